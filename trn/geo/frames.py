"""Planetocentric latitude/longitude/altitude <-> Moon-fixed (LCLF) Cartesian, on a spherical Moon.

Angles in radians, lengths in metres. Every function broadcasts over leading array dimensions.
"""

from __future__ import annotations

import numpy as np

from trn.geo.constants import R_MOON


def wrap_lon(lon: np.ndarray | float) -> np.ndarray | float:
    """Longitude into [-pi, pi)."""
    return (np.asarray(lon) + np.pi) % (2 * np.pi) - np.pi


def latlon_to_unit(lat, lon) -> np.ndarray:
    """Unit vectors (..., 3) from planetocentric latitude and east longitude."""
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    cl = np.cos(lat)
    return np.stack([cl * np.cos(lon), cl * np.sin(lon), np.sin(lat)], axis=-1)


def unit_to_latlon(u) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude of (not necessarily unit) vectors (..., 3); longitude in [-pi, pi)."""
    u = np.asarray(u, dtype=float)
    lat = np.arctan2(u[..., 2], np.hypot(u[..., 0], u[..., 1]))
    lon = wrap_lon(np.arctan2(u[..., 1], u[..., 0]))
    return lat, lon


def latlonalt_to_xyz(lat, lon, alt=0.0, radius: float = R_MOON) -> np.ndarray:
    return latlon_to_unit(lat, lon) * (radius + np.asarray(alt, dtype=float))[..., None]


def xyz_to_latlonalt(xyz, radius: float = R_MOON) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    xyz = np.asarray(xyz, dtype=float)
    lat, lon = unit_to_latlon(xyz)
    return lat, lon, np.linalg.norm(xyz, axis=-1) - radius


def enu_basis(lat, lon) -> np.ndarray:
    """Rows East, North, Up of the local frame at (lat, lon): shape (..., 3, 3).

    Defined at the poles too (east follows the given longitude), so a north-up image is defined there.
    """
    lat, lon = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    east = np.stack([-so, co, np.zeros_like(so)], axis=-1)
    north = np.stack([-sl * co, -sl * so, cl], axis=-1)
    up = np.stack([cl * co, cl * so, sl], axis=-1)
    return np.stack([east, north, up], axis=-2)


def local_axes(v: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The local axes at states (v, r) (..., 3 each; m/s, m) as rows (..., 3, 3): up (radial), along track (the
    horizontal part of v), cross track (up x along)."""
    up = r / np.linalg.norm(r, axis=-1, keepdims=True)
    along = v - np.sum(v * up, axis=-1, keepdims=True) * up
    along = along / np.linalg.norm(along, axis=-1, keepdims=True)
    return np.stack([up, along, np.cross(up, along)], axis=-2)


def orbit_plane(inclination_deg: float, raan_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors of an orbit's plane: the ascending node, and 90 degrees of argument of latitude past it
    (a position on the orbit is r (cos u node + sin u in_plane))."""
    inc, raan = np.radians(inclination_deg), np.radians(raan_deg)
    node = np.array([np.cos(raan), np.sin(raan), 0.0])
    normal = np.array([np.sin(raan) * np.sin(inc), -np.cos(raan) * np.sin(inc), np.cos(inc)])
    return node, np.cross(normal, node)


def angular_distance(u, v) -> np.ndarray:
    """Great-circle angle between directions (..., 3); accurate for tiny and near-pi angles."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def small_circle(center_unit: np.ndarray, angular_radius: float | np.ndarray, n: int = 64) -> np.ndarray:
    """Points (..., n, 3) on the sphere at an angular radius around each center: a crater's rim."""
    center_unit = np.asarray(center_unit, dtype=float)
    lat, lon = unit_to_latlon(center_unit)
    basis = enu_basis(lat, lon)  # (..., 3, 3)
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    rho = np.asarray(angular_radius, dtype=float)[..., None, None]
    east, north, up = basis[..., 0, None, :], basis[..., 1, None, :], basis[..., 2, None, :]
    ring = np.cos(phi)[:, None] * east + np.sin(phi)[:, None] * north
    return np.cos(rho) * up + np.sin(rho) * ring
