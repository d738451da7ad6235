"""The course's main-node logic without ROS: states INIT, PATH_PLANNING, RUNNING, FINISH, laps, replanning.

`MainConfig` holds every parameter of the `slam_main` node (the course's names margin, K, MaxStep,
waypoint_margin and their defaults). `LapMission` plans the circuit once (PATH_PLANNING), then at each tick
turns the current pose into a drive command (RUNNING): pure pursuit on the closed path, laps counted by
the distance driven along it (a lap = one path length of progress past the start), a stop planned at
the start after the last lap, then FINISH (speed 0, for good). When the car is farther than
`replan_distance` from the path it plans an RRT detour from its pose back to the path `rejoin_distance`
ahead (2x, 3x if that fails; along the path's heading there, else any; at most once per replan_period,
lost_speed meanwhile) and follows that
until it is back. It brakes to a stop while the lidar shows an obstacle on the path ahead within the stopping
distance (control.obstacle_stop; counted in obstacle_stops) and drives on once the corridor stays clear for
obstacle_clear_time. `PoseExtrapolator` composes AMCL's last pose with odometry.
"""
import enum
from dataclasses import dataclass, replace

import numpy as np

from project4.control.obstacle_stop import corridor_samples, obstacle_ahead, stopping_distance
from project4.control.pure_pursuit import PurePursuit, PurePursuitConfig
from project4.control.speed_profile import (CAR_ACCEL, CAR_DECEL, CAR_GRIP, CAR_V_MAX, PROFILE_MARGIN,
                                            SpeedProfileConfig)
from project4.geometry import compose, inverse
from project4.planning.circuit import plan_circuit
from project4.planning.rrt import PlanningError, RRTConfig, RRTTree, densify
from project4.planning.smoothing import KAPPA_MAX, PATH_CLEARANCE, SmoothingConfig
from project4.planning.waypoints import WaypointConfig, WaypointError


# The parameters a running slam_main takes changes of (dynamic_reconfigure) and their (min, max): the speed
# profile's limits and pure pursuit's look-ahead (LapMission.set_config).
RECONFIGURABLE = {
    'v_max': (0.1, 10.0), 'v_min': (0.1, 10.0), 'a_lat_max': (0.1, 20.0), 'a_accel': (0.1, 20.0),
    'a_decel': (0.1, 20.0), 'lost_speed': (0.1, 10.0),
    'lookahead_min': (0.1, 10.0), 'lookahead_gain': (0.0, 5.0), 'lookahead_max': (0.1, 10.0),
}


class State(enum.IntEnum):
    """The course's state numbers."""

    INIT = 0
    PATH_PLANNING = 1
    RUNNING = 2
    FINISH = -1


@dataclass(frozen=True)
class MainConfig:
    """Parameters of slam_main (private parameters of the same names)."""

    map_file: str = ''              # the map_server YAML the map server serves
    margin: int = 5                 # [px] RRT collision margin (course)
    K: int = 500                    # RRT iterations (course)
    MaxStep: float = 2.0            # [m] longest RRT arc (course)
    waypoint_margin: int = 24       # [px] clearance the waypoint loop seeks (course)
    max_alpha: float = 0.2          # [rad] RRT steering limit
    wheelbase: float = 0.325        # [m] rear to front axle (RRT car model, pure pursuit)
    start_x: float = -3.5           # [m] start pose (course start)
    start_y: float = 12.0               # [m] start pose y
    start_yaw: float = 0.0          # [rad] start pose yaw
    laps: int = 1                       # laps to drive before FINISH
    rate: float = 60.0              # [Hz] control loop
    v_max: float = CAR_V_MAX        # [m/s] speed limit of the speed profile (the car's top speed)
    v_min: float = 0.5                  # [m/s] lowest planned speed
    a_lat_max: float = PROFILE_MARGIN * CAR_GRIP  # [m/s^2] lateral acceleration limit of the speed profile, the
    #                                 radius of its friction circle (0.8 of the car's 0.9 g grip: speed_profile)
    a_accel: float = CAR_ACCEL          # [m/s^2] speeding-up limit of the speed profile (the car's motor)
    a_decel: float = PROFILE_MARGIN * CAR_DECEL  # [m/s^2] braking limit of the speed profile (0.8 of the car's
    #                                 6 m/s^2: it can brake harder when behind the profile)
    cmd_accel: float = CAR_ACCEL    # [m/s^2] AckermannDrive.acceleration sent while not braking (then a_decel)
    lookahead_min: float = 0.6      # [m] pure pursuit
    lookahead_gain: float = 0.35    # [s] pure pursuit: look-ahead grows by speed times this
    lookahead_max: float = 2.5      # [m] pure pursuit: longest look-ahead distance
    max_steering: float = 0.34      # [rad] steering command limit (the car's max_steering_angle)
    steering_margin: float = 0.05   # [rad] steering kept for tracking error when the path bends to the car's
    #                                 own limit: a track no loop within max_alpha can drive is planned with
    #                                 arcs up to max_steering - steering_margin (planning.circuit)
    path_clearance: float = PATH_CLEARANCE  # [m] clearance of the smoothed path (at most what the track allows)
    kappa_max: float = KAPPA_MAX    # [1/m] curvature target of the smoothed path (capped at kappa_limit)
    racing_line: bool = True        # follow the corridor's minimum-curvature line (planning.racing_line), not
    #                                 the elastic band's taut line (the speed profile follows its curvature)
    replan_distance: float = 0.8    # [m] farther from the path than this: plan a detour
    rejoin_distance: float = 3.0    # [m] the detour rejoins the path this far ahead (or 2x, 3x)
    finish_overshoot: float = 0.5   # [m] the car stops this far past the start after the last lap
    replan_period: float = 0.5      # [s] between the end of one detour planning and the next
    lost_speed: float = 1.0         # [m/s] speed limit while off the path without a detour
    pose_timeout: float = 1.0       # [s] no AMCL pose for this long: stop and wait
    max_pose_std_xy: float = 0.25   # [m] drive only on a pose whose position std (largest direction) is within
    max_pose_std_yaw: float = 0.2   # [rad] ... and whose yaw std is within this (control.pose_trust)
    nomotion_update_period: float = 0.5  # [s] while stopped on an untrusted pose, ask amcl for an update
    #                                      without motion this often (request_nomotion_update; 0: never)
    obstacle_stop: bool = True      # brake to a stop while the lidar shows an obstacle on the path ahead, inside
    #                                 the stopping distance (control.obstacle_stop), and while no scan comes
    car_width: float = 0.3          # [m] the car's width: the corridor checked along the path is this wide
    #                                 plus obstacle_clearance on each side
    obstacle_clearance: float = 0.05  # [m] the corridor's margin on each side of the car
    obstacle_margin: float = 0.7    # [m] the corridor's length beyond the braking distance v^2 / (2 a_decel),
    #                                 from the rear axle: the car's front (0.41 m ahead) and the gap kept
    obstacle_min_points: int = 3    # scan points inside the corridor that make an obstacle (fewer: noise)
    obstacle_clear_time: float = 0.3  # [s] the corridor stays clear this long before the car drives on
    scan_timeout: float = 0.5       # [s] with obstacle_stop, no scan for this long: stop until scans return
    odom_frame: str = 'odom'            # the odometry frame
    base_frame: str = 'base_link'       # the robot base frame
    map_frame: str = 'map'              # the map frame (of /amcl_pose and the planned path)
    publish_tree: bool = True       # /rrt_tree (MarkerArray) of the last RRT segment
    random_seed: int = -1           # -1 = from entropy

    def validate(self):
        for name in ('MaxStep', 'max_alpha', 'wheelbase', 'rate', 'v_max', 'v_min', 'a_lat_max', 'a_accel',
                     'a_decel', 'cmd_accel', 'lookahead_min', 'lookahead_max', 'max_steering', 'path_clearance',
                     'kappa_max', 'replan_distance', 'rejoin_distance', 'replan_period', 'lost_speed', 'pose_timeout',
                     'max_pose_std_xy', 'max_pose_std_yaw', 'car_width', 'scan_timeout'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.laps < 1 or self.K < 1 or self.margin < 0 or self.waypoint_margin < 1:
            raise ValueError(f'laps and K must be >= 1, margin >= 0, waypoint_margin >= 1; got laps={self.laps!r}, '
                             f'K={self.K!r}, margin={self.margin!r}, waypoint_margin={self.waypoint_margin!r}')
        if not (np.isfinite(self.nomotion_update_period) and self.nomotion_update_period >= 0):
            raise ValueError(f'nomotion_update_period must be >= 0, got {self.nomotion_update_period!r}')
        for name in ('obstacle_clearance', 'obstacle_margin', 'obstacle_clear_time'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be >= 0, got {value!r}')
        if self.obstacle_min_points < 1:
            raise ValueError(f'obstacle_min_points must be >= 1, got {self.obstacle_min_points!r}')
        if not (np.isfinite(self.finish_overshoot) and self.finish_overshoot >= 0):
            raise ValueError(f'finish_overshoot must be >= 0, got {self.finish_overshoot!r}')
        if not np.isfinite([self.start_x, self.start_y, self.start_yaw]).all():
            raise ValueError('start_x, start_y, start_yaw must be finite')
        if not (np.isfinite(self.steering_margin) and 0 <= self.steering_margin < self.max_steering):
            raise ValueError(f'steering_margin must lie in [0, max_steering), got {self.steering_margin!r}')
        if self.max_steering < self.max_alpha:
            raise ValueError(f'max_steering ({self.max_steering!r}) must be >= max_alpha ({self.max_alpha!r}): the '
                             f'path may bend as sharply as the RRT arcs')
        self.speed_config().validate()
        self.pursuit_config().validate()
        self.rrt_config().validate()
        self.waypoint_config().validate()
        self.smoothing_config().validate()
        return self

    @property
    def start(self):
        return np.array([self.start_x, self.start_y, self.start_yaw])

    def rrt_config(self):
        return replace(RRTConfig(), K=self.K, MaxStep=self.MaxStep, margin=self.margin, max_alpha=self.max_alpha,
                       wheelbase=self.wheelbase)

    def waypoint_config(self):
        return replace(WaypointConfig(), waypoint_margin=self.waypoint_margin, path_clearance=self.path_clearance,
                       kappa_max=self.path_kappa, kappa_limit=self.kappa_limit)

    def smoothing_config(self):
        return replace(SmoothingConfig(), clearance=self.path_clearance, kappa_max=self.path_kappa,
                       kappa_limit=self.kappa_limit)

    @property
    def path_kappa(self):
        """[1/m] the smoothed path's curvature target: kappa_max, but no more than the car can steer."""
        return min(self.kappa_max, self.kappa_limit)

    @property
    def kappa_limit(self):
        """[1/m] the hard curvature limit of the path: the RRT's sharpest arc, tan(max_alpha) / wheelbase."""
        return float(np.tan(self.max_alpha) / self.wheelbase)

    @property
    def car_alpha(self):
        """[rad] the steering limit of the fallback plan: max_steering - steering_margin."""
        return self.max_steering - self.steering_margin

    @property
    def car_kappa_limit(self):
        """[1/m] the fallback plan's curvature limit, tan(car_alpha) / wheelbase (0.918 1/m by default)."""
        return float(np.tan(self.car_alpha) / self.wheelbase)

    def speed_config(self):
        return SpeedProfileConfig(v_max=self.v_max, v_min=self.v_min, a_lat_max=self.a_lat_max,
                                  a_accel=self.a_accel, a_decel=self.a_decel)

    def pursuit_config(self):
        return replace(PurePursuitConfig(), wheelbase=self.wheelbase, ld_min=self.lookahead_min,
                       ld_gain=self.lookahead_gain, ld_max=self.lookahead_max, max_steering=self.max_steering)


class PoseExtrapolator:
    """map -> base_link now = (AMCL pose at t (+) (-)odom pose at t) (+) latest odom pose."""

    def __init__(self):
        self.map_to_odom = None
        self.amcl_pose = None

    def on_amcl(self, pose_map, odom_at_stamp=None):
        """AMCL's pose (3,) and odom -> base_link (3,) at the same stamp (None: no odometry available, so
        the pose is used as it is until a pose comes with odometry)."""
        self.amcl_pose = np.asarray(pose_map, dtype=float)
        self.map_to_odom = None if odom_at_stamp is None else compose(self.amcl_pose, inverse(odom_at_stamp))

    def current(self, odom_now=None):
        """The pose now from the latest odom -> base_link (3,); AMCL's pose when odometry is missing."""
        if self.amcl_pose is None:
            return None
        if odom_now is None or self.map_to_odom is None:
            return self.amcl_pose
        return compose(self.map_to_odom, odom_now)


@dataclass(frozen=True)
class Drive:
    """A drive command: speed [m/s], steering [rad], acceleration [m/s^2] (the ramp limit)."""

    speed: float
    steering: float
    acceleration: float


class LapMission:
    """The state machine; call plan() once, then tick(t, pose) at `rate`."""

    def __init__(self, config: MainConfig, rng):
        """rng: np.random.Generator for the RRT (seed it for a reproducible plan)."""
        self.config = config.validate()
        self.rng = rng
        self.state = State.INIT
        self.circuit = None
        self.pursuit = None
        self.detour = None
        self.error = ''
        self.progress0 = None
        self.lap_times = []
        self.lap_start = None
        self.start_time = None
        self.finish_time = None
        self.distance = 0.0
        self.replans = 0
        self.pose_stops = 0      # times the car stopped while running because no trusted pose came
        self.obstacle_stops = 0  # times it stopped for an obstacle on the path ahead
        self.scan_stops = 0      # times it stopped because no scan came (obstacle_stop)
        self.obstacle = None     # [m] distance along the path of the obstacle the car stopped for, or None
        self._blocked_until = -np.inf   # [s] the car waits for a clear corridor until then at least
        self._blind = False      # the last tick had no scan
        self._driving = False    # the last tick had a pose
        self._last_pose = None
        self._speed = 0.0
        self._steering = 0.0     # [rad] the last steering command while driving (a stop keeps it)
        self._ramp = (0.0, 0.0, 0.0, None)   # the car's speed set-point [m/s] as the commands ramp it, the
        #                                      last command's speed [m/s] and acceleration [m/s^2], its time [s]
        self._last_replan = -np.inf
        self._planned_last_tick = False
        self.rot = None

    def plan(self, rot):
        """PATH_PLANNING: waypoints, RRT and smoothing on the rotated map. False (state FINISH, `error` set)
        when no circuit can be planned."""
        self.state = State.PATH_PLANNING
        self.rot = rot
        cfg = self.config
        try:
            self.circuit = plan_circuit(rot, cfg.start, cfg.waypoint_config(), cfg.rrt_config(),
                                        cfg.smoothing_config(), rng=self.rng, fallback_alpha=cfg.car_alpha,
                                        racing_line=cfg.racing_line)
        except (WaypointError, PlanningError) as e:
            self.error = str(e)
            self.state = State.FINISH
            return False
        self.pursuit = PurePursuit(self.circuit.path, cfg.pursuit_config(), cfg.speed_config())
        self._collision = rot.dilated(cfg.margin)
        self.state = State.RUNNING
        return True

    def set_config(self, config):
        """New parameters from the next tick on (a live reconfiguration): the speed profile and the look-ahead of
        the path followed (and of a detour) take the new limits; the plan, the place on it and the laps stay.
        ValueError (nothing changed) for an invalid config."""
        config = config.validate()
        for follower in (self.pursuit, self.detour):
            if follower is not None:
                follower.set_limits(config.pursuit_config(), config.speed_config())
        self.config = config

    @property
    def total_length(self):
        return self.config.laps * self.pursuit.length

    def laps_completed(self):
        return len(self.lap_times)

    def _plan_detour(self, pose):
        """An RRT from the pose back onto the path, rejoining 1x, 2x or 3x rejoin_distance ahead (guided by
        the path), heading along the path there (RRTConfig.goal_heading_tolerance), else with any heading; None
        when every attempt fails."""
        cfg = self.config
        p = self.pursuit
        rrt = replace(cfg.rrt_config(), retries=0, max_alpha=self.circuit.max_alpha)
        tree = RRTTree(self._collision, self.rot.res, self.rot.map_origin_x, self.rot.map_origin_y, rrt)
        if tree.blocked(np.asarray(pose)[None])[0]:
            return None
        for tangent, factor in ((True, 1.0), (True, 2.0), (True, 3.0), (False, 1.0), (False, 2.0), (False, 3.0)):
            s_goal = p.s[p.index] + factor * cfg.rejoin_distance
            goal = p.point_at(s_goal)
            if tangent:     # the path's heading at the goal: the car rejoins along the path, not across it
                ahead = p.point_at(s_goal + 0.1) - p.point_at(s_goal - 0.1)
                goal = np.array([goal[0], goal[1], np.arctan2(ahead[1], ahead[0])])
            guide = np.array([p.point_at(s) for s in np.linspace(p.s[p.index], s_goal, 30)])
            bounds = (min(pose[0], guide[:, 0].min()) - 2.0, max(pose[0], guide[:, 0].max()) + 2.0,
                      min(pose[1], guide[:, 1].min()) - 2.0, max(pose[1], guide[:, 1].max()) + 2.0)
            if tree.generate(pose, goal, self.rng, K=2 * rrt.K, bounds=bounds, guide=guide):
                pts = densify(tree.trajectory(), cfg.wheelbase, 0.1)[:, :2]
                if len(pts) >= 4:
                    return PurePursuit(pts, cfg.pursuit_config(), cfg.speed_config(), closed=False)
        return None

    def tick(self, t, pose, obstacles=None, blind=False):
        """Drive command for pose (3,) [map frame] at time t [s]; None pose: stop (no trusted localization; the
        car waits there before its start and stops while running, counted in pose_stops).

        obstacles: (N, 2) scan points [m, map frame] of the latest scan, checked for an obstacle on the path
        ahead (None: not checked); blind: no recent scan, so stop (counted in scan_stops). Both only with
        obstacle_stop."""
        stop = Drive(0.0, 0.0, self.config.a_decel)
        if self.state != State.RUNNING:
            return stop
        if pose is None or not np.isfinite(pose).all():
            if self._driving:
                self.pose_stops += 1
                self._driving = False
            return self.stop(t)
        self._driving = True
        pose = np.asarray(pose, dtype=float)
        if self.start_time is None:
            self.start_time = self.lap_start = t
            self.pursuit.reset(pose)
            self.progress0 = self.pursuit.command(pose, 0.0).progress
        if self._last_pose is not None:
            self.distance += float(np.hypot(*(pose[:2] - self._last_pose[:2])))
        self._last_pose = pose
        main = self.pursuit.command(pose, self._speed)
        progress = main.progress - self.progress0
        while progress >= (len(self.lap_times) + 1) * self.pursuit.length and len(self.lap_times) < self.config.laps:
            # a lap ends where the path passes the start (the start's projection onto the path)
            self.lap_times.append(t - self.lap_start)
            self.lap_start = t
        remaining = self.total_length + self.config.finish_overshoot - progress
        if remaining < self.pursuit.config.stop_distance:
            self.state = State.FINISH
            self.finish_time = t
            return stop
        cmd = self.pursuit.command(pose, self._speed, remaining=remaining)
        off_path = cmd.lateral_error > self.config.replan_distance
        if self._planned_last_tick:
            # the period counts from the end of the last planning, i.e. from the first tick after it (in the
            # caller's clock): a slow failed attempt is not retried at once
            self._last_replan, self._planned_last_tick = t, False
        if self.detour is None and off_path and t - self._last_replan >= self.config.replan_period:
            self._last_replan, self._planned_last_tick = t, True
            self.detour = self._plan_detour(pose)
            self.replans += 1
        if self.detour is None and off_path:
            cmd = replace(cmd, speed=min(cmd.speed, self.config.lost_speed))
        follow = self.pursuit
        if self.detour is not None:
            dcmd = self.detour.command(pose, self._speed)
            if dcmd.progress >= self.detour.length - 0.3 or cmd.lateral_error < 0.2:
                self.detour = None
            else:
                cmd, follow = dcmd, self.detour
        self._steering = cmd.steering
        if self.config.obstacle_stop and self._must_wait(t, follow, cmd.speed, obstacles, blind):
            return self.stop(t)             # braking along the path: the pose is known
        self._speed = cmd.speed
        return Drive(cmd.speed, cmd.steering, self._ramp_limit(t, cmd.speed))

    def _must_wait(self, t, follow, speed, obstacles, blind):
        """Whether to stop this tick for an obstacle inside the stopping distance on the path `follow` ahead
        (counted in obstacle_stops when it starts) or for lack of scans (scan_stops). The corridor's length is
        that of the faster of the command's and the last driven speed, so a stopped car waits until it could
        stop again before the obstacle at the speed it would drive."""
        cfg = self.config
        if blind:
            if not self._blind:
                self.scan_stops += 1
                self._blind = True
            return True
        self._blind = False
        if obstacles is None:
            return t < self._blocked_until
        length = stopping_distance(max(speed, self._speed), cfg.a_decel, cfg.obstacle_margin)
        centers = corridor_samples(follow.points_at, follow.s[follow.index], length)
        hit = obstacle_ahead(obstacles, centers, 0.5 * cfg.car_width + cfg.obstacle_clearance,
                             cfg.obstacle_min_points)
        if hit is not None:
            if t >= self._blocked_until:
                self.obstacle_stops += 1
            self.obstacle = hit
            self._blocked_until = t + cfg.obstacle_clear_time
            return True
        self.obstacle = None
        return t < self._blocked_until

    def stop(self, t):
        """A stop command at time t [s] while running (no pose, an obstacle, no scan, or a failed control step):
        braking at a_decel with the last steering (the car brakes along the arc it was on: on a bend, straight
        wheels would take it into the outer wall), and the model of the car's speed ramp knows it is stopping."""
        return Drive(0.0, self._steering, self._ramp_limit(t, 0.0))

    def _ramp_limit(self, t, speed):
        """AckermannDrive.acceleration [m/s^2] for a command of `speed` [m/s] at time t [s]. The car ramps its
        speed set-point towards the command at most at the acceleration sent: while the set-point (followed
        here as the previous commands ramped it) is above the command it gets the profile's a_decel, else
        cmd_accel."""
        c = self.config
        ref, last_speed, last_accel, t_ref = self._ramp
        if t_ref is not None and t > t_ref:
            step = last_accel * (t - t_ref)
            ref += min(max(last_speed - ref, -step), step)
        accel = c.a_decel if speed < ref else c.cmd_accel
        self._ramp = (ref, speed, accel, t)
        return accel

    def result(self):
        """Summary dict: state, error, laps_completed, lap_times_s, distance_m, planning_time_s, replans,
        pose_stops, obstacle_stops, scan_stops."""
        running = None if self.start_time is None else ((self.finish_time or 0.0) - self.start_time)
        return {
            'state': self.state.name, 'error': self.error, 'laps_completed': self.laps_completed(),
            'laps_requested': self.config.laps, 'lap_times_s': [round(v, 3) for v in self.lap_times],
            'distance_m': round(self.distance, 3), 'replans': self.replans, 'pose_stops': self.pose_stops,
            'obstacle_stops': self.obstacle_stops, 'scan_stops': self.scan_stops,
            'planning_time_s': None if self.circuit is None else round(self.circuit.planning_time, 3),
            'path_length_m': None if self.pursuit is None else round(self.pursuit.length, 3),
            'drive_time_s': None if self.finish_time is None else round(running, 3),
        }
