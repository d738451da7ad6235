"""The ground detector on the real RGB-D frames of ../shared/data/rgbd (skipped when absent).

The five slambook2_ch5 frames' floor planes, moved into the world with the given poses, agree within 3 deg
in normal and 5 cm in offset where the floor was seen; the ground covers most of a hand-marked patch of
visible floor in each frame (the TUM frame's too) and little of a patch of furniture or wall.
"""

import numpy as np
import pytest

from project4.datasets.rgbd import load_slambook_frames, load_tum_frame
from project4.evaluation import real_frames as rf
from project4.testing import seeded_rng
from data_paths import RGBD as DATA, require

# (rows, cols) of 640x480 image patches: carpet (or office floor) in view, and something that is not floor
FLOOR_PATCH = {'slambook2_ch5/1': ((350, 450), (60, 180)), 'slambook2_ch5/2': ((380, 460), (330, 450)),
               'slambook2_ch5/3': ((350, 450), (330, 460)), 'slambook2_ch5/4': ((420, 470), (200, 500)),
               'slambook2_ch5/5': ((420, 470), (200, 500)), 'tum_office': ((430, 475), (250, 420))}
OTHER_PATCH = {'slambook2_ch5/1': ((250, 330), (380, 560)),      # the table top
               'slambook2_ch5/2': ((200, 300), (240, 300)),      # the cabinet
               'slambook2_ch5/3': ((250, 400), (40, 200)),       # the cabinet
               'slambook2_ch5/4': ((190, 300), (310, 420)),      # the armchair's back
               'slambook2_ch5/5': ((190, 300), (330, 430)),      # the armchair's back
               'tum_office': ((150, 250), (250, 500))}           # the desk


@pytest.fixture(scope='module')
def detections():
    require(DATA)
    frames = load_slambook_frames(DATA) + [load_tum_frame(DATA)]
    rng = seeded_rng(31)
    config = rf.real_frame_config()
    return frames, [rf.detect_frame(f, config, rng) for f in frames]


def test_every_frame_has_a_fitted_floor(detections):
    frames, results = detections
    for frame, res in zip(frames, results):
        assert res is not None and res.status == '', frame.name
        assert 1.0 < res.height < 2.0, frame.name          # a hand-held camera above a room's floor


def test_world_floor_planes_agree(detections):
    frames, results = detections
    posed = [(f, r) for f, r in zip(frames, results) if f.pose is not None]
    assert len(posed) == 5
    planes = [rf.world_plane(r.plane, f.pose) for f, r in posed]
    ground = [rf.to_world(r.points[r.mask], f.pose) for f, r in posed]
    for pair in rf.pair_agreements(planes, ground):
        assert pair.angle_deg < 3.0, pair
        assert pair.offset_floor < 0.05, pair


@pytest.mark.parametrize('patches, low, high', [(FLOOR_PATCH, 0.8, 1.0), (OTHER_PATCH, 0.0, 0.05)])
def test_ground_share_in_marked_patches(detections, patches, low, high):
    frames, results = detections
    for frame, res in zip(frames, results):
        (r0, r1), (c0, c1) = patches[frame.name]
        valid = np.isfinite(frame.depth[r0:r1, c0:c1])
        share = res.mask[r0:r1, c0:c1][valid].mean()
        assert low <= share <= high, (frame.name, share)
