"""Car-like RRT (the course's rrtTree), vectorized with numpy.

States are (x, y, theta) [m, m, rad] of the rear axle. A tree edge is a bicycle-model arc of length d
(0 < d <= MaxStep [m]) at a constant steering angle alpha (|alpha| <= max_alpha [rad]), wheelbase L [m]:

    R = L / tan(alpha),  th' = th + d tan(alpha) / L,
    x' = x + R (sin th' - sin th),  y' = y + R (cos th - cos th')

(written as the chord d * sinc(dth / 2) at heading th + dth / 2, exact and finite for alpha = 0). Each
iteration samples a point (the goal with probability goal_bias), finds the nearest tree node (numpy over
the tree arrays) by distance plus the minimum turning radius times the bearing error beyond max_alpha (a node
facing away from the sample is far from it for a car), tries n_alpha steering angles at once with d = min(MaxStep, distance), checks
every candidate arc by sampling its points against the margin-dilated grid in one gather, and keeps the free
arc ending closest to the sample. The tree stops growing when a node lies within goal_tolerance of the goal;
`backtracking_traj` returns the course's goal-to-start list of {x, y, th, d, alpha}.
"""
from dataclasses import dataclass

import numpy as np

from project4.geometry import wrap_angle


class PlanningError(RuntimeError):
    """A path could not be planned (the message names the segment and the attempts)."""


@dataclass(frozen=True)
class RRTConfig:
    """RRT parameters (course names where the course has them)."""

    K: int = 500                # iterations per attempt
    MaxStep: float = 2.0        # [m] longest arc
    margin: int = 5             # [px] obstacle dilation for collision checks
    max_alpha: float = 0.2      # [rad] largest steering angle of an arc
    wheelbase: float = 0.325    # [m] L
    goal_bias: float = 0.2      # probability of sampling the goal
    goal_tolerance: float = 0.3  # [m] a node this close to the goal reaches it
    goal_heading_tolerance: float = 0.4  # [rad] ... and heads within this of the goal's heading (if given)
    guide_bias: float = 0.5     # probability of sampling near the guide route (when one is given)
    guide_sigma: float = 0.3    # [m] spread of guided samples
    exit_check: float = 1.0     # [m] a goal node needs a free arc this long ahead (no dead-end hand-over)
    n_alpha: int = 9            # steering angles tried per extension
    min_step: float = 0.2       # [m] shortest arc worth adding
    sample_pad: float = 2.0     # [m] the sampling box around start and goal grows by this
    retries: int = 3            # a failed segment is retried with 2x, 4x, ... the iterations

    def validate(self):
        for name in ('MaxStep', 'max_alpha', 'wheelbase', 'goal_tolerance', 'min_step'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.K < 1 or self.n_alpha < 1 or self.margin < 0 or self.retries < 0:
            raise ValueError(f'K and n_alpha must be >= 1, margin and retries >= 0; got K={self.K!r}, '
                             f'n_alpha={self.n_alpha!r}, margin={self.margin!r}, retries={self.retries!r}')
        if not (0.0 <= self.goal_bias and 0.0 <= self.guide_bias and self.goal_bias + self.guide_bias <= 1.0):
            raise ValueError(f'goal_bias and guide_bias must be >= 0 with a sum <= 1, got {self.goal_bias!r}, '
                             f'{self.guide_bias!r}')
        if self.min_step > self.MaxStep:
            raise ValueError(f'min_step ({self.min_step!r}) must not exceed MaxStep ({self.MaxStep!r})')
        if self.max_alpha >= np.pi / 2:
            raise ValueError(f'max_alpha must be below pi/2, got {self.max_alpha!r}')


def arc_end(state, d, alpha, wheelbase):
    """End states (..., 3) of bicycle arcs from state(s) (..., 3) with length d [m] and steering alpha [rad]."""
    state = np.asarray(state, dtype=float)
    x, y, th = state[..., 0], state[..., 1], state[..., 2]
    dth = np.asarray(d) * np.tan(alpha) / wheelbase
    chord = d * np.sinc(dth / (2 * np.pi))  # np.sinc(u) = sin(pi u) / (pi u)
    mid = th + dth / 2
    return np.stack(np.broadcast_arrays(x + chord * np.cos(mid), y + chord * np.sin(mid),
                                        wrap_angle(th + dth)), axis=-1)


def arc_points(state, d, alpha, wheelbase, ds):
    """Points along one or several arcs: (n_arcs, n, 3) at arc lengths 0 .. d in n = ceil(max d / ds) + 1 steps."""
    state = np.atleast_2d(np.asarray(state, dtype=float))
    d = np.broadcast_to(np.asarray(d, dtype=float), state.shape[:1])
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), state.shape[:1])
    n = int(np.ceil(np.max(d) / ds)) + 1
    frac = np.linspace(0.0, 1.0, n)
    return arc_end(state[:, None, :], d[:, None] * frac[None, :], alpha[:, None], wheelbase)


class RRTTree:
    """A car-like RRT over a boolean collision grid in the course's layout.

    collision: (nx, ny) bool, True where the (already dilated) map is blocked; index (i, j) is the cell whose
    centre is x = res (i - map_origin_x), y = res (j - map_origin_y). Points off the grid collide.
    """

    def __init__(self, collision, res, map_origin_x, map_origin_y, config=RRTConfig()):
        config.validate()
        self.collision = np.asarray(collision, dtype=bool)
        self.res = float(res)
        self.origin = (float(map_origin_x), float(map_origin_y))
        self.config = config
        self.states = np.zeros((0, 3))
        self.parent = np.zeros(0, np.int64)
        self.edge = np.zeros((0, 2))  # (d, alpha) of the arc from the parent
        self.goal_index = -1

    def blocked(self, points):
        """(...,) bool: whether world points (..., >=2) hit the collision grid (off-grid counts as hit)."""
        points = np.asarray(points, dtype=float)
        i = np.rint(points[..., 0] / self.res + self.origin[0]).astype(np.int64)
        j = np.rint(points[..., 1] / self.res + self.origin[1]).astype(np.int64)
        nx, ny = self.collision.shape
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        out = np.ones(i.shape, bool)
        out[inside] = self.collision[i[inside], j[inside]]
        return out

    def generate(self, start, goal, rng, K=None, bounds=None, guide=None):
        """Grow the tree from start (3,) toward goal (2,) or (3,); True when the goal was reached.

        bounds: (x_min, x_max, y_min, y_max) of the sampling box (default: start and goal's box grown by
        sample_pad). rng: np.random.Generator. K: iterations (default config.K).
        """
        cfg = self.config
        K = cfg.K if K is None else int(K)
        start = np.asarray(start, dtype=float)[:3]
        goal = np.asarray(goal, dtype=float)
        goal_th = goal[2] if goal.size > 2 and np.isfinite(goal[2]) else None
        goal = goal[:2]
        if not (np.isfinite(start).all() and np.isfinite(goal).all()):
            raise PlanningError(f'start {start} and goal {goal} must be finite')
        if bounds is None:
            pad = cfg.sample_pad
            bounds = (min(start[0], goal[0]) - pad, max(start[0], goal[0]) + pad,
                      min(start[1], goal[1]) - pad, max(start[1], goal[1]) + pad)
        x_min, x_max, y_min, y_max = bounds
        self.states = np.zeros((K + 1, 3))
        self.parent = -np.ones(K + 1, np.int64)
        self.edge = np.zeros((K + 1, 2))
        self.states[0] = start
        count = 1
        self.goal_index = -1

        def reached(pts):
            pts = np.asarray(pts)
            ok = np.hypot(pts[..., 0] - goal[0], pts[..., 1] - goal[1]) <= cfg.goal_tolerance
            if goal_th is not None:
                ok &= np.abs(wrap_angle(pts[..., 2] - goal_th)) <= cfg.goal_heading_tolerance
            if cfg.exit_check > 0 and ok.any():
                flat = pts.reshape(-1, 3)
                idx = np.flatnonzero(ok.ravel())
                probe = np.linspace(-cfg.max_alpha, cfg.max_alpha, 5)
                arcs = arc_points(np.repeat(flat[idx], probe.size, 0), cfg.exit_check, np.tile(probe, idx.size),
                                  cfg.wheelbase, self.res)
                viable = (~self.blocked(arcs).any(axis=1)).reshape(idx.size, probe.size).any(axis=1)
                out = ok.ravel().copy()
                out[idx] = viable
                ok = out.reshape(ok.shape)
            return ok

        if reached(start):
            self.goal_index = 0
            self._trim(count)
            return True
        turn_radius = cfg.wheelbase / np.tan(cfg.max_alpha)
        alphas = np.linspace(-cfg.max_alpha, cfg.max_alpha, cfg.n_alpha)
        fractions = np.array([1.0, 0.5, 0.25])
        cand_alpha = np.tile(alphas, fractions.size)
        ds = self.res * 0.75
        draws = rng.random((K, 3))
        if guide is not None and len(guide):
            guide = np.asarray(guide, dtype=float)[:, :2]
            picks = guide[rng.integers(0, len(guide), K)] + rng.normal(0.0, cfg.guide_sigma, (K, 2))
        for k in range(K):
            if draws[k, 0] < cfg.goal_bias:
                target = goal
            elif guide is not None and len(guide) and draws[k, 0] < cfg.goal_bias + cfg.guide_bias:
                target = picks[k]
            else:
                target = np.array([x_min + draws[k, 1] * (x_max - x_min), y_min + draws[k, 2] * (y_max - y_min)])
            diff = target - self.states[:count, :2]
            bearing = np.abs(wrap_angle(np.arctan2(diff[:, 1], diff[:, 0]) - self.states[:count, 2]))
            metric = np.sqrt(np.einsum('ij,ij->i', diff, diff)) + turn_radius * np.maximum(bearing - cfg.max_alpha, 0)
            near = int(np.argmin(metric))
            base = self.states[near]
            d = min(cfg.MaxStep, max(cfg.min_step, float(np.hypot(*(base[:2] - target)))))
            steps = np.maximum(d * fractions, cfg.min_step)
            pts = arc_points(np.repeat(base[None], cand_alpha.size, 0), np.repeat(steps, alphas.size),
                             cand_alpha, cfg.wheelbase, ds)
            # arcs of different lengths share the sample count: points past an arc's end repeat nothing new
            free = ~self.blocked(pts).any(axis=1)
            if not free.any():
                continue
            ends = pts[:, -1, :]
            gap = np.hypot(ends[:, 0] - target[0], ends[:, 1] - target[1])
            gap[~free] = np.inf
            best = int(np.argmin(gap))
            d = float(np.repeat(steps, alphas.size)[best])
            # stop the arc early where it passes the goal closest
            to_goal = np.hypot(pts[best, :, 0] - goal[0], pts[best, :, 1] - goal[1])
            to_goal[~reached(pts[best])] = np.inf
            closest = int(np.argmin(to_goal))
            step = d
            end = ends[best]
            if np.isfinite(to_goal[closest]) and closest > 0:
                step = d * closest / (pts.shape[1] - 1)
                end = pts[best, closest]
            self.states[count] = end
            self.parent[count] = near
            self.edge[count] = (step, cand_alpha[best])
            count += 1
            if reached(end):
                self.goal_index = count - 1
                break
        self._trim(count)
        return self.goal_index >= 0

    def _trim(self, count):
        self.states = self.states[:count]
        self.parent = self.parent[:count]
        self.edge = self.edge[:count]

    def trajectory(self):
        """(n, 5) start-to-goal rows x, y, th, d, alpha (d, alpha: the arc reaching the row; 0 for the start)."""
        if self.goal_index < 0:
            raise PlanningError('the tree has not reached its goal')
        chain = [self.goal_index]
        while self.parent[chain[-1]] >= 0:
            chain.append(int(self.parent[chain[-1]]))
        chain = np.array(chain[::-1])
        return np.column_stack([self.states[chain], self.edge[chain]])

    def backtracking_traj(self):
        """The course's goal-to-start list of dicts {x, y, th, d, alpha}."""
        return [dict(zip(('x', 'y', 'th', 'd', 'alpha'), map(float, row))) for row in self.trajectory()[::-1]]

    def edges_world(self):
        """(n - 1, 2, 2): each tree edge as (parent xy, child xy) chords, for display."""
        child = np.flatnonzero(self.parent >= 0)
        return np.stack([self.states[self.parent[child], :2], self.states[child, :2]], axis=1)


def densify(trajectory, wheelbase, ds=0.05):
    """Points (m, 3) along a trajectory (n, 5) of x, y, th, d, alpha, every ~ds [m] on its arcs."""
    rows = np.asarray(trajectory, dtype=float)
    out = [rows[:1, :3]]
    for prev, row in zip(rows[:-1], rows[1:]):
        pts = arc_points(prev[:3], row[3], row[4], wheelbase, ds)[0]
        out.append(pts[1:])
    return np.vstack(out)


def plan_through(collision, res, map_origin_x, map_origin_y, waypoints, config, rng, bounds=None,
                 guide=None):
    """Plan from each waypoint to the next and join the segments.

    waypoints: (N, 2) positions or (N, 3) poses (a goal's heading must then be met within
    goal_heading_tolerance; NaN: any heading; each segment starts from the state the previous one reached).
    The last waypoint's heading is never required: a circuit's start pose need not lie on its racing line. A failed segment is retried with 2x, 4x, ... K
    iterations, `retries` times; then the previous segment is planned again (at most `retries` times in all),
    then PlanningError. Returns (trajectory (n, 5), per-segment planning times
    [s], last segment's tree). guide: optional closed route (M, 2) [m] through the waypoints (e.g. the loop
    set_waypoints found); each segment samples near the part of it between its two waypoints.
    config: RRTConfig; rng: np.random.Generator (seed it for a reproducible plan).
    """
    import time
    waypoints = np.asarray(waypoints, dtype=float).copy()
    if waypoints.shape[1] > 2:
        waypoints[-1, 2] = np.nan
    tree = RRTTree(collision, res, map_origin_x, map_origin_y, config)
    state = waypoints[0, :3].copy()
    if tree.blocked(state[None])[0]:
        raise PlanningError(f'waypoint 0 ({state[0]:.2f}, {state[1]:.2f}) lies inside the margin-dilated map')
    parts = [np.concatenate([state, [0.0, 0.0]])[None]]
    times = []
    k = 1
    redo = 0
    while k < len(waypoints):
        goal = waypoints[k]
        t0 = time.perf_counter()
        part = None
        if guide is not None:
            guide = np.asarray(guide, dtype=float)[:, :2]
            a = int(np.argmin(np.hypot(*(guide - state[:2]).T)))
            b = int(np.argmin(np.hypot(*(guide - goal[:2]).T)))
            part = guide[np.arange(a, b + (len(guide) if b < a else 0) + 1) % len(guide)]
        for attempt in range(config.retries + 1):
            if tree.generate(state, goal, rng, K=config.K * 2 ** attempt, bounds=bounds, guide=part):
                break
        else:
            if k > 1 and redo < config.retries:
                # the previous segment may have handed over a poor state: plan it again
                redo += 1
                parts.pop()
                times.pop()
                k -= 1
                state = parts[-1][-1, :3].copy()
                continue
            raise PlanningError(f'RRT failed from waypoint {k - 1} ({state[0]:.2f}, {state[1]:.2f}) to waypoint '
                                f'{k} ({goal[0]:.2f}, {goal[1]:.2f}) after {config.retries + 1} attempts '
                                f'(up to {config.K * 2 ** config.retries} iterations) and {redo} re-plans of '
                                f'earlier segments')
        times.append(time.perf_counter() - t0)
        traj = tree.trajectory()
        parts.append(traj[1:])
        state = traj[-1, :3].copy()
        k += 1
    return np.vstack(parts), np.array(times), tree
