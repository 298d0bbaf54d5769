"""A synthetic labelled grasp table where the surrogate is trustworthy in half of the space.

For tests and the benchmark, before (or beside) the simulator's datasets. The first two features
``x0, x1`` are uniform on ``[0, 1]``; like real grasp metrics, the others are correlated with them:
feature ``j >= 2`` is ``x(j mod 2)`` plus Gaussian noise (sd 0.1), so that the first two principal
components (the global GP's inputs) carry ``x0`` and ``x1``. ``x0`` splits the space into halves:

- *trusted* half (``x0 < 0.5``): ground-truth success probability ``p = sigmoid(20 (x1 - 0.5))``
  and an energy that agrees with it, ``30 - 50 (x1 - 0.6)`` plus Gaussian noise (sd 2), so
  ``energy < 30`` roughly where ``x1 > 0.6``, where the truth is a success.
- *untrusted* half (``x0 >= 0.5``): the energy is uniform on ``[5, 55]`` and the success
  probability is uniform on ``[0, 1]``, both independent of the features and of each other.

The success rate is the fraction of 10 simulated shake trials that held, ``Binomial(10, p) / 10``,
so ``success_rate >= 0.8`` is the ground truth as in the thesis.
"""

from __future__ import annotations

import numpy as np

from graspsim.learn.dataset import LabelledGrasps
from graspsim.schema import METRIC_NAMES, SURROGATE_COLUMN, TRUTH_COLUMN

#: Shake trials per grasp, as in the thesis.
N_TRIALS = 10


def surrogate_trusted(features: np.ndarray) -> np.ndarray:
    """Where the synthetic surrogate agrees with the truth: ``(n, d)`` -> ``(n,) bool``."""
    return np.asarray(features)[:, 0] < 0.5


def make_surrogate_grasps(
    n_rows: int = 522, n_features: int = 11, seed: int | np.random.Generator = 0
) -> LabelledGrasps:
    """A synthetic table of ``n_rows`` grasps with ``n_features >= 2`` features.

    Feature names are the schema's metric names when ``n_features <= 11`` (``x11``, ... beyond);
    the surrogate and truth columns are the schema's.
    """
    if n_features < 2:
        raise ValueError(f"n_features must be at least 2, got {n_features}")
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 1.0, size=(n_rows, n_features))
    X[:, 2:] = X[:, np.arange(2, n_features) % 2] + rng.normal(0.0, 0.1, (n_rows, n_features - 2))
    trusted = surrogate_trusted(X)
    p_trusted = 1.0 / (1.0 + np.exp(-20.0 * (X[:, 1] - 0.5)))
    p = np.where(trusted, p_trusted, rng.uniform(0.0, 1.0, n_rows))
    energy_trusted = 30.0 - 50.0 * (X[:, 1] - 0.6) + rng.normal(0.0, 2.0, n_rows)
    energy = np.where(trusted, energy_trusted, rng.uniform(5.0, 55.0, n_rows))
    success_rate = rng.binomial(N_TRIALS, p) / N_TRIALS
    names = tuple(METRIC_NAMES[j] if j < len(METRIC_NAMES) else f"x{j}" for j in range(n_features))
    return LabelledGrasps(features=X, energy=energy, success_rate=success_rate,
                          feature_names=names, surrogate_column=SURROGATE_COLUMN,
                          truth_column=TRUTH_COLUMN,
                          source=f"synthetic(n_rows={n_rows}, n_features={n_features})")
