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
from numpy.typing import ArrayLike

from curvitrack.checks import as_finite
from curvitrack.errors import InputError
from curvitrack.sim.quadrotor_config import RangefinderConfig

Surface = Literal["deck", "water"]


@dataclass(frozen=True)
class DeckPlate:
    """The deck as the beam sees it: a flat rectangle, world ENU. ``center`` [m] (3,);
    ``size`` (length along the deck's x, width along its y) [m] (2,), both positive (a vessel
    preset's ``deck_length``, ``deck_width``); ``rotation`` R_w,deck (3, 3), whose z axis is the
    deck normal (None: level). Checked when built (InputError naming the field)."""

    center: ArrayLike
    size: ArrayLike
    rotation: ArrayLike | None = None

    def __post_init__(self) -> None:
        center = as_finite("deck_center", self.center, (3,))
        size = as_finite("deck_size", self.size, (2,))
        if size[0] <= 0.0 or size[1] <= 0.0:
            raise InputError(f"deck_size must be positive, got {tuple(size.tolist())}")
        rotation = (
            np.eye(3) if self.rotation is None
            else as_finite("deck_rotation", self.rotation, (3, 3))
        )  # fmt: skip
        object.__setattr__(self, "center", center.astype(float))
        object.__setattr__(self, "size", size.astype(float))
        object.__setattr__(self, "rotation", rotation.astype(float))


@dataclass(frozen=True)
class RangeReading:
    """One return: distance along the beam [m] and the surface that returned it."""

    range: float
    surface: Surface


class Rangefinder:
    """Downward rangefinder; ``rng`` draws the noise (pass a seeded generator for repeatability)."""

    def __init__(
        self, config: RangefinderConfig | None = None, rng: np.random.Generator | None = None
    ) -> None:
        self.config = config or RangefinderConfig()
        self.rng = rng if rng is not None else np.random.default_rng()

    def true_range(
        self,
        position: ArrayLike,
        rotation: ArrayLike,
        water_elevation: float,
        deck: DeckPlate | None = None,
    ) -> RangeReading | None:
        """Noise-free return, or ``None`` when nothing is within [min_range, max_range].

        Args:
            position: UAV position [m] (3,), world ENU.
            rotation: UAV attitude R_wb (3, 3).
            water_elevation: height of the water surface under the UAV [m] (world z).
            deck: the deck's plate (None: no deck, only the water).
        """
        r = as_finite("rotation", rotation, (3, 3)).ravel().tolist()
        px, py, pz = as_finite("position", position, (3,)).ravel().tolist()
        mx, my, mz = self.config.mount_offset
        ox = px + r[0] * mx + r[1] * my + r[2] * mz
        oy = py + r[3] * mx + r[4] * my + r[5] * mz
        oz = pz + r[6] * mx + r[7] * my + r[8] * mz
        dx, dy, dz = -r[2], -r[5], -r[8]  # the beam: body -z in the world
        (water,) = as_finite("water_elevation", [water_elevation], (1,)).ravel().tolist()
        hits: list[tuple[float, Surface]] = []
        if dz < 0.0 and oz >= water:
            hits.append(((water - oz) / dz, "water"))
        if deck is not None:
            cx, cy, cz = np.asarray(deck.center).tolist()
            d = np.asarray(deck.rotation).ravel().tolist()
            length, width = np.asarray(deck.size).tolist()
            facing = d[2] * dx + d[5] * dy + d[8] * dz  # deck normal . beam
            if abs(facing) > 1e-12:
                distance = (d[2] * (cx - ox) + d[5] * (cy - oy) + d[8] * (cz - oz)) / facing
                hx = ox + distance * dx - cx
                hy = oy + distance * dy - cy
                hz = oz + distance * dz - cz
                along = d[0] * hx + d[3] * hy + d[6] * hz
                across = d[1] * hx + d[4] * hy + d[7] * hz
                if distance >= 0.0 and abs(along) <= 0.5 * length and abs(across) <= 0.5 * width:
                    hits.append((distance, "deck"))
        if not hits:
            return None
        distance, surface = min(hits)
        if not self.config.min_range <= distance <= self.config.max_range:
            return None
        return RangeReading(distance, surface)

    def measure(
        self,
        position: ArrayLike,
        rotation: ArrayLike,
        water_elevation: float,
        deck: DeckPlate | None = None,
    ) -> RangeReading | None:
        """A noisy reading (same arguments as :meth:`true_range`); never below zero."""
        reading = self.true_range(position, rotation, water_elevation, deck)
        if reading is None:
            return None
        noisy = reading.range + self.config.noise_sigma * float(self.rng.standard_normal())
        return RangeReading(max(noisy, 0.0), reading.surface)
