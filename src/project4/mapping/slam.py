"""Particle-filter SLAM in the manner of GMapping: sampled odometry, local scan matching, one shared map.

Each update (after linearUpdate / angularUpdate of odometry travel, or temporalUpdate seconds):
1. motion: every particle (pose in the map frame) takes the odometry increment with noise drawn
   from gmapping's model (std srr * |d| + srt * |dtheta| in translation, str * |d| + stt * |dtheta|
   in rotation; Thrun et al., Probabilistic Robotics, sample_motion_model_odometry, Table 5.6);
2. scan matching: every particle climbs the correlation of the (subsampled) scan endpoints with the
   map, times the motion prior around its odometry prediction, from its sampled pose
   (scan_correlation.hill_climb, GMapping's ScanMatcher::optimize and its improved proposal) with
   coarse steps (lstep, astep, `iterations` halvings: about a cell);
   (before it, the odometry step is corrected by an exhaustive coarse-to-fine search over +-wide_angle,
   +-wide_translation around the best particle's prediction, scan_correlation.correlative_search, and the
   corrected step is then the odometry step: the motion prior around a grossly wrong step, such as one
   logged forward while the robot backs out of a door, or 1 m / 78 deg steps with odometry 14 deg off,
   would otherwise hold the climb on the wrong pose);
   the found correction of each particle is kept only where the scan constrains it
   (degeneracy_min_eigenvalue: scan_correlation.match_information, keep_constrained): along a corridor
   whose only features are its side walls the match's likelihood is flat but not level (the map ahead
   is always newer than behind), and following it squeezed the map;
3. weights: w_i *= exp((log likelihood_i + log prior_i) / ogain), normalized;
4. refinement: the best particle (every particle with refine_all) is refined by Gauss-Newton to
   convergence (scan_correlation.gauss_newton, at most refine_iterations steps) on the point-to-line
   distances of one in (refine_skip + 1) hits to the lines fitted to the map's mean hit points around
   the nearest wall cell (DistanceField.nearest_normals), with a small sigma (refine_sigma, about the
   range noise), Huber weights (refine_huber) and the motion prior, then again kept only where the scan
   constrains it (degeneracy_min_eigenvalue, as in step 2). Lines from the map, not normals of the noisy
   scan and not each cell's own mean: with 1 cm range noise a wall's hits fall into two rows of cells whose means sit off the
   surface, which made a staircase distance that biased the heading ~0.3 deg per 10 m;
5. map: the scan is added to the log-odds grid (every beam) from the best particle's refined pose;
6. resampling: when N_eff = 1 / sum(w^2) < resampleThreshold * N, systematic resampling
   (project4.localization.resampling), weights reset to uniform.

Shared map, not one map per particle (a Rao-Blackwellized filter): each particle's scan-matched pose
already sits on the ridge of the map correlation, so the particles mostly disagree by less than a cell,
and keeping 30 maps (copying one per resampled particle) would cost 30x the memory and map updates on
the 40 Hz racecar for little gain. Since the map comes from one pose per update, that pose is the one
refined to sub-centimetre precision: a map built from well-localised scans keeps its walls one cell
thick (on the simulated lap, 99 % of the true walls within a cell of a SLAM wall and 97 % the other
way). What the shared map gives up is recovering from a wrong turn through an alternative map history at loop closure: on the course loop and the office-size logs here, the
scan-to-map matching keeps drift small enough that the first revisit matches the existing walls.
The particles still carry the multi-hypothesis pose (ambiguous matches in long corridors) and the
best particle's ancestry gives the trajectory.

Loop closure (loop_closure, off by default; tools/slam_offline turns it on for the logs with big loops): what the one
shared map cannot do by itself. Every update's best pose and scan become a keyframe of a pose graph
(project4.mapping.loop_closure, project4.mapping.pose_graph): odometry edges between consecutive keyframes
weighted by the scan match's information; when the car comes back near a keyframe from far back along the
trajectory, the scan is searched exhaustively against a submap of the old keyframes, and a distinctive,
well-conditioned match adds a loop edge; the graph is optimized (sparse Levenberg-Marquardt, Huber on loop
edges), the particles are moved by the latest keyframe's correction and the scans of the keyframes that moved are
moved in the map (their beams subtracted at the old pose and added at the new one, all keyframes in a few
vectorized passes: update_map), so the walls of the first and the second pass coincide again. The trajectory is
then the keyframes' optimized poses.

Frames: poses are base_link in the map frame; odometry poses are base_link in the odom frame; the laser
sits at `laser_pose` in base_link. The map frame coincides with the odom frame at the first scan
(as slam_gmapping), unless an initial pose is given.
"""
import numpy as np

from project4.geometry import compose, inverse, relative, wrap_angle
from project4.laser_scan import LaserScan
from project4.localization.resampling import effective_sample_size, systematic_resample
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.loop_closure import LoopCloser
from project4.mapping.scan_correlation import (DistanceField, correlative_search, correlative_steps, endpoints_in_world,
                                               gauss_newton, hill_climb, keep_constrained, log_likelihood,
                                               log_motion_prior, match_information, normal_space_sample, scan_normals,
                                               score)
from project4.mapping.slam_config import SlamConfig


class SlamInputError(ValueError):
    """A scan or odometry pose that cannot be used (wrong sizes, NaN pose, time going backwards)."""


class SlamTimeJump(SlamInputError):
    """Time went back by more than TIME_JUMP_BACK: a new timeline (a bag looping, a restarted simulation).
    The scans that follow belong to another run; the caller may start mapping again."""


class SlamOdomJump(SlamInputError):
    """The odometry moved more than max_odom_step between two updates (its source restarted). The filter
    has taken the new odometry pose as its reference, so the scans that follow are used again."""


TIME_JUMP_BACK = 1.0   # [s] a scan this much older than the last one starts a new timeline (SlamTimeJump)


MATCH_RANGE_MARGIN = 1.0   # [m] match only endpoints this much closer than maxUrange
NORMAL_SPAN = 0.0087       # [rad] half the angular span of the chord that gives a scan point's normal (~0.5 deg)
MIN_STD = np.array([0.002, 0.002, 0.002])  # [m, m, rad] floor of the motion noise (no zero-width prior)


def motion_std(delta, config):
    """(3,) std of (forward, lateral, theta) error of an odometry increment delta (3,) [m, m, rad]."""
    trans = float(np.hypot(delta[0], delta[1]))
    rot = abs(float(delta[2]))
    sigma_t = config.srr * trans + config.srt * rot
    sigma_r = config.str_ * trans + config.stt * rot
    return np.maximum(np.array([sigma_t, sigma_t, sigma_r]), MIN_STD)


def sample_odometry_motion(particles, delta, config, rng, std=None):
    """Particles (N, 3) moved by the odometry increment delta (3,) (in the robot frame), with noise of std (3,)
    [m, m, rad] (default motion_std(delta, config))."""
    n = particles.shape[0]
    sigma_t, _, sigma_r = motion_std(delta, config) if std is None else std
    noisy = np.empty((n, 3))
    noisy[:, 0] = delta[0] + rng.normal(0.0, 1.0, n) * sigma_t
    noisy[:, 1] = delta[1] + rng.normal(0.0, 1.0, n) * sigma_t
    noisy[:, 2] = delta[2] + rng.normal(0.0, 1.0, n) * sigma_r
    return compose(particles, noisy)


MAX_INITIAL_EXTENT = 40.0   # [m] per axis; the map grows beyond it as the scans need


def initial_extent(config, start=None):
    """(xmin, ymin, xmax, ymax) [m] of the first grid: the configured extent, but at most MAX_INITIAL_EXTENT per
    axis around the start pose (or the map origin) clipped into it. gmapping's default, -100..100 m at 5 cm,
    would otherwise be 16 M cells before the first scan."""
    centre = np.zeros(2) if start is None else np.asarray(start, dtype=float)[:2]
    out = []
    for lo, hi, mid in ((config.xmin, config.xmax, centre[0]), (config.ymin, config.ymax, centre[1])):
        half = 0.5 * min(hi - lo, MAX_INITIAL_EXTENT)
        mid = min(max(mid, lo + half), hi - half)
        out.append((mid - half, mid + half))
    return out[0][0], out[1][0], out[0][1], out[1][1]


class ParticleSlam:
    """GMapping-style SLAM over a shared log-odds map (see the module docstring).

    config: SlamConfig; laser_pose: (x, y, theta) of the laser in base_link; rng: np.random.Generator;
    initial_pose: pose of base_link in the map frame at the first scan (None: the first odometry pose).
    """

    def __init__(self, config=None, laser_pose=(0.0, 0.0, 0.0), rng=None, initial_pose=None):
        self.config = (config or SlamConfig()).validate()
        self.laser_pose = np.asarray(laser_pose, dtype=float).reshape(3)
        self.rng = rng if rng is not None else np.random.default_rng()
        self._initial_pose = None if initial_pose is None else np.asarray(initial_pose, dtype=float)
        c = self.config
        self.grid = LogOddsGrid(c.delta, initial_extent(c, self._initial_pose), c.lo_occ, c.lo_free,
                                c.lo_min, c.lo_max)
        self.field = None
        self.particles = None          # (N, 3) poses in the map frame
        self.log_weights = np.zeros(c.particles)
        self.last_odom = None          # odometry pose at the last update
        self.last_stamp = None         # time of the last update [s]
        self.last_scan_stamp = None
        self.best = 0
        self.updates = 0
        self.resamples = 0
        self.wide_searches = 0         # updates whose odometry step was corrected by correlative_search
        self.last_neff = float(c.particles)
        self._history = []             # per update: (stamp, poses (N, 3), parent index (N,) into the previous)
        self._ancestor = np.arange(c.particles)
        self.loop = LoopCloser(c) if c.loop_closure else None
        self.map_rebuilds = 0          # map updates from the keyframes after a loop closure
        self.retraced = 0              # keyframe scans moved in the map by those updates
        self._traced = []              # per keyframe: the pose (3,) its scan is in the grid at

    # ---- queries -------------------------------------------------------------------------------------
    @property
    def initialized(self):
        """Whether a first scan has been taken."""
        return self.particles is not None

    @property
    def traced_poses(self):
        """(K, 3) per keyframe the pose its scan is laid into the grid at (the map's own record)."""
        return np.array(self._traced, dtype=float).reshape(-1, 3)

    @property
    def weights(self):
        """(N,) normalized particle weights."""
        w = np.exp(self.log_weights - self.log_weights.max())
        return w / w.sum()

    def best_pose_at(self, odom_pose):
        """Best estimate (3,) of base_link in the map frame for the current odometry pose."""
        if not self.initialized:
            raise SlamInputError('no scan processed yet')
        return compose(self.particles[self.best], relative(self.last_odom, odom_pose))

    def map_to_odom(self):
        """Pose (3,) of the odom frame in the map frame (the tf map -> odom)."""
        if not self.initialized:
            return np.zeros(3)
        return compose(self.particles[self.best], inverse(self.last_odom))

    def occupancy_map(self):
        """The map as a project4.maps.OccupancyMap (gmapping's trinary rule with occ_thresh)."""
        return self.grid.to_occupancy_map(self.config.occ_thresh)

    def trajectory(self):
        """(stamps (K,), poses (K, 3)): the best particle's pose at each update, oldest first.

        With loop_closure: the keyframes' optimized poses (the best particle's pose at each update, as
        corrected by every loop closure since); else the best particle's ancestry.
        """
        if self.loop is not None:
            return np.asarray(self.loop.stamps), self.loop.poses.copy()
        if not self._history:
            return np.zeros(0), np.zeros((0, 3))
        k = len(self._history)
        stamps = np.empty(k)
        poses = np.empty((k, 3))
        i = int(self._ancestor[self.best])
        for n in range(k - 1, -1, -1):
            stamp, p, parent = self._history[n]
            stamps[n] = stamp
            poses[n] = p[i]
            i = int(parent[i])
        return stamps, poses

    # ---- the filter ----------------------------------------------------------------------------------
    def scan_points(self, scan: LaserScan):
        """A LaserScan -> endpoints (B, 2) in base_link and hit (B,) bool for the map; match points (M, 2),
        normals (M, 2); refinement points (F, 2), normals (F, 2); all near hits (D, 2), normals (D, 2) (loop
        closure's match).

        The near hits are the hits closer than maxUrange - MATCH_RANGE_MARGIN (the map reaches that far
        ahead, so no endpoint falls just past its frontier). The match points are one in (lskip + 1) of them,
        chosen evenly over surface directions (scan_correlation.normal_space_sample), the refinement points
        one in (refine_skip + 1) in beam order, each with the scan's surface normals there
        (scan_correlation.scan_normals, NaN at corners). Loop closure matches all near hits: its thresholds
        count correspondences, which one in (lskip + 1) of a 180-beam scan could never reach.

        Readings that are NaN or below range_min are dropped; inf, >= range_max (or >= maxRange) are
        "no return" and clear up to maxUrange, but not past that no-return range (nothing was seen beyond it);
        readings beyond maxUrange clear up to maxUrange. A range_max that is NaN or not above range_min is
        a SlamInputError.
        """
        c = self.config
        ranges, angles = scan.ranges, scan.angles
        range_min, range_max = scan.range_min, scan.range_max
        if not (np.isfinite(range_min) and range_max > range_min):   # also false for a NaN range_max
            raise SlamInputError(f'scan range_min {range_min}, range_max {range_max}: no usable interval')
        max_range = range_max if c.maxRange <= 0 else min(c.maxRange, range_max)
        valid = ~np.isnan(ranges) & (ranges >= max(range_min, 1e-3))
        no_return = valid & ~(ranges < max_range)
        hit = valid & ~no_return & (ranges <= c.maxUrange)
        use = np.where(hit, ranges, np.where(no_return, min(c.maxUrange, max_range), c.maxUrange))
        a = angles[valid]
        d = use[valid]
        lc, ls = np.cos(self.laser_pose[2]), np.sin(self.laser_pose[2])
        px = d * np.cos(a)
        py = d * np.sin(a)
        pts = np.stack([self.laser_pose[0] + lc * px - ls * py, self.laser_pose[1] + ls * px + lc * py], axis=1)
        hit_v = hit[valid]
        hit_pts = pts[hit_v]
        inc = np.median(np.abs(np.diff(angles))) if angles.size > 1 else 1.0
        normals = scan_normals(hit_pts, k=max(1, int(round(NORMAL_SPAN / max(inc, 1e-6)))))
        near = np.flatnonzero(use[valid][hit_v] < c.maxUrange - MATCH_RANGE_MARGIN)
        pick = near[normal_space_sample(normals[near], int(np.ceil(near.size / (c.lskip + 1))))]
        match = hit_pts[pick]
        match_normals = normals[pick]
        fine = near[::c.refine_skip + 1]
        return pts, hit_v, match, match_normals, hit_pts[fine], normals[fine], hit_pts[near], normals[near]

    def _add_scan(self, pose, pts, hit):
        """Trace the scan's beams (endpoints pts (B, 2) in base_link) from pose into the grid; the changed window."""
        sensor = compose(pose, self.laser_pose)[:2]
        return self.grid.integrate(sensor, endpoints_in_world(pose, pts)[0], hit)

    def _integrate(self, pose, pts, hit):
        window = self._add_scan(pose, pts, hit)
        if self.field is None:
            self.field = DistanceField(self.grid, (self.config.kernelSize + 1) * self.config.delta,
                                       self.config.lo_wall)
        elif window is not None:
            self.field.refresh(window)

    def _constrain(self, matched, predicted, points):
        """matched (N, 3) with the corrections the scan does not pin undone (scan_correlation.keep_constrained)."""
        c = self.config
        if c.degeneracy_min_eigenvalue <= 0:
            return matched
        info = match_information(self.field, matched, points, self.field.cap, c.degeneracy_length)
        return keep_constrained(matched, predicted, info, c.degeneracy_min_eigenvalue, c.degeneracy_length)

    def _keyframe(self, stamp, pts, hit, match, normals, fine, step_std):
        """Loop closure (config.loop_closure): the update's best pose becomes a keyframe; on a closure the
        particles follow the latest keyframe's correction and the keyframes that moved are moved in the map."""
        c = self.config
        pose = self.particles[self.best]
        if fine.shape[0] > 0 and self.field is not None:
            info = match_information(self.field, pose[None, :], fine, self.field.cap, c.degeneracy_length)[0]
        else:
            info = np.zeros((3, 3))
        self.loop.add_keyframe(pose, stamp, pts, hit, match, normals, info, step_std)
        self._traced.append(pose.copy())            # _integrate traced this scan from this very pose
        closure = self.loop.try_close()
        if closure is None:
            return
        self.particles = compose(closure.correction, self.particles)
        if closure.max_shift > c.loop_rebuild_tolerance:
            {'moved': self.update_map, 'rebuild': self.rebuild_sequential}[c.loop_map_update]()

    def _scan_rays(self, poses, members):
        """Rays of the keyframes members seen from poses (K, 3): (sensors (K, 2) [m], world endpoints:
        K arrays (B_k, 2) [m], hits: K bool arrays)."""
        sensors = compose(poses, self.laser_pose)[:, :2]
        ends = [endpoints_in_world(p, self.loop.scans[k][0])[0] for p, k in zip(poses, members)]
        return sensors, ends, [self.loop.scans[k][1] for k in members]

    def update_map(self):
        """Move the scans of the keyframes whose optimized pose is more than loop_rebuild_tolerance [m] (yaw x
        degeneracy_length) from the pose they were traced at: subtract their beams at the old pose and add them
        at the new one (LogOddsGrid.add_scans: exact counts; the changed cells' log-odds from the counts), then
        refresh the distance field only where cells changed. Returns the number of keyframes moved."""
        c = self.config
        poses = self.loop.poses
        traced = np.asarray(self._traced)
        shift = (np.hypot(*(poses[:, :2] - traced[:, :2]).T)
                 + np.abs(wrap_angle(poses[:, 2] - traced[:, 2])) * c.degeneracy_length)
        moved = np.flatnonzero(shift > c.loop_rebuild_tolerance)
        if moved.size == 0:
            return 0
        new = self._scan_rays(poses[moved], moved)
        self.grid.reserve(new[0], new[1])     # grow first: the removal's windows must not shift
        windows = self.grid.add_scans(*self._scan_rays(traced[moved], moved), sign=-1)
        windows += self.grid.add_scans(*new, sign=1)
        for k in moved:
            self._traced[k] = poses[k].copy()
        if windows:
            box = np.array(windows)
            self.field.refresh((box[:, 0].min(), box[:, 1].min(), box[:, 2].max(), box[:, 3].max()))
        self.map_rebuilds += 1
        self.retraced += int(moved.size)
        return int(moved.size)

    def rebuild_sequential(self):
        """Re-trace every keyframe's scan at its optimized pose, in order, with integrate (the incremental map's
        clamp after every scan; cost grows with the number of keyframes), then the whole distance field."""
        c = self.config
        self.grid.clear()
        poses = self.loop.poses
        for pose, (pts, hit) in zip(poses, self.loop.scans):
            self._add_scan(pose, pts, hit)
        self._traced = [p.copy() for p in poses]
        self.field = DistanceField(self.grid, (c.kernelSize + 1) * c.delta, c.lo_wall)
        self.map_rebuilds += 1
        self.retraced += len(poses)
        return len(poses)

    def rebuild_map(self):
        """Rebuild the log-odds grid (and its distance field) from every keyframe's scan at its optimized pose,
        all at once (LogOddsGrid.add_scans): when no pose moved, the same hits, visits and hit sums as the
        incremental grid, with the log-odds from the counts."""
        c = self.config
        self.grid.clear()
        poses = self.loop.poses
        self.grid.add_scans(*self._scan_rays(poses, np.arange(len(poses))), sign=1)
        self._traced = [p.copy() for p in poses]
        self.field = DistanceField(self.grid, (c.kernelSize + 1) * c.delta, c.lo_wall)
        self.map_rebuilds += 1
        self.retraced += len(poses)

    def _record(self, stamp):
        self._history.append((stamp, self.particles.copy(), self._ancestor.copy()))
        self._ancestor = np.arange(self.particles.shape[0])

    def process_scan(self, odom_pose, scan: LaserScan):
        """Feed one LaserScan taken at odometry pose odom_pose (3,) (base_link in odom) at time scan.stamp [s].

        Returns True when the filter updated (moved enough, or the first scan), False when skipped.
        Raises SlamInputError for a NaN pose, mismatched arrays, time going backwards or an odometry jump.
        """
        c = self.config
        odom_pose = np.asarray(odom_pose, dtype=float).reshape(3)
        if not np.isfinite(odom_pose).all():
            raise SlamInputError(f'odometry pose is not finite: {odom_pose}')
        stamp = float(scan.stamp)
        if self.last_scan_stamp is not None and stamp < self.last_scan_stamp:
            error = SlamTimeJump if stamp < self.last_scan_stamp - TIME_JUMP_BACK else SlamInputError
            raise error(f'time went backwards: scan at {stamp:.3f} s after one at {self.last_scan_stamp:.3f} s')
        pts, hit, match, normals, fine, fine_normals, dense, dense_normals = self.scan_points(scan)
        self.last_scan_stamp = stamp

        if not self.initialized:
            start = odom_pose if self._initial_pose is None else self._initial_pose
            self.particles = np.tile(start, (c.particles, 1))
            self.last_odom = odom_pose
            self.last_stamp = stamp
            self._integrate(self.particles[0], pts, hit)
            self._record(stamp)
            if self.loop is not None:
                self._keyframe(stamp, pts, hit, dense, dense_normals, fine, motion_std(np.zeros(3), c))
            self.updates = 1
            return True

        delta = relative(self.last_odom, odom_pose)
        if np.hypot(delta[0], delta[1]) > c.max_odom_step:
            self.last_odom, self.last_stamp = odom_pose, stamp     # moves on from the new odometry origin
            raise SlamOdomJump(f'odometry jumped {np.hypot(delta[0], delta[1]):.2f} m since the last update '
                               f'(max_odom_step {c.max_odom_step} m): not applied as motion')
        moved = np.hypot(delta[0], delta[1]) >= c.linearUpdate or abs(delta[2]) >= c.angularUpdate
        timed = c.temporalUpdate >= 0 and stamp - self.last_stamp >= c.temporalUpdate
        if not (moved or timed):
            return False

        step_std = motion_std(delta, c)
        odom_delta = delta
        if c.wide_angle > 0 and match.shape[0] > 0:
            # the odometry step may be grossly wrong: correct it by an exhaustive search around the prediction first
            start = self.particles[self.best]
            guess = compose(start, delta)
            points, point_normals = (fine, fine_normals) if fine.shape[0] > match.shape[0] else (match, normals)
            found = correlative_search(self.field, guess, points, c.sigma, c.wide_angle, c.wide_translation,
                                       point_normals)
            found = self._constrain(found[None, :], guess[None, :], fine)[0]   # not along what the scan leaves free
            offset = relative(guess, found)
            t_step, a_step = correlative_steps(self.field, points)
            if np.hypot(offset[0], offset[1]) > t_step:
                # off by more than the search's first step in translation: a gross odometry error. The corrected
                # step replaces the odometry's, its noise at least the search's last step (the climb refines from
                # there). Yaw alone does not count: in a cluttered room turning on the spot the search finds yaw
                # aliases that the climb under the motion prior does not
                self.wide_searches += 1
                delta = relative(start, found)
                step_std = np.maximum(step_std, np.array([t_step, t_step, a_step]) / 4)
        predicted = compose(self.particles, delta)
        # the degeneracy test keeps the odometry (not the searched step) where the scan does not pin the pose
        odometry = predicted if delta is odom_delta else compose(self.particles, odom_delta)
        sampled = sample_odometry_motion(self.particles, delta, c, self.rng, step_std)
        if match.shape[0] > 0:
            std = np.tile(step_std, (c.particles, 1))
            matched, objective = hill_climb(self.field, sampled, match, c.sigma, c.lstep, c.astep, c.iterations,
                                            predicted, std, normals)
            if c.refine_iterations > 0 and c.refine_all:
                matched = gauss_newton(self.field, matched, fine, c.refine_sigma, fine_normals, predicted, std,
                                       c.refine_iterations, c.refine_huber, map_normals=c.refine_map_normals)
            matched = self._constrain(matched, odometry, fine)
            good = score(self.field, matched, match, c.sigma, normals) >= c.minimumScore
            self.particles = np.where(good[:, None], matched, sampled)
            self.particles[:, 2] = wrap_angle(self.particles[:, 2])
            gain = (log_likelihood(self.field, self.particles, match, c.lsigma, normals)
                    + log_motion_prior(self.particles, predicted, std))
            self.log_weights = self.log_weights + gain / c.ogain
            self.log_weights -= self.log_weights.max()
        else:
            self.particles = sampled
        self.best = int(np.argmax(self.log_weights))
        if match.shape[0] > 0 and c.refine_iterations > 0 and not c.refine_all:
            b = self.best
            self.particles[b] = gauss_newton(self.field, self.particles[b:b + 1], fine, c.refine_sigma, fine_normals,
                                             predicted[b:b + 1], std[b:b + 1], c.refine_iterations, c.refine_huber,
                                             map_normals=c.refine_map_normals)[0]
            self.particles[b] = self._constrain(self.particles[b:b + 1], odometry[b:b + 1], fine)[0]
        self._integrate(self.particles[self.best], pts, hit)
        self._record(stamp)
        if self.loop is not None:
            self._keyframe(stamp, pts, hit, dense, dense_normals, fine, step_std)
        self.last_odom = odom_pose
        self.last_stamp = stamp
        self.updates += 1

        w = self.weights
        self.last_neff = float(effective_sample_size(w))
        if self.last_neff < c.resampleThreshold * c.particles:
            idx = systematic_resample(w, c.particles, self.rng)
            self.particles = self.particles[idx]
            self._ancestor = self._ancestor[idx]
            self.log_weights = np.zeros(c.particles)
            copies = np.flatnonzero(idx == self.best)
            self.best = int(copies[0]) if copies.size else int(np.argmax(np.bincount(idx)[idx]))
            self.resamples += 1
        return True
