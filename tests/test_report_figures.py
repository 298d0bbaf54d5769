"""The thesis' figures from synthetic data: files written, the contour slice, NaN handled."""

import numpy as np
import pytest

from graspsim.learn import ExperimentConfig, make_surrogate_grasps, run_experiment
from graspsim.report import figures as F

CONFIG = ExperimentConfig(n_splits=4, bin_sizes=(30,), energy_thresholds=(20.0, 30.0, 40.0),
                          n_jobs=1)


@pytest.fixture(scope="module")
def grasps():
    return make_surrogate_grasps(240, 11, seed=3)


@pytest.fixture(scope="module")
def contours(grasps):
    return F.contour_data(grasps, config=CONFIG, grid=40)


def _written(paths):
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    for p in paths:
        assert p.stat().st_size > 1000, p
    assert paths[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths[1].read_bytes()[:5] == b"%PDF-"


def test_histograms(tmp_path, grasps):
    _written(F.energy_histogram(grasps.energy, tmp_path / "energy"))
    _written(F.success_rate_histogram(grasps.success_rate, tmp_path / "rates"))
    assert F.trials_per_grasp(grasps.success_rate) == 10
    assert F.trials_per_grasp([0.0, 1 / 3, 2 / 3, 1.0]) == 3


def test_histograms_survive_nan_and_constant_values(tmp_path):
    _written(F.energy_histogram([25.0, 25.0, np.nan], tmp_path / "flat"))
    _written(F.success_rate_histogram([1.0, 1.0, np.nan], tmp_path / "ones"))


def test_contour_data_is_a_slice_through_the_plane(grasps, contours):
    assert contours.pc1.shape == (40,) and contours.pc2.shape == (40,)
    assert [p.classifier for p in contours.panels] == ["global_gp", "global_lr", "local_lr"]
    n_test = len(contours.test_truth)
    assert contours.test_pc.shape == (n_test, 2) and n_test == 80
    plane = F.DisplayPlane.fit(grasps.features)
    np.testing.assert_allclose(plane.project(plane.lift(contours.test_pc)), contours.test_pc,
                               atol=1e-9)
    for panel in contours.panels:
        assert panel.probability.shape == (40, 40)
        assert ((panel.probability >= 0) & (panel.probability <= 1)).all()
        assert panel.accepted.dtype == bool and panel.test_accepted.shape == (n_test,)
        assert 0 <= panel.n_accepted_leaves <= panel.n_leaves
        # the filter at 0.8 abstains somewhere: the synthetic surrogate is wrong in half the space
        assert not panel.test_accepted.all()


def test_contour_and_gallery_figures(tmp_path, contours):
    _written(F.contour_figure(contours, tmp_path / "fig41"))
    rows = F.pick_grasps(contours.all_pc, 5)
    assert len(set(rows)) == 5
    images = [np.full((60, 80, 3), 40 * i, dtype=np.uint8) for i in range(5)]
    labels = [f"grasp {i}" for i in rows]
    _written(F.grasp_gallery_figure(contours, contours.all_pc[rows], images, labels,
                                    tmp_path / "fig42", classifier="global_lr"))
    with pytest.raises(ValueError, match="same length"):
        F.grasp_gallery_figure(contours, contours.all_pc[rows], images[:2], labels, tmp_path / "x")


def test_pick_grasps_spreads_and_prefers_new_groups():
    pcs = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [-5.0, -5.0], [5.1, 5.0]])
    picked = F.pick_grasps(pcs, 3)
    assert picked[0] == 1  # nearest the mean (1.04, 1.0)
    assert set(picked[1:]) == {3, 4}  # then the farthest points
    groups = ["a", "a", "b", "b", "c"]
    picked = F.pick_grasps(pcs, 3, groups=groups)
    assert len({groups[i] for i in picked}) == 3
    assert F.pick_grasps(pcs, 10) and len(F.pick_grasps(pcs, 10)) == 5
    assert F.pick_grasps(np.zeros((0, 2)), 3) == []


def test_precision_figure_with_undefined_splits(tmp_path, grasps):
    result = run_experiment(grasps, CONFIG.replace(energy_thresholds=(30.0,)))
    _written(F.precision_cutoff_figure(result, tmp_path / "fig43"))
    # a grid where nothing is predicted positive at high cutoffs: NaN precision, still drawn
    nan_result = run_experiment(make_surrogate_grasps(30, 11, seed=1),
                                CONFIG.replace(energy_thresholds=(30.0,), bin_sizes=(3,)))
    p = nan_result.split_metrics("global_gp", 3, 30.0, 0.9)["precision"]
    assert np.isnan(p).any()
    _written(F.precision_cutoff_figure(nan_result, tmp_path / "fig43_nan", thesis=False))
