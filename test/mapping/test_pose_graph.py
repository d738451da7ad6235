"""PoseGraph: a drifting square loop closed by one loop edge recovers the true poses."""
import numpy as np
import pytest

from project4.geometry import compose, relative, wrap_angle
from project4.mapping.pose_graph import PoseGraph, PoseGraphError, edge_errors, edge_jacobians
from project4.testing import seeded_rng


def square_loop(n_side=10, step=1.0):
    """True poses (K, 3) around a square of side n_side * step, ending back at the start pose."""
    poses = [np.zeros(3)]
    for side in range(4):
        for k in range(n_side):
            turn = np.pi / 2 if k == n_side - 1 else 0.0
            poses.append(compose(poses[-1], np.array([step, 0.0, turn])))
    return np.array(poses)


def test_jacobian_matches_finite_differences():
    rng = seeded_rng(0)
    poses = rng.normal(size=(2, 3))
    z = rng.normal(size=(1, 3))
    i, j = np.array([0]), np.array([1])
    jac = edge_jacobians(poses, i, j)[0]
    num = np.zeros((3, 6))
    for k in range(6):
        d = np.zeros((2, 3))
        d.reshape(-1)[k] = 1e-6
        num[:, k] = (edge_errors(poses + d, i, j, z) - edge_errors(poses - d, i, j, z))[0] / 2e-6
    assert np.allclose(jac, num, atol=1e-6)


def test_loop_edge_removes_odometry_drift():
    rng = seeded_rng(1)
    truth = square_loop()
    rel = relative(truth[:-1], truth[1:])
    noisy = rel + np.column_stack([rng.normal(0, 0.02, len(rel)), rng.normal(0, 0.02, len(rel)),
                                   0.01 + rng.normal(0, 0.002, len(rel))])   # heading drifts 0.01 rad per step
    g = PoseGraph()
    pose = truth[0]
    g.add_node(pose)
    odo_info = np.diag([1 / 0.02 ** 2, 1 / 0.02 ** 2, 1 / 0.01 ** 2])
    for k, d in enumerate(noisy):
        pose = compose(pose, d)
        g.add_node(pose)
        g.add_edge(k, k + 1, d, odo_info)
    before = np.hypot(*(g.poses[:, :2] - truth[:, :2]).T).max()
    # the last pose is the first one again: an exact loop closure
    g.add_edge(0, len(truth) - 1, relative(truth[0], truth[-1]), np.diag([1e4, 1e4, 1e5]), robust=True)
    result = g.optimize()
    after = np.hypot(*(g.poses[:, :2] - truth[:, :2]).T)
    assert before > 2.0                      # 40 steps of 0.01 rad: the loop does not close by metres
    assert result.final_cost < 0.05 * result.initial_cost
    assert after.max() < 0.25 and np.sqrt(np.mean(after ** 2)) < 0.15
    assert np.abs(wrap_angle(g.poses[:, 2] - truth[:, 2])).max() < 0.03
    assert np.allclose(g.poses[0], truth[0])  # the first node is fixed


def test_huber_limits_a_wrong_loop_edge():
    truth = square_loop(5)
    moved = {}
    for huber in (1.0, 1e9):                   # 1e9: effectively plain least squares
        g = PoseGraph(huber=huber)
        for p in truth:
            g.add_node(p)
        for k, d in enumerate(relative(truth[:-1], truth[1:])):
            g.add_edge(k, k + 1, d, np.diag([1e4, 1e4, 1e4]))
        wrong = relative(truth[0], truth[10]) + np.array([3.0, 0.0, 0.0])   # an alias 3 m off
        g.add_edge(0, 10, wrong, np.diag([1e2, 1e2, 1e2]), robust=True)
        g.optimize(iterations=50)
        moved[huber] = np.hypot(*(g.poses[:, :2] - truth[:, :2]).T).max()
    assert moved[1e9] > 1.5                    # least squares bends the square by metres
    assert moved[1.0] < 0.3 and moved[1.0] < 0.15 * moved[1e9]


def test_bad_edges_are_refused():
    g = PoseGraph()
    g.add_node(np.zeros(3))
    g.add_node(np.ones(3))
    with pytest.raises(PoseGraphError):
        g.add_edge(0, 2, np.zeros(3), np.eye(3))
    with pytest.raises(PoseGraphError):
        g.add_edge(0, 1, np.array([np.nan, 0, 0]), np.eye(3))
    with pytest.raises(PoseGraphError):
        g.add_edge(0, 1, np.zeros(3), -np.eye(3))
    with pytest.raises(PoseGraphError):
        g.add_node(np.array([0.0, np.inf, 0.0]))
