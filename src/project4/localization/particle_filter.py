"""The AMCL filter core: adaptive (KLD-sampling) Monte Carlo localization with recovery, as ROS amcl.

Method: Monte Carlo localization (Thrun, Burgard and Fox, "Probabilistic Robotics", 2005, ch. 8: MCL, Table
8.2; augmented MCL with w_slow / w_fast, Table 8.3), the particle count by KLD-sampling (Fox 2003, "Adapting
the sample size in particle filters through KLD-sampling"), low-variance resampling (Prob. Rob. Table 4.4),
random poses injected by sensor resetting (Lenser and Veloso 2000), resampled poses roughened (Gordon, Salmond
and Smith 1993) and, while lost, a tempered likelihood as in annealed particle filtering (Deutscher, Blake and
Reid 2000).

Usable offline with plain numpy inputs (no ROS). The models come in through the interfaces of models.py
(typing.Protocol: MotionModel, LaserModel) and are chosen from dicts keyed by the parameter value:
- motion model: `ODOM_MODELS[odom_model_type]` (motion_models.py);
- laser model: `LASER_MODELS[laser_model_type]` (likelihood_field.py / beam_model.py).

Python API (what a replay or the ROS node uses)::

    from project4.localization import AmclConfig, AmclFilter
    f = AmclFilter(occupancy_map, AmclConfig(...), rng=np.random.default_rng(0), free_space_only=True)
    # (rng default: from config.random_seed; odom_model / laser_model override the dict choice)
    # starts from config.initial_pose_* / initial_cov_*; or f.initialize(mean (3,), cov (3, 3));
    # f.global_localization() spreads max_particles uniformly over free space.
    r = f.update(odom_pose, scan, laser_pose)
    #   odom_pose (3,): base_link in the odom frame at the scan's time [m, m, rad]
    #   scan: project4.laser_scan.LaserScan (NaN/inf ranges allowed), laser_pose (3,) in base_link
    #   r.updated: the filter ran (motion since the last update exceeded update_min_d / update_min_a,
    #   or a no-motion update was requested); r.resampled; r.estimate (Estimate or None): the new pose
    #   estimate when amcl would publish one (after a resampling step, even one that selective_resampling
    #   skipped, or the first update)
    f.estimate            # Estimate(pose (3,), cov (3, 3), weight, n_clusters): the heaviest cluster's mean,
    #                       the covariance of every hypothesis together (f.clusters)
    f.map_to_odom(odom_pose)  # (3,) the map->odom transform that puts odom_pose at the estimate
    f.particles, f.weights    # (N, 3), (N,) normalized
    f.request_nomotion_update(); f.reset_odometry()   # next update takes its odom pose as the reference

One update (amcl's laserReceived): motion model from the previous update's odom pose to this one; laser
model weights; w_slow / w_fast; every resample_interval updates, KLD resampling with random free-space
poses injected with probability max(0, 1 - w_fast / w_slow); cluster statistics for the estimate.

Deviations from amcl, each with its reason:
- map cells are centred at origin + (i + 0.5) * resolution: amcl's half-cell offset is not reproduced;
- weights accumulate between resamplings (amcl's motion model resets them to 1/N), so no scan's evidence is lost;
- w_avg is the weighted mean of the per-beam geometric-mean likelihood exp(mean_k log pz_k), without the
  poses the last resampling injected (recovery.py): amcl's total 1 + sum pz^3 is dominated by its constant
  and hardly drops on a kidnap;
- the recovery averages restart when the filter becomes converged: amcl seeds them once, with the initial
  cloud's likelihood, which keeps w_slow far below the tracking likelihood for minutes at alpha_slow 0.001;
- an update with no usable beam moves the particles but neither weights nor resamples them: amcl's weight 1
  per particle drives w_fast down and injects random poses;
- KLD-sampling with one occupied bin keeps min_particles (amcl: max_particles);
- the resampled set is the injected poses plus one systematic draw of the size KLD-sampling gives: amcl's
  multinomial draws vary more, and on near-uniform weights that random walk moves a small cloud;
- `free_space_only` (default): a particle outside free cells has likelihood 0, since one inside a solid
  block sees walls everywhere and scores like the true pose; the likelihood field counts only obstacle
  surfaces (likelihood_field.py, `surface_only`); `bilinear=True` interpolates between cell centres.

Global localization and recovery (ours; every parameter in config.py). The filter's regime is one state,
`Mode`: TRACKING, or lost (GLOBAL, KIDNAP, KIDNAP_STRONG). The filter is *lost* from
global_localization, or from a resampling that injected with probability >= global_lost_fraction, until a
resampling that injected less leaves one compact cluster (position std <= global_exit_std_xy, yaw std <=
global_exit_std_a); amcl's x-y-only `converged` would pass two mirror-image modes crossing in a corridor.
While lost:
- weights are the tempered product (prod_k pz_k)^power, which keeps rival modes alive until the drive
  separates them; the power global_likelihood_power * (1 + d / global_anneal_distance) grows with the travel
  d since the loss, up to 1, and holds per global_tempering_step of travel, so the evidence per metre does
  not depend on how many scans a busy node keeps;
- resampling keeps global_lost_particles / recovery_lost_particles (at least max_particles) with KLD off, and
  roughens the poses by N(0, global_roughening_xy / _a); with global_hill_climb a roughened pose is kept only
  where it fits the scan no worse, so a mode's mass follows its peak likelihood rather than its breadth;
- hypothesis scores (global_hypothesis_margin, hypotheses.py): each compact cluster is scored by the summed
  fit of its best particle; clusters more than the margin below the best are dropped and the estimate is
  the best one's cluster (only after global_localization);
- the kidnap power: from an injection of probability >= recovery_power_fraction on, the tempered power's base
  is recovery_likelihood_power, so the first scans after a kidnap count;
- the injection floor: each resampled particle is a sensor-reset pose with probability at least
  lost_injection_floor, since amcl's injection stops as soon as the old cloud fits again; a cluster the
  floor forms where the scores dropped a rival inherits that rival's score.
Standing still (update_min_d < 0 resamples a parked car on every scan with no motion noise), the resampled
poses are roughened by N(0, standstill_roughening_xy / _a) against sample impoverishment (Prob. Rob.
4.3.4). Injected poses are drawn from recovery_candidates free-space poses in proportion to their lost-regime
weight against the current scan (0: amcl's uniform poses).
"""
import enum
from typing import NamedTuple, Optional

import numpy as np

from project4.geometry import compose, inverse, wrap_angle
from project4.localization.beam_model import BeamModel
from project4.laser_scan import LaserScan
from project4.localization.beams import Beams, select_beams
from project4.localization.clustering import clusters, labelled_clusters, set_stats
from project4.localization.config import AmclConfig
from project4.localization.hypotheses import HYPOTHESIS_STEP, HYPOTHESIS_TIE, HypothesisTracker
from project4.localization.kld import adaptive_count
from project4.localization.likelihood_field import LikelihoodFieldModel, LikelihoodFieldProbModel
from project4.localization.models import LaserModel, MotionModel, require
from project4.localization.motion_models import make_odometry_model
from project4.localization.recovery import FreeSpaceSampler, RecoveryAverages
from project4.localization.resampling import effective_sample_size, systematic_resample

LASER_MODELS = {
    'likelihood_field': LikelihoodFieldModel,
    'likelihood_field_prob': LikelihoodFieldProbModel,
    'beam': BeamModel,
}

LOG_W_FLOOR = -700.0      # log w_avg fed to the recovery averages when every particle has likelihood 0
MAX_TEMPERING_FACTOR = 4.0  # after global_localization an update weighs at most this many global_tempering_step's
#                             of lost-regime power
CONVERGED_DISTANCE = 0.5  # [m] amcl's pf dist_threshold: converged when every particle is this close to the mean


class Mode(enum.Enum):
    """The filter's regime, its one state (see the module doc): tracking; lost since global_localization;
    lost since a kidnap-sized injection (1 - w_fast / w_slow >= global_lost_fraction); the same after one
    that reached recovery_power_fraction, whose tempered power has recovery_likelihood_power as its base."""
    TRACKING = 'tracking'
    GLOBAL = 'global'
    KIDNAP = 'kidnap'
    KIDNAP_STRONG = 'kidnap_strong'


def make_laser_model(occupancy_map, config, **options):
    """The model named by config.laser_model_type for this map; ValueError for an unknown name.

    options go to the model (likelihood fields: bilinear=False, surface_only=True).
    """
    try:
        cls = LASER_MODELS[config.laser_model_type]
    except KeyError:
        raise ValueError(f'unknown laser_model_type {config.laser_model_type!r}, expected one of '
                         f'{", ".join(LASER_MODELS)}') from None
    return cls.from_config(occupancy_map, config, **options)


class Estimate(NamedTuple):
    """The filter's pose estimate: mean of the heaviest cluster.

    pose (3,) (x [m], y [m], yaw [rad]) in the map frame; cov (3, 3) (x, y, yaw): the weighted set's without the
    random poses just injected, so it spans every hypothesis the filter holds (an ambiguous filter never
    reports a confident pose); weight: the cluster's share of the total weight; n_clusters: how many clusters
    the particles form; cluster_cov (3, 3): the estimate's cluster's own covariance.
    """
    pose: np.ndarray
    cov: np.ndarray
    weight: float
    n_clusters: int
    cluster_cov: np.ndarray


class UpdateResult(NamedTuple):
    """What one call of AmclFilter.update did (see the module doc)."""
    updated: bool
    resampled: bool
    estimate: Optional[Estimate]
    n_particles: int
    n_beams: int


class AmclFilter:
    """Adaptive Monte Carlo localization on one map (see the module docstring for the API)."""

    def __init__(self, occupancy_map, config=None, rng=None, odom_model=None, laser_model=None,
                 free_space_only=True):
        self.config = (config or AmclConfig()).validate()
        self.free_space_only = bool(free_space_only)
        seed = self.config.random_seed
        self.rng = rng if rng is not None else np.random.default_rng(None if seed < 0 else seed)
        self._odom_model_override = odom_model
        self.odom_model = require(odom_model or make_odometry_model(self.config), MotionModel, 'motion model')
        self.laser_model = None
        self._laser_model_override = laser_model
        self._force_update = False
        self._standing = False   # the odometry moved less than the standstill roughening since the last update
        c = self.config
        # scores of the compact clusters while lost (global_hypothesis_margin; set before set_map uses it)
        self.hypotheses = HypothesisTracker(c.global_exit_std_xy, c.global_exit_std_a,
                                            step=c.global_tempering_step if c.global_tempering_step > 0 else HYPOTHESIS_STEP)
        self.set_map(occupancy_map)

    # -- set-up -----------------------------------------------------------------------------------
    def set_map(self, occupancy_map, mean=None, cov=None):
        """Use a new map (distance field, free space) and re-initialize around mean/cov (default: config).

        A bad mean/cov or a map without free space raises ValueError and leaves the filter as it was.
        (A laser_model passed to the constructor stays: it was built for the map it was given.)
        """
        particles = self._initial_cloud(self.config.initial_pose if mean is None else mean,
                                        self.config.initial_cov if cov is None else cov)
        free_space = FreeSpaceSampler(occupancy_map)
        laser_model = require(self._laser_model_override or make_laser_model(occupancy_map, self.config),
                              LaserModel, 'laser model')
        self.map, self.laser_model, self.free_space = occupancy_map, laser_model, free_space
        # the free cells with a border of non-free cells, flat: one gather answers in_free_space
        self._free_padded = np.pad(occupancy_map.free, 1, constant_values=False).ravel()
        self.recovery = RecoveryAverages(self.config.recovery_alpha_slow, self.config.recovery_alpha_fast)
        self._set_particles(particles)

    def set_config(self, config):
        """Take a new AmclConfig from the next update on, keeping the particles, their weights, the odometry
        reference and the recovery averages (a live reconfiguration, as ROS amcl's dynamic_reconfigure, but
        without re-seeding the cloud). The motion model is rebuilt, and the laser model when a laser_*
        parameter (or a beam skip one) changed; the recovery averages decay at the new rates; the next resampling keeps the new
        min_particles / max_particles. ValueError (the filter unchanged) for an invalid config."""
        config = config.validate()
        old = self.config
        odom_model = require(self._odom_model_override or make_odometry_model(config), MotionModel, 'motion model')
        laser_model = self.laser_model
        if self._laser_model_override is None and any(
                getattr(old, f) != getattr(config, f) for f in config.__dataclass_fields__
                if f.startswith(('laser_', 'beam_skip_', 'do_beamskip'))):
            laser_model = require(make_laser_model(self.map, config), LaserModel, 'laser model')
        hypotheses = self.hypotheses
        if (old.global_exit_std_xy, old.global_exit_std_a, old.global_tempering_step) != (
                config.global_exit_std_xy, config.global_exit_std_a, config.global_tempering_step):
            hypotheses = HypothesisTracker(config.global_exit_std_xy, config.global_exit_std_a,
                                           step=config.global_tempering_step if config.global_tempering_step > 0
                                           else HYPOTHESIS_STEP)
        self.config, self.odom_model, self.laser_model, self.hypotheses = config, odom_model, laser_model, hypotheses
        self.recovery.alpha_slow = float(config.recovery_alpha_slow)
        self.recovery.alpha_fast = float(config.recovery_alpha_fast)

    def initialize(self, mean, cov):
        """max_particles drawn from N(mean (3,), cov (3, 3)); the next update takes its odom as reference."""
        self._set_particles(self._initial_cloud(mean, cov))

    def _initial_cloud(self, mean, cov):
        """(max_particles, 3) poses drawn from N(mean, cov); ValueError for a non-finite mean or a bad cov."""
        mean = np.asarray(mean, dtype=float)
        cov = np.asarray(cov, dtype=float)
        if mean.shape != (3,) or not np.all(np.isfinite(mean)):
            raise ValueError(f'initial pose must be 3 finite numbers, got {mean!r}')
        if cov.shape != (3, 3) or not np.all(np.isfinite(cov)):
            raise ValueError(f'initial covariance must be a finite 3x3 matrix, got {cov!r}')
        cov = 0.5 * (cov + cov.T)
        vals, vecs = np.linalg.eigh(cov)
        if vals.min() < -1e-9 * max(1.0, vals.max()):
            raise ValueError(f'initial covariance is not positive semi-definite (eigenvalues {vals})')
        n = self.config.max_particles
        z = self.rng.standard_normal((n, 3)) * np.sqrt(np.clip(vals, 0.0, None))
        p = mean + z @ vecs.T
        p[:, 2] = wrap_angle(p[:, 2])
        return p

    def global_localization(self):
        """max(global_particles, max_particles) poses uniform over the map's free space (amcl's service).

        The next update weighs all of them; its resampling keeps at most max_particles.
        """
        n = max(self.config.global_particles, self.config.max_particles)
        self._set_particles(self.free_space.sample(n, self.rng))
        if not self.converged:
            self._enter(Mode.GLOBAL)

    def _set_particles(self, particles):
        self.particles = np.ascontiguousarray(particles, dtype=np.float64)
        self.weights = np.full(len(particles), 1.0 / len(particles))
        self._injected = None   # (N,) bool: particles that the last resampling drew at random
        self._heaviest_weight = 1.0   # weight of the heaviest cluster at the last estimate
        self._lost_injection = False   # the last resampling injected with 1 - w_fast / w_slow >= global_lost_fraction
        #                                (the floor's poses do not count)
        self._odom = None
        self._resample_count = 0
        self.recovery.reset()
        self.converged = self._is_converged()
        self._enter(Mode.TRACKING)
        self._step = 0.0          # [m] odometry travel of the current update
        self._power = 1.0         # the power of the likelihood that weighed the last update (< 1: tempered)
        self._beams = self._laser_pose = None   # the scan of the update in progress
        self._estimate = self._compute_estimate()

    def _enter(self, mode):
        """Switch the regime: the lost-travel count and the hypothesis scores start again."""
        self._mode = mode
        self._lost_travel = 0.0   # [m] odometry travel since the lost regime began
        self.hypotheses.reset()

    def request_nomotion_update(self):
        """The next update runs even without motion (amcl's request_nomotion_update)."""
        self._force_update = True

    def reset_odometry(self):
        """Forget the reference odom pose: the next update takes its odom pose as the reference, no motion."""
        self._odom = None

    # -- state ------------------------------------------------------------------------------------
    @property
    def n_particles(self):
        return int(self.particles.shape[0])

    @property
    def clusters(self):
        """The hypotheses at the last estimate: the particles' clusters (clustering.Cluster: weight, mean (3,),
        cov (3, 3), count), heaviest first."""
        return self._clusters

    @property
    def injected(self):
        """(N,) bool: the particles that the last resampling drew at random (None: none were)."""
        return self._injected

    @property
    def mode(self):
        """The filter's regime (Mode), its one state."""
        return self._mode

    @property
    def lost(self):
        """Whether the filter is in a lost regime (any Mode but TRACKING)."""
        return self._mode is not Mode.TRACKING

    @property
    def _lost_particles(self):
        """Particles kept while lost: global_lost_particles after global_localization, else
        recovery_lost_particles (at least max_particles either way)."""
        c = self.config
        return c.global_lost_particles if self._mode is Mode.GLOBAL else c.recovery_lost_particles

    @property
    def lost_injection(self):
        """Whether the last resampling injected because the filter lost the car (1 - w_fast / w_slow at least
        global_lost_fraction; lost_injection_floor's poses do not count)."""
        return self._lost_injection

    @property
    def lost_travel(self):
        """[m] odometry travel since the filter got lost (0 while tracking)."""
        return self._lost_travel

    @property
    def estimate(self):
        """The latest Estimate (heaviest cluster)."""
        return self._estimate

    def map_to_odom(self, odom_pose, pose=None):
        """(3,) pose of the odom frame in the map frame such that it (+) odom_pose = pose (default: estimate)."""
        pose = self._estimate.pose if pose is None else np.asarray(pose, dtype=float)
        return compose(pose, inverse(np.asarray(odom_pose, dtype=float)))

    # -- one filter step --------------------------------------------------------------------------
    def update(self, odom_pose, scan: LaserScan, laser_pose=(0.0, 0.0, 0.0)):
        """One scan (see the module doc). Raises ValueError for a non-finite odom pose or an empty scan."""
        c = self.config
        beams = select_beams(scan, c.laser_max_beams, c.laser_min_range, c.laser_max_range)
        return self.update_beams(odom_pose, beams, laser_pose)

    def update_beams(self, odom_pose, beams: Beams, laser_pose=(0.0, 0.0, 0.0)):
        """update() with beams already selected (project4.localization.beams.select_beams)."""
        odom = np.asarray(odom_pose, dtype=float)
        laser_pose = np.asarray(laser_pose, dtype=float)
        if odom.shape != (3,) or not np.all(np.isfinite(odom)):
            raise ValueError(f'odom pose must be 3 finite numbers, got {odom_pose!r}')
        if laser_pose.shape != (3,) or not np.all(np.isfinite(laser_pose)):
            raise ValueError(f'laser pose must be 3 finite numbers, got {laser_pose!r}')
        first = self._odom is None
        odom_old = self._odom
        self._standing = False
        self._step = 0.0
        if not first:
            delta = odom - self._odom
            delta[2] = wrap_angle(delta[2])
            moved = (abs(delta[0]) > self.config.update_min_d or abs(delta[1]) > self.config.update_min_d
                     or abs(delta[2]) > self.config.update_min_a)
            if not (moved or self._force_update):
                return UpdateResult(False, False, None, self.n_particles, 0)
            self._standing = (np.hypot(delta[0], delta[1]) < self.config.standstill_roughening_xy
                              and abs(delta[2]) < self.config.standstill_roughening_a)
            self.particles = self.odom_model.sample(self.particles, self._odom, odom, self.rng)
            self._step = float(np.hypot(delta[0], delta[1]))
            if self.lost:
                self._lost_travel += self._step
        self._force_update = False
        self._odom = odom
        n_beams = beams.n_valid
        if n_beams == 0:
            return UpdateResult(True, False, self._refresh_estimate() if first else None, self.n_particles, 0)
        self._beams, self._laser_pose = beams, laser_pose
        power = self._lost_power() if self.lost else 0.0
        self._power = power if power > 0.0 else 1.0
        log_p, fit = self._score(self.particles, beams, laser_pose, self.converged, self.lost)
        self._weigh(log_p, fit)
        if self._mode is Mode.GLOBAL and self.config.global_hypothesis_margin > 0.0:
            self._prune_hypotheses(fit * n_beams, odom_old, odom)
        resampled = stepped = False
        self._resample_count += 1
        if self._resample_count % self.config.resample_interval == 0:
            # amcl's resampling step; with selective_resampling it may keep the particles (N_eff high), but
            # it still refreshes the cluster statistics and amcl publishes that pose
            resampled = self._resample(beams, laser_pose, fit)
            stepped = True
        estimate = self._refresh_estimate() if (stepped or first) else None
        self._beams = None
        if resampled and self.lost and not self._lost_injection and self._one_compact_hypothesis(estimate):
            # one hypothesis left: back to the laser model's weighting. The tempered weighting spreads
            # that mode ~1/sqrt(power) times wider than its posterior, so waiting for `converged`
            # (every particle within 0.5 m) could take for ever (Wean Hall: 99.9 % within 0.9 m, max 1.5 m)
            self._enter(Mode.TRACKING)
        return UpdateResult(True, resampled, estimate, self.n_particles, n_beams)

    def _prune_hypotheses(self, total_fit, odom_old, odom_new):
        """Score the compact clusters by their peak fit (hypotheses.py) and drop the particles of those more
        than global_hypothesis_margin nats below the best: the evidence of the untempered peaks decides, the
        tempered weights only keep the rivals alive until it does. The estimate follows the best."""
        hyp = self.hypotheses.update(self.particles, self.weights, total_fit, odom_old, odom_new, self._step,
                                     self.rng)
        losers = [h.label for h in hyp if h.score < -self.config.global_hypothesis_margin]
        if not losers:
            return
        drop = np.isin(self.hypotheses.labels, losers)
        w = np.where(drop, 0.0, self.weights)
        total = w.sum()
        if total > 0.0:
            self.weights = w / total

    def in_free_space(self, particles):
        """(N,) bool: which poses (N, 3) lie on the map's free cells."""
        i, j = self.map.world_to_cell(particles[:, 0], particles[:, 1])
        w, h = self.map.width + 2, self.map.height + 2
        i += 1          # cells outside the map land on the border
        j += 1
        np.clip(i, 0, w - 1, out=i)
        np.clip(j, 0, h - 1, out=j)
        j *= w
        j += i
        return self._free_padded[j]

    def _score(self, particles, beams, laser_pose, converged, lost):
        """(log weight factor (N,), fit (N,)) of particles (N, 3) for one scan.

        fit: mean per-beam log pz (the recovery signal); log weight: the laser model's log p, or in the
        lost regime power * sum_k log pz_k (tempered product of the beams, power annealed with the travel).
        Particles off free space (free_space_only) get -inf in both.
        """
        model = self.laser_model
        power = self._lost_power()
        if lost and power > 0.0:
            fit = model.mean_log_likelihood(particles, beams, laser_pose)   # the laser model's p is not used
            log_p = power * beams.n_valid * fit
        else:
            log_p, fit = model.log_likelihood_and_fit(particles, beams, laser_pose, converged)
        if self.free_space_only:
            free = self.in_free_space(particles)
            log_p = np.where(free, log_p, -np.inf)
            fit = np.where(free, fit, -np.inf)
        return log_p, fit

    def _lost_power(self):
        """The power of the tempered likelihood in the lost regime for the current update (0: not tempered)."""
        c = self.config
        strong = c.recovery_likelihood_power > 0.0 and self._mode is Mode.KIDNAP_STRONG
        power = (c.recovery_likelihood_power if strong else c.global_likelihood_power) * self._anneal_factor()
        if c.global_tempering_step > 0.0:
            # the power is per global_tempering_step of travel: an update that covers more ground (scans
            # skipped by a busy node, a slow scan rate) carries proportionally more evidence
            # (after global_localization at most MAX_TEMPERING_FACTOR steps: the slow first update over 50000
            # poses leaves a long step, whose full power on one scan would commit early; uncapped after a kidnap)
            factor = max(1.0, self._step / self.config.global_tempering_step)
            power = power * (min(MAX_TEMPERING_FACTOR, factor) if self._mode is Mode.GLOBAL else factor)
        return min(1.0, power)

    def _anneal_factor(self):
        """Growth of the lost-regime power with the travel since the filter got lost (1 without anneal)."""
        if self.config.global_anneal_distance > 0.0:
            return 1.0 + self._lost_travel / self.config.global_anneal_distance
        return 1.0

    def _weigh(self, log_p, fit):
        log_p = np.where(np.isnan(log_p), -np.inf, log_p)
        m = log_p.max()
        if not np.isfinite(m):
            # no particle is plausible (all off free space): a vanishing w_avg, uniform weights
            self.recovery.update(LOG_W_FLOOR)
            self.weights = np.full(self.n_particles, 1.0 / self.n_particles)
            return
        # recovery signal: log w_avg = log sum_i w_i exp(fit_i) (prior weights), the per-beam geometric
        # mean likelihood, over the particles that were not just drawn at random: counting those would
        # lower w_avg, inject more, and spiral into randomness
        rec = self.recovery
        tracked = None if self._injected is None else ~self._injected
        if rec.alpha_slow <= 0.0 or rec.alpha_fast <= 0.0:
            pass    # recovery off: random_fraction is 0 whatever the averages
        elif tracked is None or tracked.any():
            fit = np.where(np.isnan(fit), -np.inf, fit)
            f = fit if tracked is None else fit[tracked]
            fm = f.max()
            prior = self.weights if tracked is None else self.weights[tracked]
            if np.isfinite(fm):
                self.recovery.update(fm + np.log(np.dot(prior, np.exp(f - fm)) / prior.sum()))
            else:
                self.recovery.update(LOG_W_FLOOR)
        w = self.weights * np.exp(log_p - m)
        total = w.sum()
        if not (total > 0.0 and np.isfinite(total)):
            self.weights = np.full(self.n_particles, 1.0 / self.n_particles)
            return
        self.weights = w / total

    def _resample(self, beams, laser_pose, fit):
        c = self.config
        n = self.n_particles
        if c.selective_resampling and effective_sample_size(self.weights) > 0.5 * n:
            self._injected = None   # weighed once now: from the next update they count as tracked
            return False
        m = max(c.max_particles, self._lost_particles) if self.lost else c.max_particles
        idx = systematic_resample(self.weights, m, self.rng)
        idx = idx[self.rng.permutation(m)]
        w_diff = self.recovery.random_fraction
        # lost: a floor keeps the place's rivals populated until the scans tell them apart
        inject = max(w_diff, c.lost_injection_floor) if self.lost else w_diff
        rand = None
        self._lost_injection = False
        if not self.lost and inject <= 0.0:
            # tracking without injection (the common case): KLD-sampling reads the draws' bins only as far as
            # its loop goes, and the kept set is one systematic draw of that size
            keep = adaptive_count(self.particles, c.kld_err, c.kld_z, c.min_particles, c.max_particles,
                                  order=idx)
            self._injected = None
            if keep < m:
                idx = systematic_resample(self.weights, keep, self.rng)
            else:
                idx = idx[:keep]
            return self._resampled(self.particles[idx], fit[idx], beams, laser_pose)
        cand = self.particles[idx]
        cand_fit = fit[idx]
        if inject > 0.0:
            rand = self.rng.random(m) < inject
            k = int(np.count_nonzero(rand))
            if k:
                cand[rand] = self.random_poses(k, beams, laser_pose)
                cand_fit[rand] = -np.inf
                if w_diff > 0.0 and w_diff >= c.global_lost_fraction:
                    # a real drop of the likelihood (kidnap), not the trickle of w_fast's noise
                    if not self.lost:
                        self._enter(Mode.KIDNAP)
                    if self._mode is Mode.KIDNAP and w_diff >= c.recovery_power_fraction:
                        self._mode = Mode.KIDNAP_STRONG
                    self._lost_injection = True
            if self.recovery.reset_after_injection and w_diff > 0.0:
                self.recovery.reset()
        # while unconverged the cloud keeps max_particles: KLD on a multi-modal cloud whose modes are
        # compact drops to a few hundred particles and starves the true mode before the scans decide
        keep = m if self.lost else adaptive_count(cand, c.kld_err, c.kld_z, c.min_particles,
                                                           c.max_particles)
        self._injected = None if rand is None else rand[:keep]
        if keep < m:
            # KLD-sampling sized the set from the bins of the m draws; the random poses among the first `keep`
            # stay, and one systematic draw fills the other places (the first `keep` of m permuted draws would
            # vary as much as multinomial resampling, a random walk of the cloud on near-uniform weights)
            inj = np.zeros(keep, dtype=bool) if self._injected is None else self._injected
            idx = systematic_resample(self.weights, keep - int(np.count_nonzero(inj)), self.rng)
            fresh = np.empty((keep, 3))
            fresh[~inj], fresh[inj] = self.particles[idx], cand[:keep][inj]
            cand_fit = np.full(keep, -np.inf)
            cand_fit[~inj] = fit[idx]
            cand = fresh
        else:
            cand, cand_fit = cand[:keep], cand_fit[:keep]
        return self._resampled(cand, cand_fit, beams, laser_pose)

    def _resampled(self, cand, cand_fit, beams, laser_pose):
        """The resampling's end: roughen the new set cand (K, 3) (fit (K,) of each pose's original) while lost
        or standing, make it the particles with equal weights, and update `converged`. Returns True."""
        c = self.config
        if self.lost and (c.global_roughening_xy > 0.0 or c.global_roughening_a > 0.0):
            # roughening (Gordon et al. 1993): the duplicates of a resampled pose spread out again
            moved = cand + self.rng.standard_normal(cand.shape) * np.array(
                [c.global_roughening_xy, c.global_roughening_xy, c.global_roughening_a])
            moved[:, 2] = wrap_angle(moved[:, 2])
            if c.global_hill_climb:
                # keep a jittered pose only where it fits this scan at least as well: every mode's
                # particles climb to its peak, so a mode's tempered mass follows its peak likelihood
                # and not its breadth (a corridor stretch where every along-track position fits a
                # little worse outweighed the narrow true mode)
                _, moved_fit = self._score(moved, beams, laser_pose, converged=False, lost=True)
                worse = moved_fit < cand_fit
                moved[worse] = cand[worse]
            cand = moved
        elif self._standing:
            cand = cand + self.rng.standard_normal(cand.shape) * np.array(
                [c.standstill_roughening_xy, c.standstill_roughening_xy, c.standstill_roughening_a])
            cand[:, 2] = wrap_angle(cand[:, 2])
        self.particles = np.ascontiguousarray(cand)
        keep = len(cand)
        self.weights = np.full(keep, 1.0 / keep)
        was_converged = self.converged
        self.converged = self._is_converged()
        # (the lost regime does not end on `converged` alone: amcl's test ignores the yaw, and two modes
        # 180 deg apart crossing each other in a corridor pass it; update() ends it on one compact cluster)
        if self.converged and not was_converged:
            # the long-term average starts from the converged filter's likelihood, not the initial cloud's
            self.recovery.reset()
        return True

    def random_poses(self, k, beams, laser_pose):
        """(k, 3) poses to inject: uniform over free space, or with recovery_candidates > 0 drawn from that
        many uniform free-space poses in proportion to their unconverged-regime weight for this scan
        (sensor resetting, Lenser & Veloso 2000)."""
        n = self.config.recovery_candidates
        if n <= 0:
            return self.free_space.sample(k, self.rng)
        cand = self.free_space.sample(max(n, k), self.rng)
        log_w, _ = self._score(cand, beams, laser_pose, converged=False, lost=True)
        m = log_w.max()
        if not np.isfinite(m):
            return cand[:k]
        w = np.exp(log_w - m)
        return cand[systematic_resample(w / w.sum(), k, self.rng)]

    def _one_compact_hypothesis(self, estimate):
        """One compact cluster (_compact), not counting the random poses the last resampling injected (w_fast's
        noise below global_lost_fraction, or lost_injection_floor's poses; a 1 % mode must not be dropped, it
        can be the true one)."""
        if self._injected is None or not self._injected.any():
            return estimate.n_clusters == 1 and self._compact(estimate)
        kept = ~self._injected
        # the kept particles' bins lie in one cluster of all the particles, which then holds at least
        # their share of the (equal) weights: without such a cluster they cannot form one
        if self._heaviest_weight < np.count_nonzero(kept) / kept.size - 1e-9:
            return False
        cl = clusters(self.particles[kept], self.weights[kept])
        return len(cl) == 1 and self._compact(cl[0])

    def _compact(self, estimate):
        """The cluster (an Estimate or a Cluster) is one hypothesis, not a dense cloud whose bins all touch:
        position std (sqrt of the xy covariance's trace) <= global_exit_std_xy and yaw std <= global_exit_std_a.

        (50000 uniform poses over the course's free space occupy every bin and form one cluster.)"""
        cov = estimate.cov
        return bool(np.sqrt(max(cov[0, 0] + cov[1, 1], 0.0)) <= self.config.global_exit_std_xy
                    and np.sqrt(max(cov[2, 2], 0.0)) <= self.config.global_exit_std_a)

    def _is_converged(self):
        # every |p - mean| <= d, checked at the extremes (rounding is monotonic, so this is the same test)
        for col in (self.particles[:, 0], self.particles[:, 1]):
            mean = col.mean()
            if not (col.max() - mean <= CONVERGED_DISTANCE and mean - col.min() <= CONVERGED_DISTANCE):
                return False
        return True

    def _compute_estimate(self):
        cl, labels = labelled_clusters(self.particles, self.weights)
        pick = 0    # index into cl of the estimate's cluster
        self._heaviest_weight = cl[0].weight
        hyp = self.hypotheses.hypotheses if self._mode is Mode.GLOBAL else []
        if hyp and self.config.global_hypothesis_margin > 0.0:
            # while lost: the cluster of the best-scored hypothesis (hypotheses.py), not the heaviest
            # (hypotheses within HYPOTHESIS_TIE nats of the best are tied: the heaviest of them)
            q = max((h for h in hyp if h.score >= -HYPOTHESIS_TIE), key=lambda h: h.weight).pose
            h = self.hypotheses
            near = [k for k, c in enumerate(cl) if np.hypot(c.mean[0] - q[0], c.mean[1] - q[1]) <= h.match_xy
                    and abs(wrap_angle(c.mean[2] - q[2])) <= h.match_a]
            if near:
                pick = min(near, key=lambda k: np.hypot(cl[k].mean[0] - q[0], cl[k].mean[1] - q[1]))
        self._clusters = cl
        best = cl[pick]
        mean = best.mean
        if self._power < 1.0 and self._beams is not None:
            mean = self._untempered_mean(labels == pick)
        return Estimate(mean, self._hypotheses_cov(cl), best.weight, len(cl), best.cov)

    def _untempered_mean(self, members):
        """(3,) mean pose of the particles `members` (N,) bool under the untempered likelihood of this scan: while
        lost the cloud samples the tempered product (prod_k pz_k)^power, so the importance weights
        (prod_k pz_k)^(1 - power) turn it into an estimate of the posterior the scan itself gives (annealed
        importance sampling, Neal 2001) without changing how the particles move."""
        p = self.particles[members]
        log_w = np.log(self.weights[members]) + (1.0 - self._power) * self._beams.n_valid * \
            self.laser_model.mean_log_likelihood(p, self._beams, self._laser_pose)
        log_w = np.where(np.isfinite(log_w), log_w, -np.inf)
        top = log_w.max()
        return set_stats(p, np.exp(log_w - top) if np.isfinite(top) else self.weights[members]).mean

    def _hypotheses_cov(self, cl=None):
        """(3, 3) covariance of the weighted set (while tracking without the poses the last resampling drew at
        random; while lost with them): one hypothesis gives its own spread, several give a spread that spans them
        all (as ROS amcl reports the set's covariance), so an ambiguous or lost filter never reports a confident
        pose. cl: the clusters of all the particles, if known (one cluster of them all is the set)."""
        every = self._injected is None or self.lost
        if every and cl is not None and len(cl) == 1:
            return cl[0].cov.copy()
        keep = np.ones(self.n_particles, dtype=bool) if every else ~self._injected
        if not keep.any() or not self.weights[keep].sum() > 0.0:
            keep = np.ones(self.n_particles, dtype=bool)
        return set_stats(self.particles[keep], self.weights[keep]).cov

    def _refresh_estimate(self):
        self._estimate = self._compute_estimate()
        return self._estimate
