"""Wall merging and exact ray casting against analytic distances."""
import math
import os

import numpy as np
import pytest

from project4.maps import OCCUPIED, UNKNOWN, OccupancyMap, load_map
from project4.sim.lidar import Lidar, LidarModel, RayCaster, cast_rays, scan_angles
from project4.sim.walls import WallGeometry, boundary_segments, merge_rectangles, wall_mask
from project4.testing import seeded_rng
from data_paths import COURSE_MAP



def room_map(yaw=0.0, origin_xy=(0.0, 0.0)):
    """10 m x 8 m room (res 0.1) with 1-cell walls: free interior x in [0.1, 9.9], y in [0.1, 7.9] (map
    frame), plus an occupied box covering x in [6, 7), y in [3, 4) and one unknown cell at (2.0, 6.0)."""
    data = np.zeros((80, 100), dtype=np.int8)
    data[0, :] = data[-1, :] = OCCUPIED
    data[:, 0] = data[:, -1] = OCCUPIED
    data[30:40, 60:70] = OCCUPIED
    data[60, 20] = UNKNOWN
    return OccupancyMap(data, 0.1, (origin_xy[0], origin_xy[1], yaw))


def room_distance(ox, oy, angle):
    """Analytic distance from (ox, oy) along `angle` to the room walls and the box of `room_map`."""
    c, s = math.cos(angle), math.sin(angle)
    best = math.inf
    for lo, hi, fixed, axis in ((0.1, 9.9, 0.1, 1), (0.1, 9.9, 7.9, 1), (0.1, 7.9, 0.1, 0), (0.1, 7.9, 9.9, 0),
                                (6.0, 7.0, 3.0, 1), (6.0, 7.0, 4.0, 1), (3.0, 4.0, 6.0, 0), (3.0, 4.0, 7.0, 0),
                                (2.0, 2.1, 6.0, 1), (2.0, 2.1, 6.1, 1), (6.0, 6.1, 2.0, 0), (6.0, 6.1, 2.1, 0)):
        d = s if axis == 1 else c
        o = oy if axis == 1 else ox
        if abs(d) < 1e-12:
            continue
        t = (fixed - o) / d
        if t <= 0:
            continue
        along = (ox + t * c) if axis == 1 else (oy + t * s)
        if lo - 1e-9 <= along <= hi + 1e-9:
            best = min(best, t)
    return best


def test_rectangles_cover_exactly_the_wall_cells():
    rng = seeded_rng(3)
    for mask in (rng.random((40, 55)) < 0.3, wall_mask(room_map())):
        rects = merge_rectangles(mask)
        cover = np.zeros(mask.shape, dtype=int)
        for i0, j0, i1, j1 in rects:
            assert i1 > i0 and j1 > j0
            cover[j0:j1, i0:i1] += 1
        assert np.array_equal(cover, mask.astype(int))  # covers every wall cell once and nothing else


def test_course_map_walls_are_few_shapes():
    m = load_map(COURSE_MAP)
    walls = WallGeometry.from_map(m)
    cells = int((~m.free).sum())
    assert cells > 40000
    assert len(walls.rects) < 300
    assert walls.seg_a.shape[0] < 1000
    cover = np.zeros(m.data.shape, dtype=int)
    for i0, j0, i1, j1 in walls.rects:
        cover[j0:j1, i0:i1] += 1
    assert np.array_equal(cover, (~m.free).astype(int))  # unknown cells are walls too


def test_boundary_length_equals_wall_free_edges():
    rng = seeded_rng(4)
    mask = rng.random((30, 20)) < 0.4
    a, b, n = boundary_segments(mask, outside_is_wall=True)
    p = np.pad(mask, 1, constant_values=True)
    edges = (p[1:, 1:-1] != p[:-1, 1:-1]).sum() + (p[1:-1, 1:] != p[1:-1, :-1]).sum()
    assert np.isclose(np.abs(b - a).sum(), edges)
    # every normal points from a wall cell into a free cell
    mid = (a + b) / 2.0
    free_side = np.floor(mid + 0.5 * n).astype(int)
    wall_side = np.floor(mid - 0.5 * n).astype(int)
    assert not p[free_side[:, 1] + 1, free_side[:, 0] + 1].any()
    assert p[wall_side[:, 1] + 1, wall_side[:, 0] + 1].all()


@pytest.mark.parametrize('origin', [(3.0, 4.0), (8.5, 1.2), (5.05, 3.5), (2.05, 6.55)])
def test_fan_matches_analytic_distances(origin):
    caster = RayCaster.from_map(room_map())
    angles = scan_angles(1081, -math.pi * 0.75, math.pi * 0.75) + 0.37
    got = caster.cast_rays(origin, angles, 20.0)
    want = np.array([room_distance(origin[0], origin[1], a) for a in angles])
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_arbitrary_angles_and_full_circle():
    caster = RayCaster.from_map(room_map())
    rng = seeded_rng(5)
    angles = rng.uniform(-4.0, 4.0, 300)  # unordered: the general path
    got = caster.cast_rays((3.0, 4.0), angles, 20.0)
    np.testing.assert_allclose(got, [room_distance(3.0, 4.0, a) for a in angles], atol=1e-9)
    full = np.linspace(-math.pi, math.pi, 721)[:-1] + 1.0  # 360 degree fan: spans wrap around
    got = caster.cast_rays((6.5, 2.0), full, 20.0)
    np.testing.assert_allclose(got, [room_distance(6.5, 2.0, a) for a in full], atol=1e-9)
    descending = full[::-1]
    two_turns = caster.cast_fan((6.5, 2.0), full[0], 2 * math.pi / 720, 1440, 20.0)
    np.testing.assert_allclose(two_turns, np.tile([room_distance(6.5, 2.0, a) for a in full], 2), atol=1e-9)
    np.testing.assert_allclose(caster.cast_rays((6.5, 2.0), descending, 20.0), got[::-1], atol=1e-9)


def test_known_rays_corners_and_max_range():
    caster = RayCaster.from_map(room_map())
    o = (3.0, 5.0)
    angles = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])
    np.testing.assert_allclose(caster.cast_rays(o, angles, 20.0), [6.9, 2.9, 2.9, 4.9], atol=1e-12)
    # exactly into the room corner (9.9, 7.9)
    corner = math.atan2(7.9 - 5.0, 9.9 - 3.0)
    assert caster.cast_rays(o, [corner], 20.0)[0] == pytest.approx(math.hypot(6.9, 2.9), abs=1e-9)
    # exactly at the box's lower-left corner (6, 3): hits it there
    box_corner = math.atan2(3.0 - 5.0, 6.0 - 3.0)
    assert caster.cast_rays(o, [box_corner], 20.0)[0] == pytest.approx(math.hypot(3.0, 2.0), abs=1e-9)
    # beyond max range: inf
    out = caster.cast_rays(o, angles, 4.0)
    assert np.isinf(out[0]) and np.isinf(out[3]) and out[1] == pytest.approx(2.9)


def test_origin_inside_a_wall_or_outside_the_map_gives_zero():
    caster = RayCaster.from_map(room_map())
    angles = scan_angles(11, -1.0, 1.0)
    assert np.array_equal(caster.cast_rays((0.05, 4.0), angles, 10.0), np.zeros(11))
    assert np.array_equal(caster.cast_rays((6.5, 3.5), angles, 10.0), np.zeros(11))  # in the box
    assert np.array_equal(caster.cast_rays((-3.0, 4.0), angles, 10.0), np.zeros(11))
    assert np.array_equal(caster.cast_rays((2.05, 6.05), angles, 10.0), np.zeros(11))  # unknown cell


def test_rotated_map_gives_the_same_scan():
    yaw, shift = 0.4, np.array([2.0, -1.0])
    c, s = math.cos(yaw), math.sin(yaw)
    o_map = np.array([3.0, 4.013])  # not on the line of a box face (grazing rays are ambiguous)
    o_world = shift + np.array([c * o_map[0] - s * o_map[1], s * o_map[0] + c * o_map[1]])
    angles = scan_angles(541, -2.0, 2.0)
    want = RayCaster.from_map(room_map()).cast_rays(o_map, angles, 20.0)
    got = cast_rays(room_map(yaw, shift), o_world, angles + yaw, 20.0)
    np.testing.assert_allclose(got, want, atol=1e-9)


def _brute_force_ranges(caster, ox, oy, angles):
    """Every ray against every wall segment (the caster's public segment arrays): the nearest t >= 0 with
    the crossing inside the segment."""
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    rax, ray = caster.ax - ox, caster.ay - oy
    denom = c * caster.dy - s * caster.dx
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (rax * caster.dy - ray * caster.dx) / denom
        u = (rax * s - ray * c) / denom
    return np.where((t >= 0) & (u >= -1e-12) & (u <= 1 + 1e-12), t, np.inf).min(axis=1)


def test_course_map_fan_matches_brute_force():
    m = load_map(COURSE_MAP)
    caster = RayCaster.from_map(m)
    walls = WallGeometry.from_map(m)
    rng = seeded_rng(6)
    angles = scan_angles(1081, -2.356194, 2.356194)
    tested = 0
    while tested < 20:
        x, y, th = rng.uniform(-4.5, 4.5), rng.uniform(-13.5, 13.5), rng.uniform(-math.pi, math.pi)
        if walls.is_wall(x, y):
            continue
        tested += 1
        fan = caster.cast_rays((x, y), th + angles, 10.0)
        brute = _brute_force_ranges(caster, x, y, th + angles)
        brute[brute > 10.0] = np.inf
        np.testing.assert_allclose(fan, brute, atol=1e-9)


def test_lidar_noise_and_dropout_statistics():
    caster = RayCaster.from_map(room_map())
    model = LidarModel(num_beams=1081, range_noise_std=0.02, dropout_probability=0.1, range_max=20.0)
    lidar = Lidar(caster, model)
    pose = (3.0, 4.0, 0.3)
    ideal = lidar.ideal_scan(pose)
    scans = np.array([lidar.scan(pose, seeded_rng(7 + k)) for k in range(20)])
    assert scans.dtype == np.float32 and scans.shape == (20, 1081)
    dropped = np.isinf(scans)
    assert dropped.mean() == pytest.approx(0.1, abs=0.01)
    err = (scans - ideal)[~dropped]
    assert abs(err.mean()) < 0.001
    assert err.std() == pytest.approx(0.02, rel=0.05)
    a = lidar.scan(pose, seeded_rng(1))
    b = lidar.scan(pose, seeded_rng(1))
    assert np.array_equal(a, b)


def test_cast_scans_matches_single_casts():
    caster = RayCaster.from_map(room_map())
    poses = np.array([[3.0, 4.0, 0.2], [8.0, 6.0, -2.0]])
    angles = scan_angles(181, -1.5, 1.5)
    many = caster.cast_scans(poses, angles, 20.0)
    assert many.shape == (2, 181)
    for k, (x, y, th) in enumerate(poses):
        np.testing.assert_array_equal(many[k], caster.cast_rays((x, y), th + angles, 20.0))
