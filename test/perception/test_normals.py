"""Surface normals from organized points: exact on planes, NaN-aware, turned to the viewpoint."""
import numpy as np
import pytest
from scipy.ndimage import binary_erosion

from project4.perception.normals import surface_normals
from project4.perception.pinhole import PinholeCamera

CAMERA = PinholeCamera.from_fov(64, 48, np.radians(60))


def plane_depth(normal, offset):
    """Depth image of the plane n . p + d = 0 seen by CAMERA (rays with z = 1: depth = -d / (n . ray))."""
    rays = CAMERA.pixel_rays()
    return -offset / (rays @ normal)


@pytest.mark.parametrize('normal', [(0.0, -1.0, 0.0), (0.0, -0.8, -0.6), (0.3, -0.9, -0.3), (0.0, 0.0, -1.0)])
@pytest.mark.parametrize('radius', [1, 3])
def test_plane_normals_are_exact_everywhere(normal, radius):
    n = np.asarray(normal) / np.linalg.norm(normal)
    depth = plane_depth(n, 1.5)
    depth[depth <= 0] = np.nan
    normals = surface_normals(CAMERA.backproject(depth), radius)
    ok = np.isfinite(normals[..., 0])
    away_from_nan = binary_erosion(np.isfinite(depth), np.ones((2 * radius + 1, 2 * radius + 1)), border_value=1)
    assert ok[away_from_nan].all()                        # image borders included (one-sided differences)
    np.testing.assert_allclose(normals[ok], np.broadcast_to(n, normals[ok].shape), atol=2e-4)


def test_invalid_pixels_are_nan_and_do_not_bend_the_neighbours():
    n = np.array([0.0, -0.8, -0.6])
    depth = plane_depth(n, 1.0)
    depth[20:23, 30:34] = np.nan
    depth[5, :] = 0.0 * np.nan
    normals = surface_normals(CAMERA.backproject(depth), 2)
    assert np.isnan(normals[20:23, 30:34]).all() and np.isnan(normals[5]).all()
    ok = np.isfinite(normals[..., 0])
    np.testing.assert_allclose(normals[ok], np.broadcast_to(n, normals[ok].shape), atol=2e-4)


def test_normals_face_the_camera_on_both_sides_of_a_crease():
    """A box corner: the floor's normal points up (-y optical), the wall's back to the camera (-z)."""
    rays = CAMERA.pixel_rays()
    floor = 0.5 / rays[..., 1]                 # y = 0.5 (below the camera)
    wall = np.full(floor.shape, 2.0)           # z = 2
    depth = np.where((floor > 0) & (floor < 2.0), floor, wall)
    normals = surface_normals(CAMERA.backproject(depth), 1)
    np.testing.assert_allclose(normals[-3, 32], [0.0, -1.0, 0.0], atol=1e-4)
    np.testing.assert_allclose(normals[3, 32], [0.0, 0.0, -1.0], atol=1e-4)


def test_too_little_support_gives_nan():
    depth = plane_depth(np.array([0.0, 0.0, -1.0]), 2.0)
    sparse = np.full_like(depth, np.nan)
    sparse[::3, ::3] = depth[::3, ::3]         # 1 pixel in 9 valid
    normals = surface_normals(CAMERA.backproject(sparse), 1, min_support=0.5)
    assert np.isnan(normals).all()
