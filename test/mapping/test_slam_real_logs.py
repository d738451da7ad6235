"""ParticleSlam on short slices of real logs (../shared/data/logs), against each log's reference trajectory.

The references are other systems' corrected trajectories (GMapping's for the CARMEN logs, the g2o
vertices for Killian), not ground truth, so the bounds are loose multiples of what was measured.
"""
import os

import numpy as np
import pytest

from project4.laser_scan import LaserScan
from project4.mapping import trajectory_error as te
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng
from data_paths import SHARED_DATA, missing_reason

LOGS = os.path.join(SHARED_DATA, 'logs')
INTEL = os.path.join(LOGS, 'carmen', 'intel-corrected.log.gz')
FREIBURG_101 = os.path.join(LOGS, 'carmen', 'freiburg-101-corrected.log.gz')
KILLIAN = os.path.join(LOGS, 'mit_killian', 'killian.g2o.zip')
# as tools/slam_offline: the corrected logs hold one scan per GMapping update, so update on every scan
CARMEN_CONFIG = dict(linearUpdate=0.0, angularUpdate=0.0, lskip=0, maxUrange=15.0, iterations=8, srr=0.2, stt=0.4,
                     xmin=-20.0, ymin=-20.0, xmax=20.0, ymax=20.0, particles=15,
                     # the bounds below were measured without the degeneracy test (intel's 60 scans with it: ATE
                     # 0.13-0.28 m over 3 seeds, relative 1 m 0.050 m, where without it 0.106 m and 0.062-0.069 m)
                     degeneracy_min_eigenvalue=0.0)


def run_slam(log, reference, seed=0, **overrides):
    """SLAM over the log -> (slam, estimate (K, 3), reference at the estimate's stamps, odometry there)."""
    config = SlamConfig(**dict(CARMEN_CONFIG, **overrides))
    slam = ParticleSlam(config, log.laser_pose, seeded_rng(seed))
    angles = log.angles
    for k in range(len(log)):
        slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
    _, est = slam.trajectory()
    assert slam.updates == len(log)                # one update per scan (linearUpdate 0): est[k] is at scan k
    return slam, est, reference, log.odom_poses


def errors(est, ref):
    """(ATE rmse, relative 1 m translation mean, relative 1 m rotation mean [rad])."""
    ate, _, _ = te.absolute_error(est, ref)
    r1, r1_th = te.relative_error(est, ref, 1.0)
    return ate.rmse, r1.mean, r1_th.mean


def needs(path):
    return pytest.mark.skipif(not os.path.isfile(path), reason=missing_reason(path))


@needs(INTEL)
def test_intel_first_scans_beat_odometry():
    from project4.datasets.carmen import load_carmen
    c = load_carmen(INTEL, max_scans=60)           # ~200 s of the log, ~25 m of travel
    slam, est, ref, odom = run_slam(c.log, c.reference)
    ate, r1, r1_th = errors(est, ref)
    o_ate, o_r1, o_r1_th = errors(odom, ref)
    print(f'intel 60 scans: SLAM ATE {ate:.3f} r1 {r1:.3f} m {np.degrees(r1_th):.2f} deg; '
          f'odometry ATE {o_ate:.3f} r1 {o_r1:.3f} m {np.degrees(o_r1_th):.2f} deg')
    assert r1 < 0.12 and r1 < o_r1                 # 0.056-0.080 m, 0.52-0.73 of odometry's over 6 seeds
    assert ate < 0.25 and ate < 0.5 * o_ate


@needs(FREIBURG_101)
def test_freiburg_101_first_scans_beat_odometry():
    from project4.datasets.carmen import load_carmen
    c = load_carmen(FREIBURG_101, max_scans=60)
    slam, est, ref, odom = run_slam(c.log, c.reference)
    ate, r1, r1_th = errors(est, ref)
    o_ate, o_r1, o_r1_th = errors(odom, ref)
    print(f'freiburg-101 60 scans: SLAM ATE {ate:.3f} r1 {r1:.3f} m {np.degrees(r1_th):.2f} deg; '
          f'odometry ATE {o_ate:.3f} r1 {o_r1:.3f} m {np.degrees(o_r1_th):.2f} deg')
    assert r1 < 0.07 and r1 < o_r1
    assert ate < 0.25


@needs(KILLIAN)
def test_killian_first_scans_stay_on_the_reference():
    from project4.datasets.killian import load_killian
    k = load_killian(KILLIAN, max_scans=60)        # ~30 m of corridor
    slam, est, ref, odom = run_slam(k.log, k.reference, maxUrange=20.0, srr=0.05, srt=0.05, str_=0.05,
                                    stt=0.1)   # as tools/slam_offline killian
    ate, r1, r1_th = errors(est, ref)
    o_ate, o_r1, _ = errors(odom, ref)
    print(f'killian 60 scans: SLAM ATE {ate:.3f} r1 {r1:.3f} m {np.degrees(r1_th):.2f} deg; '
          f'odometry ATE {o_ate:.3f} r1 {o_r1:.3f} m')
    assert r1 < 0.07 and ate < 0.3
