"""Camera messages <-> numpy: sensor_msgs/Image (what cv_bridge does, for the encodings the project uses:
32FC1 depth [m], 16UC1 depth [mm], rgb8, bgr8, mono8), CameraInfo <-> `PinholeCamera`, and 3-D transforms
(4x4 matrices <-> geometry_msgs/Transform)."""
import numpy as np
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import CameraInfo, Image

from project4.perception.pinhole import PinholeCamera

# encoding -> (numpy dtype, channels)
ENCODINGS = {'32FC1': (np.float32, 1), '16UC1': (np.uint16, 1), 'mono8': (np.uint8, 1), '8UC1': (np.uint8, 1),
             'rgb8': (np.uint8, 3), 'bgr8': (np.uint8, 3)}


def array_to_image(array, encoding, stamp=None, frame_id='', msg=None):
    """A sensor_msgs/Image of `array` ((H, W) or (H, W, 3), of the encoding's dtype), little-endian.

    msg: an Image to refill (its other fields kept), else a new one."""
    dtype, channels = ENCODINGS[encoding]
    array = np.ascontiguousarray(array, dtype=dtype)
    if array.ndim != (2 if channels == 1 else 3) or (channels > 1 and array.shape[2] != channels):
        raise ValueError(f'{encoding} image needs shape (H, W{", %d" % channels if channels > 1 else ""}), '
                         f'got {array.shape}')
    msg = Image() if msg is None else msg
    if stamp is not None:
        msg.header.stamp = stamp
    if frame_id:
        msg.header.frame_id = frame_id
    msg.height, msg.width = array.shape[0], array.shape[1]
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = array.shape[1] * channels * array.itemsize
    msg.data = array.astype(array.dtype.newbyteorder('<'), copy=False).tobytes()
    return msg


def image_to_array(msg):
    """The pixels of a sensor_msgs/Image as a read-only (H, W) or (H, W, 3) array of the encoding's dtype
    (rows padded to `step` are cut). ValueError for an unknown encoding or a data size that does not fit."""
    if msg.encoding not in ENCODINGS:
        raise ValueError(f'image encoding {msg.encoding!r} not supported (one of {", ".join(ENCODINGS)})')
    dtype, channels = ENCODINGS[msg.encoding]
    dtype = np.dtype(dtype).newbyteorder('>' if msg.is_bigendian else '<')
    row = msg.width * channels * dtype.itemsize
    if msg.height < 1 or msg.width < 1 or msg.step < row or len(msg.data) < msg.step * msg.height:
        raise ValueError(f'{msg.encoding} image {msg.width}x{msg.height} (step {msg.step}) does not fit its '
                         f'{len(msg.data)} data bytes')
    raw = np.frombuffer(msg.data, np.uint8, msg.step * msg.height).reshape(msg.height, msg.step)[:, :row]
    out = np.ascontiguousarray(raw).view(dtype)
    out = out.reshape(msg.height, msg.width) if channels == 1 else out.reshape(msg.height, msg.width, channels)
    if dtype.byteorder == '>':
        out = out.astype(dtype.newbyteorder('='))
    return out


def depth_image_metres(msg):
    """(H, W) float32 depth [m] from a 32FC1 [m] or 16UC1 [mm] image (0 in 16UC1 = no reading -> NaN)."""
    a = image_to_array(msg)
    if msg.encoding == '32FC1':
        return a.astype(np.float32)
    if msg.encoding == '16UC1':
        out = a.astype(np.float32) * np.float32(0.001)
        out[a == 0] = np.nan
        return out
    raise ValueError(f'depth image encoding must be 32FC1 or 16UC1, got {msg.encoding!r}')


def camera_info(camera: PinholeCamera, frame_id, stamp=None, msg=None):
    """CameraInfo of an undistorted pinhole camera (plumb_bob, zero distortion; P = [K | 0])."""
    msg = CameraInfo() if msg is None else msg
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.width, msg.height = camera.width, camera.height
    msg.distortion_model = 'plumb_bob'
    msg.D = [0.0] * 5
    msg.K = [float(v) for v in camera.k().ravel()]
    msg.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    p = np.zeros((3, 4))
    p[:, :3] = camera.k()
    msg.P = [float(v) for v in p.ravel()]
    return msg


def camera_from_info(msg):
    """The PinholeCamera of a CameraInfo (its K and size; distortion ignored). ValueError if K is unusable."""
    return PinholeCamera.from_k(msg.K, msg.width, msg.height)


def matrix_to_transform(t, parent, child, stamp=None):
    """geometry_msgs/TransformStamped parent <- child of a 4x4 rigid transform (rotation as a quaternion,
    Shepperd's method)."""
    t = np.asarray(t, dtype=float)
    r = t[:3, :3]
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (r[j, i] + r[i, j]) / s
        v[k] = (r[k, i] + r[i, k]) / s
        q = ((r[k, j] - r[j, k]) / s, v[0], v[1], v[2])
    msg = TransformStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id, msg.child_frame_id = parent, child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = (float(v) for v in t[:3, 3])
    rot = msg.transform.rotation
    rot.w, rot.x, rot.y, rot.z = (float(v) for v in q)
    return msg


def transform_to_matrix(transform):
    """4x4 parent <- child of a geometry_msgs/Transform."""
    q = transform.rotation
    w, x, y, z = q.w, q.x, q.y, q.z
    n = w * w + x * x + y * y + z * z
    if not n > 0:
        raise ValueError('transform rotation is a zero quaternion')
    s = 2.0 / n
    out = np.eye(4)
    out[:3, :3] = [[1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
                   [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
                   [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)]]
    tr = transform.translation
    out[:3, 3] = (tr.x, tr.y, tr.z)
    return out
