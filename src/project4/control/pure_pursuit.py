"""Pure pursuit on a closed path with a curvature-limited speed profile.

The car is the rear axle pose (x, y, theta) [m, m, rad] of a bicycle of wheelbase L. Each call finds the
path point nearest the car (searched in a window around the last one, so a loop that passes close to itself
is not confused), picks the target at lookahead Ld = clip(ld_min + ld_gain * v, ld_min, ld_max) further along
the path (counted from the foot of the car's distance to the path's polyline, the lateral error), and steers
delta = atan(L kappa), clamped to max_steering. Plain pure pursuit (Coulter, "Implementation of the Pure Pursuit
Path Tracking Algorithm", CMU-RI-TR-92-01, 1992) drives the arc through the target, kappa = 2 sin(eta) / d
(eta the target's bearing in the car frame, d its distance); that arc averages the path's curvature over the
look-ahead, so where the curvature changes the car cuts in or runs wide, the more the faster it goes (Snider,
"Automatic Steering Methods for Autonomous Automobile Path Tracking", CMU-RI-TR-09-08, 2009). With
`feedforward` the share of the arc that answers the path's own shape (the arc from the foot point, heading along
the path) is replaced by the path's curvature at the foot: kappa = kappa_path + kappa_arc(car) - kappa_arc(foot),
which is plain pure pursuit on a circle and exact on the path. The speed is the profile's minimum over the next
`preview` metres (the car's response lags), reduced by the lateral error beyond `error_tolerance` (the error the
path's clearance is planned for) and by the bearing of the target beyond the path's own (a car pointing away
from it turns first), and limited by sqrt(2 a_decel * remaining) (but at least creep_speed until
stop_distance) so the car stops at the end (of an open path, or after `remaining` metres given by the caller).
`progress` is the distance driven along the path, unwrapped over laps [m].
"""
from dataclasses import dataclass

import numpy as np

from project4.control.speed_profile import SpeedProfileConfig, speed_profile
from project4.geometry import wrap_angle
from project4.planning.polyline import closed_curvature


@dataclass(frozen=True)
class PurePursuitConfig:
    """Controller parameters (lengths [m], angles [rad])."""

    wheelbase: float = 0.325
    ld_min: float = 0.6
    ld_gain: float = 0.35         # [s] lookahead grows with speed
    ld_max: float = 2.5
    max_steering: float = 0.34
    preview: float = 0.8          # [m] the speed is the profile's minimum this far ahead
    error_tolerance: float = 0.1  # [m] lateral error that costs no speed: the path's clearance beyond the car's
    #                               half width is planned for this much tracking and localization error
    error_slowdown: float = 0.6   # [m] lateral error beyond error_tolerance at which the speed halves
    search_back: float = 1.0      # [m] nearest-point search window behind the last point
    search_ahead: float = 4.0     # [m] ... and ahead of it
    relocate_distance: float = 2.0  # [m] no path point that near within the window: search the whole path
    #                                 (the pose jumped, e.g. localization recovered; the progress does not)
    feedforward: bool = True      # steer the path's curvature at the car plus pure pursuit's answer to the
    #                               car's offset and heading error (False: plain pure pursuit, which cuts the
    #                               path where its curvature changes within the look-ahead)
    feedforward_lead: float = 0.0   # [s] the feedforward curvature is the path's this far ahead at the speed (a
    #                                 car whose steering lags; the simulated servo follows within a tick)
    creep_speed: float = 0.3      # [m/s] least speed while approaching a stop
    stop_distance: float = 0.15   # [m] closer than this to the stop: speed 0

    def validate(self):
        for name in ('wheelbase', 'ld_min', 'ld_max', 'max_steering', 'error_slowdown', 'search_back',
                     'search_ahead', 'relocate_distance'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if not (np.isfinite(self.feedforward_lead) and self.feedforward_lead >= 0):
            raise ValueError(f'feedforward_lead must be >= 0, got {self.feedforward_lead!r}')
        if not (np.isfinite(self.error_tolerance) and self.error_tolerance >= 0):
            raise ValueError(f'error_tolerance must be >= 0, got {self.error_tolerance!r}')
        if self.ld_gain < 0 or self.preview < 0 or self.ld_min > self.ld_max:
            raise ValueError(f'need ld_gain >= 0, preview >= 0, ld_min <= ld_max; got {self.ld_gain!r}, '
                             f'{self.preview!r}, {self.ld_min!r}, {self.ld_max!r}')


@dataclass(frozen=True)
class Command:
    """speed [m/s], steering [rad], lateral error [m], progress [m] along the path (unwrapped), target (2,)."""

    speed: float
    steering: float
    lateral_error: float
    progress: float
    target: np.ndarray


class PurePursuit:
    """Follows a path (M, 2) [m]; closed loops by default (point M-1 joins point 0)."""

    def __init__(self, path, config=PurePursuitConfig(), speed_config=SpeedProfileConfig(), closed=True,
                 speeds=None):
        config.validate()
        path = np.asarray(path, dtype=float)[:, :2]
        if path.ndim != 2 or len(path) < 4 or not np.isfinite(path).all():
            raise ValueError(f'path must be (M >= 4, 2) finite points, got shape {path.shape}')
        self.config = config
        self.closed = closed
        self.path = path
        nxt = np.vstack([path[1:], path[:1]]) if closed else np.vstack([path[1:], path[-1:]])
        self.seg = np.hypot(*(nxt - path).T)
        self.s = np.concatenate([[0.0], np.cumsum(self.seg)])[:len(path)]
        self.length = float(self.seg.sum()) if closed else float(self.s[-1])
        self.kappa, self.heading = closed_curvature(path)
        if not closed:
            self.kappa[[0, -1]] = self.kappa[[1, -2]]
            self.heading[[0, -1]] = np.arctan2(*(path[1] - path[0])[::-1]), np.arctan2(*(path[-1] - path[-2])[::-1])
        self._profiled = speeds is None     # the speeds come from the path's curvature and speed_config
        self.speed_config = speed_config
        self.speeds = self._profile() if speeds is None else np.asarray(speeds, dtype=float)
        self.index = 0
        self.laps = 0
        self.offset = 0.0             # [m] added to the progress: a relocation moves the index, not the progress
        self._initialised = False

    def _profile(self):
        """(M,) speeds [m/s]: the speed profile of the path's curvature under speed_config."""
        return speed_profile(self.kappa, self.seg, self.speed_config, closed=self.closed)

    def set_limits(self, config, speed_config):
        """New controller parameters and speed limits from the next command on (the place on the path kept);
        the speed profile is computed again when it came from speed_config. ValueError for an invalid config."""
        config.validate()
        speed_config.validate()
        recompute = self._profiled and speed_config != self.speed_config
        self.config, self.speed_config = config, speed_config
        if recompute:
            self.speeds = self._profile()

    def _nearest(self, xy):
        n = len(self.path)
        if not self._initialised:
            window = np.arange(n)
        else:
            ds = max(float(np.median(self.seg)), 1e-6)
            back, ahead = int(self.config.search_back / ds) + 1, int(self.config.search_ahead / ds) + 1
            window = np.arange(self.index - back, self.index + ahead)
            window = window % n if self.closed else np.clip(window, 0, n - 1)
        d = np.hypot(*(self.path[window] - xy).T)
        relocated = self._initialised and d.min() > self.config.relocate_distance
        if relocated:
            window = np.arange(n)
            d = np.hypot(*(self.path - xy).T)
        best = int(window[np.argmin(d)])
        return best, float(d.min()), relocated

    def _foot(self, xy, best):
        """(s [m], distance [m], point (2,), heading [rad]) of the point of the path nearest xy (2,) on the two
        segments at vertex `best` (the heading interpolated between the vertices'): the lateral error is the
        distance to the polyline, not to its nearest vertex (which, with points ds apart, reads up to ds / 2 for
        a car on the path)."""
        n = len(self.path)
        if self.closed:
            starts = np.array([(best - 1) % n, best])
        else:
            starts = np.array([i for i in (best - 1, best) if 0 <= i < n - 1] or [best])
        a = self.path[starts]
        b = self.path[(starts + 1) % n]
        ab = b - a
        den = np.maximum(np.einsum('ij,ij->i', ab, ab), 1e-12)
        u = np.clip(np.einsum('ij,ij->i', xy - a, ab) / den, 0.0, 1.0)
        foot = a + u[:, None] * ab
        d = np.hypot(*(foot - xy).T)
        k = int(np.argmin(d))
        i = starts[k]
        heading = self.heading[i] + u[k] * wrap_angle(self.heading[(i + 1) % n] - self.heading[i])
        return float(self.s[i] + u[k] * self.seg[i]), float(d[k]), foot[k], float(heading)

    def curvature_at(self, s):
        """Signed curvature [1/m] of the path at arc length s [m] (interpolated; wrapped on a closed path,
        clamped on an open one)."""
        if self.closed:
            return float(np.interp(s % self.length, np.append(self.s, self.length), np.append(self.kappa,
                                                                                             self.kappa[0])))
        return float(np.interp(s, self.s, self.kappa))

    def point_at(self, s):
        """Point (2,) at arc length s (wrapped on a closed path, clamped on an open one)."""
        return self.points_at([s])[0]

    def points_at(self, s):
        """Points (K, 2) at arc lengths s (K,) (wrapped on a closed path, clamped on an open one)."""
        s = np.asarray(s, dtype=float)
        if self.closed:
            s = s % self.length
            xs = np.append(self.s, self.length)
            pts = np.vstack([self.path, self.path[:1]])
        else:
            s = np.clip(s, 0.0, self.length)
            xs, pts = self.s, self.path
        return np.column_stack([np.interp(s, xs, pts[:, 0]), np.interp(s, xs, pts[:, 1])])

    def reset(self, pose):
        """Forget the last nearest point (after a jump of the pose)."""
        self._initialised = False
        self.command(pose, 0.0)

    def command(self, pose, speed_now, remaining=None):
        """Command for the car at `pose` (3,) moving at `speed_now` [m/s]; remaining: metres to the planned
        stop (None: no stop)."""
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (3,) or not np.isfinite(pose).all():
            raise ValueError(f'pose must be 3 finite numbers, got {pose!r}')
        cfg = self.config
        old = self.index
        best, err, relocated = self._nearest(pose[:2])
        if relocated:
            self.offset += self.s[old] - self.s[best]
        elif self.closed and self._initialised and best < old - len(self.path) // 2:
            self.laps += 1
        elif self.closed and self._initialised and best > old + len(self.path) // 2:
            self.laps -= 1
        self.index = best
        self._initialised = True
        s_near = self.s[best]
        progress = (self.laps * self.length if self.closed else 0.0) + s_near + self.offset
        s_foot, err, foot, foot_heading = self._foot(pose[:2], best)
        v_ref = max(float(speed_now), 0.0)
        ld = float(np.clip(cfg.ld_min + cfg.ld_gain * v_ref, cfg.ld_min, cfg.ld_max))
        target = self.point_at(s_foot + max(ld, 0.1))
        kappa, eta = _arc_to(pose[:2], pose[2], target)
        if cfg.feedforward:
            # pure pursuit's arc from the foot of the path, heading along it, answers the path's own shape:
            # the path's curvature there replaces it, the rest answers the car's offset and heading error
            kappa_path, eta_path = _arc_to(foot, foot_heading, target)
            s_ff = s_foot + cfg.feedforward_lead * v_ref
            kappa += self.curvature_at(s_ff) - kappa_path
            eta -= eta_path
        steering = float(np.clip(np.arctan(cfg.wheelbase * kappa), -cfg.max_steering, cfg.max_steering))
        # speed: profile minimum over the preview window
        ds = max(float(np.median(self.seg)), 1e-6)
        k = best + np.arange(0, int(cfg.preview / ds) + 1)
        k = k % len(self.path) if self.closed else np.clip(k, 0, len(self.path) - 1)
        v = float(self.speeds[k].min())
        v /= 1.0 + max(err - cfg.error_tolerance, 0.0) / cfg.error_slowdown
        # a car pointing away from the target slows down to turn (with the feedforward: the bearing beyond
        # what the path's own bend puts the target at)
        v *= max(0.3, np.cos(min(abs(wrap_angle(eta)), np.pi / 2)))
        if remaining is None and not self.closed:
            remaining = self.length - s_near
        if remaining is not None:
            stop = np.sqrt(2.0 * self.speed_config.a_decel * max(remaining, 0.0))
            v = min(v, max(stop, cfg.creep_speed) if remaining > cfg.stop_distance else 0.0)
        return Command(v, steering, err, progress, target)


def _arc_to(xy, heading, target):
    """(curvature [1/m], bearing [rad]) of the arc from position xy (2,) with `heading` [rad] through target
    (2,): kappa = 2 sin(eta) / d, eta the target's bearing and d its distance (pure pursuit's law)."""
    dx, dy = target[0] - xy[0], target[1] - xy[1]
    c, s = np.cos(heading), np.sin(heading)
    tx, ty = c * dx + s * dy, -s * dx + c * dy
    eta = float(np.arctan2(ty, tx))
    return 2.0 * np.sin(eta) / max(float(np.hypot(tx, ty)), 1e-6), eta
