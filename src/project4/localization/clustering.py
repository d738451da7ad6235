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
    cols = keys.T.copy()                      # (3, N): the reductions run along contiguous rows
    na = n_angle_bins(bin_size)
    yaw_bins = np.zeros(na, dtype=bool)
    yaw_bins[cols[2]] = True
    if yaw_bins[0] and yaw_bins[-1] and not yaw_bins.all():
        # the poses straddle yaw +-pi but leave a yaw bin empty: renumber the yaw bins cyclically so that the
        # empty one is last; no two occupied bins are neighbours across it, so the components are the same
        # and the grid needs no wrap-around
        gap = int(np.flatnonzero(~yaw_bins)[0])
        cols[2] -= gap + 1
        cols[2] %= na
    lo = cols.min(axis=1)
    span = cols.max(axis=1) - lo + 1
    if int(np.prod(span)) + span[0] * span[1] <= _DENSE_LIMIT:
        cols -= lo[:, None]
        return _labels_dense(cols, span, na)
    return _labels_graph(keys, bin_size)


def _labels_dense(k, span, na):
    """Connected components on a dense grid of the bins' bounding box (k: (3, N) bin indices from its corner);
    yaw bins wrap when they span all."""
    wrap = span[2] == na
    sx, sy, sz = int(span[0]), int(span[1]), int(span[2]) + (1 if wrap else 0)
    flat = (k[0] * sy + k[1]) * sz + k[2]      # each pose's bin in the grid, C order
    grid = np.zeros(sx * sy * sz, dtype=bool)
    grid[flat] = True
    grid = grid.reshape(sx, sy, sz)
    if wrap:
        grid[:, :, -1] = grid[:, :, 0]        # bin 0 again after the last bin: wrap-around neighbours
    lab, n = ndimage.label(grid, structure=_STRUCTURE)
    if not wrap:
        # every component holds a pose's bin: the labels 1..n are all taken, in the order np.unique gives
        return lab.ravel()[flat].astype(np.int64) - 1, int(n)
    a, b = lab[:, :, -1].ravel(), lab[:, :, 0].ravel()
    pairs = (a > 0) & (a != b)
    if pairs.any():
        g = coo_matrix((np.ones(int(pairs.sum())), (a[pairs], b[pairs])), shape=(n + 1, n + 1))
        _, comp = connected_components(g, directed=False)
        lab = comp[lab]
    uniq, labels = np.unique(lab.ravel()[flat], return_inverse=True)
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
    # per pose: w, w x, w y, w cos, w sin, w x^2, w x y, w y^2; summed per cluster
    q = np.empty((8, p.shape[0]))
    q[0] = w
    np.multiply(w, p[:, 0], out=q[1])
    np.multiply(w, p[:, 1], out=q[2])
    np.multiply(w, np.cos(p[:, 2]), out=q[3])
    np.multiply(w, np.sin(p[:, 2]), out=q[4])
    np.multiply(q[1], p[:, 0], out=q[5])
    np.multiply(q[1], p[:, 1], out=q[6])
    np.multiply(q[2], p[:, 1], out=q[7])
    if n_clusters == 1:
        sums = q.sum(axis=1)[:, None]
        count = np.array([p.shape[0]])
    else:
        sums = np.stack([np.bincount(labels, weights=row, minlength=n_clusters) for row in q])
        count = np.bincount(labels, minlength=n_clusters)
    sw = sums[0]
    safe = np.where(sw > 0, sw, 1.0)
    mx, my, mc, ms, sxx, sxy, syy = sums[1:] / safe
    cxx = sxx - mx * mx
    cxy = sxy - mx * my
    cyy = syy - my * my
    r = np.clip(np.hypot(mc, ms), 1e-300, 1.0)
    caa = -2.0 * np.log(r)
    yaw = np.arctan2(ms, mc)
    out = []
    for c in range(n_clusters):
        cov = np.array([[max(cxx[c], 0.0), cxy[c], 0.0], [cxy[c], max(cyy[c], 0.0), 0.0], [0.0, 0.0, caa[c]]])
        out.append(Cluster(float(sw[c]), np.array([mx[c], my[c], yaw[c]]), cov, int(count[c])))
    return out


def set_stats(poses, weights):
    """The Cluster of poses (N, 3) with weights (N,) taken as one set: its weight, mean and covariance."""
    return cluster_stats(poses, weights, np.zeros(len(poses), dtype=np.int64), 1)[0]


def clusters(poses, weights, bin_size=BIN_SIZE):
    """Clusters of poses (N, 3) with weights (N,), heaviest first."""
    return labelled_clusters(poses, weights, bin_size)[0]


def labelled_clusters(poses, weights, bin_size=BIN_SIZE):
    """(clusters heaviest first, labels (N,)): each pose's index into that list."""
    labels, n = cluster_labels(poses, bin_size)
    if n == 0:
        return [], labels
    stats = cluster_stats(poses, weights, labels, n)
    order = sorted(range(n), key=lambda k: -stats[k].weight)
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    return [stats[k] for k in order], rank[labels]
