"""Follow-the-gap drives the course loop by itself (kinematic bicycle, exact simulated lidar); LapCounter."""
import numpy as np
import pytest

from project4.control.follow_the_gap import FollowTheGapConfig, LapCounter, follow_the_gap
from project4.geometry import compose
from project4.maps.course_track import COURSE_START, course_map
from project4.sim.lidar import Lidar, LidarModel, RayCaster
from project4.testing import seeded_rng


def test_steers_toward_the_open_side():
    a = np.linspace(-2.3, 2.3, 461)
    r = np.where(a > 0.3, 8.0, 1.0)             # open to the left
    steering, speed = follow_the_gap(r, a, FollowTheGapConfig())
    assert steering > 0.1 and speed > 0
    assert follow_the_gap(np.full(461, np.nan), a, FollowTheGapConfig()) == (0.0, 0.0)
    with pytest.raises(ValueError):
        follow_the_gap(r[:-1], a, FollowTheGapConfig())


def test_drives_a_lap_of_the_course_without_touching_a_wall():
    world = course_map()
    lidar = Lidar(RayCaster.from_map(world), LidarModel(num_beams=541))
    cfg = FollowTheGapConfig()
    laps = LapCounter(cfg.lap_min_distance, cfg.lap_radius)
    pose = np.array(COURSE_START, dtype=float)
    rng = seeded_rng(0)
    dt, wheelbase = 0.025, 0.325
    for k in range(2400):                       # 60 s
        steering, speed = follow_the_gap(lidar.scan(compose(pose, [0.265, 0.0, 0.0]), rng), lidar.model.angles, cfg)
        pose = pose + [speed * dt * np.cos(pose[2]), speed * dt * np.sin(pose[2]), speed * dt * np.tan(steering) / wheelbase]
        i, j = world.world_to_cell(pose[0], pose[1])
        assert not world.occupied[j, i], f'hit a wall at {pose}'
        if laps.update(pose):
            break
    assert laps.laps == 1 and 25.0 < k * dt < 50.0


def test_lap_counter_needs_distance_first():
    c = LapCounter(10.0, 1.0)
    assert not c.update([0, 0, 0]) and not c.update([0.5, 0, 0])     # near the start, but no travel yet
    for x in np.linspace(0.5, 6, 20):
        c.update([x, 0, 0])
    assert c.update([0.3, 0.2, 0]) and c.laps == 1
