"""Waves as in VRX's ``ocean_waves``: a few linear wave components sampled from a Pierson-Moskowitz
spectrum, and the deck's wave-induced motion (heave z, vz, roll, pitch).

Wave field (VRX ``Wavefield.cc``, model "PMS"): peak frequency w_p = 2 pi / period; component n
(n = -(N-1)/2 ... (N-1)/2, N = 3 in VRX) has frequency w_n = w_p scale^n, deep-water wave number
k_n = w_n^2 / g, direction rotated by n * angle from the mean direction, and amplitude
a_n = gain sqrt(2 S(w_n) dw_n) with the Pierson-Moskowitz spectrum
S(w) = alpha g^2 / w^5 exp(-5/4 (w_p / w)^4) (alpha = 0.0081) and VRX's bin widths
dw = w_p [1 - 1/scale, (scale - 1/scale)/2, scale - 1] (for N = 3). Every component grows in with
VRX's exponential ramp (1 - exp(-t / tau)). Unlike VRX, whose components share one phase, each
component gets a seeded random phase, so that runs with different seeds differ.

Elevation at world point p (ENU) and time t::

    eta(p, t) = ramp(t) sum_n a_n cos(k_n d_n . p - w_n t + phi_n)

Deck response (our choice, documented): the deck follows the linear wave surface at its centre
quasi-statically (a unit response, RAO = 1). This is sound while the wavelengths are long against
the hull (lambda = 2 pi g / w^2 = 17 m for the shortest VRX component at T = 5 s against a 4.9 m
WAM-V): heave z = eta, roll and pitch = the surface slopes along body y and x
(pitch positive nose down, roll positive left side up, body frame x forward, y left, z up), and
vz = d eta / dt along the moving hull (partial time derivative plus the gradient times the hull's
world velocity, i.e. the heave the deck feels at its encounter frequency).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError


class WaveConfig(Config):
    """Wave-field settings (VRX ``ocean_waves`` plugin names in brackets)."""

    period: float = Field(
        default=5.0, gt=0, description="peak period [s] (<period>; VRX worlds: 5 s)"
    )
    gain: float = Field(
        default=0.1,
        ge=0,
        description="amplitude gain [-] (<gain>; VRX task worlds 0.1, ocean.world 0.6)",
    )
    scale: float = Field(
        default=1.5,
        gt=1,
        description="frequency ratio between components [-] (<scale>; VRX worlds 1.5)",
    )
    components: int = Field(
        default=3, ge=1, le=9, description="number of components (<number>; VRX 3)"
    )
    angle: float = Field(
        default=0.4,
        description="direction step between components [rad] (<angle>; VRX default 0.4)",
    )
    direction: float = Field(
        default=0.0,
        description="mean propagation direction, CCW from +x (east) [rad] (VRX <direction> 1 0)",
    )
    tau: float = Field(
        default=2.0, gt=0, description="exponential ramp-in time constant [s] (<tau>; VRX 2 s)"
    )
    phillips_alpha: float = Field(
        default=0.0081, gt=0, description="Pierson-Moskowitz (Phillips) constant alpha [-]"
    )
    gravity: float = Field(default=9.81, gt=0, description="gravitational acceleration g [m/s^2]")


@dataclass(frozen=True)
class SeaState:
    """A named wave setting and where it comes from."""

    config: WaveConfig
    meaning: str


#: Named sea states. The gain scales every amplitude; at T = 5 s the three components have
#: amplitudes 0.053, 0.273, 0.179 m times the gain.
SEA_STATES: dict[str, SeaState] = {
    "calm": SeaState(WaveConfig(gain=0.0), "flat water: no waves (gain 0)"),
    "vrx-task": SeaState(
        WaveConfig(gain=0.1), "VRX task worlds: period 5 s, gain 0.1 (deck heave +-5 cm)"
    ),
    "moderate": SeaState(
        WaveConfig(gain=0.3),
        "between the VRX task and ocean worlds: period 5 s, gain 0.3 (our choice)",
    ),
    "rough": SeaState(
        WaveConfig(gain=0.6), "VRX ocean.world: period 5 s, gain 0.6 (deck heave +-30 cm)"
    ),
}


def sea_state(name: str) -> WaveConfig:
    """The wave config of sea state ``name``; :class:`InputError` listing the valid names."""
    try:
        return SEA_STATES[name].config
    except (KeyError, TypeError):
        raise InputError(
            f"unknown sea state {name!r}; valid sea states: {', '.join(SEA_STATES)}"
        ) from None


def pierson_moskowitz(omega: ArrayLike, omega_peak: float, alpha: float, gravity: float):
    """Pierson-Moskowitz spectral density S(w) [m^2 s] at ``omega`` [rad/s] (peak ``omega_peak``).

    S(w) = alpha g^2 / w^5 exp(-5/4 (w_p / w)^4), as in VRX ``Wavefield.cc``.
    """
    w = np.asarray(omega, dtype=float)
    return alpha * gravity**2 / w**5 * np.exp(-1.25 * (omega_peak / w) ** 4)


#: a deck motion's value type: arrays over time, or floats at one time
V = TypeVar("V", NDArray[np.float64], float)


@dataclass(frozen=True)
class DeckMotion(Generic[V]):
    """Wave-induced deck motion at the deck centre: arrays over time (``DeckMotion[NDArray]``),
    or floats at one time (``DeckMotion[float]``,
    :meth:`VesselSimulator.deck <curvitrack.sim.world.VesselSimulator.deck>`).

    Attributes:
        z: heave about the mean water level [m]; vz: its rate [m/s] (world frame, up).
        roll, pitch: deck attitude [rad] (body x forward, y left; pitch positive nose down).
    """

    z: V
    vz: V
    roll: V
    pitch: V


class WaveField:
    """A seeded realisation of the wave field of :class:`WaveConfig` (see the module docstring)."""

    def __init__(self, config: WaveConfig | None = None, seed: int = 0) -> None:
        self.config = config or WaveConfig()
        c = self.config
        omega_p = 2.0 * math.pi / c.period
        n = np.arange(c.components) - (c.components - 1) / 2.0
        self.omega = omega_p * c.scale**n
        self.wavenumber = self.omega**2 / c.gravity
        self.amplitude = c.gain * np.sqrt(
            2.0
            * pierson_moskowitz(self.omega, omega_p, c.phillips_alpha, c.gravity)
            * _bin_widths(omega_p, c.scale, c.components)
        )
        heading = c.direction + n * c.angle
        self.kx = self.wavenumber * np.cos(heading)
        self.ky = self.wavenumber * np.sin(heading)
        self.phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, c.components)
        columns = (self.amplitude, self.kx, self.ky, self.omega, self.phase)
        self._components = list(zip(*(a.tolist() for a in columns), strict=True))

    def elevation(
        self, t: ArrayLike, x: ArrayLike = 0.0, y: ArrayLike = 0.0
    ) -> NDArray[np.float64]:
        """Surface elevation eta [m] at world points (x, y) [m] and times t [s] (broadcast)."""
        t = np.asarray(t, dtype=float)
        theta = self._theta(t, x, y)
        return _ramp(t, self.config.tau) * np.sum(self.amplitude * np.cos(theta), axis=-1)

    def elevation_at(self, t: float, x: float, y: float) -> float:
        """:meth:`elevation` at one point and instant, in plain Python floats (the closed loop's
        per-step path, like :meth:`deck_state`)."""
        eta = 0.0
        for a, kx, ky, w, phi in self._components:
            eta += a * math.cos(kx * x + ky * y - w * t + phi)
        return (1.0 - math.exp(-max(t, 0.0) / self.config.tau)) * eta

    def deck_motion(
        self,
        t: ArrayLike,
        x: ArrayLike,
        y: ArrayLike,
        heading: ArrayLike,
        vx: ArrayLike = 0.0,
        vy: ArrayLike = 0.0,
    ) -> DeckMotion[NDArray[np.float64]]:
        """Deck heave, heave rate, roll and pitch along a hull track (vectorised over time).

        Args:
            t: times [s]; x, y: deck centre in the world frame [m]; heading: yaw [rad];
            vx, vy: the deck's world-frame velocity [m/s] (for the encountered heave rate).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        shape = t.shape
        x, y, heading, vx, vy = (
            np.broadcast_to(np.asarray(a, dtype=float), shape) for a in (x, y, heading, vx, vy)
        )
        if not all(np.all(np.isfinite(a)) for a in (t, x, y, heading, vx, vy)):
            raise InputError("deck_motion: t, x, y, heading, vx and vy must be finite")
        theta = self._theta(t, x, y)
        a = self.amplitude
        cos_t, sin_t = np.cos(theta), np.sin(theta)
        ramp = _ramp(t, self.config.tau)
        ramp_rate = np.where(
            t > 0.0, np.exp(-np.maximum(t, 0.0) / self.config.tau) / self.config.tau, 0.0
        )
        eta = np.sum(a * cos_t, axis=-1)
        # gradient of the (un-ramped) surface and its partial time derivative
        deta_dx = -np.sum(a * self.kx * sin_t, axis=-1)
        deta_dy = -np.sum(a * self.ky * sin_t, axis=-1)
        deta_dt = np.sum(a * self.omega * sin_t, axis=-1)
        z = ramp * eta
        vz = ramp * (deta_dt + deta_dx * vx + deta_dy * vy) + ramp_rate * eta
        ch, sh = np.cos(heading), np.sin(heading)
        slope_forward = ramp * (ch * deta_dx + sh * deta_dy)
        slope_left = ramp * (-sh * deta_dx + ch * deta_dy)
        return DeckMotion(z=z, vz=vz, roll=np.arctan(slope_left), pitch=-np.arctan(slope_forward))

    def deck_state(
        self, t: float, x: float, y: float, heading: float, vx: float = 0.0, vy: float = 0.0
    ) -> tuple[float, float, float, float]:
        """(z, vz, roll, pitch) of :meth:`deck_motion` at one instant, in plain Python floats.

        The per-step path of a closed loop: numpy's overhead on 3 components is ~100x the
        arithmetic. Same formulas as :meth:`deck_motion` (a test holds the two equal).
        """
        tau = self.config.tau
        decay = math.exp(-t / tau) if t > 0.0 else 1.0
        ramp, ramp_rate = 1.0 - decay, (decay / tau if t > 0.0 else 0.0)
        eta = dx = dy = dt = 0.0
        for a, kx, ky, w, phi in self._components:
            theta = kx * x + ky * y - w * t + phi
            c, s = math.cos(theta), math.sin(theta)
            eta += a * c
            dx -= a * kx * s
            dy -= a * ky * s
            dt += a * w * s
        ch, sh = math.cos(heading), math.sin(heading)
        return (
            ramp * eta,
            ramp * (dt + dx * vx + dy * vy) + ramp_rate * eta,
            math.atan(ramp * (-sh * dx + ch * dy)),
            -math.atan(ramp * (ch * dx + sh * dy)),
        )

    def _theta(self, t, x, y) -> NDArray[np.float64]:
        t = np.asarray(t, dtype=float)[..., None]
        x = np.asarray(x, dtype=float)[..., None]
        y = np.asarray(y, dtype=float)[..., None]
        return self.kx * x + self.ky * y - self.omega * t + self.phase


def _ramp(t: NDArray[np.float64], tau: float) -> NDArray[np.float64]:
    """VRX's exponential ramp-in 1 - exp(-t / tau), zero before t = 0."""
    return 1.0 - np.exp(-np.maximum(t, 0.0) / tau)


def _bin_widths(omega_p: float, scale: float, count: int) -> NDArray[np.float64]:
    """Frequency bin width [rad/s] of each component.

    For three components these are VRX's widths w_p [1 - 1/s, (s - 1/s)/2, s - 1]; in general each
    component spans half the gap to each neighbour, the end ones the full gap to their only
    neighbour (which gives VRX's values for three).
    """
    n = np.arange(count) - (count - 1) / 2.0
    omega = omega_p * scale**n
    if count == 1:
        return np.array([omega_p * (scale - 1.0 / scale) / 2.0])
    gaps = np.diff(omega)
    widths = np.empty(count)
    widths[0], widths[-1] = gaps[0], gaps[-1]
    widths[1:-1] = 0.5 * (gaps[:-1] + gaps[1:])
    return widths
