"""Clusters of particles: connected sets of occupied KLD histogram bins (amcl's pf_cluster_stats).

Two occupied bins are connected when their indices differ by at most 1 in x, y and yaw (26
neighbours), yaw bins wrapping around (+pi next to -pi). Each cluster gets its total weight, the
weighted mean of x, y, the circular weighted mean of yaw, and the covariance: the weighted 2x2
(x, y) covariance and the circular yaw variance -2 ln R (R the mean resultant length of the normalized
weights; amcl takes R from the cluster's unnormalized sums, which inflates the variance by -2 ln(weight)).
"""
from typing import NamedTuple

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from project4.localization.kld import BIN_SIZE, bin_keys, n_angle_bins, pack_keys, unpack_keys

# half of the 26 neighbour offsets: the graph is undirected, so (a, b, c) covers (-a, -b, -c) too
_NEIGHBOURS = np.array([(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
                        if (a, b, c) > (0, 0, 0)], dtype=np.int64)


class Cluster(NamedTuple):
    """weight: summed normalized weight; mean (3,) (x [m], y [m], yaw [rad]); cov (3, 3); count: particles."""
    weight: float
    mean: np.ndarray
    cov: np.ndarray
    count: int


_DENSE_LIMIT = 4_000_000   # bins in the bounding box up to which labelling uses a dense grid
_STRUCTURE = np.ones((3, 3, 3), dtype=bool)


def cluster_labels(poses, bin_size=BIN_SIZE):
    """(labels (N,) int, number of clusters) for poses (N, 3)."""
    keys = bin_keys(poses, bin_size)
    if keys.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), 0
    lo = keys.min(axis=0)
    span = keys.max(axis=0) - lo + 1
    if int(np.prod(span)) + span[0] * span[1] <= _DENSE_LIMIT:
        return _labels_dense(keys - lo, span, n_angle_bins(bin_size))
    return _labels_graph(keys, bin_size)


def _labels_dense(k, span, na):
    """Connected components on a dense grid of the bins' bounding box; yaw bins wrap when they span all."""
    wrap = span[2] == na
    grid = np.zeros((span[0], span[1], span[2] + (1 if wrap else 0)), dtype=bool)
    grid[k[:, 0], k[:, 1], k[:, 2]] = True
    if wrap:
        grid[:, :, -1] = grid[:, :, 0]        # bin 0 again after the last bin: wrap-around neighbours
    lab, n = ndimage.label(grid, structure=_STRUCTURE)
    if wrap:
        a, b = lab[:, :, -1].ravel(), lab[:, :, 0].ravel()
        pairs = (a > 0) & (a != b)
        if pairs.any():
            g = coo_matrix((np.ones(int(pairs.sum())), (a[pairs], b[pairs])), shape=(n + 1, n + 1))
            _, comp = connected_components(g, directed=False)
            lab = comp[lab]
    per = lab[k[:, 0], k[:, 1], k[:, 2]]
    uniq, labels = np.unique(per, return_inverse=True)
    return labels.ravel(), int(uniq.size)


def _labels_graph(keys, bin_size):
    """Connected components of the occupied bins as a sparse graph (for huge bounding boxes)."""
    packed = pack_keys(keys)
    bins, inverse = np.unique(packed, return_inverse=True)
    nb = bins.size
    if nb == 0:
        return np.zeros(0, dtype=np.int64), 0
    bk = unpack_keys(bins)
    na = n_angle_bins(bin_size)
    src, dst = [], []
    for off in _NEIGHBOURS:
        nk = bk + off
        nk[:, 2] %= na
        q = pack_keys(nk)
        pos = np.searchsorted(bins, q)
        pos = np.minimum(pos, nb - 1)
        found = bins[pos] == q
        if found.any():
            src.append(np.flatnonzero(found))
            dst.append(pos[found])
    if src:
        s = np.concatenate(src)
        d = np.concatenate(dst)
        graph = coo_matrix((np.ones(s.size, dtype=np.int8), (s, d)), shape=(nb, nb))
        n, bin_label = connected_components(graph, directed=False)
    else:
        n, bin_label = nb, np.arange(nb)
    return bin_label[inverse.ravel()], int(n)


def cluster_stats(poses, weights, labels, n_clusters):
    """List of Cluster for each label 0..n_clusters-1 (weights need not be normalized)."""
    p = np.asarray(poses, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    def acc(v):
        return np.bincount(labels, weights=v, minlength=n_clusters)
    sw = acc(w)
    count = np.bincount(labels, minlength=n_clusters)
    safe = np.where(sw > 0, sw, 1.0)
    mx, my = acc(w * p[:, 0]) / safe, acc(w * p[:, 1]) / safe
    mc, ms = acc(w * np.cos(p[:, 2])) / safe, acc(w * np.sin(p[:, 2])) / safe
    cxx = acc(w * p[:, 0] ** 2) / safe - mx * mx
    cxy = acc(w * p[:, 0] * p[:, 1]) / safe - mx * my
    cyy = acc(w * p[:, 1] ** 2) / safe - my * my
    r = np.clip(np.hypot(mc, ms), 1e-300, 1.0)
    caa = -2.0 * np.log(r)
    out = []
    for c in range(n_clusters):
        cov = np.array([[max(cxx[c], 0.0), cxy[c], 0.0], [cxy[c], max(cyy[c], 0.0), 0.0], [0.0, 0.0, caa[c]]])
        out.append(Cluster(float(sw[c]), np.array([mx[c], my[c], np.arctan2(ms[c], mc[c])]), cov, int(count[c])))
    return out


def clusters(poses, weights, bin_size=BIN_SIZE):
    """Clusters of poses (N, 3) with weights (N,), heaviest first."""
    labels, n = cluster_labels(poses, bin_size)
    if n == 0:
        return []
    return sorted(cluster_stats(poses, weights, labels, n), key=lambda c: -c.weight)
