"""Loop closure on a slice of MIT Killian Court: the first loop (scans 100-289, ~95 m) closes where the reference says.

The reference is the g2o vertices (not ground truth). Settings as tools/slam_offline killian, 5 particles.
How far the loop comes back off before closing depends on the filter's luck (0.1-0.5 m, 1-7 deg between the
closure's two keyframes over seeds and particle counts), so the test asserts what a right closure does: the
two keyframes' relative pose then agrees with the reference, and the trajectory is no worse for it.
"""
import os

import numpy as np
import pytest

from project4.geometry import relative
from project4.mapping import trajectory_error as te
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig

LOGS = os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', '..', '..', 'shared', 'data', 'logs')
KILLIAN = os.path.join(LOGS, 'mit_killian', 'killian.g2o.zip')
# tools/slam_offline's KILLIAN_CONFIG
CONFIG = dict(linearUpdate=0.0, angularUpdate=0.0, lskip=0, maxUrange=20.0, iterations=8, srr=0.05, srt=0.05,
              str_=0.05, stt=0.1, xmin=-20.0, ymin=-20.0, xmax=20.0, ymax=20.0, refine_iterations=2,
              refine_sigma=0.05, refine_huber=1.0, refine_skip=0, refine_all=True, refine_map_normals=False,
              loop_closure=True, particles=5)


@pytest.mark.skipif(not os.path.isfile(KILLIAN), reason=f'shared data not present: {KILLIAN}')
def test_killian_first_loop_closes_and_lowers_the_ate():
    from project4.datasets.killian import load_killian
    k = load_killian(KILLIAN, max_scans=290)
    log = k.log
    first = 100
    slam = ParticleSlam(SlamConfig(**CONFIG), log.laser_pose, np.random.default_rng(1))
    for i in range(first, len(log)):
        slam.process_scan(log.odom_poses[i], log.ranges[i], log.angles, log.range_min, log.range_max, log.times[i])
    ref = k.reference[first:]
    _, est = slam.trajectory()
    assert est.shape == ref.shape                   # one keyframe per scan
    closures = slam.loop.closures
    assert len(closures) >= 1 and slam.map_rebuilds >= 1
    c = closures[0]
    assert c.node - c.anchor > 100                  # a loop, not the last few metres
    # at the closure: the keyframes before and after the optimization, against the reference
    n = c.node + 1
    before, _, _ = te.absolute_error(c.before[:n], ref[:n])
    after_closure = te.absolute_error(est[:n], ref[:n])[0]
    final, _, _ = te.absolute_error(est, ref)
    print(f'killian 100-289: {len(closures)} closures; ATE up to the first closure {before.rmse:.3f} m before, '
          f'{after_closure.rmse:.3f} m now; whole slice {final.rmse:.3f} m (max {final.max:.3f})')
    # the closure's keyframes: relative pose vs the reference's (a 5 m alias or a wrong turn would fail here)
    err = relative(est[c.anchor], est[c.node]) - relative(ref[c.anchor], ref[c.node])
    print(f'  anchor -> node vs the reference: {np.hypot(err[0], err[1]):.3f} m, {np.degrees(err[2]):.2f} deg')
    assert np.hypot(err[0], err[1]) < 0.15 and abs(err[2]) < np.radians(2.0)
    assert after_closure.rmse < before.rmse + 0.02
    assert final.rmse < 0.2
    # the particles follow the corrected keyframe: the filter's pose is the graph's latest node
    assert np.allclose(slam.particles[slam.best][:2], est[-1][:2], atol=0.3)
