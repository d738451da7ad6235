"""Perception from a depth camera: the pinhole model, surface normals, the floor plane, ground pixels.

`pinhole` (camera model and frames), `normals` (integral-image surface normals), `floor_plane` (the prior
from the mount, RANSAC + IRLS fit), `ground_detection` (the detector), `depth_to_scan` (obstacle points as a
laser scan), `kinect` (Kinect v1 raw disparity and registration), `config` (GroundDetectionConfig).
"""
from .config import GroundDetectionConfig
from .floor_plane import FloorPrior, Plane
from .ground_detection import GroundDetector, GroundResult, mount_prior
from .pinhole import LINK_FROM_OPTICAL, PinholeCamera, camera_link_to_base

__all__ = ["FloorPrior", "GroundDetectionConfig", "GroundDetector", "GroundResult", "LINK_FROM_OPTICAL",
           "PinholeCamera", "Plane", "camera_link_to_base", "mount_prior"]
