import numpy as np
import pytest

from project4.geometry import wrap_angle
from project4.localization.clustering import cluster_labels, clusters, labelled_clusters
from project4.testing import seeded_rng


def test_cluster_mean_with_yaw_near_pi():
    rng = seeded_rng(0)
    n = 4000
    yaw = np.pi + 0.05 * rng.standard_normal(n)           # straddles +-pi
    p = np.column_stack([1.0 + 0.05 * rng.standard_normal(n), -2.0 + 0.05 * rng.standard_normal(n),
                         wrap_angle(yaw)])
    cl = clusters(p, np.ones(n))
    assert len(cl) == 1                                      # bins across +-pi are neighbours
    c = cl[0]
    assert abs(np.angle(np.exp(1j * (c.mean[2] - np.pi)))) < 0.005
    assert c.mean[:2] == pytest.approx([1.0, -2.0], abs=0.005)
    assert c.cov[0, 0] == pytest.approx(0.05 ** 2, rel=0.1)
    assert c.cov[2, 2] == pytest.approx(0.05 ** 2, rel=0.1)  # circular variance -2 ln R ~ sigma^2
    assert c.weight == pytest.approx(1.0)


def test_two_clusters_weighted_heaviest_first():
    rng = seeded_rng(1)
    a = np.column_stack([rng.normal(0, 0.05, 500), rng.normal(0, 0.05, 500), rng.normal(0, 0.02, 500)])
    b = np.column_stack([rng.normal(5, 0.05, 300), rng.normal(5, 0.05, 300), rng.normal(1, 0.02, 300)])
    p = np.vstack([a, b])
    w = np.concatenate([np.full(500, 0.1), np.full(300, 1.0)])   # b is heavier despite fewer particles
    labels, n = cluster_labels(p)
    assert n == 2
    cl = clusters(p, w)
    assert cl[0].mean[:2] == pytest.approx([5, 5], abs=0.02) and cl[0].count == 300
    assert cl[0].weight == pytest.approx(300 / 350)
    assert cl[1].weight == pytest.approx(50 / 350)
    # each pose's label indexes the heaviest-first list: b's poses (the heavier) are cluster 0
    cl2, lab = labelled_clusters(p, w)
    assert [c.weight for c in cl2] == [c.weight for c in cl]
    assert (lab[500:] == 0).all() and (lab[:500] == 1).all()
    # weighted mean inside a cluster
    q = np.array([[0.1, 0.1, 0.0], [0.2, 0.1, 0.0]])
    c = clusters(q, np.array([3.0, 1.0]))[0]
    assert c.mean[0] == pytest.approx(0.125)
    assert c.cov[0, 0] == pytest.approx(0.75 * 0.025 ** 2 + 0.25 * 0.075 ** 2)


def test_diagonal_neighbours_join():
    p = np.array([[0.25, 0.25, 0.0], [0.75, 0.75, 0.0], [1.25, 1.25, np.deg2rad(12)], [3.0, 3.0, 0.0]])
    labels, n = cluster_labels(p)
    assert n == 2 and labels[0] == labels[1] == labels[2] != labels[3]


def test_dense_and_graph_labelling_agree():
    from project4.localization.clustering import _labels_graph
    from project4.localization.kld import BIN_SIZE
    rng = seeded_rng(5)
    centres = rng.uniform(-5, 5, (30, 3))
    centres[:, 2] = rng.uniform(-np.pi, np.pi, 30)
    p = np.repeat(centres, 40, axis=0) + rng.normal(0, [0.3, 0.3, 0.2], (1200, 3))
    p[:, 2] = wrap_angle(p[:, 2])
    la, na = cluster_labels(p)
    from project4.localization.kld import bin_keys
    lb, nb = _labels_graph(bin_keys(p), BIN_SIZE)
    assert na == nb
    # same partition: a bijection between the label sets
    pairs = set(zip(la.tolist(), lb.tolist()))
    assert len(pairs) == na


def _union_find_partition(poses):
    """Cluster id per pose by union-find over the occupied bins (26 neighbours, yaw bins cyclic)."""
    from project4.localization.kld import bin_keys, n_angle_bins
    keys = [tuple(k) for k in bin_keys(poses)]
    na = n_angle_bins()
    parent = {k: k for k in keys}

    def find(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k
    for k in set(keys):
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    nb = (k[0] + dx, k[1] + dy, (k[2] + dz) % na)
                    if nb in parent:
                        parent[find(k)] = find(nb)
    return [find(k) for k in keys]


@pytest.mark.parametrize('yaw_std', [0.05, 0.3, 1.0, 3.0])
def test_labels_across_yaw_pi_are_the_bins_connected_components(yaw_std):
    rng = seeded_rng(70)
    for _ in range(20):
        n = int(rng.integers(2, 300))
        poses = np.column_stack([rng.normal(0.0, 1.0, (n, 2)), wrap_angle(np.pi + rng.normal(0.0, yaw_std, n))])
        labels, count = cluster_labels(poses)
        ref = _union_find_partition(poses)
        assert count == len(set(ref))
        assert len(set(zip(labels.tolist(), ref))) == count      # one reference component per label
