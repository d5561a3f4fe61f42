"""Lunar geometry: constants, planetocentric coordinates, local frames and camera models.

SI inside (m, s, rad); configs and reports use km and degrees, converted once at the edge.
"""

from trn.geo.constants import GM_MOON, R_MOON
from trn.geo.frames import (
    angular_distance,
    enu_basis,
    latlon_to_unit,
    latlonalt_to_xyz,
    unit_to_latlon,
    wrap_lon,
    xyz_to_latlonalt,
)

__all__ = [
    "GM_MOON",
    "R_MOON",
    "angular_distance",
    "enu_basis",
    "latlon_to_unit",
    "latlonalt_to_xyz",
    "unit_to_latlon",
    "wrap_lon",
    "xyz_to_latlonalt",
]
