"""The filter on a synthetic room: tracking from a wrong-but-close pose, global localization, recovery, API rules."""
import dataclasses

import numpy as np
import pytest

from project4.geometry import compose, relative, wrap_angle
from project4.laser_scan import LaserScan
from project4.localization import AmclConfig, AmclFilter, Mode
from project4.localization.recovery import RecoveryAverages
from project4.maps import OccupancyMap
from project4.testing import seeded_rng, shifted_seed

PATH_START = np.array([3.2, -0.4, 0.0])   # on a circle of radius 1.4 m about (3.2, 1.0), clear of the boxes


def _config(**kw):
    base = dict(min_particles=300, max_particles=1500, kld_err=0.05, kld_z=0.99, odom_model_type='diff-corrected',
                odom_alpha1=0.01, odom_alpha2=0.02, odom_alpha3=0.01, odom_alpha4=0.02, laser_max_beams=60,
                laser_z_hit=0.5, laser_z_rand=0.5, laser_sigma_hit=0.2, laser_likelihood_max_dist=1.0,
                update_min_d=-1.0, update_min_a=-1.0, resample_interval=1, recovery_alpha_slow=0.0,
                recovery_alpha_fast=0.0)
    base.update(kw)
    return AmclConfig(**base)


def _drive(n, step=0.05, turn=0.05 / 1.4):
    """True poses: the circle inside the room, anticlockwise from PATH_START."""
    poses = [PATH_START]
    for _ in range(n - 1):
        poses.append(compose(poses[-1], np.array([step, 0.0, turn])))
    return np.array(poses)


def _odometry(true, rng, noise=0.01):
    rel = relative(true[:-1], true[1:]) * (1 + noise * rng.standard_normal((len(true) - 1, 3)))
    odom = [np.array([5.0, -3.0, 1.0])]     # odom frame unrelated to the map frame
    for r in rel:
        odom.append(compose(odom[-1], r))
    return np.array(odom)


def _run(amcl, sim, true, odom, rng, events=None):
    err = []
    for k in range(len(true)):
        if events and k in events:
            events[k](amcl)
        sim.update(amcl, odom[k], true[k], rng)
        est = compose(amcl.map_to_odom(odom[k]), odom[k])
        err.append((np.hypot(*(est[:2] - true[k, :2])), abs(wrap_angle(est[2] - true[k, 2]))))
    return np.array(err)


@pytest.mark.parametrize('laser', ['likelihood_field', 'likelihood_field_prob', 'beam'])
def test_converges_from_wrong_but_close_pose(room, scan_sim, laser):
    rng = seeded_rng(7)
    n = 40 if laser == 'beam' else 80
    true = _drive(n)
    odom = _odometry(true, rng)
    wrong = PATH_START + np.array([0.3, -0.25, 0.15])
    cfg = _config(laser_model_type=laser, initial_pose_x=wrong[0], initial_pose_y=wrong[1], initial_pose_a=wrong[2],
                  initial_cov_xx=0.2 ** 2, initial_cov_yy=0.2 ** 2, initial_cov_aa=0.15 ** 2,
                  max_particles=800 if laser == 'beam' else 1500)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(1))
    assert np.hypot(*(amcl.estimate.pose[:2] - true[0, :2])) > 0.3   # starts wrong
    err = _run(amcl, scan_sim, true, odom, rng)
    assert err[-10:, 0].max() < 0.06             # ends within 6 cm
    assert err[-10:, 1].max() < np.deg2rad(2.0)
    assert amcl.n_particles < cfg.max_particles  # KLD shrank the set once converged
    assert amcl.converged


def test_global_localization_converges_in_the_room(room, scan_sim):
    ok = 0
    for seed in range(3):
        rng = seeded_rng(3 + seed)
        true = _drive(120)
        odom = _odometry(true, rng)
        amcl = AmclFilter(room, _config(max_particles=2000, min_particles=500, global_particles=20000,
                                        global_lost_particles=3000), rng=seeded_rng(seed))
        amcl.global_localization()
        assert amcl.n_particles == 20000 and not amcl.converged and amcl.lost
        assert amcl.in_free_space(amcl.particles).all()
        err = _run(amcl, scan_sim, true, odom, rng)
        ok += err[-10:, 0].max() < 0.1 and err[-10:, 1].max() < 0.05
    assert ok >= 2


def test_recovery_from_kidnapping(room, scan_sim):
    ok = 0
    for seed in range(3):
        rng = seeded_rng(11 + seed)
        true = _drive(160)
        # after 40 scans the robot is carried 1 m along x; odometry does not see it
        true[40:, :2] += np.array([1.0, 0.0])
        odom = _odometry(np.vstack([true[:40], true[40:] - np.array([1.0, 0.0, 0.0])]), rng)
        cfg = _config(recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, max_particles=3000,
                      initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                      initial_cov_xx=0.01, initial_cov_yy=0.01, initial_cov_aa=0.01)
        amcl = AmclFilter(room, cfg, rng=seeded_rng(2 + seed))
        err = _run(amcl, scan_sim, true, odom, rng)
        assert err[38, 0] < 0.1 and err[41, 0] > 0.8
        ok += err[-10:, 0].max() < 0.1
    assert ok >= 2
    # without recovery the filter stays lost
    cfg = _config(max_particles=3000, initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1],
                  initial_pose_a=PATH_START[2], initial_cov_xx=0.01, initial_cov_yy=0.01, initial_cov_aa=0.01)
    rng = seeded_rng(12)
    odom = _odometry(np.vstack([true[:40], true[40:] - np.array([1.0, 0.0, 0.0])]), rng)
    err = _run(AmclFilter(room, cfg, rng=seeded_rng(3)), scan_sim, true, odom, rng)
    assert err[-10:, 0].min() > 0.5


def test_seed_reproduces_and_update_thresholds(room, scan_sim):
    rng = seeded_rng(0)
    scan = scan_sim.scan(PATH_START, rng)
    cfg = _config(update_min_d=0.2, update_min_a=0.5, random_seed=shifted_seed(4), initial_pose_x=1.0, initial_pose_a=0.3)
    outs = []
    for _ in range(2):
        amcl = AmclFilter(room, cfg)
        first = amcl.update(PATH_START, scan_sim.laser_scan(scan), scan_sim.laser_pose)
        assert first.updated and first.estimate is not None
        small = amcl.update(PATH_START + [0.1, 0.0, 0.1], scan_sim.laser_scan(scan))
        assert not small.updated                     # below update_min_d / update_min_a
        amcl.request_nomotion_update()
        forced = amcl.update(PATH_START + [0.1, 0.0, 0.1], scan_sim.laser_scan(scan))
        assert forced.updated and forced.resampled
        outs.append(amcl.particles.copy())
    assert np.array_equal(outs[0], outs[1])


def test_bad_input_raises_or_skips(room, scan_sim):
    amcl = AmclFilter(room, _config(), rng=seeded_rng(0))
    with pytest.raises(ValueError, match='odom'):
        amcl.update([np.nan, 0, 0], LaserScan(np.ones(10), -1.0, 0.2))
    with pytest.raises(ValueError, match='empty'):
        amcl.update([0, 0, 0], LaserScan([], -1.0, 0.2))
    before = amcl.particles.copy()
    r = amcl.update([0, 0, 0], LaserScan(np.full(100, np.nan), -1.0, 0.02, 0.05, 10.0))
    assert r.updated and r.n_beams == 0 and not r.resampled
    assert np.array_equal(before, amcl.particles)   # first update: no motion, no weighting
    with pytest.raises(ValueError, match='covariance'):
        amcl.initialize([0, 0, 0], [[1, 0, 0], [0, -1, 0], [0, 0, 1]])


def test_unknown_model_type_is_rejected(room):
    with pytest.raises(ValueError, match='laser_model_type'):
        AmclFilter(room, _config(laser_model_type='sonar'))


def test_map_to_odom_composes_to_estimate(room):
    amcl = AmclFilter(room, _config(initial_pose_x=2.0, initial_pose_y=1.0, initial_pose_a=0.5,
                                    initial_cov_xx=1e-6, initial_cov_yy=1e-6, initial_cov_aa=1e-6),
                      rng=seeded_rng(0))
    odom = np.array([3.0, -1.0, 2.0])
    assert compose(amcl.map_to_odom(odom), odom) == pytest.approx(amcl.estimate.pose, abs=1e-9)
    assert amcl.estimate.pose == pytest.approx([2.0, 1.0, 0.5], abs=1e-3)


def test_sensor_resetting_draws_poses_that_fit_the_scan(room, scan_sim):
    """Injected poses come from recovery_candidates free-space poses weighted by the scan (Lenser & Veloso)."""
    from project4.localization.beams import select_beams
    true = np.array([3.2, -0.4, 0.0])
    scan = scan_sim.scan(true, seeded_rng(0))
    beams = select_beams(scan_sim.laser_scan(scan), 60)

    def near_fraction(candidates):
        amcl = AmclFilter(room, _config(recovery_candidates=candidates, global_likelihood_power=0.1),
                          rng=seeded_rng(1))
        p = amcl.random_poses(500, beams, scan_sim.laser_pose)
        assert p.shape == (500, 3) and amcl.in_free_space(p).all()
        return np.mean((np.hypot(*(p[:, :2] - true[:2]).T) < 0.5) & (abs(wrap_angle(p[:, 2] - true[2])) < 0.3))

    uniform, resetting = near_fraction(0), near_fraction(20000)
    assert uniform < 0.05
    assert resetting > 0.15 and resetting > 10 * uniform


class _Uninformative:
    """A laser model whose scans say nothing: log p = 0 for every pose."""

    def log_likelihood(self, particles, beams, laser_pose, converged=False):
        return np.zeros(len(particles))

    def log_likelihood_and_fit(self, particles, beams, laser_pose, converged=False, fit=True):
        return np.zeros(len(particles)), (np.zeros(len(particles)) if fit else None)

    def mean_log_likelihood(self, particles, beams, laser_pose):
        return np.zeros(len(particles))


def test_a_model_without_the_declared_interface_is_refused_by_name(room):
    class ScoreOnly:
        def log_likelihood(self, particles, beams, laser_pose, converged=False):
            return np.zeros(len(particles))
    with pytest.raises(TypeError, match='log_likelihood_and_fit, mean_log_likelihood'):
        AmclFilter(room, _config(), rng=seeded_rng(0), laser_model=ScoreOnly())
    with pytest.raises(TypeError, match='motion model: it has no sample'):
        AmclFilter(room, _config(), rng=seeded_rng(0), odom_model=object())


def test_resampling_without_evidence_leaves_the_kld_sized_cloud_in_place(room):
    # KLD-sampling sizes the set, and a low-variance draw of that size keeps a cloud of equal weights as
    # it is. (Keeping the first `keep` of max_particles permuted draws moved a 300-particle cloud's mean
    # by a random walk: genetic drift, the course track's along-corridor error in the full stack.)
    cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                  initial_cov_xx=0.1 ** 2, initial_cov_yy=0.1 ** 2, initial_cov_aa=0.05 ** 2,
                  standstill_roughening_xy=0.0, standstill_roughening_a=0.0)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(3), laser_model=_Uninformative())
    ranges = np.full(181, 2.0)
    odom = np.array([1.0, 2.0, 0.5])
    means = []
    for _ in range(150):
        assert amcl.update(odom, LaserScan(ranges, -np.pi / 2, np.pi / 180, 0.05, 10.0)).resampled
        means.append(amcl.particles[:, :2].mean(axis=0))
    assert amcl.n_particles < cfg.max_particles // 4     # KLD: a compact cloud needs few particles
    drift = np.hypot(*(np.array(means[1:]) - means[0]).T).max()
    assert drift < 1e-9, drift


class _SteadyInjection(RecoveryAverages):
    """Recovery averages whose injection probability is fixed (below global_lost_fraction: not lost)."""

    @property
    def random_fraction(self):
        return 0.05


def test_resampling_with_injection_keeps_the_random_poses_and_draws_the_rest_systematically(room):
    cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                  initial_cov_xx=0.1 ** 2, initial_cov_yy=0.1 ** 2, initial_cov_aa=0.05 ** 2,
                  standstill_roughening_xy=0.0, standstill_roughening_a=0.0, recovery_candidates=0)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(4), laser_model=_Uninformative())
    amcl.recovery = _SteadyInjection(0.001, 0.1)
    ranges, odom = np.full(181, 2.0), np.array([1.0, 2.0, 0.5])
    amcl.update(odom, LaserScan(ranges, -np.pi / 2, np.pi / 180, 0.05, 10.0))
    prev = amcl.particles.copy()
    assert amcl.update(odom, LaserScan(ranges, -np.pi / 2, np.pi / 180, 0.05, 10.0)).resampled and not amcl.lost
    inj = amcl.injected
    n = np.count_nonzero(~inj)
    assert len(inj) == amcl.n_particles < cfg.max_particles   # KLD sized the set below the draws
    assert 0.02 < inj.mean() < 0.09
    # the others are one systematic draw of the equal-weight previous set: each old particle floor or ceil
    # of n / len(prev) times
    same = np.all(amcl.particles[~inj][:, None, :] == prev[None, :, :], axis=2)
    assert same.any(axis=1).all()
    copies = same.sum(axis=0)
    assert copies.min() >= n // len(prev) and copies.max() <= -(-n // len(prev))
    # the injected ones are the random poses (none repeats an old particle)
    assert not np.all(amcl.particles[inj][:, None, :] == prev[None, :, :], axis=2).any()


def test_lost_regime_keeps_particles_until_converged(room, scan_sim):
    """After global_localization the filter is lost: global_lost_particles kept, KLD only once converged."""
    rng = seeded_rng(5)
    true = _drive(100)
    odom = _odometry(true, rng)
    amcl = AmclFilter(room, _config(max_particles=1500, min_particles=300, global_particles=20000,
                                    global_lost_particles=3000), rng=seeded_rng(0))
    amcl.global_localization()
    counts, lost = [], []
    for k in range(len(true)):
        scan_sim.update(amcl, odom[k], true[k], rng)
        counts.append(amcl.n_particles)
        lost.append(amcl.lost)
    counts, lost = np.array(counts), np.array(lost)
    assert lost[0] and not lost[-1] and amcl.converged
    assert (counts[lost] == 3000).all()
    assert counts[-1] < 1500                 # KLD shrinks the converged cloud
    est = amcl.estimate.pose
    assert np.hypot(*(est[:2] - true[-1, :2])) < 0.1


def test_lost_regime_ends_with_one_cluster_even_when_not_converged(room, scan_sim):
    """A tempered cloud wider than amcl's 0.5 m test (roughening 0.25 m): the lost regime still ends once
    one cluster is left; then the laser model's weighting and KLD shrink it until `converged` (amcl's
    every-particle-within-0.5 m test) holds."""
    rng = seeded_rng(7)
    true = _drive(100)
    odom = _odometry(true, rng)
    amcl = AmclFilter(room, _config(global_particles=20000, global_lost_particles=3000, global_roughening_xy=0.25),
                      rng=seeded_rng(1))
    amcl.global_localization()
    rows = []
    for k in range(len(true)):
        r = scan_sim.update(amcl, odom[k], true[k], rng)
        rows.append((amcl.lost, amcl.converged, r.estimate.n_clusters if r.estimate else -1, amcl.n_particles))
    lost, conv, ncl, counts = (np.array(c) for c in zip(*rows))
    end = int(np.argmin(lost))
    assert lost[0] and end > 0 and not lost[end:].any()
    assert ncl[end] == 1 and not conv[:end + 1].any()     # left on one cluster, before amcl's test held
    assert conv[-1] and counts[-1] < 1500
    assert np.hypot(*(amcl.estimate.pose[:2] - true[-1, :2])) < 0.1


def _lost_log_weight_change(room, scan_sim, travel, prepare=None, **kw):
    """Lost after global_localization (2000 particles, no resampling), two scans `travel` [m] apart: the change of
    each particle's log weight from the first to the second update, less its mean, and which particles are on
    free space (finite). prepare(amcl) runs after global_localization."""
    rng = seeded_rng(3)
    odom = np.array([[5.0, -3.0, 1.0], compose(np.array([5.0, -3.0, 1.0]), np.array([travel, 0.0, 0.0]))])
    true = np.array([PATH_START, compose(PATH_START, np.array([travel, 0.0, 0.0]))])
    scans = [scan_sim.scan(p, rng) for p in true]
    amcl = AmclFilter(room, _config(max_particles=2000, global_particles=2000, global_lost_particles=2000,
                                    resample_interval=3, **kw), rng=seeded_rng(0))
    amcl.global_localization()
    if prepare:
        prepare(amcl)
    logs = []
    for o, z in zip(odom, scans):
        r = amcl.update(o, scan_sim.laser_scan(z), scan_sim.laser_pose)
        assert r.updated and not r.resampled and amcl.lost
        with np.errstate(divide='ignore'):      # particles off free space weigh 0
            logs.append(np.log(amcl.weights))
    d = logs[1] - logs[0]
    ok = np.isfinite(d)
    return d[ok] - d[ok].mean(), ok


@pytest.mark.parametrize('step, anneal, factor', [(0.05, 0.0, 4.0), (0.0, 0.1, 3.0), (0.05, 0.1, 12.0),
                                                  (0.025, 0.0, 4.0)])   # 8 steps, capped at 4 (MAX_TEMPERING_FACTOR)
def test_lost_regime_power_grows_with_travel_and_update_length(room, scan_sim, step, anneal, factor):
    """While lost the log weights of an update scale with the power: x (1 + travel / global_anneal_distance)
    and x (update's travel / global_tempering_step), after global_localization at most x 4 (here one update
    of 0.2 m after a standing one)."""
    def log_weight_change(**kw):
        return _lost_log_weight_change(room, scan_sim, 0.2, **kw)

    plain, ok_plain = log_weight_change()
    scaled, ok_scaled = log_weight_change(global_tempering_step=step, global_anneal_distance=anneal)
    assert (ok_plain == ok_scaled).all() and plain.std() > 0.1
    np.testing.assert_allclose(scaled, factor * plain, rtol=1e-6, atol=1e-6)


def test_standing_still_keeps_the_cloud_diverse(room, scan_sim):
    """Updates on every scan of a standing car: without roughening the cloud collapses onto a few duplicates."""
    true = PATH_START
    odom = np.array([5.0, -3.0, 1.0])

    def stand(**kw):
        rng = seeded_rng(2)
        cfg = _config(initial_pose_x=true[0], initial_pose_y=true[1], initial_pose_a=true[2], max_particles=1000,
                      min_particles=1000, initial_cov_xx=0.1 ** 2, initial_cov_yy=0.1 ** 2,
                      initial_cov_aa=0.05 ** 2, **kw)
        amcl = AmclFilter(room, cfg, rng=seeded_rng(3))
        for _ in range(120):
            scan_sim.update(amcl, odom, true, rng)
        return amcl

    collapsed = stand(standstill_roughening_xy=0.0, standstill_roughening_a=0.0)
    rough = stand()
    assert len(np.unique(collapsed.particles, axis=0)) < 200      # 44-61 over 8 seeds; roughened: all 1000
    assert len(np.unique(rough.particles, axis=0)) > 500
    spread = rough.particles[:, :2].std(axis=0)
    assert (spread > 0.003).all() and (spread < 0.05).all()
    assert np.hypot(*(rough.estimate.pose[:2] - true[:2])) < 0.03


def test_lost_regime_does_not_end_on_one_dense_cloud(room, scan_sim):
    """20000 uniform poses over the room touch in every histogram bin: one cluster, but no hypothesis yet.
    The lost regime ends only on a compact cluster (global_exit_std_xy / _a)."""
    rng = seeded_rng(4)
    amcl = AmclFilter(room, _config(global_particles=20000, global_lost_particles=20000),
                      rng=seeded_rng(2))
    amcl.global_localization()
    r = scan_sim.update(amcl, np.array([5.0, -3.0, 1.0]), PATH_START, rng)
    assert r.resampled and r.estimate.n_clusters == 1
    assert np.sqrt(r.estimate.cov[0, 0] + r.estimate.cov[1, 1]) > 1.0   # spread over the room
    assert amcl.lost and amcl.n_particles == 20000
    # with the exit test off (huge limits) the same update would have ended it
    loose = AmclFilter(room, _config(global_particles=20000, global_lost_particles=20000, global_exit_std_xy=1e3,
                                     global_exit_std_a=1e3), rng=seeded_rng(2))
    loose.global_localization()
    scan_sim.update(loose, np.array([5.0, -3.0, 1.0]), PATH_START, seeded_rng(4))
    assert not loose.lost


def test_lost_regime_survives_converged_with_two_headings(room, scan_sim):
    """Two modes at one place, 180 deg apart (corridor mirror images crossing): amcl's converged test (x, y
    only) holds, but two clusters remain, so the filter stays lost (tempered, global_lost_particles)."""
    rng = seeded_rng(6)
    amcl = AmclFilter(room, _config(global_particles=4000, global_lost_particles=4000),
                      rng=seeded_rng(3))
    amcl.global_localization()
    p = np.tile(PATH_START, (4000, 1)) + rng.normal(0.0, [0.03, 0.03, 0.01], (4000, 3))
    p[::2, 2] = wrap_angle(p[::2, 2] + np.pi)
    amcl.particles = p
    r = scan_sim.update(amcl, np.array([5.0, -3.0, 1.0]), PATH_START, rng)
    assert r.resampled and amcl.converged
    assert r.estimate.n_clusters == 2 and amcl.lost and amcl.n_particles == 4000
    assert abs(wrap_angle(r.estimate.pose[2] - PATH_START[2])) < 0.05   # the right heading weighs more


def test_a_trickle_of_random_poses_does_not_make_the_filter_lost(room, scan_sim):
    """Injection probability 1 - w_fast / w_slow below global_lost_fraction (w_fast's noise after a global
    localization): random poses are injected as amcl does, but the filter keeps tracking; above it (a
    kidnap) the filter is lost."""
    rng = seeded_rng(8)
    cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                  initial_cov_xx=0.05 ** 2, initial_cov_yy=0.05 ** 2, initial_cov_aa=0.02 ** 2,
                  recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, recovery_candidates=0, global_lost_fraction=0.1)
    true = _drive(3)
    odom = _odometry(true, rng)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(4))
    scan_sim.update(amcl, odom[0], true[0], rng)
    for k, (fraction, lost) in enumerate(((0.05, False), (0.3, True)), start=1):
        amcl.recovery.log_w_fast = 0.0
        amcl.recovery.log_w_slow = -np.log1p(-fraction)      # random_fraction == fraction before the update
        r = scan_sim.update(amcl, odom[k], true[k], rng)
        assert r.resampled and amcl.injected.any()
        assert amcl.lost == lost




def test_hypothesis_margin_drops_the_worse_cluster_and_the_estimate_follows_the_better(room, scan_sim):
    """Lost with two compact clusters, the wrong one 3x heavier. Without global_hypothesis_margin the
    estimate is the heavier wrong cluster (the tempered weights, power 0.001 here, keep it alive: a mode's
    mass is not its peak's evidence). With it the scores of the clusters' best particles decide
    (hypotheses.py): the estimate is the true cluster (margin 1e6: both kept), and with margin 5 the wrong
    one is dropped at once and the filter tracks again."""
    wrong = np.array([1.0, 2.5, -1.0])
    true = _drive(2)
    for margin in (0.0, 1e6, 5.0):
        rng = seeded_rng(9)
        odom = _odometry(true, rng)
        amcl = AmclFilter(room, _config(global_particles=4000, global_lost_particles=4000,
                                        global_likelihood_power=0.001, global_hypothesis_margin=margin),
                          rng=seeded_rng(5))
        amcl.global_localization()
        amcl.particles = np.vstack([true[0] + rng.normal(0.0, [0.03, 0.03, 0.01], (1000, 3)),
                                    wrong + rng.normal(0.0, [0.03, 0.03, 0.01], (3000, 3))])
        r = scan_sim.update(amcl, odom[0], true[0], rng)
        near_wrong = np.hypot(amcl.particles[:, 0] - wrong[0], amcl.particles[:, 1] - wrong[1]) < 1.0
        on_true = np.hypot(*(r.estimate.pose[:2] - true[0, :2])) < 0.1
        if margin == 0.0:
            assert amcl.lost and r.estimate.n_clusters == 2 and not on_true
        elif margin == 1e6:
            assert amcl.lost and r.estimate.n_clusters == 2 and on_true and near_wrong.sum() > 1000
            assert len(amcl.hypotheses.hypotheses) == 2 and amcl.hypotheses.hypotheses[1].score < -5.0
        else:
            assert on_true and not near_wrong.any() and not amcl.lost


@pytest.mark.parametrize('fraction, strong', [(0.15, False), (0.5, True)])
def test_recovery_power_tempers_a_lost_episode_after_a_strong_injection_only(room, scan_sim, fraction, strong):
    """A kidnap-sized injection (1 - w_fast / w_slow >= global_lost_fraction, 0.1) makes a tracking filter lost. When
    it reaches recovery_power_fraction (0.2) the lost episode weighs with recovery_likelihood_power (here 0.1, 5 x
    global_likelihood_power 0.02); a smaller one keeps global_likelihood_power."""
    def log_weights(**kw):
        rng = seeded_rng(3)
        true = _drive(3)
        odom = _odometry(true, rng)
        cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                      initial_cov_xx=0.05 ** 2, initial_cov_yy=0.05 ** 2, initial_cov_aa=0.02 ** 2,
                      recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, recovery_candidates=0,
                      recovery_lost_particles=2000, max_particles=2000, global_lost_fraction=0.1,
                      recovery_power_fraction=0.2, global_likelihood_power=0.02, resample_interval=2, **kw)
        amcl = AmclFilter(room, cfg, rng=seeded_rng(4))
        assert not scan_sim.update(amcl, odom[0], true[0], rng).resampled
        amcl.recovery.log_w_fast, amcl.recovery.log_w_slow = 0.0, -np.log1p(-fraction)
        assert scan_sim.update(amcl, odom[1], true[1], rng).resampled          # the injection
        assert amcl.mode is (Mode.KIDNAP_STRONG if strong else Mode.KIDNAP)
        assert not scan_sim.update(amcl, odom[2], true[2], rng).resampled      # weighed from equal weights
        with np.errstate(divide='ignore'):                                      # off free space: weight 0
            logs = np.log(amcl.weights)
        ok = np.isfinite(logs)
        return logs[ok] - logs[ok].mean()

    plain = log_weights()
    recovery = log_weights(recovery_likelihood_power=0.1)
    assert plain.std() > 0.01
    np.testing.assert_allclose(recovery, (5.0 if strong else 1.0) * plain, rtol=1e-6, atol=1e-6)


def test_a_kidnap_opens_the_recovery_power_gate_and_the_exit_closes_it(room, scan_sim):
    """The room kidnap of test_recovery_from_kidnapping: the injection after it reaches recovery_power_fraction
    (0.2), so the lost episode is flagged strong (weighs with recovery_likelihood_power); the flag is off while
    tracking before the kidnap and after the filter found the car again, never on with a gate no injection
    reaches, and never on while lost after global_localization, however large the injection."""
    rng = seeded_rng(11)
    true = _drive(160)
    true[40:, :2] += np.array([1.0, 0.0])
    odom = _odometry(np.vstack([true[:40], true[40:] - np.array([1.0, 0.0, 0.0])]), rng)
    scans = [scan_sim.scan(p, rng) for p in true]
    for fraction in (0.2, 1.0):
        cfg = _config(recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, max_particles=3000,
                      recovery_likelihood_power=0.1, recovery_power_fraction=fraction,
                      initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                      initial_cov_xx=0.01, initial_cov_yy=0.01, initial_cov_aa=0.01)
        amcl = AmclFilter(room, cfg, rng=seeded_rng(2))
        strong, lost, peak = [], [], []
        for o, z in zip(odom, scans):
            amcl.update(o, scan_sim.laser_scan(z), scan_sim.laser_pose)
            strong.append(amcl.mode is Mode.KIDNAP_STRONG)
            lost.append(amcl.lost)
            peak.append(amcl.recovery.random_fraction)
        strong, lost = np.array(strong), np.array(lost)
        assert not lost[:40].any() and lost[40:].any() and not lost[-10:].any()
        if fraction < 1.0:
            first = int(np.argmax(strong))
            assert strong.any() and first >= 40 and peak[first] >= fraction     # the injection that opened it
            assert not (strong & ~lost).any()
        else:
            assert not strong.any()
    # after global_localization: an injection of probability 0.5 while lost does not flag the episode
    amcl = AmclFilter(room, _config(recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, max_particles=3000,
                                    recovery_likelihood_power=0.1, global_particles=3000,
                                    global_lost_particles=3000), rng=seeded_rng(2))
    amcl.global_localization()
    for o, z in zip(odom[:5], scans[:5]):
        amcl.recovery.log_w_slow, amcl.recovery.log_w_fast = 0.0, np.log(0.5)
        assert amcl.recovery.random_fraction >= 0.5 - 1e-9
        r = amcl.update(o, scan_sim.laser_scan(z), scan_sim.laser_pose)
        assert r.resampled and amcl.mode is Mode.GLOBAL and amcl.lost_injection


@pytest.mark.parametrize('floor', [0.0, 0.3])
def test_a_lost_filter_keeps_injecting_at_lost_injection_floor(room, scan_sim, floor):
    """Lost after a kidnap-sized injection, then the averages agree again (the wrong cloud fits the scans): amcl's
    1 - w_fast / w_slow injects nothing more, lost_injection_floor keeps injecting that share of the poses. The
    floor alone (here above global_lost_fraction 0.1) neither makes a tracking filter lost nor holds an episode
    open: a compact cloud still ends it. While lost after global_localization, the same floor."""
    def agree(amcl):   # w_fast will exceed w_slow after this update: random_fraction 0
        amcl.recovery.log_w_fast = amcl.recovery.log_w_slow = -50.0

    def injected_share(amcl):
        return 0.0 if amcl.injected is None else float(amcl.injected.mean())

    rng = seeded_rng(12)
    true = _drive(5)
    odom = _odometry(true, rng)
    cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                  initial_cov_xx=0.05 ** 2, initial_cov_yy=0.05 ** 2, initial_cov_aa=0.02 ** 2,
                  recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, recovery_candidates=0,
                  recovery_lost_particles=4000, global_lost_fraction=0.1, lost_injection_floor=floor)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(4))
    scan_sim.update(amcl, odom[0], true[0], rng)
    agree(amcl)
    r = scan_sim.update(amcl, odom[1], true[1], rng)
    assert r.resampled and not amcl.lost and injected_share(amcl) == 0.0
    amcl.recovery.log_w_fast, amcl.recovery.log_w_slow = 0.0, -np.log1p(-0.3)   # a kidnap: 30 % injected
    scan_sim.update(amcl, odom[2], true[2], rng)
    assert amcl.lost and amcl.lost_injection
    agree(amcl)
    r = scan_sim.update(amcl, odom[3], true[3], rng)
    assert r.resampled and amcl.recovery.random_fraction == 0.0 and not amcl.lost_injection
    assert injected_share(amcl) == pytest.approx(floor, abs=0.03)
    # the cloud found the car again (all on the true pose): the floor's poses aside, the episode ends
    amcl.particles = true[3] + rng.normal(0.0, [0.02, 0.02, 0.01], (amcl.n_particles, 3))
    agree(amcl)
    r = scan_sim.update(amcl, odom[4], true[4], rng)
    assert r.resampled and not amcl.lost and injected_share(amcl) == pytest.approx(floor, abs=0.03)
    amcl = AmclFilter(room, _config(recovery_alpha_slow=0.001, recovery_alpha_fast=0.1, recovery_candidates=0,
                                    global_particles=3000, global_lost_particles=3000,
                                    lost_injection_floor=floor), rng=seeded_rng(4))
    amcl.global_localization()
    for k in range(2):
        agree(amcl)
        r = scan_sim.update(amcl, odom[k], true[k], rng)
        assert r.resampled and amcl.lost and injected_share(amcl) == pytest.approx(floor, abs=0.03)


def test_selective_resampling_still_publishes_an_estimate_at_every_resampling_step(room, scan_sim):
    """amcl's resampling step computes the clusters (and amcl publishes the pose) even when selective
    resampling keeps the particles because N_eff is high."""
    rng = seeded_rng(5)
    true = _drive(30)
    odom = _odometry(true, rng)
    cfg = _config(selective_resampling=True, initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1],
                  initial_pose_a=PATH_START[2], initial_cov_xx=0.05 ** 2, initial_cov_yy=0.05 ** 2,
                  initial_cov_aa=0.05 ** 2)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(2))
    results = [scan_sim.update(amcl, odom[k], true[k], rng) for k in range(len(true))]
    assert all(r.updated for r in results)
    assert any(not r.resampled for r in results[1:])    # selective resampling kept the particles sometimes
    assert all(r.estimate is not None for r in results)
    last = results[-1].estimate
    assert np.hypot(*(last.pose[:2] - compose(amcl.map_to_odom(odom[-1]), odom[-1])[:2])) < 1e-9


def test_set_map_with_a_bad_pose_leaves_the_filter_as_it_was(room):
    amcl = AmclFilter(room, _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1]),
                      rng=seeded_rng(0))
    before = amcl.particles.copy()
    other = OccupancyMap(room.data.copy(), room.resolution, room.origin)
    for mean, cov in (([np.nan, 0.0, 0.0], np.eye(3)), ([0.0, 0.0, 0.0], -np.eye(3))):
        with pytest.raises(ValueError):
            amcl.set_map(other, mean, cov)
        assert amcl.map is room
        np.testing.assert_array_equal(amcl.particles, before)
    amcl.set_map(other, [1.0, 1.0, 0.0], 0.01 * np.eye(3))
    assert amcl.map is other and np.hypot(*(amcl.particles[:, :2].mean(axis=0) - 1.0)) < 0.05


def test_a_lost_filter_reports_a_covariance_that_spans_its_hypotheses(room, scan_sim):
    """Lost with two compact clusters 2.5 m apart, the estimate is one of them but its covariance spans both
    (never a confident pose while ambiguous); once tracking, the covariance is the cluster's own."""
    rng = seeded_rng(9)
    a, b = np.array([1.0, 0.0, 0.0]), np.array([3.5, 0.0, 0.0])
    amcl = AmclFilter(room, _config(global_particles=2000, global_lost_particles=2000, global_hypothesis_margin=1e6,
                                    resample_interval=10), rng=seeded_rng(5))
    amcl.global_localization()
    amcl.particles = np.vstack([a + rng.normal(0.0, [0.03, 0.03, 0.01], (1000, 3)),
                                b + rng.normal(0.0, [0.03, 0.03, 0.01], (1000, 3))])
    r = amcl.update(np.zeros(3), scan_sim.laser_scan(np.full(181, np.nan)))
    est = r.estimate
    assert amcl.lost and est.n_clusters == 2 and len(amcl.clusters) == 2
    assert np.sqrt(est.cov[0, 0]) > 1.0                                  # half the 2.5 m between the modes
    assert min(np.hypot(*(est.pose[:2] - m[:2])) for m in (a, b)) < 0.05  # the pose is one of them
    tracking = AmclFilter(room, _config(initial_pose_x=a[0], initial_pose_y=a[1], initial_cov_xx=0.03 ** 2,
                                        initial_cov_yy=0.03 ** 2, initial_cov_aa=0.01 ** 2), rng=seeded_rng(6))
    assert not tracking.lost and np.sqrt(tracking.estimate.cov[0, 0]) < 0.06


def test_set_config_keeps_the_cloud_and_the_next_resampling_takes_the_new_limits(room, scan_sim):
    """A live reconfiguration (dynamic_reconfigure): the particles stay where they are, the next resampling keeps
    at most the new max_particles (KLD off: min = max), and the filter tracks on."""
    rng = seeded_rng(11)
    true = _drive(60)
    odom = _odometry(true, rng)
    cfg = _config(initial_pose_x=PATH_START[0], initial_pose_y=PATH_START[1], initial_pose_a=PATH_START[2],
                  initial_cov_xx=0.05 ** 2, initial_cov_yy=0.05 ** 2, initial_cov_aa=0.05 ** 2)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(2))
    _run(amcl, scan_sim, true[:30], odom[:30], rng)
    before = amcl.particles.copy()
    smaller = dataclasses.replace(cfg, min_particles=200, max_particles=200, laser_sigma_hit=0.1, odom_alpha3=0.05)
    amcl.set_config(smaller)
    assert amcl.config == smaller
    np.testing.assert_array_equal(amcl.particles, before)    # kept, not re-seeded
    err = _run(amcl, scan_sim, true[30:], odom[30:], rng)
    assert amcl.n_particles == 200
    assert err[:, 0].max() < 0.1 and err[-10:, 0].max() < 0.06
    with pytest.raises(ValueError, match='max_particles'):
        amcl.set_config(dataclasses.replace(smaller, max_particles=100))
    assert amcl.config == smaller                              # a bad config changes nothing


class _Peak:
    """A laser model whose fit peaks at PEAK: log pz per beam = -|xy - PEAK|^2 / 2 [m^2] (yaw ignored)."""
    PEAK = np.array([-0.6, 0.5])   # 0.3 m from the room's left wall

    def mean_log_likelihood(self, particles, beams, laser_pose):
        return -0.5 * ((particles[:, :2] - self.PEAK) ** 2).sum(axis=1)

    def log_likelihood_and_fit(self, particles, beams, laser_pose, converged=False, fit=True):
        f = self.mean_log_likelihood(particles, beams, laser_pose)
        return beams.n_valid * f, (f if fit else None)

    def log_likelihood(self, particles, beams, laser_pose, converged=False):
        return self.log_likelihood_and_fit(particles, beams, laser_pose, converged)[0]


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_lost_estimate_is_the_untempered_mean_of_its_cluster(room, seed):
    # With global_likelihood_power 0.02 and 60 beams the tempered cloud has a std of 1 / sqrt(1.2) = 0.9 m,
    # cut by the wall 0.3 m from the peak, so its mean lies well off the peak; the untempered weights of the
    # scan (std 1 / sqrt(60) = 0.13 m) put the estimate back on it.
    cfg = _config(global_particles=20000, global_likelihood_power=0.02, global_roughening_xy=0.0,
                  global_roughening_a=0.0)
    amcl = AmclFilter(room, cfg, rng=seeded_rng(seed), laser_model=_Peak())
    amcl.global_localization()
    r = amcl.update(np.zeros(3), LaserScan(np.full(60, 2.0), -np.pi / 2, np.pi / 60, 0.05, 10.0))
    assert r.estimate is not None and r.n_beams == 60
    tempered = np.hypot(*(amcl.clusters[0].mean[:2] - _Peak.PEAK))
    untempered = np.hypot(*(r.estimate.pose[:2] - _Peak.PEAK))
    assert tempered > 0.2 and untempered < 0.08, (tempered, untempered)
