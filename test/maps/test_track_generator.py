"""Random tracks: one closed loop, corridor width, start pose, obstacles, determinism, the make_track tool."""
import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy import ndimage

from project4.maps import distance_to_obstacles, load_map
from project4.maps.track_generator import TrackConfig, TrackGenerationError, generate_track
from project4.maps.track_io import read_start_pose
from project4.testing import seeded_rng, shifted_seed

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
SEEDS = (1, 3, 5, 6)


@pytest.fixture(scope='module')
def tracks():
    return {seed: generate_track(seeded_rng(seed)) for seed in SEEDS}


def free_component_at(m, x, y):
    labels, _ = ndimage.label(m.free)
    i, j = m.world_to_cell(x, y)
    assert labels[j, i] > 0, 'the point is not on free space'
    return labels == labels[j, i]


@pytest.mark.parametrize('seed', SEEDS)
def test_free_space_is_one_loop_around_an_obstacle(tracks, seed):
    track = tracks[seed]
    m = track.occupancy_map
    component = free_component_at(m, *track.start_pose[:2])
    # the whole centre line lies in the start's free component
    i, j = m.world_to_cell(track.centerline[:, 0], track.centerline[:, 1])
    assert component[j, i].all()
    # not simply connected: its complement (padded, so the outside is one piece) has a hole
    complement = np.pad(~component, 1, constant_values=True)
    _, pieces = ndimage.label(complement)
    assert pieces >= 2
    # the centre line winds once around the inner region: total turning +-2 pi
    d = np.diff(np.vstack([track.centerline, track.centerline[:1]]), axis=0)
    turning = np.sum(np.angle(np.exp(1j * np.diff(np.arctan2(d[:, 1], d[:, 0]), append=np.arctan2(d[0, 1], d[0, 0])))))
    assert abs(abs(turning) - 2 * np.pi) < 1e-6


@pytest.mark.parametrize('seed', SEEDS)
def test_corridor_is_at_least_min_width_along_the_centre_line(tracks, seed):
    track = tracks[seed]
    m = track.occupancy_map
    dist = distance_to_obstacles(m, unknown_is_obstacle=True)
    i, j = m.world_to_cell(track.centerline[:, 0], track.centerline[:, 1])
    clearance = dist[j, i]
    # the cell holding a centre-line point is up to half a cell diagonal from it
    assert clearance.min() >= TrackConfig.min_width / 2 - m.resolution
    # the narrowest part really is narrow (about min_width) and the widest wide: the width varies
    assert clearance.min() <= TrackConfig.min_width / 2 + 2 * m.resolution
    assert 2 * track.half_width.max() == pytest.approx(TrackConfig.max_width)
    assert 2 * track.half_width.min() == pytest.approx(TrackConfig.min_width)


@pytest.mark.parametrize('seed', SEEDS)
def test_curvature_has_sharp_and_gentle_turns(tracks, seed):
    radius = 1.0 / np.abs(tracks[seed].curvature)
    assert TrackConfig.min_turn_radius <= radius.min() < TrackConfig.sharp_turn_radius
    assert radius.max() > TrackConfig.gentle_turn_radius


@pytest.mark.parametrize('seed', SEEDS)
def test_start_pose_on_the_centre_line_with_clearance_facing_along_the_loop(tracks, seed):
    track = tracks[seed]
    m = track.occupancy_map
    x, y, yaw = track.start_pose
    np.testing.assert_allclose(track.centerline[0], (x, y))
    i, j = m.world_to_cell(x, y)
    assert m.free[j, i]
    assert distance_to_obstacles(m, unknown_is_obstacle=True)[j, i] >= TrackConfig.min_width / 2 - m.resolution
    ahead = track.centerline[10] - track.centerline[0]
    assert np.cos(np.arctan2(ahead[1], ahead[0]) - yaw) > 0.99
    # the recorded direction matches the sign of the loop's area
    px, py = track.centerline[:, 0], track.centerline[:, 1]
    area = 0.5 * np.sum(px * np.roll(py, -1) - np.roll(px, -1) * py)
    assert (area < 0) == (track.direction == 'clockwise')


@pytest.mark.parametrize('seed', SEEDS)
def test_obstacles_are_drawn_bumps_touch_walls_and_boxes_stand_free(tracks, seed):
    track = tracks[seed]
    m = track.occupancy_map
    kinds = [k for k, _ in track.obstacles]
    assert kinds.count('bump') == TrackConfig.n_bumps
    labels, _ = ndimage.label(m.occupied)
    wall_labels = set(np.unique(labels[0]).tolist()) | set(np.unique(labels[-1]).tolist())
    for kind, rect in track.obstacles:
        i, j = m.world_to_cell(rect.cx, rect.cy)
        assert m.occupied[j, i]
        own = labels[j, i]
        touches_wall = (labels == own).sum() > 2 * (rect.length * rect.width) / m.resolution ** 2
        assert touches_wall == (kind == 'bump'), (kind, rect)


def test_both_directions_and_boxes_occur(tracks):
    found = list(tracks.values())
    assert {t.direction for t in found} == {'clockwise', 'counterclockwise'}
    assert any(k == 'box' for t in found for k, _ in t.obstacles)


def test_direction_can_be_forced():
    config = dataclasses.replace(TrackConfig(), direction='clockwise', n_bumps=0, n_boxes=0)
    track = generate_track(seeded_rng(5), config)
    assert track.direction == 'clockwise' and track.obstacles == []


def test_same_seed_same_track_other_seed_other_track(tracks):
    again = generate_track(seeded_rng(1))
    np.testing.assert_array_equal(again.occupancy_map.data, tracks[1].occupancy_map.data)
    np.testing.assert_array_equal(again.start_pose, tracks[1].start_pose)
    assert again.occupancy_map.origin == tracks[1].occupancy_map.origin
    assert tracks[3].occupancy_map.data.shape != tracks[1].occupancy_map.data.shape or \
        not np.array_equal(tracks[3].occupancy_map.data, tracks[1].occupancy_map.data)


def test_narrower_tracks_honour_their_minimum():
    config = dataclasses.replace(TrackConfig(), min_width=0.8, max_width=1.4)
    track = generate_track(seeded_rng(11), config)
    m = track.occupancy_map
    i, j = m.world_to_cell(track.centerline[:, 0], track.centerline[:, 1])
    assert distance_to_obstacles(m, unknown_is_obstacle=True)[j, i].min() >= 0.4 - m.resolution


def test_bad_configs_and_impossible_tracks():
    with pytest.raises(ValueError, match='max_width'):
        generate_track(seeded_rng(0), dataclasses.replace(TrackConfig(), min_width=3.0))
    with pytest.raises(ValueError, match='direction'):
        dataclasses.replace(TrackConfig(), direction='sideways').validate()
    with pytest.raises(ValueError, match='resolution'):
        dataclasses.replace(TrackConfig(), resolution=float('nan')).validate()
    with pytest.raises(TrackGenerationError):  # 10 m wide corridors cannot fit a 3 m loop
        generate_track(seeded_rng(0), dataclasses.replace(
            TrackConfig(), mean_radius=3.0, min_width=8.0, max_width=10.0, max_attempts=5))


def test_make_track_tool_writes_a_map_with_a_start_pose(tmp_path):
    out = tmp_path / 'track3'
    run = subprocess.run([sys.executable, os.path.join(ROOT, 'tools', 'make_track'), '--seed', str(shifted_seed(3)),
                          '--out', str(out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    m = load_map(str(out) + '.yaml')
    track = generate_track(seeded_rng(3))
    np.testing.assert_array_equal(m.data, track.occupancy_map.data)
    np.testing.assert_allclose(m.origin, track.occupancy_map.origin, atol=1e-6)
    np.testing.assert_allclose(read_start_pose(str(out) + '.yaml'), track.start_pose, atol=1e-5)
    assert f'direction: {track.direction}' in (tmp_path / 'track3.yaml').read_text()
    bad = subprocess.run([sys.executable, os.path.join(ROOT, 'tools', 'make_track'), '--seed', '3', '--out',
                          str(out), '--min-width', '0'], capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and 'min_width' in bad.stderr and 'Traceback' not in bad.stderr


def test_hard_tracks_have_a_hairpin_and_bumps_leaving_the_narrow_gap():
    from project4.maps.track_generator import HARD_TRACK
    from project4.planning.map_rotation import RotatedMap
    from project4.planning.waypoints import WaypointConfig, find_loop
    track = generate_track(seeded_rng(2), HARD_TRACK)
    radius = 1.0 / np.abs(track.curvature).max()
    assert HARD_TRACK.min_turn_radius <= radius <= HARD_TRACK.hairpin_radius[1]
    widths = 2 * track.half_width
    assert widths.min() >= HARD_TRACK.min_width - 1e-9 and widths.max() <= HARD_TRACK.max_width + 1e-9
    kinds = [kind for kind, _ in track.obstacles]
    assert kinds.count('bump') == HARD_TRACK.n_bumps
    # the narrowest passage (twice the clearance along the clearance ridge) is the narrow bumps' gap,
    # within a cell of the raster (cell-centre distances)
    loop, clearance = find_loop(RotatedMap.from_occupancy(track.occupancy_map), track.start_pose,
                                WaypointConfig(min_clearance=0.05), saturation=np.inf)
    res = HARD_TRACK.resolution
    if 'narrow' in kinds:
        assert HARD_TRACK.narrow_gap - 2 * res <= 2 * clearance.min() <= HARD_TRACK.narrow_gap + res
    else:
        assert 2 * clearance.min() >= HARD_TRACK.min_width - 2 * res
