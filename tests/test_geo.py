"""Frames and camera models: round trips, visibility, the poles and the antimeridian."""

from __future__ import annotations

import numpy as np
import pytest

from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.constants import R_MOON
from trn.geo.frames import (
    angular_distance,
    enu_basis,
    latlon_to_unit,
    latlonalt_to_xyz,
    small_circle,
    wrap_lon,
    xyz_to_latlonalt,
)

PLACES = [
    (0.0, 0.0),
    (80.0, 30.0),
    (-80.0, -100.0),
    (0.5, 179.95),
    (-30.0, -179.99),
    (89.999, 10.0),
    (-90.0, 0.0),
]
CAMERAS = [OrthoCamera(), PinholeCamera()]


def pose_at(lat, lon, alt_km=100.0):
    return nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), alt_km * 1e3))


def test_latlonalt_round_trip_and_wrap():
    rng = np.random.default_rng(0)
    lat = np.arcsin(rng.uniform(-1, 1, 1000))
    lon = rng.uniform(-np.pi, np.pi, 1000)
    alt = rng.uniform(0, 2e5, 1000)
    lat2, lon2, alt2 = xyz_to_latlonalt(latlonalt_to_xyz(lat, lon, alt))
    np.testing.assert_allclose(lat2, lat, atol=1e-12)
    np.testing.assert_allclose(wrap_lon(lon2 - lon), 0, atol=1e-12)
    np.testing.assert_allclose(alt2, alt, atol=1e-6)
    assert wrap_lon(np.pi) == pytest.approx(-np.pi)


def test_enu_is_orthonormal_right_handed_even_at_the_pole():
    for lat, lon in PLACES:
        B = enu_basis(np.radians(lat), np.radians(lon))
        np.testing.assert_allclose(B @ B.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.cross(B[0], B[1]), B[2], atol=1e-12)


def test_small_circle_has_the_requested_radius():
    c = latlon_to_unit(np.radians(40.0), np.radians(-179.9))
    ring = small_circle(c, 0.01, 32)
    np.testing.assert_allclose(angular_distance(ring, c), 0.01, atol=1e-12)


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: type(c).__name__)
@pytest.mark.parametrize("place", PLACES)
def test_pixel_to_surface_to_pixel_round_trip(camera, place):
    pose = pose_at(*place)
    rng = np.random.default_rng(1)
    uv = rng.uniform(-0.5, 255.5, (500, 2))
    pts, ok = camera.rays_to_surface(pose, uv)
    assert ok.all()
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), R_MOON, rtol=1e-12)
    uv2, seen = camera.project(pose, pts)
    assert seen.all()
    np.testing.assert_allclose(uv2, uv, atol=1e-6)


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: type(c).__name__)
def test_image_center_is_the_sub_spacecraft_point_and_north_is_up(camera):
    pose = pose_at(10.0, 20.0)
    pts, _ = camera.rays_to_surface(pose, np.array([[127.5, 127.5], [127.5, 10.0], [250.0, 127.5]]))
    lat, lon, _ = xyz_to_latlonalt(pts)
    assert np.degrees(lat[0]) == pytest.approx(10.0) and np.degrees(lon[0]) == pytest.approx(20.0)
    assert lat[1] > lat[0]  # up in the image is north
    assert lon[2] > lon[0]  # right is east


def test_ortho_pixels_ignore_altitude_pinhole_scale_with_it():
    crater = latlonalt_to_xyz(np.radians(0.0), np.radians(10.0 / 1737.4 * 180 / np.pi), 0.0)[None]
    ortho, pin = OrthoCamera(), PinholeCamera()
    u_o = [ortho.project(pose_at(0, 0, alt), crater)[0][0, 0] - 127.5 for alt in (50.0, 100.0)]
    u_p = [pin.project(pose_at(0, 0, alt), crater)[0][0, 0] - 127.5 for alt in (50.0, 100.0)]
    assert u_o[0] == pytest.approx(u_o[1]) == pytest.approx(10e3 / ortho.gsd, rel=1e-3)
    assert u_p[0] / u_p[1] == pytest.approx(2.0, rel=0.01)  # half the altitude, twice the offset


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: type(c).__name__)
def test_far_side_and_out_of_frame_points_are_not_seen(camera):
    pose = pose_at(0.0, 0.0)
    far_side = latlonalt_to_xyz(0.0, np.pi, 0.0)
    beyond_frame = latlonalt_to_xyz(0.0, np.radians(5.0), 0.0)
    near = latlonalt_to_xyz(0.0, np.radians(0.5), 0.0)
    _, seen = camera.project(pose, np.stack([far_side, beyond_frame, near]))
    assert seen.tolist() == [False, False, True]


def test_pinhole_sky_pixels_miss_the_surface():
    wide = PinholeCamera(fov_deg=170.0)
    _, ok = wide.rays_to_surface(pose_at(0, 0, 100.0), np.array([[127.5, 127.5], [0.0, 0.0]]))
    assert ok.tolist() == [True, False]


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: type(c).__name__)
def test_footprint_cone_holds_the_whole_frame(camera):
    for place in PLACES:
        pose = pose_at(*place)
        center, angle = camera.footprint_radius(pose)
        pts, _ = camera.surface_points(pose)
        d = angular_distance(pts / R_MOON, center)
        assert d.max() <= angle * (1 + 1e-9)


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: type(c).__name__)
def test_rim_centre_points_project_to_the_centre_of_the_rims_image(camera):
    """A crater rim (a small circle on the sphere) seen off the nadir: the ellipse fitted to its projected
    rim is centred where `rim_centre_points` projects -- under perspective not where the crater's centre
    projects (the Moon's curvature tilts the rim's plane), orthographically at the centre itself."""
    import cv2

    pose = pose_at(10.0, 20.0, 97.0)
    up = pose.r / np.linalg.norm(pose.r)
    east = np.cross([0.0, 0.0, 1.0], up)
    east /= np.linalg.norm(east)
    shifts = []
    for ground_km, radius_km in [(40.0, 7.6), (25.0, 3.8), (-30.0, 5.0)]:
        centre = np.cos(ground_km * 1e3 / R_MOON) * up + np.sin(ground_km * 1e3 / R_MOON) * east
        rim = small_circle(centre, radius_km * 1e3 / R_MOON, 720) * R_MOON
        uv, seen = camera.project(pose, rim)
        assert seen.all()
        (ex, ey), _, _ = cv2.fitEllipse(uv.astype(np.float32))
        point = camera.rim_centre_points(pose, (centre * R_MOON)[None], np.array([radius_km * 1e3]))
        predicted = camera.project(pose, point)[0][0]
        np.testing.assert_allclose([ex, ey], predicted, atol=2e-3)  # cv2's float32 fit
        shifts.append(np.hypot(*(camera.project(pose, (centre * R_MOON)[None])[0][0] - predicted)))
    if camera.perspective:  # the 20 px rim 105 px off the centre: ~0.05 px, inward
        assert shifts[0] > 0.03
    else:
        assert max(shifts) < 1e-9
