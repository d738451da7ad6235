"""Loop closure on a slice of MIT Killian Court: the first loop (scans 100-289, ~95 m) and what a closure does.

The reference is the g2o vertices (not ground truth). Settings as tools/slam_offline killian, 5 particles.
Whether the filter comes back close enough to close the loop depends on its luck (it closed in 4 of 6 seeds;
0.1-0.5 m, 1-7 deg off between the closure's two keyframes over seeds and particle counts), so the test asserts
what holds for every run: each closure it makes is right (the two keyframes' relative pose agrees with the
reference, and the trajectory is no worse for it), and the whole slice stays near the reference. How often
loops close is measured by the SLAM benchmark (`make eval`), not here.
"""
import os

import numpy as np
import pytest

from project4.geometry import relative
from project4.laser_scan import LaserScan
from project4.mapping import trajectory_error as te
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng
from data_paths import SHARED_DATA, missing_reason

LOGS = os.path.join(SHARED_DATA, 'logs')
KILLIAN = os.path.join(LOGS, 'mit_killian', 'killian.g2o.zip')
# tools/slam_offline's KILLIAN_CONFIG
CONFIG = dict(linearUpdate=0.0, angularUpdate=0.0, lskip=0, maxUrange=20.0, iterations=8, srr=0.05, srt=0.05,
              str_=0.05, stt=0.1, xmin=-20.0, ymin=-20.0, xmax=20.0, ymax=20.0, refine_iterations=2,
              refine_sigma=0.05, refine_huber=1.0, refine_skip=0, refine_all=True, refine_map_normals=False,
              loop_closure=True, particles=5)


@pytest.mark.skipif(not os.path.isfile(KILLIAN), reason=missing_reason(KILLIAN))
@pytest.mark.parametrize('seed', [1, 2])
def test_killian_first_loop_closures_are_right_and_the_slice_stays_near_the_reference(seed):
    from project4.datasets.killian import load_killian
    k = load_killian(KILLIAN, max_scans=290)
    log = k.log
    first = 100
    slam = ParticleSlam(SlamConfig(**CONFIG), log.laser_pose, seeded_rng(seed))
    for i in range(first, len(log)):
        slam.process_scan(log.odom_poses[i], LaserScan.of_log(log, i))
    ref = k.reference[first:]
    _, est = slam.trajectory()
    assert est.shape == ref.shape                   # one keyframe per scan
    final, _, _ = te.absolute_error(est, ref)
    closures = slam.loop.closures
    print(f'killian 100-289, seed {seed}: {len(closures)} closures; whole slice ATE {final.rmse:.3f} m '
          f'(max {final.max:.3f})')
    assert final.rmse < 0.3                         # 0.12-0.21 m over 7 seeds
    assert slam.map_rebuilds == len(closures)
    for c in closures:
        assert c.node - c.anchor > 100              # a loop, not the last few metres
        # at the closure: the keyframes before and after the optimization, against the reference
        n = c.node + 1
        before, _, _ = te.absolute_error(c.before[:n], ref[:n])
        after_closure = te.absolute_error(est[:n], ref[:n])[0]
        # the closure's keyframes: relative pose vs the reference's (a 5 m alias or a wrong turn would fail here)
        err = relative(est[c.anchor], est[c.node]) - relative(ref[c.anchor], ref[c.node])
        print(f'  closure {c.anchor} -> {c.node}: {np.hypot(err[0], err[1]):.3f} m, {np.degrees(err[2]):.2f} deg '
              f'against the reference; ATE to it {before.rmse:.3f} m before, {after_closure.rmse:.3f} m after')
        assert np.hypot(err[0], err[1]) < 0.25 and abs(err[2]) < np.radians(3.0)   # 0.07-0.13 m, 0.3-1.2 deg
        assert after_closure.rmse < before.rmse + 0.05       # up to +0.025 m; a wrong closure: metres
    if closures:
        # the particles follow the corrected keyframe: the filter's pose is the graph's latest node
        assert np.allclose(slam.particles[slam.best][:2], est[-1][:2], atol=0.3)
