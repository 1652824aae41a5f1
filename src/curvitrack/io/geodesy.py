"""WGS-84 geodetic coordinates to a local East-North-Up frame, via Earth-centred Earth-fixed (ECEF).

Textbook formulas (e.g. Hofmann-Wellenhof et al., "GNSS", 2008, sections 10.2.1 and 10.2.3):
geodetic (lat, lon, h) -> ECEF with the prime-vertical radius N = a / sqrt(1 - e^2 sin^2 lat), then
the ECEF offset from the origin rotated into ENU at the origin. Exact (no flat-earth approximation),
vectorised over numpy arrays. Heights are ellipsoidal heights [m]; for NMEA GGA that is the
altitude above mean sea level plus the geoidal separation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.errors import InputError

#: WGS-84 semi-major axis [m] (NIMA TR8350.2, 3rd ed., table 3.1).
WGS84_A = 6378137.0
#: WGS-84 flattening [-] (NIMA TR8350.2, table 3.1).
WGS84_F = 1.0 / 298.257223563
#: First eccentricity squared [-].
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


@dataclass(frozen=True)
class GeodeticPoint:
    """A WGS-84 point: latitude and longitude [deg], ellipsoidal height [m]."""

    lat: float
    lon: float
    h: float = 0.0

    def __post_init__(self) -> None:
        _check_geodetic(np.asarray(self.lat), np.asarray(self.lon), np.asarray(self.h), "origin")


def _check_geodetic(lat: NDArray, lon: NDArray, h: NDArray, what: str) -> None:
    for name, values in (("latitude", lat), ("longitude", lon), ("height", h)):
        if not np.all(np.isfinite(values)):
            raise InputError(f"{what} {name} is not finite")
    if np.any(np.abs(lat) > 90.0):
        raise InputError(
            f"{what} latitude must be within [-90, 90] deg, got {float(np.max(np.abs(lat)))}"
        )
    if np.any(np.abs(lon) > 180.0):
        raise InputError(
            f"{what} longitude must be within [-180, 180] deg, got {float(np.max(np.abs(lon)))}"
        )


def geodetic_to_ecef(lat_deg: ArrayLike, lon_deg: ArrayLike, h: ArrayLike = 0.0):
    """ECEF coordinates (X, Y, Z) [m] of WGS-84 lat, lon [deg], ellipsoidal height [m]."""
    lat = np.deg2rad(np.asarray(lat_deg, dtype=float))
    lon = np.deg2rad(np.asarray(lon_deg, dtype=float))
    h = np.asarray(h, dtype=float)
    sin_lat = np.sin(lat)
    n = WGS84_A / np.sqrt(1.0 - WGS84_E2 * sin_lat**2)
    x = (n + h) * np.cos(lat) * np.cos(lon)
    y = (n + h) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + h) * sin_lat
    return x, y, z


def geodetic_to_enu(
    lat_deg: ArrayLike, lon_deg: ArrayLike, h: ArrayLike, origin: GeodeticPoint
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Local ENU coordinates (east, north, up) [m] about ``origin`` of WGS-84 points.

    Raises:
        InputError: a coordinate is not finite or out of range.
    """
    lat = np.asarray(lat_deg, dtype=float)
    lon = np.asarray(lon_deg, dtype=float)
    height = np.broadcast_to(np.asarray(h, dtype=float), lat.shape)
    _check_geodetic(lat, lon, height, "point")
    x, y, z = geodetic_to_ecef(lat, lon, height)
    x0, y0, z0 = geodetic_to_ecef(origin.lat, origin.lon, origin.h)
    dx, dy, dz = x - x0, y - y0, z - z0
    lat0, lon0 = np.deg2rad(origin.lat), np.deg2rad(origin.lon)
    sl, cl = np.sin(lat0), np.cos(lat0)
    so, co = np.sin(lon0), np.cos(lon0)
    east = -so * dx + co * dy
    north = -sl * co * dx - sl * so * dy + cl * dz
    up = cl * co * dx + cl * so * dy + sl * dz
    return east, north, up
