"""Moving scans in the map after a loop closure: batched tracing, exact removal, the distance field after growth.

LogOddsGrid.add_scans must give the counts K calls of integrate give and undo them exactly (also across the
grid growing); ParticleSlam.update_map must leave the grid as if every keyframe had been traced at the pose
it is now recorded at; DistanceField.refresh after growth must equal a field computed from scratch.
"""
import numpy as np
import pytest

from project4.laser_scan import LaserScan
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.scan_correlation import DistanceField
from project4.mapping.simulated_lap import simulate_lap
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng


def random_scans(rng, k, spread=3.0, beams=150):
    sensors = rng.uniform(-spread, spread, (k, 2))
    ends = [s + rng.uniform(-4, 4, (beams, 2)) for s in sensors]
    hits = [rng.random(beams) < 0.7 for _ in range(k)]
    ends[1][3] = np.nan                                       # skipped like integrate skips it
    return sensors, ends, hits


def test_batched_scans_count_exactly_like_one_at_a_time():
    rng = seeded_rng(4)
    sensors, ends, hits = random_scans(rng, 12)
    one = LogOddsGrid(0.05, (-8, -8, 8, 8))
    for s, e, h in zip(sensors, ends, hits):
        one.integrate(s, e, h)
    many = LogOddsGrid(0.05, (-8, -8, 8, 8))
    windows = many.add_scans(sensors, ends, hits, max_samples=20_000)     # several chunks
    assert len(windows) > 1 and one.shape == many.shape
    np.testing.assert_array_equal(many.hits, one.hits)
    np.testing.assert_array_equal(many.visits, one.visits)
    for name in ('hit_w', 'hit_x', 'hit_y'):
        np.testing.assert_allclose(getattr(many, name), getattr(one, name), atol=1e-9)
    # log-odds: the clamped sum of the counts, not integrate's clamp after every scan
    expect = np.clip(one.hits * 0.85 + (one.visits - one.hits) * -0.4, -4.0, 4.0)
    np.testing.assert_allclose(many.logodds, expect, atol=1e-5)
    assert np.any(np.abs(one.logodds - expect) > 0.1)          # the two rules do differ somewhere


def test_removing_scans_undoes_them_exactly_even_after_the_grid_grew():
    rng = seeded_rng(5)
    sensors, ends, hits = random_scans(rng, 6)
    g = LogOddsGrid(0.05, (-2, -2, 2, 2), grow_margin=1.3)
    for s, e, h in zip(sensors[:3], ends[:3], hits[:3]):
        g.integrate(s, e, h)
    shape = g.shape
    for s, e, h in zip(sensors[3:], ends[3:], hits[3:]):       # grow the grid, shifting the old cells
        g.integrate(s + 30.0, e + 30.0, h)
    assert g.shape != shape
    g.add_scans(sensors[:3], ends[:3], hits[:3], sign=-1)
    g.add_scans(sensors[3:] + 30.0, [e + 30.0 for e in ends[3:]], hits[3:], sign=-1)
    assert g.hits.min() == 0 and g.visits.max() == 0 and g.hits.max() == 0
    assert np.all(g.hit_w == 0) and np.all(g.logodds == 0)


def test_distance_field_after_growth_equals_a_fresh_one():
    rng = seeded_rng(6)
    g = LogOddsGrid(0.05, (-3, -3, 3, 3), grow_margin=0.7)
    a = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    room = np.stack([2.5 * np.cos(a), 1.8 * np.sin(a)], axis=1)
    g.integrate((0.0, 0.0), room, np.ones(len(a), bool))
    field = DistanceField(g, 0.15)
    for dx in (2.0, 4.5, -3.0):                               # each scan reaches beyond the grid
        scan = room + [dx, 0.4 * dx] + rng.normal(0, 0.01, room.shape)
        window = g.integrate((dx, 0.4 * dx), scan, np.ones(len(a), bool))
        field.refresh(window)
    fresh = DistanceField(g, 0.15)
    assert field.shape == fresh.shape
    found = fresh.nearest >= 0                                # elsewhere the cached values are unused
    np.testing.assert_array_equal(field.nearest >= 0, found)
    np.testing.assert_allclose(field.mean_xy[found], fresh.mean_xy[found], atol=1e-9)
    np.testing.assert_allclose(field.wall_normal[found], fresh.wall_normal[found], atol=1e-6)
    pts = rng.uniform(-6, 8, (2000, 2))
    np.testing.assert_allclose(field.distance(pts), fresh.distance(pts), atol=1e-9)


@pytest.fixture(scope='module')
def run():
    log, truth = simulate_lap(seeded_rng(3), laps=0.1, scale_error=0.05, turn_error=0.03)
    slam = ParticleSlam(SlamConfig(particles=3, loop_closure=True), log.laser_pose, seeded_rng(0),
                        initial_pose=truth[0])
    for k in range(len(log)):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    assert not slam.loop.closures and slam.updates > 20
    return slam


def test_rebuild_with_no_pose_moved_gives_the_incremental_counts(run):
    slam = run
    hits, visits, hit_x = slam.grid.hits.copy(), slam.grid.visits.copy(), slam.grid.hit_x.copy()
    slam.rebuild_map()
    np.testing.assert_array_equal(slam.grid.hits, hits)
    np.testing.assert_array_equal(slam.grid.visits, visits)
    np.testing.assert_allclose(slam.grid.hit_x, hit_x, atol=1e-9)


def test_update_map_moves_only_the_moved_keyframes_and_matches_a_rebuild(run):
    slam = run
    k = len(slam.loop)
    poses = slam.loop.poses.copy()
    moved = poses.copy()
    moved[k // 2:] += [0.3, -0.2, 0.01]                      # as a loop closure would move the newer half
    moved[1] += [0.01, 0.0, 0.0]                             # below loop_rebuild_tolerance: stays
    slam.loop.graph.set_poses(moved)
    assert slam.update_map() == k - k // 2
    hits, visits = slam.grid.hits.copy(), slam.grid.visits.copy()
    field = slam.field
    traced = slam.traced_poses
    np.testing.assert_array_equal(traced[k // 2:], moved[k // 2:])
    np.testing.assert_array_equal(traced[1], poses[1])
    # the same as tracing every keyframe from scratch at the pose it is now in the grid at
    slam.loop.graph.set_poses(traced)
    slam.rebuild_map()
    np.testing.assert_array_equal(slam.grid.hits, hits)
    np.testing.assert_array_equal(slam.grid.visits, visits)
    # and the refreshed distance field equals the one computed over the whole grid
    found = slam.field.nearest >= 0
    np.testing.assert_array_equal(field.nearest >= 0, found)
    np.testing.assert_allclose(field.mean_xy[found], slam.field.mean_xy[found], atol=1e-9)


def test_sequential_rebuild_with_no_pose_moved_gives_the_incremental_grid():
    log, truth = simulate_lap(seeded_rng(4), laps=0.05)
    slam = ParticleSlam(SlamConfig(particles=2, loop_closure=True, loop_map_update='rebuild'), log.laser_pose,
                        seeded_rng(0), initial_pose=truth[0])
    for k in range(len(log)):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    logodds, hits, visits = slam.grid.logodds.copy(), slam.grid.hits.copy(), slam.grid.visits.copy()
    assert slam.rebuild_sequential() == len(slam.loop) > 10
    np.testing.assert_array_equal(slam.grid.logodds, logodds)     # integrate's rule, exactly
    np.testing.assert_array_equal(slam.grid.hits, hits)
    np.testing.assert_array_equal(slam.grid.visits, visits)


def test_loop_map_update_is_validated():
    with pytest.raises(ValueError, match='loop_map_update'):
        SlamConfig(loop_map_update='sometimes').validate()


def test_adding_scans_keeps_the_log_odds_of_cells_they_do_not_cross():
    rng = seeded_rng(8)
    sensors, ends, hits = random_scans(rng, 8, spread=1.0)
    g = LogOddsGrid(0.05, (-8, -8, 8, 8))
    for s, e, h in zip(sensors, ends, hits):
        g.integrate(s, e, h)
    before = g.logodds.copy()
    far = np.array([[20.0, 20.0]])
    g.add_scans(far, [far + rng.uniform(-1, 1, (50, 2))], [np.ones(50, bool)])
    old = (slice(0, before.shape[0]), slice(0, before.shape[1]))      # the grid grew up and right only
    np.testing.assert_array_equal(g.logodds[old], before)


def test_update_map_that_grows_the_grid_low_refreshes_the_field_where_walls_left():
    log, truth = simulate_lap(seeded_rng(5), laps=0.05)
    slam = ParticleSlam(SlamConfig(particles=2, loop_closure=True), log.laser_pose, seeded_rng(0),
                        initial_pose=truth[0])
    for k in range(len(log)):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    moved = slam.loop.poses.copy()
    moved[len(moved) // 2:] += [-12.0, -9.0, 0.0]               # beyond the grid's low corner: it grows there
    shape = slam.grid.shape
    slam.loop.graph.set_poses(moved)
    assert slam.update_map() > 0 and slam.grid.shape != shape
    fresh = DistanceField(slam.grid, slam.field.cap, slam.config.lo_wall)
    found = fresh.nearest >= 0
    np.testing.assert_array_equal(slam.field.nearest >= 0, found)
    np.testing.assert_allclose(slam.field.mean_xy[found], fresh.mean_xy[found], atol=1e-9)
    pts = seeded_rng(1).uniform(-20, 20, (3000, 2))
    np.testing.assert_allclose(slam.field.distance(pts), fresh.distance(pts), atol=1e-9)


def test_graph_travel_limit_below_min_travel_is_refused():
    with pytest.raises(ValueError, match='loop_max_graph_travel'):
        SlamConfig(loop_min_travel=20.0, loop_max_graph_travel=10.0).validate()
    SlamConfig(loop_min_travel=20.0, loop_max_graph_travel=0.0).validate()
