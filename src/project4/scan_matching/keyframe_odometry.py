"""Laser odometry: each scan matched against a keyframe, with a motion prediction and safe fallbacks.

Frames: the odometry tracks the base (`base_frame`) in the fixed frame (`fixed_frame`, e.g. odom), which
coincides with the base pose at the first scan (or `initial_pose`). The matcher works on laser poses
L = B (+) base_to_laser and converts back with the static offset.

Per scan (`KeyframeOdometry.process`):
1. Predict the base motion since the previous scan. Rotation: the IMU's yaw increment if given, else the
   wheel odometry's, else constant velocity (`use_vel`: the last matched body twist times dt), else 0.
   Translation: the wheel odometry's if given, else constant velocity, else 0. The velocity is the
   matched motion per scan, low-pass filtered (time constant velocity_smoothing [s]), in the body frame.
2. Match the scan against the keyframe by PL-ICP (plicp.match) from the predicted pose.
3. Refuse an implausible match and use the prediction instead (counted in `stats.fallbacks`): too few
   correspondences, residual above max_residual, or a correction from the prediction larger than
   max_linear_correction [m] / max_angular_correction_deg [deg], limits per scan period: a scan after a gap
   of k periods (the median interval of the last PERIOD_SCANS scans; scans lost or the lidar silent) accepts
   k times the correction, as the prediction's error grows with the time it spans; and after a gap of
   GAP_SEARCH_PERIODS or more, the speed meanwhile being unknown (the car may have braked), the scan is also
   matched from GAP_FRACTIONS of the predicted translation and the accepted match of least residual is kept. After a fallback the scan becomes the
   keyframe (unless it has fewer than min_correspondences valid readings), so the next match is
   against the newest data.
4. Make the scan the new keyframe when the base has moved more than kf_dist_linear [m] or turned more
   than kf_dist_angular [rad] since the current keyframe.
Special cases, each flagged in the returned update: the first scan (or a scan after a reset) only becomes
the keyframe; a scan whose beam count differs from the keyframe's re-initialises the keyframe (pose
kept; a blind one, with fewer than min_correspondences valid readings, is a fallback that keeps the old
keyframe); a time stamp earlier than the previous scan's (a bag loop) resets the odometry to the initial
pose; a stamp equal to the previous one is skipped.
"""
import math
import statistics
from collections import deque
from dataclasses import dataclass, field
from typing import NamedTuple, Optional

import numpy as np

from project4.geometry import compose, inverse, relative
from project4.scan_matching.config import LaserScanMatcherConfig
from project4.laser_scan import LaserScan
from project4.scan_matching.correspondences import build_reference, scan_points
from project4.scan_matching.plicp import match

PERIOD_SCANS = 20   # scan intervals whose median is the scan period of the correction limits
GAP_SEARCH_PERIODS = 4.0   # after a gap of this many scan periods the scan is also matched ...
GAP_FRACTIONS = (0.0, 0.25, 0.5, 0.75)   # ... from these fractions of the predicted translation

# statuses of an OdometryUpdate
INITIALISED = 'initialised'
MATCHED = 'matched'
FALLBACK = 'fallback'
REINITIALISED = 'reinitialised'   # beam count changed: new keyframe at the predicted pose
RESET = 'reset'                   # time went backwards: back to the initial pose
SKIPPED = 'skipped'               # duplicate stamp


class OdometryUpdate(NamedTuple):
    """The result of one scan.

    stamp [s]; pose (3,) base in the fixed frame; velocity (3,) body twist (vx [m/s], vy [m/s], wz [rad/s]);
    pose_covariance (3, 3) accumulated since the start [m^2, m rad, rad^2]; twist_covariance (3, 3);
    status (see the module constants); reason: why a fallback/reset happened ('' otherwise);
    keyframe: the scan became the keyframe; degenerate: directions that kept the prediction;
    match: the plicp.MatchResult (None when no match was run).
    """
    stamp: float
    pose: np.ndarray
    velocity: np.ndarray
    pose_covariance: np.ndarray
    twist_covariance: np.ndarray
    status: str
    reason: str
    keyframe: bool
    degenerate: int
    match: Optional[object]


@dataclass
class OdometryStats:
    """Counters since construction (never reset)."""
    scans: int = 0
    matched: int = 0
    fallbacks: int = 0
    degenerate: int = 0        # matched scans with at least one degenerate direction
    keyframes: int = 0
    reinitialisations: int = 0
    resets: int = 0
    skipped: int = 0
    last_fallback_reason: str = ''


@dataclass
class _Keyframe:
    laser_pose: np.ndarray      # laser pose of the keyframe in the fixed frame
    reference: object           # correspondences.Reference
    beams: int                  # beam count of the keyframe scan
    covariance: np.ndarray      # (3, 3) of the keyframe's base pose in the fixed frame


@dataclass
class KeyframeOdometry:
    """Keyframe-based PL-ICP laser odometry (see the module docstring).

    config: LaserScanMatcherConfig; base_to_laser: (3,) laser pose in the base frame (from tf);
    initial_pose: (3,) base pose in the fixed frame at the first scan.
    """
    config: LaserScanMatcherConfig = field(default_factory=LaserScanMatcherConfig)
    base_to_laser: np.ndarray = field(default_factory=lambda: np.zeros(3))
    initial_pose: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.config.validate()
        self.base_to_laser = np.asarray(self.base_to_laser, dtype=float).reshape(3)
        self.initial_pose = np.asarray(self.initial_pose, dtype=float).reshape(3)
        self._laser_to_base = inverse(self.base_to_laser)
        self.stats = OdometryStats()
        self.reset()

    # -- state -------------------------------------------------------------------------------------
    def reset(self, pose=None):
        """Forget the keyframe and the velocity; the next scan starts again at `pose` (default initial_pose)."""
        self.pose = self.initial_pose.copy() if pose is None else np.asarray(pose, dtype=float).copy()
        self.velocity = np.zeros(3)
        self.pose_covariance = np.zeros((3, 3))
        self.twist_covariance = np.eye(3) * 1e3
        self._keyframe = None
        self._last_stamp = None
        self._have_velocity = False
        self._intervals = deque(maxlen=PERIOD_SCANS)   # [s] the last intervals between scans

    @property
    def laser_pose(self):
        """(3,) laser pose in the fixed frame."""
        return compose(self.pose, self.base_to_laser)

    # -- prediction --------------------------------------------------------------------------------
    def predict_increment(self, dt, imu_yaw_delta=None, odom_delta=None):
        """Predicted base motion (3,) in the previous base frame over dt [s] (see module docstring)."""
        cv = self.velocity * dt if (self.config.use_vel and self._have_velocity) else np.zeros(3)
        inc = cv.copy()
        if odom_delta is not None:
            inc = np.asarray(odom_delta, dtype=float).copy()
        if imu_yaw_delta is not None:
            inc[2] = float(imu_yaw_delta)
        return inc

    # -- main entry ----------------------------------------------------------------------------------
    def process(self, scan: LaserScan, imu_yaw_delta=None, odom_delta=None):
        """Update the odometry with a LaserScan (in the laser frame) taken at scan.stamp [s].

        imu_yaw_delta: base yaw change [rad] since the previous scan from the IMU, or None.
        odom_delta: base motion (3,) since the previous scan in the previous base frame, from wheel
        odometry, or None. Returns an OdometryUpdate.
        """
        cfg = self.config
        stamp = float(scan.stamp)
        self.stats.scans += 1
        beams = len(scan.ranges)
        if self._last_stamp is not None and stamp < self._last_stamp:
            self.stats.resets += 1
            reason = f'time went backwards ({stamp:.3f} s < {self._last_stamp:.3f} s): odometry reset'
            self.reset()
            self._start_keyframe(scan, stamp)
            return self._update(stamp, RESET, reason, True, 0, None)
        if self._last_stamp is not None and stamp == self._last_stamp:
            self.stats.skipped += 1
            return self._update(stamp, SKIPPED, 'duplicate time stamp', False, 0, None)
        if self._keyframe is None:
            self._start_keyframe(scan, stamp)
            return self._update(stamp, INITIALISED, '', True, 0, None)

        dt = stamp - self._last_stamp
        gap = dt / float(statistics.median(self._intervals)) if self._intervals else 1.0   # scan periods spanned
        self._intervals.append(dt)
        inc = self.predict_increment(dt, imu_yaw_delta, odom_delta)
        predicted_base = compose(self.pose, inc)
        points, beams_idx = scan_points(scan)
        if beams != self._keyframe.beams:
            reason = f'scan has {beams} beams, keyframe {self._keyframe.beams}: keyframe re-initialised'
            if len(points) < cfg.min_correspondences:   # a blind scan would make a useless keyframe
                blind = (f'scan has {beams} beams, keyframe {self._keyframe.beams}, and {len(points)} valid '
                         'readings: keyframe kept')
                return self._fall_back(predicted_base, scan, stamp, dt, points, beams_idx, blind, None)
            self.stats.reinitialisations += 1
            self._accept(predicted_base, dt, matched=False)
            self._start_keyframe(scan, stamp, points, beams_idx)
            return self._update(stamp, REINITIALISED, reason, True, 0, None)

        kf = self._keyframe
        predicted_laser = compose(predicted_base, self.base_to_laser)
        guess = relative(kf.laser_pose, predicted_laser)
        # the prediction's own uncertainty (for directions the scan cannot fix): 10 % of the step + 5 mm
        guess_std = 0.1 * math.hypot(inc[0], inc[1]) + 0.005
        result = match(kf.reference, points, guess, cfg, guess_std)
        reason = self._refusal(result, guess, gap)
        if gap >= GAP_SEARCH_PERIODS and math.hypot(inc[0], inc[1]) > 0.0:
            # over a gap the speed is unknown between standing and the last one (the car may have braked):
            # match again from guesses along the predicted translation, keep the best accepted match
            for fraction in GAP_FRACTIONS:
                alt_laser = compose(compose(self.pose, np.array([fraction * inc[0], fraction * inc[1], inc[2]])),
                                    self.base_to_laser)
                alt_guess = relative(kf.laser_pose, alt_laser)
                alt = match(kf.reference, points, alt_guess, cfg, guess_std)
                if not self._refusal(alt, alt_guess, gap) and (not result.ok or reason or
                                                                alt.residual < result.residual):
                    result, reason = alt, ''
        if reason:
            return self._fall_back(predicted_base, scan, stamp, dt, points, beams_idx, reason, result)

        self.stats.matched += 1
        if result.degenerate:
            self.stats.degenerate += 1
        laser = compose(kf.laser_pose, result.pose)
        base = compose(laser, self._laser_to_base)
        self._accept(base, dt, matched=True, match_cov=self._base_covariance(kf.laser_pose, result, laser))
        moved = relative(compose(kf.laser_pose, self._laser_to_base), base)   # the base's, as laser_scan_matcher
        new_kf = math.hypot(moved[0], moved[1]) > cfg.kf_dist_linear or abs(moved[2]) > cfg.kf_dist_angular
        if new_kf:
            self._start_keyframe(scan, stamp, points, beams_idx)
        else:
            self._last_stamp = stamp
        return self._update(stamp, MATCHED, '', new_kf, result.degenerate, result)

    # -- helpers -------------------------------------------------------------------------------------
    def _refusal(self, result, guess, gap):
        """Why the match `result` from `guess` (laser pose in the keyframe) is refused, '' when accepted; the
        correction limits grow with the scan periods `gap` spanned."""
        cfg = self.config
        if not result.ok:
            return result.reason
        correction = relative(guess, result.pose)
        scale = max(gap, 1.0)
        span = f' over {gap:.1f} scan periods' if scale > 1.0 else ''
        if math.hypot(correction[0], correction[1]) > scale * cfg.max_linear_correction:
            return (f'correction {np.hypot(correction[0], correction[1]):.3f} m from the prediction '
                    f'exceeds max_linear_correction {cfg.max_linear_correction} m{span}')
        if abs(correction[2]) > scale * math.radians(cfg.max_angular_correction_deg):
            return (f'correction {np.degrees(abs(correction[2])):.1f} deg from the prediction '
                    f'exceeds max_angular_correction_deg {cfg.max_angular_correction_deg} deg{span}')
        return ''

    def _fall_back(self, predicted_base, scan, stamp, dt, points, beams_idx, reason, result):
        """Take the prediction; the scan becomes the keyframe unless it is blind (too few valid readings)."""
        self.stats.fallbacks += 1
        self.stats.last_fallback_reason = reason
        self._accept(predicted_base, dt, matched=False)
        new_kf = len(points) >= self.config.min_correspondences
        if new_kf:
            self._start_keyframe(scan, stamp, points, beams_idx)
        else:
            self._last_stamp = stamp
        return self._update(stamp, FALLBACK, reason, new_kf, 0, result)

    def _base_covariance(self, kf_laser_pose, result, laser=None):
        """Covariance (3, 3) in the fixed frame of the base pose from the match (laser pose in keyframe; laser: its
        pose in the fixed frame, kf_laser_pose (+) result.pose, when known).

        base = kf (+) q (+) laser_to_base: the match covariance rotated by the keyframe yaw, plus the
        lever arm of the laser mount turning with the yaw uncertainty.
        """
        c, s = math.cos(kf_laser_pose[2]), math.sin(kf_laser_pose[2])
        if laser is None:
            laser = compose(kf_laser_pose, result.pose)
        cl, sl = math.cos(laser[2]), math.sin(laser[2])
        lx, ly = self._laser_to_base[0], self._laser_to_base[1]
        # lever [[1, 0, -sl lx - cl ly], [0, 1, cl lx - sl ly], [0, 0, 1]] times the rotation by the keyframe yaw
        jac = np.array([[c, -s, -sl * lx - cl * ly], [s, c, cl * lx - sl * ly], [0.0, 0.0, 1.0]])
        return jac @ result.covariance @ jac.T

    def _accept(self, base, dt, matched, match_cov=None):
        """Move to base pose `base`, update the velocity and the covariance."""
        step = relative(self.pose, base)
        if dt > 0:
            measured = step / dt
            if self._have_velocity:   # first-order low-pass with time constant velocity_smoothing [s]
                alpha = dt / (self.config.velocity_smoothing + dt)
                self.velocity = self.velocity + alpha * (measured - self.velocity)
            else:
                self.velocity = measured
            self._have_velocity = True
        if matched and match_cov is not None:
            # keyframe uncertainty plus the match's (cross terms through the keyframe yaw ignored)
            self.pose_covariance = self._keyframe.covariance + match_cov
            self.twist_covariance = result_twist_cov(match_cov, dt)
        else:
            # fallback: the prediction's growth, a fixed 5 cm / 1 deg per step
            self.pose_covariance = self.pose_covariance + np.diag([0.05 ** 2, 0.05 ** 2, np.radians(1.0) ** 2])
            self.twist_covariance = np.eye(3) * 1.0
        self.pose = base

    def _start_keyframe(self, scan, stamp, points=None, beams=None):
        if points is None:
            points, beams = scan_points(scan)
        cfg = self.config
        ref = build_reference(points, beams, scan.angles, cfg.normal_fit_length, cfg.clustering_threshold,
                              cfg.sigma, cfg.corr_search_window if cfg.use_corr_tricks else 0)
        self._keyframe = _Keyframe(self.laser_pose, ref, len(scan.ranges), self.pose_covariance.copy())
        self.stats.keyframes += 1
        self._last_stamp = stamp

    def _update(self, stamp, status, reason, keyframe, degenerate, result):
        return OdometryUpdate(stamp, self.pose.copy(), self.velocity.copy(), self.pose_covariance.copy(),
                              self.twist_covariance.copy(), status, reason, keyframe, degenerate, result)


def result_twist_cov(match_cov, dt):
    """Twist covariance (3, 3) from a pose-increment covariance over dt [s] (two uncorrelated poses)."""
    return 2.0 * match_cov / max(dt, 1e-3) ** 2
