"""Downward laser rangefinder (Garmin LIDAR-Lite v3 class, the paper's "Garmin LiDAR").

The beam leaves the sensor (mounted at ``mount_offset`` in the body frame) along body -z and
returns from the first surface it meets: the deck, a flat rectangle of the given size at the
deck pose, or the water, the horizontal plane at the given wave elevation. The reading is the
distance along the beam [m] plus Gaussian noise (datasheet accuracy +-2.5 cm beyond 1 m); beyond
``max_range`` (40 m) or below ``min_range`` there is no return (``None``), never a NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.errors import InputError
from curvitrack.sim.quadrotor_config import RangefinderConfig

Surface = Literal["deck", "water"]


@dataclass(frozen=True)
class RangeReading:
    """One return: distance along the beam [m] and the surface that returned it."""

    range: float
    surface: Surface


def _checked(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        where = "".join(f"[{i}]" for i in index)
        raise InputError(f"{name}{where} must be finite, got {array[index]}")
    return array


class Rangefinder:
    """Downward rangefinder; ``rng`` draws the noise (pass a seeded generator for repeatability)."""

    def __init__(self, config: RangefinderConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.config = config or RangefinderConfig()
        self.rng = rng if rng is not None else np.random.default_rng()
        self._offset = np.array(self.config.mount_offset)

    def true_range(
        self, position: ArrayLike, rotation: ArrayLike, water_elevation: float,
        deck_center: ArrayLike | None = None, deck_rotation: ArrayLike | None = None,
        deck_size: ArrayLike | None = None,
    ) -> RangeReading | None:
        """Noise-free return, or ``None`` when nothing is within [min_range, max_range].

        Args:
            position: UAV position [m] (3,), world ENU.
            rotation: UAV attitude R_wb (3, 3).
            water_elevation: height of the water surface under the UAV [m] (world z).
            deck_center: deck centre [m] (3,); ``None`` for no deck.
            deck_rotation: deck attitude R_w,deck (3, 3); its z axis is the deck normal, its x
                and y axes span the rectangle. Defaults to level.
            deck_size: (length along deck x, width along deck y) [m], required with a deck
                (the vessel preset's ``deck_length``, ``deck_width``: 2 m x 2 m).
        """
        rot = _checked("rotation", rotation, (3, 3))
        origin = _checked("position", position, (3,)) + rot @ self._offset
        direction = -rot[:, 2]
        (water,) = _checked("water_elevation", [water_elevation], (1,))
        hits: list[tuple[float, Surface]] = []
        if direction[2] < 0.0 and origin[2] >= water:
            hits.append(((water - origin[2]) / direction[2], "water"))
        if deck_center is not None:
            if deck_size is None:
                raise InputError("deck_size (length, width) [m] is required with deck_center")
            center = _checked("deck_center", deck_center, (3,))
            deck_rot = (np.eye(3) if deck_rotation is None
                        else _checked("deck_rotation", deck_rotation, (3, 3)))
            length, width = _checked("deck_size", deck_size, (2,))
            if length <= 0.0 or width <= 0.0:
                raise InputError(f"deck_size must be positive, got {(length, width)}")
            normal = deck_rot[:, 2]
            facing = float(normal @ direction)
            if abs(facing) > 1e-12:
                distance = float(normal @ (center - origin)) / facing
                offset = origin + distance * direction - center
                if (distance >= 0.0 and abs(float(deck_rot[:, 0] @ offset)) <= 0.5 * length
                        and abs(float(deck_rot[:, 1] @ offset)) <= 0.5 * width):
                    hits.append((distance, "deck"))
        if not hits:
            return None
        distance, surface = min(hits)
        if not self.config.min_range <= distance <= self.config.max_range:
            return None
        return RangeReading(float(distance), surface)

    def measure(
        self, position: ArrayLike, rotation: ArrayLike, water_elevation: float,
        deck_center: ArrayLike | None = None, deck_rotation: ArrayLike | None = None,
        deck_size: ArrayLike | None = None,
    ) -> RangeReading | None:
        """A noisy reading (same arguments as :meth:`true_range`); never below zero."""
        reading = self.true_range(position, rotation, water_elevation, deck_center,
                                  deck_rotation, deck_size)
        if reading is None:
            return None
        noisy = reading.range + self.config.noise_sigma * float(self.rng.standard_normal())
        return RangeReading(max(noisy, 0.0), reading.surface)
