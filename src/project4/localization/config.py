"""Every parameter of ROS 1 amcl (navigation/amcl, amcl_node.cpp) with its ROS default, in one frozen dataclass.

Names are amcl's private parameter names, so a user's amcl launch file or YAML carries over unchanged.
Defaults are those of amcl_node.cpp (Noetic), which differ from the wiki for recovery_alpha_slow/fast
(code: 0.001 / 0.1; wiki: 0.0 / 0.0). `random_seed` is ours (-1: from entropy).
"""
import math
from dataclasses import dataclass, fields

from project4.localization.hypotheses import HYPOTHESIS_TIE

ODOM_MODEL_TYPES = ('diff', 'omni', 'diff-corrected', 'omni-corrected')
# The parameters a running amcl takes changes of (dynamic_reconfigure, as ROS amcl's cfg/AMCL.cfg) and their
# (min, max): AMCL.cfg's ranges, below 0 for update_min_d / update_min_a (negative: update on every scan) and
# from 1 (validate()'s least) for the particle counts, resample_interval and 2 for laser_max_beams.
RECONFIGURABLE = {
    'min_particles': (1, 1000), 'max_particles': (1, 10000), 'kld_err': (0.0, 1.0), 'kld_z': (0.0, 1.0),
    'update_min_d': (-1.0, 5.0), 'update_min_a': (-1.0, 2.0 * math.pi), 'resample_interval': (1, 20),
    'transform_tolerance': (0.0, 2.0), 'recovery_alpha_slow': (0.0, 0.5), 'recovery_alpha_fast': (0.0, 1.0),
    'gui_publish_rate': (-1.0, 100.0), 'save_pose_rate': (-1.0, 10.0),
    'laser_min_range': (-1.0, 1000.0), 'laser_max_range': (-1.0, 1000.0), 'laser_max_beams': (2, 250),
    'laser_z_hit': (0.0, 1.0), 'laser_z_short': (0.0, 1.0), 'laser_z_max': (0.0, 1.0), 'laser_z_rand': (0.0, 1.0),
    'laser_sigma_hit': (0.0, 10.0), 'laser_lambda_short': (0.0, 10.0), 'laser_likelihood_max_dist': (0.0, 20.0),
    'odom_alpha1': (0.0, 10.0), 'odom_alpha2': (0.0, 10.0), 'odom_alpha3': (0.0, 10.0), 'odom_alpha4': (0.0, 10.0),
    'odom_alpha5': (0.0, 10.0),
}
LASER_MODEL_TYPES = ('likelihood_field', 'beam', 'likelihood_field_prob')
# The parameters that are the project's own, not ROS amcl's (random_seed aside): the lost regime, sensor
# resetting, the likelihood field's cells and the standstill roughening (particle_filter.py).
OWN_FIELDS = ('global_particles', 'global_lost_particles', 'recovery_lost_particles', 'global_hypothesis_margin',
              'global_likelihood_power', 'recovery_likelihood_power', 'recovery_power_fraction',
              'lost_injection_floor', 'global_anneal_distance', 'global_tempering_step', 'global_hill_climb',
              'global_roughening_xy', 'global_roughening_a', 'global_exit_std_xy', 'global_exit_std_a',
              'global_lost_fraction', 'recovery_candidates', 'laser_field_subdivide', 'standstill_roughening_xy',
              'standstill_roughening_a')


@dataclass(frozen=True)
class AmclConfig:
    """ROS amcl's parameters (units: m, rad, s, Hz). Meanings as on the ROS wiki amcl page."""

    # overall filter
    min_particles: int = 100            # lower bound of the adaptive particle count
    max_particles: int = 5000           # upper bound of the adaptive particle count
    kld_err: float = 0.01               # KLD-sampling: max error between true and estimated distribution
    kld_z: float = 0.99                 # KLD-sampling: upper standard normal quantile z_(1-delta) (used as is)
    update_min_d: float = 0.2           # [m] translation needed before a filter update (negative: every scan)
    update_min_a: float = math.pi / 6.0  # [rad] rotation needed before a filter update (negative: every scan)
    resample_interval: int = 2          # filter updates between resamplings
    transform_tolerance: float = 0.1    # [s] map->odom tf is dated this far in the future
    recovery_alpha_slow: float = 0.001  # decay of the slow average weight (0 disables recovery)
    recovery_alpha_fast: float = 0.1    # decay of the fast average weight (0 disables recovery)
    initial_pose_x: float = 0.0         # [m] initial pose mean, frame global_frame_id
    initial_pose_y: float = 0.0         # [m] initial pose mean y
    initial_pose_a: float = 0.0         # [rad] initial pose mean yaw
    initial_cov_xx: float = 0.5 * 0.5   # [m^2] initial covariance of x
    initial_cov_yy: float = 0.5 * 0.5   # [m^2] initial covariance of y
    initial_cov_aa: float = (math.pi / 12.0) ** 2  # [rad^2] initial covariance of yaw
    gui_publish_rate: float = -1.0      # [Hz] max rate of particlecloud publication (-1: every update)
    save_pose_rate: float = 0.5         # [Hz] rate of storing the pose into ~initial_pose_* (-1: never)
    use_map_topic: bool = False         # subscribe to `map` instead of calling `static_map`
    first_map_only: bool = False        # with use_map_topic, keep only the first map received
    selective_resampling: bool = False  # resample only when N_eff < N/2
    # laser model
    laser_min_range: float = -1.0       # [m] readings below are max-range readings (-1: the scan's range_min)
    laser_max_range: float = -1.0       # [m] max range used (-1: the scan's range_max)
    laser_max_beams: int = 30           # evenly spaced beams used per update
    laser_z_hit: float = 0.95           # mixture weight of the hit part
    laser_z_short: float = 0.1          # mixture weight of the short part (beam model)
    laser_z_max: float = 0.05           # mixture weight of the max-range part (beam model)
    laser_z_rand: float = 0.05          # mixture weight of the random part
    laser_sigma_hit: float = 0.2        # [m] std dev of the Gaussian hit part
    laser_lambda_short: float = 0.1     # [1/m] exponential decay of the short part (beam model)
    laser_likelihood_max_dist: float = 2.0  # [m] cap of the distance field (likelihood field models)
    laser_model_type: str = 'likelihood_field'  # likelihood_field | beam | likelihood_field_prob
    do_beamskip: bool = False           # likelihood_field_prob: skip beams that disagree with most particles
    beam_skip_distance: float = 0.5     # [m] an endpoint this close to an obstacle agrees with the map
    beam_skip_threshold: float = 0.3    # fraction of particles that must agree for a beam to be used
    beam_skip_error_threshold: float = 0.9  # fraction of skipped beams above which all beams are used
    # odometry model
    odom_model_type: str = 'diff'       # diff | omni | diff-corrected | omni-corrected
    odom_alpha1: float = 0.2            # rotation noise from rotation
    odom_alpha2: float = 0.2            # rotation noise from translation
    odom_alpha3: float = 0.2            # translation noise from translation
    odom_alpha4: float = 0.2            # translation noise from rotation
    odom_alpha5: float = 0.2            # strafe noise from translation (omni models)
    odom_frame_id: str = 'odom'         # the odometry frame
    base_frame_id: str = 'base_link'    # the robot base frame
    global_frame_id: str = 'map'        # the map frame: of the published pose, particle cloud and map -> odom tf
    tf_broadcast: bool = True           # publish map->odom
    random_seed: int = -1               # seed of the filter's generator (-1: from entropy)
    # ours, not ROS amcl's: the unconverged regime and sensor-resetting recovery (particle_filter.py)
    global_particles: int = 50000       # poses global_localization spreads over free space (first update
    #                                     weighs them all, its resampling keeps <= max_particles)
    global_lost_particles: int = 5000   # particles kept while lost after global_localization (max with
    #                                     max_particles; KLD off; the course's config/localization.yaml: 20000)
    recovery_lost_particles: int = 5000  # particles kept while lost after an injection (a kidnap: sensor
    #                                     resetting already put the injected poses where the scan fits)
    global_hypothesis_margin: float = 0.0  # [nats] while lost, a compact cluster whose summed peak fit
    #                                     (hypotheses.py) falls this far below the best one's is dropped,
    #                                     and the estimate is the best one's cluster (0: off)
    global_likelihood_power: float = 0.02 # while unconverged: weight = (prod_k pz_k)^power (0: laser model)
    recovery_likelihood_power: float = 0.0  # while lost after an injection of probability at least
    #                                     recovery_power_fraction (a strong loss): the tempered power's base
    #                                     instead of global_likelihood_power (0: the same)
    recovery_power_fraction: float = 0.2  # ... from this injection probability on (above a tracking filter's
    #                                     false losses; below global_lost_fraction it acts as that)
    lost_injection_floor: float = 0.0   # while lost (after an injection or global_localization) each
    #                                     resampled particle is a random pose with at least this probability
    #                                     (0: amcl's max(0, 1 - w_fast / w_slow) only)
    global_anneal_distance: float = 0.0  # [m] while lost the power's base is multiplied by 1 + travel / this
    #                                      (odometry travel since the loss), up to power 1 (0: constant power;
    #                                      the course's track: 0.5, config/localization.yaml)
    global_tempering_step: float = 0.0  # [m] the lost-regime power holds for this much travel per update;
    #                                     an update covering more is weighted up in proportion (0: per update)
    global_hill_climb: bool = False     # while lost, keep a roughened pose only if it fits the scan no worse
    global_roughening_xy: float = 0.02  # [m] std of the jitter added to x, y after resampling while unconverged
    global_roughening_a: float = 0.01   # [rad] std of the yaw jitter after resampling while unconverged
    global_exit_std_xy: float = 1.0     # [m] the lost regime ends on one cluster (the trickle of random
    #                                     poses aside) whose position std sqrt(cov_xx + cov_yy) is at most this,
    global_exit_std_a: float = 0.3      # [rad] ... whose yaw std is at most this, after a resampling that
    #                                     injected less than global_lost_fraction
    global_lost_fraction: float = 0.1   # an injection with probability max(0, 1 - w_fast / w_slow) at least
    #                                     this makes the filter lost (smaller: the trickle of w_fast's noise)
    recovery_candidates: int = 10000    # sensor resetting: free-space poses scored per injection (0: uniform)
    laser_field_subdivide: int = 4      # likelihood field on cells 1/4 of the map's (likelihood_field.py)
    standstill_roughening_xy: float = 0.005  # [m] std of the x, y jitter after a resampling the odometry moved
    #                                          less than this for (no motion noise: duplicates stay stacked)
    standstill_roughening_a: float = 0.005   # [rad] yaw jitter, and the rotation below which the car stands

    def validate(self):
        """Raise ValueError naming the first parameter whose value is impossible."""
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and math.isnan(v):
                raise ValueError(f'amcl parameter {f.name} is NaN')
        if self.odom_model_type not in ODOM_MODEL_TYPES:
            raise ValueError(f'amcl parameter odom_model_type: unknown model {self.odom_model_type!r}, '
                             f'expected one of {", ".join(ODOM_MODEL_TYPES)}')
        if self.laser_model_type not in LASER_MODEL_TYPES:
            raise ValueError(f'amcl parameter laser_model_type: unknown model {self.laser_model_type!r}, '
                             f'expected one of {", ".join(LASER_MODEL_TYPES)}')
        _check(self.min_particles >= 1, 'min_particles', self.min_particles, 'must be >= 1')
        _check(self.max_particles >= self.min_particles, 'max_particles', self.max_particles,
               f'must be >= min_particles ({self.min_particles})')
        _check(0.0 < self.kld_err < 1.0, 'kld_err', self.kld_err, 'must be in (0, 1)')
        _check(self.kld_z > 0.0 and math.isfinite(self.kld_z), 'kld_z', self.kld_z, 'must be > 0')
        _check(self.resample_interval >= 1, 'resample_interval', self.resample_interval, 'must be >= 1')
        _check(self.transform_tolerance >= 0.0, 'transform_tolerance', self.transform_tolerance, 'must be >= 0')
        for name in ('recovery_alpha_slow', 'recovery_alpha_fast'):
            _check(0.0 <= getattr(self, name) <= 1.0, name, getattr(self, name), 'must be in [0, 1]')
        for name in ('initial_cov_xx', 'initial_cov_yy', 'initial_cov_aa'):
            _check(getattr(self, name) >= 0.0, name, getattr(self, name), 'must be >= 0')
        _check(self.laser_max_beams >= 2, 'laser_max_beams', self.laser_max_beams, 'must be >= 2')
        for name in ('laser_z_hit', 'laser_z_short', 'laser_z_max', 'laser_z_rand'):
            _check(0.0 <= getattr(self, name) <= 1.0, name, getattr(self, name), 'must be in [0, 1]')
        if self.laser_model_type != 'beam':
            _check(self.laser_z_hit + self.laser_z_rand > 0.0, 'laser_z_hit', self.laser_z_hit,
                   'laser_z_hit + laser_z_rand must be > 0')
        _check(self.laser_sigma_hit > 0.0, 'laser_sigma_hit', self.laser_sigma_hit, 'must be > 0')
        _check(self.laser_lambda_short > 0.0, 'laser_lambda_short', self.laser_lambda_short, 'must be > 0')
        _check(self.laser_likelihood_max_dist > 0.0, 'laser_likelihood_max_dist',
               self.laser_likelihood_max_dist, 'must be > 0')
        if self.laser_max_range > 0.0 and self.laser_min_range > 0.0:
            _check(self.laser_max_range > self.laser_min_range, 'laser_max_range', self.laser_max_range,
                   f'must exceed laser_min_range ({self.laser_min_range})')
        _check(self.beam_skip_distance > 0.0, 'beam_skip_distance', self.beam_skip_distance, 'must be > 0')
        for name in ('beam_skip_threshold', 'beam_skip_error_threshold'):
            _check(0.0 <= getattr(self, name) <= 1.0, name, getattr(self, name), 'must be in [0, 1]')
        for name in ('odom_alpha1', 'odom_alpha2', 'odom_alpha3', 'odom_alpha4', 'odom_alpha5'):
            _check(getattr(self, name) >= 0.0 and math.isfinite(getattr(self, name)), name,
                   getattr(self, name), 'must be >= 0')
        for name in ('global_lost_particles', 'recovery_lost_particles'):
            _check(getattr(self, name) >= 0, name, getattr(self, name), 'must be >= 0')
        _check(self.laser_field_subdivide >= 1, 'laser_field_subdivide', self.laser_field_subdivide, 'must be >= 1')
        _check(self.global_particles >= 0, 'global_particles', self.global_particles, 'must be >= 0')
        for name in ('global_likelihood_power', 'recovery_likelihood_power', 'global_hypothesis_margin',
                     'global_anneal_distance', 'global_tempering_step',
                     'global_roughening_xy', 'global_roughening_a', 'global_exit_std_xy', 'global_exit_std_a',
                     'standstill_roughening_xy', 'standstill_roughening_a'):
            _check(getattr(self, name) >= 0.0 and math.isfinite(getattr(self, name)), name,
                   getattr(self, name), 'must be finite and >= 0')
        _check(self.global_hypothesis_margin == 0.0 or self.global_hypothesis_margin >= HYPOTHESIS_TIE,
               'global_hypothesis_margin', self.global_hypothesis_margin,
               f'must be 0 (off) or >= {HYPOTHESIS_TIE} (the tie within which the heavier cluster is chosen)')
        _check(0.0 <= self.recovery_power_fraction <= 1.0, 'recovery_power_fraction', self.recovery_power_fraction,
               'must be in [0, 1]')
        _check(0.0 <= self.lost_injection_floor < 1.0, 'lost_injection_floor', self.lost_injection_floor,
               'must be in [0, 1)')
        _check(0.0 <= self.global_lost_fraction <= 1.0, 'global_lost_fraction', self.global_lost_fraction,
               'must be in [0, 1]')
        _check(self.recovery_candidates >= 0, 'recovery_candidates', self.recovery_candidates, 'must be >= 0')
        for name in ('odom_frame_id', 'base_frame_id', 'global_frame_id'):
            _check(bool(getattr(self, name).strip('/')), name, getattr(self, name), 'must not be empty')
        _check(len({self.odom_frame_id, self.base_frame_id, self.global_frame_id}) == 3, 'odom_frame_id',
               self.odom_frame_id, 'odom_frame_id, base_frame_id and global_frame_id must differ')
        return self

    @property
    def initial_pose(self):
        """(x, y, yaw) of the initial pose mean."""
        return (self.initial_pose_x, self.initial_pose_y, self.initial_pose_a)

    @property
    def initial_cov(self):
        """(3, 3) diagonal initial covariance as nested lists."""
        return [[self.initial_cov_xx, 0.0, 0.0], [0.0, self.initial_cov_yy, 0.0], [0.0, 0.0, self.initial_cov_aa]]


def _check(ok, name, value, why):
    if not ok:
        raise ValueError(f'amcl parameter {name} = {value!r}: {why}')
