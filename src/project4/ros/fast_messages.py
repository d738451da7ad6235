"""Messages serialized and deserialized from numpy arrays, without a Python object per element.

- `ParticleCloud`: a geometry_msgs/PoseArray whose poses are an (N, 3) array of planar poses (x, y, theta);
  its serialize() writes the PoseArray wire format (ROS 1 serialization: little-endian, a uint32 length
  before every array and string) straight from the array, byte for byte what PoseArray.serialize writes for
  the same poses built with conversions.array_to_pose (z = 0, orientation (0, 0, sin(theta/2),
  cos(theta/2))). rospy publishes it like any PoseArray (same type, md5sum and connection header).
- `NumpyLaserScan`: sensor_msgs/LaserScan deserialized by rospy.numpy_msg: ranges and intensities are
  float32 arrays read with np.frombuffer instead of tuples of Python floats.
"""
import struct

import numpy as np
from geometry_msgs.msg import PoseArray
from rospy.numpy_msg import numpy_msg
from sensor_msgs.msg import LaserScan

NumpyLaserScan = numpy_msg(LaserScan)

_HEADER = struct.Struct('<3I')
_UINT32 = struct.Struct('<I')
# a geometry_msgs/Pose on the wire: position x, y, z, orientation x, y, z, w (float64)
_POSE_DTYPE = np.dtype([(name, '<f8') for name in ('px', 'py', 'pz', 'qx', 'qy', 'qz', 'qw')])


def poses_wire_bytes(poses):
    """The serialized geometry_msgs/Pose[] elements (no length prefix) of planar poses (N, 3) [m, m, rad]."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    out = np.zeros(len(poses), dtype=_POSE_DTYPE)
    out['px'], out['py'] = poses[:, 0], poses[:, 1]
    half = poses[:, 2] / 2.0
    out['qz'], out['qw'] = np.sin(half), np.cos(half)
    return out.tobytes()


class ParticleCloud(PoseArray):
    """geometry_msgs/PoseArray of planar poses held as an array: `ParticleCloud(particles, frame_id, stamp)`.

    particles (N, 3) [m, m, rad] are copied. `poses` (the Python list) stays empty; only serialize() knows
    the particles, so the message is for publishing, not for reading back.
    """
    __slots__ = ('particles',)

    def __init__(self, particles=None, frame_id='', stamp=None):
        super().__init__()
        self.header.frame_id = frame_id
        if stamp is not None:
            self.header.stamp = stamp
        self.particles = np.zeros((0, 3)) if particles is None else np.array(particles, dtype=np.float64)

    def serialize(self, buff):
        h = self.header
        buff.write(_HEADER.pack(h.seq, h.stamp.secs, h.stamp.nsecs))
        frame = h.frame_id.encode('utf-8')
        buff.write(_UINT32.pack(len(frame)))
        buff.write(frame)
        buff.write(_UINT32.pack(len(self.particles)))
        buff.write(poses_wire_bytes(self.particles))
