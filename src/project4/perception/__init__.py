"""Perception from a depth camera: the pinhole model, surface normals, the floor plane, ground pixels."""
from .pinhole import LINK_FROM_OPTICAL, PinholeCamera, camera_link_to_base

__all__ = ["LINK_FROM_OPTICAL", "PinholeCamera", "camera_link_to_base"]
