"""Wall agreement of a SLAM map with the true map, as is and after the best small rigid fit."""
import dataclasses

import numpy as np

from project4.maps.course_track import course_map
from project4.mapping.map_agreement import aligned_wall_agreement, visible_walls, wall_agreement


def walls_only(true):
    """A SLAM-like map of the true map: its visible wall cells occupied, everything else free."""
    return dataclasses.replace(true, data=np.where(visible_walls(true), 100, 0).astype(np.int8))


def test_a_rigidly_moved_map_agrees_after_the_fit_and_the_fit_is_the_move():
    true = course_map()
    x, y, _ = true.origin
    moved = dataclasses.replace(walls_only(true), origin=(x + 0.2, y - 0.1, 0.0))   # its frame 0.2 / -0.1 m off
    plain = wall_agreement(moved, true, 1)
    assert plain.found < 0.5 and plain.precise < 0.8
    agree, (dx, dy, dth) = aligned_wall_agreement(moved, true, 1)
    assert agree.found > 0.99 and agree.precise > 0.99
    assert abs(dx + 0.2) <= 0.03 and abs(dy - 0.1) <= 0.03 and abs(dth) < 0.002
    same, t = aligned_wall_agreement(walls_only(true), true, 1)
    assert same.found == 1.0 and same.precise == 1.0 and np.allclose(t, 0.0)


def test_a_squeezed_map_does_not_fit():
    true = course_map()
    squeezed = dataclasses.replace(walls_only(true), resolution=true.resolution * 0.97)   # 3 % short: 0.8 m in y
    agree, _ = aligned_wall_agreement(squeezed, true, 1)
    assert min(agree.found, agree.precise) < 0.8
