"""Local flat-earth frame around a geodetic origin (x north, y east, metres).

The survey works in a local frame; JSBSim and MAVLink work in geodetic latitude and
longitude. Over the few kilometres of a survey the tangent-plane approximation with the
WGS-84 radii of curvature at the origin is accurate to well under a metre:

    north = (lat - lat0) * M(lat0),      east = (lon - lon0) * N(lat0) * cos(lat0)

with M the meridional and N the prime-vertical radius of curvature (NIMA TR8350.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

WGS84_A_M = 6378137.0
"""WGS-84 semi-major axis [m]."""

WGS84_F = 1.0 / 298.257223563
"""WGS-84 flattening [-]."""

_E2 = WGS84_F * (2.0 - WGS84_F)


def north_east(
    lat0_rad: float, lon0_rad: float, m_m: float, n_m: float, lat_rad: float, lon_rad: float
) -> tuple[float, float]:
    """Local north and east [m] of a geodetic position [rad] in the frame at
    (``lat0_rad``, ``lon0_rad``) with the radii ``m_m`` = M(lat0) and ``n_m`` =
    N(lat0) cos(lat0) [m] (:meth:`LocalFrame.to_north_east`; plain floats, so that a
    compiled caller can use it too)."""
    dlon = (lon_rad - lon0_rad + math.pi) % (2.0 * math.pi) - math.pi
    return (lat_rad - lat0_rad) * m_m, dlon * n_m


@dataclass(frozen=True, kw_only=True)
class LocalFrame:
    """Tangent-plane frame at a geodetic origin.

    Parameters
    ----------
    lat0_deg, lon0_deg
        Geodetic latitude and longitude of the origin [deg].
    """

    lat0_deg: float
    lon0_deg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat0_deg) and -89.0 <= self.lat0_deg <= 89.0):
            raise ValueError(f"lat0_deg must be within [-89, 89], got {self.lat0_deg}")
        if not (math.isfinite(self.lon0_deg) and -180.0 <= self.lon0_deg <= 180.0):
            raise ValueError(f"lon0_deg must be within [-180, 180], got {self.lon0_deg}")

    @cached_property
    def meridional_radius_m(self) -> float:
        """M(lat0): metres of northing per radian of latitude [m]."""
        s = math.sin(math.radians(self.lat0_deg))
        return WGS84_A_M * (1.0 - _E2) / (1.0 - _E2 * s * s) ** 1.5

    @cached_property
    def east_radius_m(self) -> float:
        """N(lat0) cos(lat0): metres of easting per radian of longitude [m]."""
        lat = math.radians(self.lat0_deg)
        s = math.sin(lat)
        return WGS84_A_M / math.sqrt(1.0 - _E2 * s * s) * math.cos(lat)

    @cached_property
    def origin_rad(self) -> tuple[float, float]:
        """Origin latitude and longitude [rad]."""
        return math.radians(self.lat0_deg), math.radians(self.lon0_deg)

    def to_north_east(self, lat_rad: float, lon_rad: float) -> tuple[float, float]:
        """Local north and east [m] of a geodetic position given in radians."""
        lat0, lon0 = self.origin_rad
        return north_east(
            lat0, lon0, self.meridional_radius_m, self.east_radius_m, lat_rad, lon_rad
        )

    def to_lat_lon_deg(self, north_m: float, east_m: float) -> tuple[float, float]:
        """Geodetic latitude and longitude [deg] of a local position [m]."""
        lat = self.lat0_deg + math.degrees(north_m / self.meridional_radius_m)
        lon = self.lon0_deg + math.degrees(east_m / self.east_radius_m)
        return lat, (lon + 180.0) % 360.0 - 180.0

    def to_lat_lon_deg_arrays(
        self, north_m: ArrayLike, east_m: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Vectorised :meth:`to_lat_lon_deg`: latitudes and longitudes [deg] of arrays of
        local positions [m]."""
        lat = self.lat0_deg + np.degrees(
            np.asarray(north_m, dtype=float) / self.meridional_radius_m
        )
        lon = self.lon0_deg + np.degrees(np.asarray(east_m, dtype=float) / self.east_radius_m)
        return lat, (lon + 180.0) % 360.0 - 180.0

    def to_north_east_arrays(
        self, lat_deg: ArrayLike, lon_deg: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Local north and east [m] of arrays of geodetic positions given in degrees (the
        inverse of :meth:`to_lat_lon_deg_arrays`)."""
        dlat = np.radians(np.asarray(lat_deg, dtype=float) - self.lat0_deg)
        dlon = (np.asarray(lon_deg, dtype=float) - self.lon0_deg + 180.0) % 360.0 - 180.0
        return dlat * self.meridional_radius_m, np.radians(dlon) * self.east_radius_m


SURVEY_ORIGIN = LocalFrame(lat0_deg=37.5836, lon0_deg=-99.4818)
"""Default origin: Mullinville, Kansas (the reference tornado of 2002)."""
