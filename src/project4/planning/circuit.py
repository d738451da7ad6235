"""The whole planning pipeline of the main node, as one library call: map -> waypoints -> RRT -> smoothed loop.

plan_circuit(rot, start) runs set_waypoints, plans the car-like RRT from each waypoint to the next (guided by
the waypoint loop), joins the segments, and smooths the joined path into a closed racing line
(smoothing.smooth_closed_path, which repairs spots above the curvature limit). The smoothed loop is accepted
only when it meets both limits: no point in the margin-dilated map (the RRT's own collision check) and
max |kappa| <= smoothing_config.kappa_limit (tan(max_alpha) / L, the RRT's sharpest arc); otherwise the
clearance is raised twice by 5 cm and the smoothing run again (the square dilation reaches margin * sqrt(2)
at wall corners). Should every smoothed loop fail, the joined RRT arcs are used when they meet the curvature
limit themselves (alpha <= max_alpha holds on every arc by construction, but the loop's closure at the start
may kink); else PlanningError: the car is not sent along a path it cannot steer.
"""
import time
from dataclasses import dataclass, field, replace

import numpy as np

from project4.planning.map_rotation import RotatedMap
from project4.planning.polyline import closed_curvature, resample_closed
from project4.planning.rrt import PlanningError, RRTConfig, RRTTree, densify, plan_through
from project4.planning.smoothing import ClearanceField, SmoothingConfig, smooth_closed_path
from project4.planning.waypoints import WaypointConfig, Waypoints, clearance_map, set_waypoints


@dataclass(frozen=True, eq=False)
class Circuit:
    """waypoints: Waypoints; trajectory: (n, 5) joined RRT rows x, y, th, d, alpha; path: (M, 2) [m] the closed
    loop to follow (from near the start, not repeated); kappa: (M,) signed curvature [1/m]; clearance: (M,)
    [m]; segment_times: (N - 1,) RRT planning time per segment [s]; smoothed: whether path is the smoothed
    loop (else the RRT arcs); planning_time: total [s]; tree: the last RRT tree (for display)."""

    waypoints: Waypoints
    trajectory: np.ndarray
    path: np.ndarray
    kappa: np.ndarray
    clearance: np.ndarray
    segment_times: np.ndarray
    smoothed: bool
    planning_time: float
    tree: RRTTree = field(repr=False, default=None)


def plan_circuit(rot: RotatedMap, start, waypoint_config=WaypointConfig(), rrt_config=RRTConfig(),
                 smoothing_config=SmoothingConfig(), *, rng, smooth=True):
    """Plan the closed path around the circuit through `start` (x, y, theta); rng: np.random.Generator for the
    RRT (seed it for a reproducible plan). Raises WaypointError or
    PlanningError (from set_waypoints / plan_through) with a clear message when that is impossible."""
    t0 = time.perf_counter()
    wps = set_waypoints(rot, start, waypoint_config)
    collision = rot.dilated(rrt_config.margin)
    traj, times, tree = plan_through(collision, rot.res, rot.map_origin_x, rot.map_origin_y, wps.points,
                                     rrt_config, rng, guide=wps.loop)
    dense = densify(traj, rrt_config.wheelbase, ds=0.1)[:-1, :2]
    _, dist = clearance_map(rot, 0.0)
    fieldc = ClearanceField(dist, rot.res, rot.map_origin_x, rot.map_origin_y)
    limit = smoothing_config.kappa_limit
    path, smoothed, tried = None, False, []
    if smooth:
        # the square dilation reaches margin * sqrt(2) at wall corners: raise the clearance until it fits
        for extra in (0.0, 0.05, 0.1):
            cfg = replace(smoothing_config, clearance=smoothing_config.clearance + extra)
            candidate = smooth_closed_path(dense, fieldc, cfg)
            kmax = float(np.abs(closed_curvature(candidate)[0]).max())
            blocked = bool(tree.blocked(candidate).any())
            tried.append(f'clearance {cfg.clearance:.2f} m: max |kappa| {kmax:.2f} 1/m'
                         f'{", inside the margin" if blocked else ""}')
            if not blocked and kmax <= limit:
                path, smoothed = candidate, True
                break
    if path is None:
        arcs = resample_closed(dense, 0.1)
        kmax = float(np.abs(closed_curvature(arcs)[0]).max())
        if kmax > limit:
            raise PlanningError(f'no closed path meets the curvature limit {limit:.3f} 1/m and the margin: '
                                f'smoothed ({"; ".join(tried) or "smoothing off"}), RRT arcs max |kappa| '
                                f'{kmax:.2f} 1/m')
        path = arcs
    kappa, _ = closed_curvature(path)
    clearance, _ = fieldc(path)
    return Circuit(wps, traj, path, kappa, clearance, times, smoothed, time.perf_counter() - t0, tree)
