"""The whole planning pipeline of the main node, as one library call: map -> waypoints -> RRT -> smoothed loop.

plan_circuit(rot, start) runs set_waypoints, plans the car-like RRT from each waypoint to the next (guided by
the waypoint loop), joins the segments, and smooths the joined path into a closed racing line
(smoothing.smooth_closed_path, which repairs spots above the curvature limit). The smoothed loop is accepted
only when it meets both limits: no point in the margin-dilated map (the RRT's own collision check) and
max |kappa| <= smoothing_config.kappa_limit (tan(max_alpha) / L, the RRT's sharpest arc); otherwise the
minimum-curvature line (racing_line.min_curvature_line, from the smoothed loop, with the clearance and 5 cm
more) is tried: the band pulls the loop against the inside of a tight turn, the minimum-curvature line takes
the wide line; then the band's clearance is raised twice by 5 cm (the square dilation reaches
margin * sqrt(2) at wall corners). Should every smoothed loop fail, the joined RRT arcs are used when they
meet the curvature limit themselves (alpha <= max_alpha holds on every arc by construction, but the loop's
closure at the start may kink).

The course's max_alpha is the RRT's primary arc limit. When no closed loop meets it (the RRT cannot pass a
hairpin, or no loop stays below its curvature) and `fallback_alpha` (the car's own steering limit less a
margin for tracking error) is larger, the RRT and the smoothing run again with that steering angle and its
curvature limit tan(fallback_alpha) / L; should the RRT find no way even then, the minimum-curvature line
of the waypoint loop itself is used when it meets the margin and that limit. Only when that fails too is the
track refused, with PlanningError naming the place (x, y) and the measure; a gap narrower than the car needs
is refused earlier by set_waypoints (WaypointError naming the narrowest place).
"""
import time
from dataclasses import dataclass, field, replace

import numpy as np

from project4.planning.map_rotation import RotatedMap
from project4.planning.polyline import closed_curvature, resample_closed
from project4.planning.rrt import PlanningError, RRTConfig, RRTTree, densify, plan_through
from project4.planning.racing_line import RacingLineConfig, min_curvature_line
from project4.planning.smoothing import ClearanceField, SmoothingConfig, smooth_closed_path
from project4.planning.waypoints import WaypointConfig, Waypoints, clearance_map, set_waypoints


@dataclass(frozen=True, eq=False)
class Circuit:
    """waypoints: Waypoints; trajectory: (n, 5) joined RRT rows x, y, th, d, alpha; path: (M, 2) [m] the closed
    loop to follow (from near the start, not repeated); kappa: (M,) signed curvature [1/m]; clearance: (M,)
    [m]; segment_times: (N - 1,) RRT planning time per segment [s]; smoothed: whether path is the smoothed
    loop (else the RRT arcs); planning_time: total [s]; tree: the last RRT tree (for display);
    max_alpha: [rad] the RRT arcs' steering limit the loop was planned with; kappa_limit: [1/m] the curvature
    limit it meets (tan(max_alpha) / L); fallback: whether that is the car's limit (the course's max_alpha
    gave no loop); line: which path was accepted ('band', 'minimum curvature' or 'rrt arcs' of the RRT's
    path; 'corridor': the minimum-curvature line of the waypoint loop when the RRT found no way within the
    car's limit, then trajectory and segment_times are empty)."""

    waypoints: Waypoints
    trajectory: np.ndarray
    path: np.ndarray
    kappa: np.ndarray
    clearance: np.ndarray
    segment_times: np.ndarray
    smoothed: bool
    planning_time: float
    tree: RRTTree = field(repr=False, default=None)
    max_alpha: float = RRTConfig.max_alpha
    kappa_limit: float = float(np.tan(RRTConfig.max_alpha) / RRTConfig.wheelbase)
    fallback: bool = False
    line: str = 'band'


def plan_circuit(rot: RotatedMap, start, waypoint_config=WaypointConfig(), rrt_config=RRTConfig(),
                 smoothing_config=SmoothingConfig(), *, rng, smooth=True, fallback_alpha=None, racing_line=False):
    """Plan the closed path around the circuit through `start` (x, y, theta); rng: np.random.Generator for the
    RRT (seed it for a reproducible plan). fallback_alpha: [rad] the steering limit to plan with when no loop
    meets rrt_config.max_alpha (None or <= max_alpha: no fallback). racing_line: follow the minimum-curvature
    line of the corridor (racing_line.min_curvature_line from the planned loop, kept when it meets the same
    limits) instead of the band. Raises WaypointError or PlanningError
    (from set_waypoints / plan_through) with a clear message when that is impossible."""
    t0 = time.perf_counter()
    wps = set_waypoints(rot, start, waypoint_config)
    _, dist = clearance_map(rot, 0.0)
    fieldc = ClearanceField(dist, rot.res, rot.map_origin_x, rot.map_origin_y)
    try:
        found = _plan_loop(rot, wps, fieldc, rrt_config, smoothing_config, rng, smooth)
        fallback = False
    except PlanningError as first:
        if fallback_alpha is None or not fallback_alpha > rrt_config.max_alpha:
            raise
        rrt = replace(rrt_config, max_alpha=float(fallback_alpha))
        limit = float(np.tan(fallback_alpha) / rrt_config.wheelbase)
        smoothing = replace(smoothing_config, kappa_limit=max(limit, smoothing_config.kappa_limit))
        try:
            found = _plan_loop(rot, wps, fieldc, rrt, smoothing, rng, smooth)
        except PlanningError as second:
            found = _corridor_loop(rot, wps, fieldc, rrt, smoothing) if smooth else None
            if found is None:
                raise PlanningError(f'within the car\'s steering limit {fallback_alpha:.3f} rad: {second} '
                                    f'(with max_alpha {rrt_config.max_alpha:.3f} rad: {first})') from None
        rrt_config, smoothing_config, fallback = rrt, smoothing, True
    traj, times, tree, path, line = found
    if racing_line and smooth and line not in ('minimum curvature', 'corridor'):
        fast = min_curvature_line(path, fieldc, replace(RacingLineConfig(), clearance=smoothing_config.clearance))
        if (not tree.blocked(fast).any()
                and np.abs(closed_curvature(fast)[0]).max() <= smoothing_config.kappa_limit):
            path, line = fast, 'minimum curvature'
    kappa, _ = closed_curvature(path)
    clearance, _ = fieldc(path)
    return Circuit(wps, traj, path, kappa, clearance, times, line != 'rrt arcs', time.perf_counter() - t0, tree,
                   rrt_config.max_alpha, smoothing_config.kappa_limit, fallback, line)


def _corridor_loop(rot, wps, fieldc, rrt_config, smoothing_config):
    """The minimum-curvature line from the waypoint loop itself (no RRT: the sampling planner can miss the one
    way through a tight hairpin), when it meets the margin and smoothing_config.kappa_limit; else None.
    Returns _plan_loop's tuple with no RRT rows and an empty tree."""
    tree = RRTTree(rot.dilated(rrt_config.margin), rot.res, rot.map_origin_x, rot.map_origin_y, rrt_config)
    for extra in (0.0, 0.05):
        cfg = replace(RacingLineConfig(), clearance=smoothing_config.clearance + extra)
        line = min_curvature_line(wps.loop, fieldc, cfg)
        if (not tree.blocked(line).any()
                and np.abs(closed_curvature(line)[0]).max() <= smoothing_config.kappa_limit):
            return np.zeros((0, 5)), np.zeros(0), tree, line, 'corridor'
    return None


def _plan_loop(rot, wps, fieldc, rrt_config, smoothing_config, rng, smooth):
    """RRT through the waypoints, then the smoothed loop (or the arcs) within smoothing_config.kappa_limit:
    (trajectory, segment times, tree, path (M, 2), Circuit.line); PlanningError naming the sharpest place."""
    collision = rot.dilated(rrt_config.margin)
    traj, times, tree = plan_through(collision, rot.res, rot.map_origin_x, rot.map_origin_y, wps.points,
                                     rrt_config, rng, guide=wps.loop)
    dense = densify(traj, rrt_config.wheelbase, ds=0.1)[:-1, :2]
    limit = smoothing_config.kappa_limit
    tried = []

    def accept(candidate, label):
        kappa = np.abs(closed_curvature(candidate)[0])
        blocked = tree.blocked(candidate)
        if not blocked.any() and kappa.max() <= limit:
            return True
        worst = candidate[int(np.argmax(kappa))]
        where = (f', inside the margin at ({candidate[blocked][0, 0]:.2f}, {candidate[blocked][0, 1]:.2f})'
                 if blocked.any() else '')
        tried.append(f'{label}: max |kappa| {kappa.max():.2f} 1/m at ({worst[0]:.2f}, {worst[1]:.2f}){where}')
        return False

    if smooth:
        band = smooth_closed_path(dense, fieldc, smoothing_config)
        if accept(band, f'clearance {smoothing_config.clearance:.2f} m'):
            return traj, times, tree, band, 'band'
        # the band pulls the loop taut against the inside of a tight turn: the minimum-curvature line takes
        # the wide line the corridor allows; then the band with more clearance (the square dilation reaches
        # margin * sqrt(2) at wall corners)
        for extra in (0.0, 0.05):
            clearance = smoothing_config.clearance + extra
            line = min_curvature_line(band, fieldc, replace(RacingLineConfig(), clearance=clearance))
            if accept(line, f'minimum curvature, clearance {clearance:.2f} m'):
                return traj, times, tree, line, 'minimum curvature'
        for extra in (0.05, 0.1):
            cfg = replace(smoothing_config, clearance=smoothing_config.clearance + extra)
            candidate = smooth_closed_path(dense, fieldc, cfg)
            if accept(candidate, f'clearance {cfg.clearance:.2f} m'):
                return traj, times, tree, candidate, 'band'
    arcs = resample_closed(dense, 0.1)
    kappa = np.abs(closed_curvature(arcs)[0])
    if kappa.max() > limit:
        worst = arcs[int(np.argmax(kappa))]
        raise PlanningError(f'no closed path meets the curvature limit {limit:.3f} 1/m and the margin: '
                            f'smoothed ({"; ".join(tried) or "smoothing off"}), RRT arcs max |kappa| '
                            f'{kappa.max():.2f} 1/m at ({worst[0]:.2f}, {worst[1]:.2f})')
    return traj, times, tree, arcs, 'rrt arcs'
