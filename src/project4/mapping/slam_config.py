"""Every parameter of the particle-filter SLAM, with slam_gmapping's names where they mean the same.

A gmapping launch file carries over: the node reads these names as private parameters (`str` is
spelled `str_` in Python and read from `~str`, see SLAM_PARAM_ALIASES). Defaults are tuned for the
1/10-scale racecar (Hokuyo 1081 beams, 40 Hz, 0.1-10 m); gmapping's own default is noted where it differs.
"""
import math
from dataclasses import dataclass, fields

import numpy as np

SLAM_PARAM_ALIASES = {'str': 'str_'}
LOOP_MAP_UPDATES = ('moved', 'rebuild')   # loop_map_update: ParticleSlam.update_map / rebuild_sequential


@dataclass(frozen=True)
class SlamConfig:
    """Parameters of project4.mapping.slam.ParticleSlam (units in the comments)."""

    # frames (node only)
    base_frame: str = 'base_link'       # the robot base frame
    map_frame: str = 'map'              # the frame of the map built
    odom_frame: str = 'odom'            # the odometry frame
    throttle_scans: int = 1              # process one scan in this many
    map_update_interval: float = 1.0     # [s] between /map publications (gmapping 5.0)
    transform_publish_period: float = 0.05  # [s] between map -> odom broadcasts (0: none)
    # laser
    maxRange: float = 0.0                # [m] readings at or beyond this are "no return" (<= 0: the scan's range_max)
    maxUrange: float = 10.0              # [m] beams are used for the map up to this range (gmapping 80)
    lskip: int = 7                       # match with one beam in (lskip + 1) (gmapping 0)
    # scan matching (GMapping's hill climbing: a step in x, y or theta while the score improves, else halve)
    sigma: float = 0.05                  # [m] std of an endpoint's distance to the nearest wall, for the match score
    kernelSize: int = 2                  # the distance to a wall is capped at (kernelSize + 1) * delta [cells -> m]
    #                                      (gmapping 1)
    lstep: float = 0.05                  # [m] initial translation step
    astep: float = 0.05                  # [rad] initial rotation step
    iterations: int = 2                  # step halvings before the search stops (gmapping 5; ~1.2 cm / 0.7 deg;
    #                                      the refinement below does the rest: 4 halvings did no better on the
    #                                      lap, nor on the node's recorded runs, and cost 25 % more)
    lsigma: float = 0.075                # [m] std of the endpoint distance in the particle likelihood
    ogain: float = 3.0                   # the log likelihood is divided by this (smooths the weights)
    minimumScore: float = 0.0            # a match scoring below this (mean per beam, 0..1) keeps the odometry pose
    # final refinement (not in gmapping): Gauss-Newton on point-to-line distances to the map's mean hit points
    refine_sigma: float = 0.01           # [m] std of an endpoint's distance in the refinement (range noise + map)
    refine_huber: float = 0.03           # [m] residuals beyond this are down-weighted (Huber)
    refine_iterations: int = 8           # at most this many steps (stops when a step moves < 0.1 mm / rad)
    refine_skip: int = 3                 # refine with one hit in (refine_skip + 1)
    refine_all: bool = False             # refine every particle (False: the best one only, 2x faster)
    refine_map_normals: bool = True      # point-to-line along the map's wall normals (else the scan's)
    # degenerate matches (not in gmapping): along a direction the scan does not pin, keep the odometry
    degeneracy_min_eigenvalue: float = 0.0   # [correspondences] worth of the odometry against the match (0: off);
    #                                      counted in the points the match is checked with, one hit in
    #                                      (refine_skip + 1) within maxUrange - 1 m: with refine_skip 3 it weighs the
    #                                      odometry like 40 of the full scan's hits (gmapping: no such test)
    degeneracy_length: float = 1.0       # [m] scales yaw against translation in the information matrix
    # the odometry step's search (not in gmapping): an exhaustive coarse-to-fine search of the scan against the map
    # around the best particle's odometry prediction corrects the step before the hill climbing, so a gross
    # odometry error (a step logged forward while the robot backs out of a door, a turn under-reported by a
    # slipping wheel) is found where the motion prior would hold the climb at the wrong pose
    wide_angle: float = 0.0              # [rad] half-window of its yaw search (0: off)
    wide_translation: float = 0.3        # [m] half-window of its x, y search
    max_odom_step: float = 5.0           # [m] (not in gmapping) a longer odometry step between two updates is a
    #                                      jump (the odometry restarted): skipped, not applied as motion
    # loop closure (not in gmapping; Karto / Cartographer style, project4.mapping.loop_closure): a pose graph of
    # every update's best pose and scan; when the car comes back near a keyframe from loop_min_travel ago, the
    # scan is searched against a submap of the old keyframes; an accepted closure re-optimizes the graph, moves
    # the particles by the latest keyframe's correction and rebuilds the map from all keyframes
    loop_closure: bool = False           # tools/slam_offline: on for killian, freiburg-079, aces; off in the node
    loop_search_radius: float = 5.0      # [m] keyframes this close to the current pose are candidates
    loop_max_window: float = 2.5         # [m] cap of the translation half-window
    loop_min_travel: float = 20.0        # [m] ... if at least this far back along the trajectory
    loop_max_graph_travel: float = 0.0   # [m] ... and at most this far through the pose graph (0: no limit)
    loop_check_distance: float = 1.0     # [m] of travel between two detection attempts
    loop_submap_travel: float = 10.0     # [m] the submap: the candidate's chain of keyframes within this travel
    loop_search_window: float = 0.5      # [m] half-window of the translation search ...
    loop_window_growth: float = 0.02     # [m/m] ... growing with the travel since the last closure (or the candidate)
    loop_search_angle: float = 0.1       # [rad] half-window of the yaw search ...
    loop_angle_growth: float = 0.005     # [rad/m] ... growing likewise,
    loop_max_angle: float = 0.4          # [rad] ... up to this
    loop_coarse_cap: float = 0.5         # [m] distance cap of the submap field for the coarse search level
    loop_inlier_distance: float = 0.1    # [m] a scan hit this close to a submap wall after the match is an inlier
    loop_min_score: float = 0.75         # accept a closure only with at least this fraction of inliers ...
    loop_min_eigenvalue: float = 30.0    # [correspondences] ... a match information at least this in every direction
    loop_alias_ratio: float = 0.9        # ... and no other place (coarse peak, refined) with this share of its inliers
    loop_min_correction: float = 0.05    # [m] a closure moving the pose less (yaw x degeneracy_length) is not added
    loop_point_sigma: float = 0.15       # [m] per-correspondence std: match information -> edge information
    loop_huber: float = 3.0              # [sigmas] Huber threshold on loop edges
    loop_max_residual: float = 6.0       # [sigmas] a closure still this far off after optimizing is removed
    loop_optimize_iterations: int = 10   # Levenberg-Marquardt iterations per closure
    # the wide search (project4.mapping.wide_search, branch and bound): for a candidate far back through the pose
    # graph, whose drift may exceed loop_max_window, the candidate radius and the search window grow with the
    # graph travel t between it and the newest keyframe: window = min(loop_wide_growth * t, loop_wide_max_window);
    # it replaces the search above for candidates beyond loop_max_graph_travel (when that is set; else once the
    # window exceeds loop_max_window): the narrow search stays where it is known to be safe
    loop_wide_growth: float = 0.0        # [m/m] translation half-window per metre of graph travel (0: off)
    loop_wide_angle_growth: float = 0.001  # [rad/m] yaw half-window per metre of graph travel ...
    loop_wide_max_window: float = 15.0   # [m] ... capped here
    loop_wide_max_angle: float = 0.175   # [rad] ... and here (10 deg)
    loop_wide_resolution: float = 0.1    # [m] likelihood grid cell and translation step of the wide search
    loop_wide_sigma: float = 0.1         # [m] width of its likelihood exp(-d^2 / (2 sigma^2))
    loop_wide_alias_distance: float = 1.0  # [m] accept only if no pose farther than this from the best ...
    loop_wide_alias_ratio: float = 0.8   # ... scores this share of the best's score, anywhere in the window
    loop_wide_submap_travel: float = 10.0  # [m] its submap: the candidate's chain of keyframes within this travel
    loop_rebuild_tolerance: float = 0.02  # [m] re-trace a keyframe scan when it moved more (yaw x degeneracy_length)
    loop_map_update: str = 'moved'       # after a closure: 'moved' re-traces the moved keyframes (log-odds from the
    #                                      counts there); 'rebuild' re-traces every keyframe in order (integrate's rule)
    # motion model noise (std of a sampled increment, as gmapping's srr/srt/str/stt)
    srr: float = 0.1                     # [m/m] translation error from translation
    srt: float = 0.2                     # [m/rad] translation error from rotation
    str_: float = 0.1                    # [rad/m] rotation error from translation
    stt: float = 0.2                     # [rad/rad] rotation error from rotation
    # when to update the filter
    linearUpdate: float = 0.1            # [m] of travel between updates (gmapping 1.0)
    angularUpdate: float = 0.1           # [rad] of turn between updates (gmapping 0.5)
    temporalUpdate: float = -1.0         # [s] also update after this long (<0: never)
    resampleThreshold: float = 0.5       # resample when N_eff < resampleThreshold * particles
    particles: int = 30                 # number of particles (map hypotheses)
    # map
    xmin: float = -10.0                  # [m] initial map extent in the map frame (at most 40 m a side is made at
    #                                      first, slam.initial_extent); the map grows (gmapping -100)
    ymin: float = -10.0                 # [m] initial map extent: lower y
    xmax: float = 10.0                  # [m] initial map extent: upper x
    ymax: float = 10.0                  # [m] initial map extent: upper y
    delta: float = 0.05                  # [m] cell size
    occ_thresh: float = 0.25             # a cell is a wall when hits / visits exceeds this (as gmapping)
    lo_occ: float = 0.85                 # log-odds added to the cell at a beam's end
    lo_free: float = -0.4                # log-odds added to each cell a beam crosses
    lo_min: float = -4.0                 # log-odds clamp
    lo_max: float = 4.0                 # log-odds clamp: upper bound
    lo_wall: float = 0.0                 # cells above this log-odds are walls for the scan matcher
    # where the map frame is (names as amcl's initial pose)
    use_initial_pose: bool = False       # False: the map frame is the odom frame at the first scan (gmapping)
    initial_pose_x: float = 0.0          # [m] pose of the odom frame's origin in the map frame
    initial_pose_y: float = 0.0          # [m] y of that pose
    initial_pose_a: float = 0.0          # [rad] yaw of that pose
    # misc
    random_seed: int = -1                # -1: from entropy
    save_on_shutdown: str = ''           # node only: map basename saved on shutdown ('' = none)

    def validate(self):
        """Raise ValueError naming the first parameter out of range."""
        positive = ('maxUrange', 'max_odom_step', 'sigma', 'lstep', 'astep', 'lsigma', 'ogain', 'delta', 'refine_sigma',
                    'refine_huber', 'degeneracy_length', 'wide_translation', 'loop_search_radius',
                    'loop_check_distance',
                    'loop_submap_travel', 'loop_search_window', 'loop_search_angle', 'loop_max_angle',
                    'loop_max_window',
                    'loop_coarse_cap', 'loop_inlier_distance', 'loop_point_sigma', 'loop_huber',
                    'loop_max_residual', 'loop_optimize_iterations', 'loop_wide_max_window', 'loop_wide_max_angle',
                    'loop_wide_resolution', 'loop_wide_sigma', 'loop_wide_alias_distance', 'loop_wide_submap_travel')
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)!r}')
        non_negative = ('srr', 'srt', 'str_', 'stt', 'linearUpdate', 'angularUpdate', 'lskip',
                        'kernelSize', 'iterations', 'map_update_interval', 'transform_publish_period',
                        'refine_iterations', 'refine_skip', 'degeneracy_min_eigenvalue',
                        'wide_angle', 'loop_min_travel', 'loop_max_graph_travel', 'loop_window_growth',
                        'loop_angle_growth', 'loop_min_eigenvalue', 'loop_rebuild_tolerance', 'loop_min_correction',
                        'loop_wide_growth', 'loop_wide_angle_growth')
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise ValueError(f'{SlamConfig.param_name(name)} must be >= 0, got {getattr(self, name)!r}')
        for name in ('initial_pose_x', 'initial_pose_y', 'initial_pose_a'):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f'{name} must be finite, got {getattr(self, name)!r}')
        for name in ('loop_min_score', 'loop_alias_ratio', 'loop_wide_alias_ratio'):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {getattr(self, name)!r}')
        if self.loop_wide_growth > 0 and self.loop_wide_max_window < self.loop_max_window:
            raise ValueError(f'loop_wide_max_window ({self.loop_wide_max_window!r}) must be >= loop_max_window '
                             f'({self.loop_max_window!r}): the wide search would search less than the narrow one')
        if self.loop_wide_max_angle > math.pi:
            raise ValueError(f'loop_wide_max_angle must be <= pi, got {self.loop_wide_max_angle!r}')
        if 0 < self.loop_max_graph_travel < self.loop_min_travel:
            raise ValueError(f'loop_max_graph_travel must be 0 (no limit) or >= loop_min_travel '
                             f'({self.loop_min_travel}), got {self.loop_max_graph_travel!r}: no candidate could pass')
        if self.loop_map_update not in LOOP_MAP_UPDATES:
            raise ValueError(f'loop_map_update must be one of {LOOP_MAP_UPDATES}, got {self.loop_map_update!r}')
        if not self.max_odom_step > self.linearUpdate:
            raise ValueError(f'max_odom_step ({self.max_odom_step!r}) must exceed linearUpdate '
                             f'({self.linearUpdate!r}): every update would be a jump')
        if not 0.0 <= self.minimumScore <= 1.0:
            raise ValueError(f'minimumScore must be in [0, 1] (a mean score per beam; gmapping\'s is a sum over '
                             f'the beams, on another scale), got {self.minimumScore!r}')
        if self.particles < 1:
            raise ValueError(f'particles must be >= 1, got {self.particles!r}')
        if self.throttle_scans < 1:
            raise ValueError(f'throttle_scans must be >= 1, got {self.throttle_scans!r}')
        if not 0.0 <= self.resampleThreshold <= 1.0:
            raise ValueError(f'resampleThreshold must be in [0, 1], got {self.resampleThreshold!r}')
        if not 0.0 < self.occ_thresh < 1.0:
            raise ValueError(f'occ_thresh must be in (0, 1), got {self.occ_thresh!r}')
        if not (self.xmin < self.xmax and self.ymin < self.ymax):
            raise ValueError(f'map extent xmin {self.xmin} .. xmax {self.xmax}, ymin {self.ymin} .. ymax '
                             f'{self.ymax} is empty')
        if not (self.lo_occ > 0 > self.lo_free):
            raise ValueError(f'lo_occ must be > 0 and lo_free < 0, got {self.lo_occ!r}, {self.lo_free!r}')
        if not (self.lo_min < self.lo_wall < self.lo_max):
            raise ValueError(f'need lo_min < lo_wall < lo_max, got {self.lo_min}, {self.lo_wall}, {self.lo_max}')
        return self

    def odom_in_map(self):
        """Pose (3,) of the odom frame in the map frame, or None (use_initial_pose off: the first scan's odom frame)."""
        if not self.use_initial_pose:
            return None
        return np.array([self.initial_pose_x, self.initial_pose_y, self.initial_pose_a])

    @staticmethod
    def param_name(field_name):
        """The ROS parameter name of a field (`str_` -> `str`)."""
        inverse = {v: k for k, v in SLAM_PARAM_ALIASES.items()}
        return inverse.get(field_name, field_name)

    @classmethod
    def field_names(cls):
        """Names of all fields."""
        return [f.name for f in fields(cls)]
