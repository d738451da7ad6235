"""Messages serialized and deserialized from numpy arrays, without a Python object per element.

- `ParticleCloud`: a geometry_msgs/PoseArray whose poses are an (N, 3) array of planar poses (x, y, theta);
  its serialize() writes the PoseArray wire format (ROS 1 serialization: little-endian, a uint32 length
  before every array and string) straight from the array, byte for byte what PoseArray.serialize writes for
  the same poses built with conversions.array_to_pose (z = 0, orientation (0, 0, sin(theta/2),
  cos(theta/2))). rospy publishes it like any PoseArray (same type, md5sum and connection header).
- `NumpyLaserScan`: sensor_msgs/LaserScan whose ranges and intensities are float32 arrays over the message's
  bytes (np.frombuffer) instead of tuples of Python floats: the values rospy.numpy_msg(LaserScan) reads, without
  genpy's default construction of the message and its header before reading.
- `PlanarPoseWithCovariance`: a geometry_msgs/PoseWithCovarianceStamped from a planar pose (3,) and its
  (x, y, yaw) covariance (3, 3), serialized as PoseWithCovarianceStamped.serialize writes the message that
  conversions.array_to_pose and covariance_3x3_to_6x6 build.
- `PlanarTransforms`: a tf2_msgs/TFMessage of planar transforms (x, y, yaw), serialized as TFMessage.serialize
  writes the conversions.array_to_transform messages.
- `PlanarOdometry`: a nav_msgs/Odometry of a planar pose and twist with their 36-value covariances, serialized as
  Odometry.serialize writes the message built with conversions.array_to_pose.
- `GridMessage`: a nav_msgs/OccupancyGrid whose cells are an int8 array, written with one tobytes() instead of
  genpy's struct.pack of a list (a 1000 x 1000 map is a million Python ints).
- `PlanarPath`: a nav_msgs/Path of planar poses (K, 3) and their stamps (K,) [s], serialized as Path.serialize
  writes the PoseStamped list built with rospy.Time.from_sec and conversions.array_to_pose.
- `WeightArray`: a std_msgs/Float32MultiArray of values (N,) with an empty layout, serialized as
  Float32MultiArray.serialize writes Float32MultiArray(data=values).
- `LazyTFMessage`: a tf2_msgs/TFMessage whose deserialization waits until `transforms` is read, so that a
  listener can drop the messages it does not want (its own broadcasts) unread; `read_tf_message` reads its
  bytes into plain tuples, without a Python object per field.
"""
import io
import struct

import genpy
import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float32MultiArray, Header
from tf2_msgs.msg import TFMessage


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
        # (no genpy default construction: the header is built from its fields, `poses` is unused)
        self.header = _header(frame_id, stamp)
        self.poses = []
        self.particles = np.zeros((0, 3)) if particles is None else np.array(particles, dtype=np.float64)

    def serialize(self, buff):
        h = self.header
        buff.write(_HEADER.pack(h.seq, h.stamp.secs, h.stamp.nsecs))
        frame = h.frame_id.encode('utf-8')
        buff.write(_UINT32.pack(len(frame)))
        buff.write(frame)
        buff.write(_UINT32.pack(len(self.particles)))
        buff.write(poses_wire_bytes(self.particles))


_SCAN_HEAD = struct.Struct('<4I')     # header seq, stamp secs, nsecs, frame_id length
_SCAN_FIELDS = struct.Struct('<7f')   # angle_min, angle_max, angle_increment, time_increment, scan_time,
#                                       range_min, range_max


class NumpyLaserScan(LaserScan):
    """sensor_msgs/LaserScan (same type and md5sum) with float32 arrays `ranges` and `intensities` (read-only views
    of the received bytes), for subscribing."""
    __slots__ = ()

    def __init__(self):   # (no genpy default construction: deserialize sets every field)
        pass

    def deserialize(self, str):   # noqa: A002 (genpy's argument name)
        try:
            seq, secs, nsecs, length = _SCAN_HEAD.unpack_from(str, 0)
            pos = 16
            stamp = genpy.Time()
            stamp.secs, stamp.nsecs = secs, nsecs
            self.header = Header(seq, stamp, bytes(str[pos:pos + length]).decode('utf-8', 'rosmsg'))
            pos += length
            (self.angle_min, self.angle_max, self.angle_increment, self.time_increment, self.scan_time,
             self.range_min, self.range_max) = _SCAN_FIELDS.unpack_from(str, pos)
            pos += 28
            (n,) = _UINT32.unpack_from(str, pos)
            self.ranges = np.frombuffer(str, dtype='<f4', count=n, offset=pos + 4)
            pos += 4 + 4 * n
            (n,) = _UINT32.unpack_from(str, pos)
            self.intensities = np.frombuffer(str, dtype='<f4', count=n, offset=pos + 4)
            return self
        except (struct.error, ValueError, UnicodeDecodeError) as e:   # short bytes (frombuffer: ValueError)
            raise genpy.DeserializationError(e) from e


def _header(frame_id, stamp):
    """std_msgs/Header(seq 0, stamp (zero if None), frame_id), from its fields (cheaper than a default one)."""
    return Header(0, genpy.Time() if stamp is None else stamp, frame_id)


def _write_header(buff, seq, stamp, frame_id):
    buff.write(_HEADER.pack(seq, stamp.secs, stamp.nsecs))
    frame = frame_id.encode('utf-8')
    buff.write(_UINT32.pack(len(frame)))
    buff.write(frame)


def _planar_pose_values(xyt):
    """The 7 float64 of a geometry_msgs/Pose of (x, y, yaw), as conversions.array_to_pose sets them."""
    half = float(xyt[2]) / 2.0
    return (float(xyt[0]), float(xyt[1]), 0.0, 0.0, 0.0, float(np.sin(half)), float(np.cos(half)))


_POSE7 = struct.Struct('<7d')


class PlanarPoseWithCovariance(PoseWithCovarianceStamped):
    """geometry_msgs/PoseWithCovarianceStamped of a planar pose: `PlanarPoseWithCovariance(pose (3,) [m, m, rad],
    cov (3, 3) of (x, y, yaw), frame_id, stamp)`, for publishing (its `pose` field stays the default)."""
    __slots__ = ('planar_pose', 'planar_cov')

    def __init__(self, pose=(0.0, 0.0, 0.0), cov=None, frame_id='', stamp=None):
        # (no genpy default construction: `pose` is unused)
        self.header = _header(frame_id, stamp)
        self.pose = None
        self.planar_pose = tuple(float(v) for v in pose)
        full = np.zeros(36)
        if cov is not None:
            full[_PLANAR_FLAT] = np.asarray(cov, dtype=np.float64).ravel()   # as conversions.covariance_3x3_to_6x6
        self.planar_cov = full

    def serialize(self, buff):
        h = self.header
        _write_header(buff, h.seq, h.stamp, h.frame_id)
        buff.write(_POSE7.pack(*_planar_pose_values(self.planar_pose)))
        buff.write(self.planar_cov.astype('<f8').tobytes())


# the (x, y, yaw) rows and columns (0, 1, 5) of a row-major 6x6 covariance
_PLANAR_FLAT = np.array([6 * i + j for i in (0, 1, 5) for j in (0, 1, 5)])


class PlanarTransforms(TFMessage):
    """tf2_msgs/TFMessage of planar transforms: `PlanarTransforms([(xyt (3,), parent, child, stamp), ...])`, each
    the child frame's pose (x [m], y [m], yaw [rad]) in the parent frame at stamp; for publishing."""
    __slots__ = ('planar',)

    def __init__(self, transforms=()):
        self.transforms = []       # (unused: serialize() writes `planar`)
        self.planar = [(tuple(float(v) for v in xyt), parent, child, stamp) for xyt, parent, child, stamp in transforms]

    def serialize(self, buff):
        buff.write(_UINT32.pack(len(self.planar)))
        for xyt, parent, child, stamp in self.planar:
            _write_header(buff, 0, stamp, parent)
            name = child.encode('utf-8')
            buff.write(_UINT32.pack(len(name)))
            buff.write(name)
            buff.write(_POSE7.pack(*_planar_pose_values(xyt)))


class WeightArray(Float32MultiArray):
    """std_msgs/Float32MultiArray of `values` (N,) (float32 on the wire) with an empty layout; for publishing (`data`
    stays empty)."""
    __slots__ = ('values',)

    def __init__(self, values=()):
        self.layout = None
        self.data = []
        self.values = np.asarray(values, dtype='<f4').ravel()

    def serialize(self, buff):
        buff.write(_EMPTY_LAYOUT)
        buff.write(_UINT32.pack(self.values.size))
        buff.write(self.values.tobytes())


_EMPTY_LAYOUT = struct.pack('<2I', 0, 0)    # MultiArrayLayout: no dimensions, data_offset 0


class LazyTFMessage(TFMessage):
    """tf2_msgs/TFMessage (same type and md5sum) whose bytes are parsed only by unpack(): subscribe with it to
    drop unwanted messages (a node's own broadcasts) unread. `transforms` is empty until unpack()."""
    __slots__ = ('_raw',)

    def __init__(self, *args, **kwds):
        super().__init__(*args, **kwds)
        self._raw = None

    def deserialize(self, str):   # noqa: A002 (genpy's argument name)
        self._raw = str
        return self

    def unpack(self):
        """Parse the bytes (once); returns self. Raises genpy.DeserializationError for broken bytes."""
        raw, self._raw = self._raw, None
        if raw is not None:
            TFMessage.deserialize(self, raw)
        return self

    def raw_transforms(self):
        """read_tf_message of the bytes not yet unpacked (None once unpacked or when built in Python)."""
        return None if self._raw is None else read_tf_message(self._raw)


_STAMPED = struct.Struct('<4I')     # header seq, stamp secs, nsecs, frame_id length


def read_tf_message(raw):
    """The transforms of a serialized tf2_msgs/TFMessage, each a tuple (frame_id, child_frame_id, secs, nsecs, x, y,
    z, qx, qy, qz, qw): the values TFMessage.deserialize gives (header.seq left out). Raises
    genpy.DeserializationError for broken bytes."""
    try:
        (n,) = _UINT32.unpack_from(raw, 0)
        pos = 4
        out = []
        for _ in range(n):
            _, secs, nsecs, length = _STAMPED.unpack_from(raw, pos)
            pos += 16
            parent = bytes(raw[pos:pos + length]).decode('utf-8', 'rosmsg')
            pos += length
            (length,) = _UINT32.unpack_from(raw, pos)
            pos += 4
            child = bytes(raw[pos:pos + length]).decode('utf-8', 'rosmsg')
            pos += length
            out.append((parent, child, secs, nsecs) + _POSE7.unpack_from(raw, pos))
            pos += 56
        return out
    except (struct.error, UnicodeDecodeError) as e:
        raise genpy.DeserializationError(e) from e


class GridMessage(OccupancyGrid):
    """nav_msgs/OccupancyGrid with `cells`, an int8 array (rows from the map's bottom, as `data`), instead of the
    `data` list: `GridMessage(header, info, cells)`. serialize() writes what OccupancyGrid.serialize writes for
    data = cells.ravel().tolist(); `data` reads as that list (built on use)."""
    __slots__ = ('cells',)

    def __init__(self, header, info, cells):
        self.header, self.info = header, info
        self.cells = np.ascontiguousarray(cells, dtype=np.int8).ravel()

    @property
    def data(self):
        return self.cells.tolist()

    def serialize(self, buff):
        head = OccupancyGrid(self.header, self.info, [])
        b = io.BytesIO()
        head.serialize(b)
        buff.write(b.getbuffer()[:-4])                 # everything but the empty data's length
        buff.write(_UINT32.pack(self.cells.size))
        buff.write(self.cells.tobytes())


class PlanarPath(Path):
    """nav_msgs/Path of planar poses: `PlanarPath(frame_id, stamp, stamps (K,) [s], poses (K, 3) [m, m, rad])`,
    every PoseStamped in frame_id (seq 0) at its stamp; for publishing (`poses` stays empty)."""
    __slots__ = ('stamps', 'planar')

    def __init__(self, frame_id='', stamp=None, stamps=(), poses=()):
        self.header = _header(frame_id, stamp)
        self.poses = []
        self.stamps = np.asarray(stamps, dtype=np.float64).ravel()
        self.planar = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if len(self.stamps) != len(self.planar):
            raise ValueError(f'{len(self.stamps)} stamps for {len(self.planar)} poses')

    def serialize(self, buff):
        h = self.header
        _write_header(buff, h.seq, h.stamp, h.frame_id)
        k = len(self.planar)
        buff.write(_UINT32.pack(k))
        if k == 0:
            return
        frame = h.frame_id.encode('utf-8')
        rec = np.zeros(k, dtype=np.dtype([('seq', '<u4'), ('secs', '<u4'), ('nsecs', '<u4'), ('len', '<u4'),
                                          ('frame', f'V{len(frame)}'), ('pose', _POSE_DTYPE)]))
        # rospy.Time.from_sec: secs = int(t), nsecs = int((t - secs) * 1e9)
        secs = np.trunc(self.stamps)
        rec['secs'] = secs.astype(np.int64)
        rec['nsecs'] = ((self.stamps - secs) * 1000000000).astype(np.int64)
        rec['len'] = len(frame)
        if frame:
            rec['frame'] = np.frombuffer(frame, dtype=f'V{len(frame)}')[0]
        rec['pose'] = np.frombuffer(poses_wire_bytes(self.planar), dtype=_POSE_DTYPE)
        buff.write(rec.tobytes())


_COV36 = struct.Struct('<36d')
_TWIST6 = struct.Struct('<6d')


class PlanarOdometry(Odometry):
    """nav_msgs/Odometry of a planar pose: `PlanarOdometry(frame_id, child_frame_id, stamp, pose (3,) [m, m, rad],
    pose_cov36 (36 values), twist (3,) (vx [m/s], vy [m/s], wz [rad/s]), twist_cov36 (36 values))`; for
    publishing (`pose` and `twist` stay unset)."""
    __slots__ = ('planar_pose', 'pose_cov36', 'planar_twist', 'twist_cov36')

    def __init__(self, frame_id, child_frame_id, stamp, pose, pose_cov36, twist, twist_cov36):
        self.header = _header(frame_id, stamp)
        self.child_frame_id = child_frame_id
        self.pose = self.twist = None
        self.planar_pose = tuple(float(v) for v in pose)
        self.pose_cov36 = [float(v) for v in pose_cov36]
        self.planar_twist = tuple(float(v) for v in twist)
        self.twist_cov36 = [float(v) for v in twist_cov36]

    def serialize(self, buff):
        h = self.header
        _write_header(buff, h.seq, h.stamp, h.frame_id)
        child = self.child_frame_id.encode('utf-8')
        buff.write(_UINT32.pack(len(child)))
        buff.write(child)
        buff.write(_POSE7.pack(*_planar_pose_values(self.planar_pose)))
        buff.write(_COV36.pack(*self.pose_cov36))
        vx, vy, wz = self.planar_twist
        buff.write(_TWIST6.pack(vx, vy, 0.0, 0.0, 0.0, wz))
        buff.write(_COV36.pack(*self.twist_cov36))
