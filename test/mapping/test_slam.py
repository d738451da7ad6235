"""Particle-filter SLAM: correlation field, local search, the filter on a short simulated drive, bad input."""
import numpy as np
import pytest

from project4.geometry import compose
from project4.laser_scan import LaserScan
from project4.mapping import scan_correlation as sc
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.simulated_lap import simulate_lap
from project4.mapping.slam import ParticleSlam, SlamInputError, SlamOdomJump, SlamTimeJump, initial_extent
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng


@pytest.fixture(scope='module')
def lap():
    # a fifth of a lap (top straight and the first corner), odometry with a 5 % scale error
    return simulate_lap(seeded_rng(3), laps=0.2, scale_error=0.05, turn_error=0.03)


def _room_grid():
    """A 4 m x 3 m room's walls seen from its centre, built into a grid."""
    g = LogOddsGrid(0.05, (-3, -3, 3, 3))
    a = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    r = np.minimum(np.where(c != 0, 2.0 / np.abs(c + 1e-12), np.inf), np.where(s != 0, 1.5 / np.abs(s + 1e-12), np.inf))
    pts = np.stack([r * c, r * s], axis=1)
    for _ in range(3):
        g.integrate((0.0, 0.0), pts, np.ones(len(pts), bool))
    return g, pts


def test_distance_field_is_small_on_walls_and_capped_away():
    g, pts = _room_grid()
    f = sc.DistanceField(g, cap=0.15)
    assert np.all(f.distance(pts) < 0.04)
    assert np.allclose(f.distance(np.array([[0.0, 0.0], [1.0, 0.5], [50.0, 0.0]])), 0.15)
    normals = sc.scan_normals(pts)
    along = f.distance(pts, normals)[np.isfinite(normals[:, 0])]                  # point to line
    assert np.median(along) < 1e-6 and np.percentile(along, 95) < 0.01


def test_hill_climb_and_gauss_newton_recover_an_offset_pose():
    g, pts = _room_grid()
    f = sc.DistanceField(g, cap=0.15)
    scan = pts[::4]
    normals = sc.scan_normals(pts)[::4]
    start = np.array([[0.04, -0.03, 0.03], [-0.05, 0.02, -0.02]])
    # the scan was taken at the origin: matching from the offset poses must come back to it
    climbed, _ = sc.hill_climb(f, start, scan, 0.05, 0.05, 0.05, 6, normals=normals)
    refined = sc.gauss_newton(f, climbed, scan, 0.05, normals)
    assert np.abs(refined[:, :2]).max() < 0.005 and np.abs(refined[:, 2]).max() < 0.003
    assert sc.score(f, np.zeros((1, 3)), scan, 0.05)[0] > sc.score(f, start[:1], scan, 0.05)[0]


def test_map_lines_refine_a_noisy_scan_without_bias():
    # a room mapped from 20 scans with 1 cm range noise: its hits spread over two rows of cells per wall
    rng = seeded_rng(4)
    g = LogOddsGrid(0.05, (-3, -3, 3, 3))
    a = np.linspace(-np.pi, np.pi, 1440, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    r = np.minimum(np.abs(2.0 / (c + 1e-12)), np.abs(1.5 / (s + 1e-12)))

    def noisy():
        rr = r + rng.normal(0.0, 0.01, r.size)
        return np.stack([rr * c, rr * s], axis=1)
    for _ in range(20):
        g.integrate((0.0, 0.0), noisy(), np.ones(a.size, bool))
    f = sc.DistanceField(g, cap=0.15)
    # the fitted wall normals are the walls' own (x on the side walls, y on the end walls)
    nrm, pt = f.nearest_normals(np.array([[1.99, 0.3], [-0.4, 1.49]]))
    np.testing.assert_allclose(np.abs(nrm), [[1, 0], [0, 1]], atol=0.06)   # up to 0.03 over 12 seeds
    np.testing.assert_allclose([pt[0, 0], pt[1, 1]], [2.0, 1.5], atol=0.003)
    # a new noisy scan from the origin, refined from offset poses along the map's lines, comes back to it
    scan = noisy()
    start = np.array([[0.02, -0.015, 0.01], [-0.02, 0.01, -0.01]])
    refined = sc.gauss_newton(f, start, scan, 0.01, huber=0.03, iterations=10, map_normals=True)
    # from 2 cm / 0.6 deg off to within 1.3 mm / 0.05 deg over 12 seeds
    assert np.abs(refined[:, :2]).max() < 0.004 and np.abs(refined[:, 2]).max() < np.radians(0.15)
    walls = sc.wall_normals(g.logodds > 0, g.hit_x, g.hit_y, g.hit_w)[0]
    assert np.isnan(walls[g.logodds <= 0]).all()                                   # NaN off the walls


def test_normal_space_sampling_keeps_rare_directions():
    normals = np.zeros((1000, 2))
    normals[:, 1] = 1.0             # 990 points on a wall along x ...
    normals[990:] = [1.0, 0.0]      # ... and 10 on a face across it
    pick = sc.normal_space_sample(normals, 100)
    assert np.count_nonzero(pick >= 990) == 10 and len(pick) < 120


def test_slam_follows_the_true_path_better_than_odometry(lap):
    log, truth = lap
    slam = ParticleSlam(SlamConfig(particles=10), log.laser_pose, seeded_rng(0), initial_pose=truth[0])
    for k in range(len(log)):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    stamps, poses = slam.trajectory()
    idx = np.searchsorted(log.times, stamps)
    assert np.array_equal(log.times[idx], stamps)
    err = np.hypot(*(poses[:, :2] - truth[idx, :2]).T)
    odom_in_map = compose(compose(truth[0], -0.0 * truth[0]), log.odom_poses[idx])  # odom starts at truth[0]
    odom_err = np.hypot(*(odom_in_map[:, :2] - truth[idx, :2]).T)
    assert odom_err.max() > 0.3                      # the odometry drifted ...
    assert np.sqrt(np.mean(err ** 2)) < 0.05 and err.max() < min(0.12, odom_err.max() / 3)   # ... SLAM much less
    # fewer updates than scans (linearUpdate), and the map holds the top wall (y = 13.3) where it is
    assert 0.3 * len(log) < slam.updates < 0.7 * len(log)
    m = slam.occupancy_map()
    xs = np.concatenate([np.linspace(-3, -0.5, 10), np.linspace(1.0, 2.5, 10)])   # the top box hides 0.2 +- 0.5
    i, j = m.world_to_cell(xs, np.full(20, 13.31))
    assert m.occupied[j, i].mean() > 0.9
    # tf consistency: map -> odom composed with the odometry pose gives the best pose
    np.testing.assert_allclose(compose(slam.map_to_odom(), log.odom_poses[-1]), slam.best_pose_at(log.odom_poses[-1]),
                               atol=1e-9)


def test_resampling_happens_when_n_eff_drops(lap):
    log, truth = lap
    slam = ParticleSlam(SlamConfig(particles=20, resampleThreshold=1.0), log.laser_pose, seeded_rng(1))
    for k in range(60):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    assert slam.resamples > 0 and slam.last_neff <= 20
    slam2 = ParticleSlam(SlamConfig(particles=20, resampleThreshold=0.0), log.laser_pose, seeded_rng(1))
    for k in range(60):
        slam2.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    assert slam2.resamples == 0


def test_same_seed_same_result(lap):
    log, _ = lap
    runs = []
    for _ in range(2):
        slam = ParticleSlam(SlamConfig(particles=5), log.laser_pose, seeded_rng(7))
        for k in range(40):
            slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
        runs.append(slam.trajectory()[1])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_bad_input_raises_clear_errors(lap):
    log, _ = lap
    slam = ParticleSlam(SlamConfig(particles=3), log.laser_pose, seeded_rng(0))

    def scan(ranges, stamp):
        return LaserScan.from_angles(ranges, log.angles, log.range_min, log.range_max, stamp)
    assert slam.process_scan(log.odom_poses[0], scan(log.ranges[0], 10.0))
    assert not slam.process_scan(log.odom_poses[0], scan(log.ranges[0], 10.1))    # did not move: skipped
    with pytest.raises(SlamInputError, match='backwards') as jitter:
        slam.process_scan(log.odom_poses[1], scan(log.ranges[1], 9.5))
    assert not isinstance(jitter.value, SlamTimeJump)
    with pytest.raises(SlamTimeJump, match='backwards'):                          # a bag looping
        slam.process_scan(log.odom_poses[1], scan(log.ranges[1], 8.0))
    with pytest.raises(SlamInputError, match='not finite'):
        slam.process_scan([np.nan, 0, 0], scan(log.ranges[1], 11.0))
    with pytest.raises(ValueError, match='ranges'):
        scan(log.ranges[1][:-3], 11.0)
    nan_scan = np.full(log.beam_count, np.nan)
    slam.process_scan(log.odom_poses[20], scan(nan_scan, 12.0))                   # no usable beam: odometry only


def test_no_return_clears_only_as_far_as_the_sensor_reaches():
    # a 5.6 m lidar (URG-04LX) and maxUrange 10: a beam without return says nothing beyond 5.6 m
    slam = ParticleSlam(SlamConfig(particles=1, maxUrange=10.0), np.zeros(3), seeded_rng(0))
    angles = np.array([0.0, 0.5, 1.0])
    pts, hit = slam.scan_points(LaserScan.from_angles([np.inf, 5.6, 3.0], angles, 0.02, 5.6))[:2]
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [5.6, 5.6, 3.0])
    assert hit.tolist() == [False, False, True]
    far = ParticleSlam(SlamConfig(particles=1, maxUrange=4.0), np.zeros(3), seeded_rng(0))
    pts, hit = far.scan_points(LaserScan.from_angles([np.inf, 5.0, 3.0], angles, 0.02, 5.6))[:2]
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [4.0, 4.0, 3.0])   # clipped to maxUrange
    for bad_max in (np.nan, 0.01):
        with pytest.raises(SlamInputError, match='range_max'):
            slam.scan_points(LaserScan.from_angles([1.0, 2.0, 3.0], angles, 0.02, bad_max))


def test_a_gmapping_sized_extent_starts_small_around_the_start(lap):
    log, _ = lap
    wide = SlamConfig(particles=2, xmin=-100.0, ymin=-100.0, xmax=100.0, ymax=100.0)
    assert initial_extent(wide) == (-20.0, -20.0, 20.0, 20.0)
    assert initial_extent(wide, (95.0, -3.0, 0.0)) == (60.0, -23.0, 100.0, 17.0)      # kept inside the extent
    assert initial_extent(SlamConfig()) == (-10.0, -10.0, 10.0, 10.0)                  # small ones as they are
    slam = ParticleSlam(wide, log.laser_pose, seeded_rng(0))
    assert slam.grid.shape == (800, 800)                                               # not 4000 x 4000
    for k in range(5):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))


def test_an_odometry_jump_is_skipped_and_mapping_goes_on_from_the_new_origin(lap):
    log, _ = lap
    slam = ParticleSlam(SlamConfig(particles=3), log.laser_pose, seeded_rng(0))
    for k in range(10):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    before = slam.trajectory()[1][-1].copy()
    restarted = log.odom_poses - log.odom_poses[10] + np.array([1000.0, 0.0, 0.0])   # the odometry restarted far off
    with pytest.raises(SlamOdomJump, match='jumped'):
        slam.process_scan(restarted[10], LaserScan.of_log(log, 10))
    for k in range(11, 30):
        slam.process_scan(restarted[k], LaserScan.of_log(log, k))
    after = slam.trajectory()[1][-1]
    travelled = np.hypot(*(log.odom_poses[29, :2] - log.odom_poses[10, :2]))
    assert np.hypot(*(after[:2] - before[:2])) < travelled + 0.5                    # not 1000 m away
    assert slam.occupancy_map().width * slam.occupancy_map().resolution < 100


@pytest.mark.parametrize('field,value', [('particles', 0), ('delta', 0.0), ('resampleThreshold', 1.5),
                                         ('str_', -0.1), ('occ_thresh', 1.0), ('xmax', -20.0),
                                         ('minimumScore', 50.0), ('max_odom_step', 0.0),
                                         ('max_odom_step', 0.05)])   # not above linearUpdate 0.1
def test_config_validate_names_the_parameter(field, value):
    name = SlamConfig.param_name(field)
    with pytest.raises(ValueError, match=name):
        SlamConfig(**{field: value}).validate()


def _reversed_odometry(log, truth, start, count):
    """The log's odometry with the steps of scans start .. start + count logged forward by as much as the robot
    really moved back: each of those steps' true motion mirrored (x -> -x in the robot frame)."""
    from project4.geometry import relative
    steps = relative(log.odom_poses[:-1], log.odom_poses[1:])
    steps[start:start + count, 0] *= -1.0
    odom = [log.odom_poses[0]]
    for d in steps:
        odom.append(compose(odom[-1], d))
    return np.array(odom)


def test_a_step_logged_the_wrong_way_is_found_by_the_search_around_the_prediction(lap):
    # a few scans' odometry with the sign of the motion flipped (a raw log's robot backing out of a door shows
    # forward travel): the motion prior alone holds the climb near the wrong prediction; the search of the step
    # finds the true one
    log, truth = lap
    odom = _reversed_odometry(log, truth, 60, 24)
    errors = {}
    for wide in (0.05, 0.0):
        slam = ParticleSlam(SlamConfig(particles=5, wide_angle=wide), log.laser_pose, seeded_rng(0),
                            initial_pose=truth[0])
        for k in range(110):
            slam.process_scan(odom[k], LaserScan.of_log(log, k))
        stamps, poses = slam.trajectory()
        idx = np.searchsorted(log.times, stamps)
        errors[wide] = np.hypot(*(poses[:, :2] - truth[idx, :2]).T)[-5:].mean()
        if wide:
            assert slam.wide_searches >= 1
    assert errors[0.05] < 0.05 < errors[0.0]

