"""Follow-the-gap: steer toward the deepest free direction of a scan, after a safety bubble around the nearest point.

(Sezer and Gokasan, "A novel obstacle avoidance algorithm: Follow the Gap Method", 2012; the F1TENTH
variant.) For one scan: readings are clipped to `lookahead`; every beam whose endpoint lies within
`bubble_radius` of the nearest obstacle point is zeroed; the widest run of beams longer than `gap_min`
is the gap; the target is the beam of maximum range in that gap's middle part (the central
`centre_fraction` of it), its angle the heading error. Steering = clip(gain * angle, +-max_steering) as an
Ackermann angle; speed falls linearly from max_speed to min_speed with |steering| / max_steering and
with closeness to the obstacle straight ahead. A stateless function of the scan: no loop per beam.
Also: LapCounter decides from odometry poses when the car is back at its start after a lap.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FollowTheGapConfig:
    """Parameters of follow_the_gap (units in the comments)."""
    lookahead: float = 4.0          # [m] ranges are clipped to this
    bubble_radius: float = 0.45     # [m] free space removed around the nearest point
    gap_min: float = 1.2            # [m] a beam is "free" beyond this
    centre_fraction: float = 0.5    # the target is searched in this central part of the gap
    fov: float = 1.9                # [rad] half field of view used (beams beyond it are ignored)
    gain: float = 0.9               # steering per heading error [rad/rad]
    max_steering: float = 0.34      # [rad] steering command limit
    max_speed: float = 2.0          # [m/s] speed on a straight clear way
    min_speed: float = 0.8          # [m/s] speed at full steering or close to an obstacle
    front_slow_distance: float = 1.5  # [m] slow down when the way ahead is shorter than this
    lap_min_distance: float = 20.0  # [m] of travel before a lap can count as done
    lap_radius: float = 1.5         # [m] half-width of the start line
    drive_topic: str = 'vesc/high_level/ackermann_cmd_mux/input/nav_0'  # AckermannDriveStamped commands' topic
    odom_frame: str = 'odom'            # the odometry frame (lap counting)
    base_frame: str = 'base_link'       # the robot base frame
    laps: int = 1                   # stop after this many laps (0: never)

    def validate(self):
        """Raise ValueError naming the first bad parameter."""
        for name in ('lookahead', 'bubble_radius', 'gap_min', 'fov', 'gain', 'max_steering', 'max_speed',
                     'lap_radius'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        if not 0 < self.centre_fraction <= 1:
            raise ValueError(f'centre_fraction must be in (0, 1], got {self.centre_fraction!r}')
        if not 0 <= self.min_speed <= self.max_speed:
            raise ValueError(f'min_speed must be in [0, max_speed], got {self.min_speed!r}')
        if self.laps < 0:
            raise ValueError(f'laps must be >= 0, got {self.laps!r}')
        return self


def follow_the_gap(ranges, angles, config):
    """(steering [rad], speed [m/s]) for a scan: ranges (N,) [m] (NaN/inf allowed), angles (N,) [rad]."""
    r = np.asarray(ranges, dtype=float)
    a = np.asarray(angles, dtype=float)
    if r.shape != a.shape or r.size == 0:
        raise ValueError(f'ranges {r.shape} and angles {a.shape} must be the same non-empty shape')
    c = config
    r = np.where(np.isnan(r) | (r <= 0), 0.0, r)
    r = np.minimum(r, c.lookahead)
    r = np.where(np.abs(a) <= c.fov, r, 0.0)
    valid = r > 0
    if not valid.any():
        return 0.0, 0.0
    # safety bubble around the nearest point
    k = int(np.argmin(np.where(valid, r, np.inf)))
    px, py = r * np.cos(a), r * np.sin(a)
    near = np.hypot(px - px[k], py - py[k]) < c.bubble_radius
    r = np.where(near, 0.0, r)
    free = r > c.gap_min
    if not free.any():
        return 0.0, 0.0
    # widest run of free beams
    edges = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    w = int(np.argmax(ends - starts))
    s, e = starts[w], ends[w]
    margin = int((e - s) * (1 - c.centre_fraction) / 2)
    lo, hi = s + margin, max(e - margin, s + margin + 1)
    target = lo + int(np.argmax(r[lo:hi]))
    steering = float(np.clip(c.gain * a[target], -c.max_steering, c.max_steering))
    ahead = np.abs(a) < 0.15
    front = float(np.min(np.asarray(ranges, dtype=float)[ahead & np.isfinite(ranges)], initial=c.lookahead))
    turn = abs(steering) / c.max_steering
    speed = c.max_speed - (c.max_speed - c.min_speed) * turn
    if front < c.front_slow_distance:
        speed = min(speed, c.min_speed + (c.max_speed - c.min_speed) * front / c.front_slow_distance / 2)
    return steering, float(speed)


class LapCounter:
    """Counts laps from odometry positions (any fixed frame, e.g. odom): a lap is done when, after
    lap_min_distance of travel since the start (or the last lap), the car is within lap_radius of its start."""

    def __init__(self, lap_min_distance, lap_radius):
        self.lap_min_distance = float(lap_min_distance)
        self.lap_radius = float(lap_radius)
        self.start = None
        self.last = None
        self.travel = 0.0
        self.laps = 0

    def update(self, pose):
        """Feed a pose (x, y[, theta]) [m]; returns True when this pose completes a lap."""
        xy = np.asarray(pose, dtype=float)[:2]
        if not np.isfinite(xy).all():
            return False
        if self.start is None:
            self.start = self.last = xy
            return False
        self.travel += float(np.hypot(*(xy - self.last)))
        self.last = xy
        if self.travel >= self.lap_min_distance and np.hypot(*(xy - self.start)) < self.lap_radius:
            self.laps += 1
            self.travel = 0.0
            return True
        return False
