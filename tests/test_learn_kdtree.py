"""The kd-tree against the thesis' pseudocode worked by hand, and its invariants."""

import numpy as np
import pytest

from graspsim.learn import KDTreePartition


def leaves(tree: KDTreePartition) -> list[list[int]]:
    return [sorted(rows.tolist()) for rows in tree.leaf_indices_]


# Eight points in 2-D, worked through the pseudocode with maxPoints = 3:
#   root, dim 0: median(1..8) = 4.5 -> left rows 0-3 (x < 4.5), right rows 4-7
#   left, dim 1: median(8, 3, 6, 1) = 4.5 -> leaf {1, 3} (y < 4.5), leaf {0, 2}
#   right, dim 1: median(9, 2, 7, 4) = 5.5 -> leaf {5, 7}, leaf {4, 6}
EIGHT = np.array([[1, 8], [2, 3], [3, 6], [4, 1], [5, 9], [6, 2], [7, 7], [8, 4]], float)


def test_eight_points_give_the_leaves_worked_by_hand():
    tree = KDTreePartition(bin_size=3).fit(EIGHT)
    assert leaves(tree) == [[1, 3], [0, 2], [5, 7], [4, 6]]
    assert tree.split_dim_[0] == 0 and tree.pivot_[0] == 4.5
    assert tree.depth_ == 2


def test_median_point_goes_right_and_dimensions_cycle():
    # A ninth point (9, 5) makes the counts odd, so medians fall on points:
    #   root, dim 0: median(1..9) = 5 -> left rows 0-3, right rows 4-8 (x >= 5 keeps x = 5)
    #   left as before; right, dim 1: median(9, 2, 7, 4, 5) = 5 -> leaf {5, 7}; rows 4, 6, 8
    #   (y >= 5, three points, not < 3) split again on dim 0 (cycled): median(5, 7, 9) = 7
    #   -> leaf {4}, leaf {6, 8}
    X = np.vstack([EIGHT, [9, 5]])
    tree = KDTreePartition(bin_size=3).fit(X)
    assert leaves(tree) == [[1, 3], [0, 2], [5, 7], [4], [6, 8]]
    assert tree.pivot_[0] == 5.0


def test_node_of_exactly_bin_size_points_is_split():
    # The pseudocode's "|x| < maxPoints" is a leaf, so a node of maxPoints points is split.
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    assert leaves(KDTreePartition(bin_size=4).fit(X)) == [[0, 1], [2, 3]]
    assert leaves(KDTreePartition(bin_size=5).fit(X)) == [[0, 1, 2, 3]]


def test_degenerate_median_tries_the_next_dimension():
    # Column 0 is mostly 0: its median is 0 and nothing is < 0, so the root splits on column 1
    # (median 3.5). Rows 0-2 again have column 0 all equal and split on column 1 (median 2);
    # rows 3-5 are back on column 0 (median 1).
    X = np.array([[0, 1], [0, 2], [0, 3], [0, 4], [1, 5], [2, 6]], float)
    tree = KDTreePartition(bin_size=3).fit(X)
    assert tree.split_dim_[0] == 1 and tree.pivot_[0] == 3.5
    assert leaves(tree) == [[0], [1, 2], [3], [4, 5]]


def test_identical_points_make_one_leaf():
    # No dimension can separate them: the guard makes a leaf (the only oversized leaf possible).
    X = np.ones((10, 3))
    tree = KDTreePartition(bin_size=3).fit(X)
    assert leaves(tree) == [list(range(10))]
    np.testing.assert_array_equal(tree.apply(X), 0)


@pytest.mark.parametrize(
    "n, d, bin_size", [(50, 2, 5), (174, 11, 10), (174, 11, 30), (300, 3, 40)]
)
def test_leaves_are_small_partition_the_rows_and_hold_their_queries(n, d, bin_size):
    rng = np.random.default_rng(n + d + bin_size)
    X = rng.normal(size=(n, d))
    tree = KDTreePartition(bin_size=bin_size).fit(X)
    assert np.all(tree.leaf_sizes_ < bin_size)
    rows = np.concatenate(tree.leaf_indices_)
    np.testing.assert_array_equal(np.sort(rows), np.arange(n))  # disjoint and complete
    leaf_of_row = tree.apply(X)
    for leaf, members in enumerate(tree.leaf_indices_):
        np.testing.assert_array_equal(leaf_of_row[members], leaf)
    # Copies of training points land where the originals are, one row at a time as well.
    np.testing.assert_array_equal(tree.apply(X[::-1]), leaf_of_row[::-1])
    assert tree.apply(X[7:8])[0] == leaf_of_row[7]


def test_new_points_follow_the_splits():
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(120, 3))
    tree = KDTreePartition(bin_size=10).fit(X)
    queries = rng.uniform(-0.2, 1.2, size=(500, 3))
    got = tree.apply(queries)
    for q, leaf in zip(queries, got, strict=True):
        node = 0
        while tree.split_dim_[node] >= 0:
            d = tree.split_dim_[node]
            node = tree.left_[node] if q[d] < tree.pivot_[node] else tree.right_[node]
        assert tree.node_leaf_[node] == leaf


def test_standardising_does_not_change_the_partition():
    rng = np.random.default_rng(3)
    X = rng.lognormal(size=(200, 5)) * [1, 10, 100, 0.1, 669]
    Z = (X - X.mean(axis=0)) / X.std(axis=0)
    a = KDTreePartition(bin_size=20).fit(X)
    b = KDTreePartition(bin_size=20).fit(Z)
    assert leaves(a) == leaves(b)


@pytest.mark.parametrize("bad", [1, 0, 2.5, True, "30"])
def test_bad_bin_size_is_refused(bad):
    with pytest.raises(ValueError, match="bin_size"):
        KDTreePartition(bin_size=bad).fit(EIGHT)


def test_query_with_wrong_width_is_refused():
    tree = KDTreePartition(bin_size=3).fit(EIGHT)
    with pytest.raises(ValueError, match="features"):
        tree.apply(np.zeros((2, 3)))
