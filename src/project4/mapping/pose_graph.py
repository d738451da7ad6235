"""A 2-D pose graph and its sparse least-squares optimization (Levenberg-Marquardt on SE(2)).

Nodes are poses x_k = (x, y, theta) [m, m, rad] in the map frame; an edge (i, j, z, Omega) says that pose j
seen from pose i is z (3,) (relative(x_i, x_j), in the frame of node i) with information Omega (3, 3) (the
inverse covariance of (x, y, theta) in that frame). The error of an edge is

    e = (R_i^T (t_j - t_i) - z_xy, wrap(theta_j - theta_i - z_theta))

and the optimizer minimizes sum_e rho(e^T Omega e) over all nodes but the first (fixed: it anchors the
map frame), as Karto's SPA solver or g2o do (Konolige et al., Efficient sparse pose adjustment for 2D
mapping, 2010): every iteration assembles the Jacobians of all edges at once (numpy), the normal equations
H dx = -b as a scipy.sparse matrix, and solves them with spsolve; the damping lambda (Levenberg-Marquardt)
grows when a step does not lower the cost and shrinks when it does. Edges marked robust (loop closures)
use a Huber kernel on their Mahalanobis distance (huber [sigmas]): a closure that disagrees with the rest
of the graph by more than that is weighted down instead of bending the whole map to it.
"""
from typing import NamedTuple

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from project4.geometry import relative, wrap_angle


class PoseGraphError(ValueError):
    """An edge or node that cannot be used (unknown node, non-finite values, bad information matrix)."""


class OptimizeResult(NamedTuple):
    """Summary of an optimization: cost before / after (sum of robust squared Mahalanobis errors), iterations."""
    initial_cost: float
    final_cost: float
    iterations: int


def edge_errors(poses, i, j, z):
    """Errors (E, 3) of edges i (E,), j (E,) with measurements z (E, 3) at node poses (K, 3)."""
    pi, pj = poses[i], poses[j]
    c, s = np.cos(pi[:, 2]), np.sin(pi[:, 2])
    dx = pj[:, 0] - pi[:, 0]
    dy = pj[:, 1] - pi[:, 1]
    e = np.empty((len(i), 3))
    e[:, 0] = c * dx + s * dy - z[:, 0]
    e[:, 1] = -s * dx + c * dy - z[:, 1]
    e[:, 2] = wrap_angle(pj[:, 2] - pi[:, 2] - z[:, 2])
    return e


def edge_jacobians(poses, i, j):
    """Jacobians (E, 3, 6) of the edge errors with respect to (x_i, x_j)."""
    pi, pj = poses[i], poses[j]
    c, s = np.cos(pi[:, 2]), np.sin(pi[:, 2])
    dx = pj[:, 0] - pi[:, 0]
    dy = pj[:, 1] - pi[:, 1]
    jac = np.zeros((len(i), 3, 6))
    jac[:, 0, 0], jac[:, 0, 1], jac[:, 0, 2] = -c, -s, -s * dx + c * dy
    jac[:, 1, 0], jac[:, 1, 1], jac[:, 1, 2] = s, -c, -c * dx - s * dy
    jac[:, 2, 2] = -1.0
    jac[:, 0, 3], jac[:, 0, 4] = c, s
    jac[:, 1, 3], jac[:, 1, 4] = -s, c
    jac[:, 2, 5] = 1.0
    return jac


def huber_weights(chi2, delta):
    """IRLS weights (E,) of the Huber kernel on Mahalanobis distances sqrt(chi2) (E,), threshold delta (inf: 1)."""
    r = np.sqrt(np.maximum(chi2, 0.0))
    return np.where(r <= delta, 1.0, delta / np.maximum(r, 1e-12))


def huber_cost(chi2, delta):
    """Robust cost (E,) of squared Mahalanobis distances chi2 (E,): chi2 inside delta, linear beyond."""
    if np.isinf(delta):
        return chi2
    r = np.sqrt(np.maximum(chi2, 0.0))
    return np.where(r <= delta, chi2, 2.0 * delta * r - delta * delta)


class PoseGraph:
    """Nodes (K, 3) and edges of a 2-D pose graph (see the module docstring).

    huber: threshold [Mahalanobis sigmas] of the Huber kernel on robust edges (loop closures; inf: plain least
    squares). Below it the kernel is quadratic, so a closure the rest of the graph can absorb within huber sigmas
    is fitted exactly as by least squares; only one the graph disagrees with by more is weighted down.
    """

    def __init__(self, huber=3.0):
        if not huber > 0:
            raise PoseGraphError(f'huber must be > 0, got {huber!r}')
        self.huber = float(huber)
        self._poses = np.zeros((0, 3))
        self._count = 0
        self._edges = []   # (i, j, z (3,), info (3, 3), robust)

    def __len__(self):
        return self._count

    @property
    def poses(self):
        """(K, 3) node poses [m, m, rad] in the map frame (a view; copy before changing)."""
        return self._poses[:self._count]

    @property
    def edge_count(self):
        return len(self._edges)

    def loop_edges(self):
        """List of (i, j) of the robust (loop closure) edges."""
        return [(e[0], e[1]) for e in self._edges if e[4]]

    def add_node(self, pose):
        """Append a node at pose (3,); returns its index."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not np.isfinite(pose).all():
            raise PoseGraphError(f'node pose is not finite: {pose}')
        if self._count == self._poses.shape[0]:
            grown = np.zeros((max(64, 2 * self._count), 3))
            grown[:self._count] = self._poses[:self._count]
            self._poses = grown
        self._poses[self._count] = pose
        self._count += 1
        return self._count - 1

    def set_poses(self, poses):
        """Replace all node poses (K, 3)."""
        poses = np.asarray(poses, dtype=float)
        if poses.shape != (self._count, 3) or not np.isfinite(poses).all():
            raise PoseGraphError(f'need finite poses of shape {(self._count, 3)}, got {poses.shape}')
        self._poses[:self._count] = poses

    def add_edge(self, i, j, z, information, robust=False):
        """Constraint: node j seen from node i is z (3,) with information (3, 3) (symmetric, positive definite)."""
        i, j = int(i), int(j)
        if not (0 <= i < self._count and 0 <= j < self._count) or i == j:
            raise PoseGraphError(f'edge between nodes {i} and {j} of {self._count}')
        z = np.asarray(z, dtype=float).reshape(3)
        info = np.asarray(information, dtype=float).reshape(3, 3)
        if not (np.isfinite(z).all() and np.isfinite(info).all()):
            raise PoseGraphError(f'edge {i} -> {j}: measurement or information not finite')
        info = 0.5 * (info + info.T)
        if np.linalg.eigvalsh(info).min() <= 0:
            raise PoseGraphError(f'edge {i} -> {j}: information matrix is not positive definite')
        self._edges.append((i, j, z, info, bool(robust)))

    def remove_last_edge(self):
        """Drop the most recently added edge (a closure found inconsistent after optimizing)."""
        self._edges.pop()

    def _arrays(self):
        i = np.array([e[0] for e in self._edges], dtype=np.int64)
        j = np.array([e[1] for e in self._edges], dtype=np.int64)
        z = np.array([e[2] for e in self._edges]).reshape(-1, 3)
        info = np.array([e[3] for e in self._edges]).reshape(-1, 3, 3)
        robust = np.array([e[4] for e in self._edges], dtype=bool)
        return i, j, z, info, robust

    def _cost(self, poses, i, j, z, info, robust):
        e = edge_errors(poses, i, j, z)
        chi2 = np.einsum('ei,eij,ej->e', e, info, e)
        cost = np.where(robust, huber_cost(chi2, self.huber), chi2)
        return float(cost.sum()), e, chi2

    def chi2(self):
        """(E,) squared Mahalanobis errors of all edges at the current poses, in insertion order."""
        if not self._edges:
            return np.zeros(0)
        i, j, z, info, robust = self._arrays()
        return self._cost(self.poses, i, j, z, info, robust)[2]

    def optimize(self, iterations=20, tolerance=1e-6, damping=1e-4):
        """Levenberg-Marquardt over all nodes but node 0; updates the poses, returns an OptimizeResult.

        Stops after `iterations` steps or when the cost falls by less than `tolerance` (relative).
        """
        if not self._edges or self._count < 2:
            return OptimizeResult(0.0, 0.0, 0)
        i, j, z, info, robust = self._arrays()
        poses = self.poses.copy()
        n = self._count
        cost, e, chi2 = self._cost(poses, i, j, z, info, robust)
        initial = cost
        lam = float(damping)
        cols = np.concatenate([3 * i[:, None] + np.arange(3), 3 * j[:, None] + np.arange(3)], axis=1)   # (E, 6)
        rows_h = np.repeat(cols, 6, axis=1).ravel()
        cols_h = np.tile(cols, (1, 6)).ravel()
        done = 0
        for done in range(1, iterations + 1):
            w = np.where(robust, huber_weights(chi2, self.huber), 1.0)
            wi = info * w[:, None, None]
            jac = edge_jacobians(poses, i, j)                                  # (E, 3, 6)
            jt_w = np.einsum('eki,ekl->eil', jac, wi)                          # (E, 6, 3)
            h_blocks = np.einsum('eil,elj->eij', jt_w, jac)                    # (E, 6, 6)
            g_blocks = np.einsum('eil,el->ei', jt_w, e)                        # (E, 6)
            h = sparse.coo_matrix((h_blocks.ravel(), (rows_h, cols_h)), shape=(3 * n, 3 * n)).tocsr()
            g = np.bincount(cols.ravel(), weights=g_blocks.ravel(), minlength=3 * n)
            h = h[3:, 3:]
            g = g[3:]
            diag = h.diagonal()
            improved = False
            for _ in range(10):
                step = spsolve((h + sparse.diags(lam * (diag + 1e-9))).tocsc(), -g)
                if not np.isfinite(step).all():
                    lam *= 10.0
                    continue
                trial = poses.copy()
                trial[1:] += step.reshape(-1, 3)
                trial[:, 2] = wrap_angle(trial[:, 2])
                new_cost, new_e, new_chi2 = self._cost(trial, i, j, z, info, robust)
                if new_cost <= cost:
                    improved = True
                    lam = max(lam / 10.0, 1e-9)
                    break
                lam *= 10.0
            if not improved:
                break
            drop = cost - new_cost
            poses, cost, e, chi2 = trial, new_cost, new_e, new_chi2
            if drop <= tolerance * max(initial, 1e-12):
                break
        self._poses[:n] = poses
        return OptimizeResult(initial, cost, done)

    def relative_pose(self, i, j):
        """Pose (3,) of node j in the frame of node i at the current estimate."""
        return relative(self.poses[i], self.poses[j])
