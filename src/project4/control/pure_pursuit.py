"""Pure pursuit on a closed path with a curvature-limited speed profile.

The car is the rear axle pose (x, y, theta) [m, m, rad] of a bicycle of wheelbase L. Each call finds the
path point nearest the car (searched in a window around the last one, so a loop that passes close to itself
is not confused), picks the target at lookahead Ld = clip(ld_min + ld_gain * v, ld_min, ld_max) further along
the path, and steers delta = atan(2 L sin(eta) / Ld) with eta the target's bearing in the car frame,
clamped to max_steering. The speed is the profile's minimum over the next `preview` metres (the car's
response lags), reduced by the lateral error and by the steering needed, and limited by
sqrt(2 a_decel * remaining) (but at least creep_speed until stop_distance) so the car stops at the end
(of an open path, or after `remaining` metres given by the caller). `progress` is the distance driven along the path,
unwrapped over laps [m].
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
    error_slowdown: float = 0.6   # [m] lateral error at which the speed halves
    search_back: float = 1.0      # [m] nearest-point search window behind the last point
    search_ahead: float = 4.0     # [m] ... and ahead of it
    relocate_distance: float = 2.0  # [m] no path point that near within the window: search the whole path
    #                                 (the pose jumped, e.g. localization recovered; the progress does not)
    creep_speed: float = 0.3      # [m/s] least speed while approaching a stop
    stop_distance: float = 0.15   # [m] closer than this to the stop: speed 0

    def validate(self):
        for name in ('wheelbase', 'ld_min', 'ld_max', 'max_steering', 'error_slowdown', 'search_back',
                     'search_ahead', 'relocate_distance'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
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
        self._profiled = speeds is None     # the speeds come from the path's curvature and speed_config
        self.speed_config = speed_config
        self.speeds = self._profile() if speeds is None else np.asarray(speeds, dtype=float)
        self.index = 0
        self.laps = 0
        self.offset = 0.0             # [m] added to the progress: a relocation moves the index, not the progress
        self._initialised = False

    def _profile(self):
        """(M,) speeds [m/s]: the speed profile of the path's curvature under speed_config."""
        kappa, _ = closed_curvature(self.path)
        if not self.closed:
            kappa[[0, -1]] = kappa[[1, -2]]
        return speed_profile(kappa, self.seg, self.speed_config, closed=self.closed)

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
        v_ref = max(float(speed_now), 0.0)
        ld = float(np.clip(cfg.ld_min + cfg.ld_gain * v_ref, cfg.ld_min, cfg.ld_max))
        target = self.point_at(s_near + max(ld, 0.1))
        dx, dy = target - pose[:2]
        c, s_ = np.cos(pose[2]), np.sin(pose[2])
        tx, ty = c * dx + s_ * dy, -s_ * dx + c * dy
        dist = max(np.hypot(tx, ty), 1e-6)
        eta = np.arctan2(ty, tx)
        steering = float(np.arctan2(2.0 * cfg.wheelbase * np.sin(eta), dist))
        steering = float(np.clip(steering, -cfg.max_steering, cfg.max_steering))
        # speed: profile minimum over the preview window
        ds = max(float(np.median(self.seg)), 1e-6)
        k = best + np.arange(0, int(cfg.preview / ds) + 1)
        k = k % len(self.path) if self.closed else np.clip(k, 0, len(self.path) - 1)
        v = float(self.speeds[k].min())
        v /= 1.0 + err / cfg.error_slowdown
        # a car pointing away from the target slows down to turn
        v *= max(0.3, np.cos(min(abs(wrap_angle(eta)), np.pi / 2)))
        if remaining is None and not self.closed:
            remaining = self.length - s_near
        if remaining is not None:
            stop = np.sqrt(2.0 * self.speed_config.a_decel * max(remaining, 0.0))
            v = min(v, max(stop, cfg.creep_speed) if remaining > cfg.stop_distance else 0.0)
        return Command(v, steering, err, progress, target)
