"""The thesis' kd-tree (section 3.2.1): a multi-resolution partition of grasp space.

The tree is built exactly as the thesis' pseudocode::

    function kd-tree(x, maxPoints, dim)
        if |x| < maxPoints: return node(x)                  # a leaf
        pivot = median(x[dim])
        x1 = all xi in x where xi[dim] <  pivot             # left child
        x2 = all xi in x where xi[dim] >= pivot             # right child
        recurse on x1 and x2 with dim + 1 (cycling over the dimensions)

Two notes on the thesis' text:

- The prose says "every node in the tree contains at most maxPoints", the pseudocode makes a
  leaf when ``|x| < maxPoints``. We follow the pseudocode: a node of exactly ``bin_size``
  points is split, so every leaf holds *fewer* than ``bin_size`` points (but see the guard).
- The pseudocode does not say what to do when the split is degenerate. The right side can never be
  empty (the largest value is ``>=`` the median), but the left side is empty whenever at least half
  of the values equal the smallest one (ties, for example a metric that is often exactly 0). The
  guard: try the following dimensions in cyclic order and split on the first one whose left side
  is non-empty; the children then continue with the dimension after the one used. If no dimension
  separates the points (all of them are identical), the node becomes a leaf even though it holds
  ``bin_size`` or more points. This is the only way a leaf can reach ``bin_size``.

The median is :func:`numpy.median` (the mean of the two middle values for an even count), so the
partition does not change under a per-feature increasing affine map such as standardisation: it
does not matter whether the tree is built on raw or standardised features.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted, validate_data


class KDTreePartition(BaseEstimator):
    """Partition of feature space into the leaves of the thesis' kd-tree.

    Parameters
    ----------
    bin_size : int, >= 2
        The thesis' ``maxPoints`` ("bin size"): a node with fewer points is a leaf.

    Attributes
    ----------
    n_features_in_ : int
    n_leaves_ : int
    leaf_indices_ : list of (m_leaf,) int arrays
        Rows of the fitting data in each leaf, leaves numbered left to right (depth first, the
        ``<`` child before the ``>=`` child).
    leaf_sizes_ : (n_leaves,) int
    split_dim_ : (n_nodes,) int
        Dimension each node splits on, ``-1`` for a leaf. Node 0 is the root.
    pivot_ : (n_nodes,) float
        Median each node splits at (NaN for a leaf).
    left_, right_ : (n_nodes,) int
        Children of each node (``-1`` for a leaf).
    node_leaf_ : (n_nodes,) int
        Leaf number of each leaf node, ``-1`` for an inner node.
    depth_ : int
        Number of splits on the longest root-to-leaf path.
    """

    def __init__(self, bin_size: int = 30):
        self.bin_size = bin_size

    def fit(self, X, y=None) -> KDTreePartition:
        """Build the tree on ``X : (n, d) float`` (finite). ``y`` is ignored."""
        if (
            not isinstance(self.bin_size, numbers.Integral)
            or isinstance(self.bin_size, bool)
            or self.bin_size < 2
        ):
            raise ValueError(f"bin_size must be an integer >= 2, got {self.bin_size!r}")
        X = validate_data(self, X, dtype=np.float64)
        bin_size = int(self.bin_size)
        n, d = X.shape

        split_dim: list[int] = []
        pivot: list[float] = []
        left: list[int] = []
        right: list[int] = []
        node_leaf: list[int] = []
        leaves: list[np.ndarray] = []
        depth = 0

        def new_node() -> int:
            split_dim.append(-1)
            pivot.append(np.nan)
            left.append(-1)
            right.append(-1)
            node_leaf.append(-1)
            return len(split_dim) - 1

        # Explicit stack instead of recursion: heavy ties can make the tree deep.
        # Entries: (node id, rows under it, dimension to split on, depth). Right is pushed
        # before left so that leaves are numbered left to right.
        stack = [(new_node(), np.arange(n), 0, 0)]
        while stack:
            node, rows, dim, level = stack.pop()
            depth = max(depth, level)
            split = None if len(rows) < bin_size else _median_split(X, rows, dim)
            if split is None:
                node_leaf[node] = len(leaves)
                leaves.append(rows)
                continue
            used_dim, median, goes_left = split
            split_dim[node] = used_dim
            pivot[node] = median
            left[node] = new_node()
            right[node] = new_node()
            next_dim = (used_dim + 1) % d
            stack.append((right[node], rows[~goes_left], next_dim, level + 1))
            stack.append((left[node], rows[goes_left], next_dim, level + 1))

        self.split_dim_ = np.asarray(split_dim, dtype=np.intp)
        self.pivot_ = np.asarray(pivot, dtype=np.float64)
        self.left_ = np.asarray(left, dtype=np.intp)
        self.right_ = np.asarray(right, dtype=np.intp)
        self.node_leaf_ = np.asarray(node_leaf, dtype=np.intp)
        self.leaf_indices_ = leaves
        self.leaf_sizes_ = np.asarray([len(rows) for rows in leaves], dtype=np.intp)
        self.n_leaves_ = len(leaves)
        self.depth_ = depth
        return self

    def apply(self, X) -> np.ndarray:
        """Leaf of each point: ``X : (n, d) float`` -> ``(n,) int`` in ``[0, n_leaves_)``.

        A point follows the same comparisons as the fitting data (``<`` pivot goes left), so
        every fitting row lands in the leaf that holds it.
        """
        check_is_fitted(self, "split_dim_")
        X = validate_data(self, X, dtype=np.float64, reset=False)
        node = np.zeros(len(X), dtype=np.intp)
        active = np.flatnonzero(self.split_dim_[node] >= 0)
        while active.size:
            at = node[active]
            goes_left = X[active, self.split_dim_[at]] < self.pivot_[at]
            node[active] = np.where(goes_left, self.left_[at], self.right_[at])
            active = active[self.split_dim_[node[active]] >= 0]
        return self.node_leaf_[node]


def _median_split(X: np.ndarray, rows: np.ndarray, dim: int):
    """Median split of ``X[rows]`` on ``dim``, or the next dimension that splits (the guard).

    Returns ``(dimension used, median, (m,) bool: goes left)`` or ``None`` when no dimension
    gives a non-empty left side (all points identical).
    """
    n_dims = X.shape[1]
    for offset in range(n_dims):
        d = (dim + offset) % n_dims
        values = X[rows, d]
        median = float(np.median(values))
        goes_left = values < median
        if goes_left.any():  # the right side always holds the maximum
            return d, median, goes_left
    return None
