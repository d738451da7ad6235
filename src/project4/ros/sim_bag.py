"""A simulated drive read back from a ROS 1 bag: the real nodes' scans with the simulator's ground truth.

The bag holds /scan (sensor_msgs/LaserScan), /ground_truth/odom (nav_msgs/Odometry) and, optionally, the
odometry node's /odom, as test/rostest/amcl_recovery.test records them with `bag:=FILE`. The offline tools
(tools/alias_evidence, tools/eval_localization) use it to replay a place the real nodes met.
"""
import json
from typing import List, NamedTuple, Optional, Tuple

import numpy as np
import rosbag

from project4.geometry import wrap_angle
from project4.ros.conversions import quaternion_to_yaw

SCAN_TOPIC = '/scan'
TRUTH_TOPIC = '/ground_truth/odom'
ODOM_TOPIC = '/odom'
TELEPORT_SPEED = 20.0   # [m/s] between consecutive ground-truth poses: the simulator teleported the car


class SimDrive(NamedTuple):
    """stamps (n,) [s]; path (n, 3) true base_link poses in the map frame at the stamps; scans: per stamp
    (ranges (B,) [m], angle_min [rad], angle_increment [rad], range_min [m], range_max [m]); odom (n, 3)
    the odometry node's base_link poses in its odom frame at the stamps (None: the bag has no /odom)."""
    stamps: np.ndarray
    path: np.ndarray
    scans: List[Tuple[np.ndarray, float, float, float, float]]
    odom: Optional[np.ndarray]


def read_global_at(results_file):
    """(x, y) [m, map frame] where amcl_recovery_check.py called global_localization (`global_at` of its
    results JSON). Raises ValueError when the file is missing or holds no such pose."""
    try:
        with open(results_file, 'r', encoding='utf-8') as f:
            return tuple(float(v) for v in json.load(f)['global_at'][:2])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ValueError(f'{results_file}: no global_at from the check node ({e})') from e


def read_sim_drive(bag_file, start_xy, travel):
    """The scans from the car's first pass at start_xy (x, y) [m, map frame] on, for `travel` metres or until
    the car is teleported (/simulator/teleport: ground truth moving faster than TELEPORT_SPEED).

    Raises ValueError when the bag lacks either topic or the car never comes within 0.5 m of start_xy.
    """
    poses = {TRUTH_TOPIC: ([], []), ODOM_TOPIC: ([], [])}
    scans = []
    with rosbag.Bag(bag_file) as bag:
        for topic, msg, _ in bag.read_messages(topics=[SCAN_TOPIC, TRUTH_TOPIC, ODOM_TOPIC]):
            t = msg.header.stamp.to_sec()
            if topic == SCAN_TOPIC:
                scans.append((t, (np.array(msg.ranges, dtype=float), msg.angle_min, msg.angle_increment,
                                  msg.range_min, msg.range_max)))
            else:
                p = msg.pose.pose.position
                poses[topic][0].append(t)
                poses[topic][1].append((p.x, p.y, quaternion_to_yaw(msg.pose.pose.orientation)))
    gt_t, gt_p = poses[TRUTH_TOPIC]
    if not scans or len(gt_t) < 2:
        raise ValueError(f'{bag_file}: needs {SCAN_TOPIC} and {TRUTH_TOPIC} (got {len(scans)} scans, '
                         f'{len(gt_t)} ground-truth poses)')
    gt_t, gt_p = _sorted_unwrapped(gt_t, gt_p)
    near = np.hypot(gt_p[:, 0] - start_xy[0], gt_p[:, 1] - start_xy[1])
    if near.min() > 0.5:
        raise ValueError(f'{bag_file}: the car never passes within 0.5 m of {tuple(start_xy)} '
                         f'(closest {near.min():.2f} m)')
    # the first pass (a kidnap may bring the car back later): from the first sample near it, downhill
    k = int(np.flatnonzero(near <= near.min() + 0.05)[0])
    while k + 1 < len(near) and near[k + 1] < near[k]:
        k += 1
    # the drive ends where the car was teleported (the kidnap): ground truth jumps there
    speed = np.hypot(*np.diff(gt_p[k:, :2], axis=0).T) / np.maximum(np.diff(gt_t[k:]), 1e-9)
    jumps = np.flatnonzero(speed > TELEPORT_SPEED)
    end = gt_t[k + jumps[0]] if jumps.size else gt_t[-1]
    scans = sorted((s for s in scans if gt_t[k] <= s[0] <= end), key=lambda s: s[0])
    stamps = np.array([s[0] for s in scans])
    path = _interpolate(stamps, gt_t, gt_p)
    odom = None
    if len(poses[ODOM_TOPIC][0]) >= 2:
        odom = _interpolate(stamps, *_sorted_unwrapped(*poses[ODOM_TOPIC]))
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    n = int(np.searchsorted(along, travel)) + 1
    return SimDrive(stamps[:n], path[:n], [s[1] for s in scans[:n]], None if odom is None else odom[:n])


def _sorted_unwrapped(stamps, poses):
    """(stamps (m,), poses (m, 3)) in time order, yaw unwrapped (continuous) for interpolation."""
    order = np.argsort(stamps, kind='stable')
    t, p = np.asarray(stamps, dtype=float)[order], np.asarray(poses, dtype=float)[order]
    p[:, 2] = np.unwrap(p[:, 2])
    return t, p


def _interpolate(stamps, t, poses):
    """(n, 3) poses at stamps (n,), linear between the samples (t (m,), unwrapped poses (m, 3))."""
    out = np.stack([np.interp(stamps, t, poses[:, i]) for i in range(3)], axis=1)
    out[:, 2] = wrap_angle(out[:, 2])
    return out
