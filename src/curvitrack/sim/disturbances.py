"""Environmental disturbances on the hull: wind with gusts, current, planar wave forces.

Every disturbance is off by default (:class:`DisturbanceConfig` with zero speeds and the wave
forces disabled); then the vessel runs the undisturbed code and today's results stay the same.
:class:`Disturbances` is the seeded realisation of one run. Once per integration step
(:meth:`Disturbances.sample`) it returns the body-frame force and moment (X, Y, N) that wind and
waves put on the hull and the world-frame water velocity (cx, cy); the vessel model
(:mod:`curvitrack.sim.vessel`) holds them over the RK4 step and lets its damping act on the
velocity relative to the water. docs/simulator.md ("Disturbances") lists every model and source.

Wind (VRX ``usv_gazebo_wind_plugin``, after Sarda et al. 2016, "Station-keeping control of an
unmanned surface vehicle exposed to current and wind disturbances", Ocean Eng. 127): the wind
speed is a mean plus a gust g, a first-order (Ornstein-Uhlenbeck) filtered white noise::

    g_dot = (-g + K sqrt(2 tau) w(t)) / tau      (stationary std K, time constant tau)

discretised exactly per step (VRX integrates the same process with Euler steps; it starts at
g = 0, as here). With the wind velocity W (world frame, blowing toward ``direction``) in body
axes (wu, wv), the force and moment are VRX's::

    X = c_x wu |wu|,   Y = c_y wv |wv|,   N = -2 c_z wu wv

VRX's code uses the wind rotated into the body frame without subtracting the hull's velocity
(it computes the apparent wind but does not use it); ``WindConfig.apparent`` (default True) uses
the apparent wind W - V_hull, the physical reading of "relative wind".

Current: a uniform water velocity of constant direction whose speed is constant or varies slowly,
``speed + variation sin(2 pi t / period)``. The hull's damping acts on the velocity relative to
the water (Fossen 2021, sec. 10.3: nu_r = nu - nu_c); inertia and Coriolis terms keep the velocity
over ground (exact for the rigid body; for the added mass it neglects the current's rotation in
the body frame, r x nu_c, small at our current speeds).

Planar wave forces: the first-order Froude-Krylov force of the wave components of
:class:`~curvitrack.sim.waves.WaveField` (the same ones that move the deck). A deep-water linear
component of amplitude a, frequency w, wave number k and phase theta = k . p - w t + phi
accelerates the water at the surface by a w^2 sin(theta) along its direction; the undisturbed
pressure field pushes a slender hull of displaced volume V = m / rho and waterline length L with
rho (V / L) times that acceleration per metre. Integrated along the hull (body x from -L/2 to
L/2, the phase growing by kappa x with kappa = k cos(beta), beta the wave direction relative to
the heading)::

    X = rho V a w^2 cos(beta) sin(theta0) sinc(kappa L / 2)
    Y = rho V a w^2 sin(beta) sin(theta0) sinc(kappa L / 2)
    N = rho (V / L) a w^2 sin(beta) cos(theta0) 2 (sin z - z cos z) / kappa^2,  z = kappa L / 2

summed over the components and ramped in with the waves. Evaluated at the surface (no e^{kz}
decay over the draft: the draft is small against the >= 17 m wavelengths); no diffraction,
radiation or second-order drift.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.sim.vessel_presets import VesselParams
from curvitrack.sim.waves import WaveField

#: sea-water density [kg/m^3] for the hull's displaced volume (ITTC 7.5-02-01-03, 15 C)
RHO_SEA = 1025.0
#: how many gust noise samples are drawn at once
_NOISE_BLOCK = 4096


class WindConfig(Config):
    """Wind on the hull (VRX ``usv_gazebo_wind_plugin`` names in brackets)."""

    mean_speed: float = Field(
        0.0, ge=0.0, description="mean wind speed [m/s] (<wind_mean_velocity>)"
    )
    gust_std: float = Field(
        0.0,
        ge=0.0,
        description="gust standard deviation K [m/s] (<var_wind_gain_constants>: the stationary "
        "std of VRX's filtered noise)",
    )
    gust_tau: float = Field(
        2.0, gt=0.0, description="gust time constant tau [s] (<var_wind_time_constants>)"
    )
    direction_deg: float | None = Field(
        None,
        description="direction the wind blows toward [deg], CCW from east (<wind_direction>); "
        "None: drawn uniformly per seed",
    )
    coefficients: tuple[float, float, float] = Field(
        (0.5, 0.5, 0.33),
        description="c_x [N s^2/m^2], c_y [N s^2/m^2], c_z [N s^2/m] (<coeff_vector>; VRX's "
        "WAM-V: 0.5 0.5 0.33)",
    )
    apparent: bool = Field(
        True,
        description="use the apparent wind (wind minus hull velocity); False: VRX's code, the "
        "wind in body axes alone",
    )

    @property
    def active(self) -> bool:
        """Whether the wind acts at all."""
        return self.mean_speed > 0.0 or self.gust_std > 0.0


class CurrentConfig(Config):
    """A uniform water velocity, constant or slowly varying in speed."""

    speed: float = Field(0.0, ge=0.0, description="mean current speed [m/s]")
    direction_deg: float | None = Field(
        None,
        description="direction the water flows toward [deg], CCW from east; None: drawn "
        "uniformly per seed",
    )
    variation: float = Field(
        0.0, ge=0.0, description="amplitude of the slow sinusoidal speed variation [m/s]"
    )
    variation_period: float = Field(600.0, gt=0.0, description="period of the speed variation [s]")

    @property
    def active(self) -> bool:
        """Whether there is any current."""
        return self.speed > 0.0 or self.variation > 0.0


class WaveForceConfig(Config):
    """First-order Froude-Krylov wave forces in surge, sway and yaw."""

    enabled: bool = Field(False, description="apply the planar wave forces")
    water_density: float = Field(RHO_SEA, gt=0.0, description="water density rho [kg/m^3]")

    @property
    def active(self) -> bool:
        """Whether the wave forces act."""
        return self.enabled


class DisturbanceConfig(Config):
    """All disturbances on the hull; each one is off by default."""

    wind: WindConfig = Field(default_factory=WindConfig, description="wind and gusts")
    current: CurrentConfig = Field(default_factory=CurrentConfig, description="water current")
    wave_forces: WaveForceConfig = Field(
        default_factory=WaveForceConfig, description="planar Froude-Krylov wave forces"
    )

    @property
    def active(self) -> bool:
        """Whether any disturbance acts (False: the vessel runs the undisturbed code)."""
        return self.wind.active or self.current.active or self.wave_forces.active


def disturbance_rng(seed: int) -> np.random.Generator:
    """The generator of a run's disturbances: its own stream, apart from waves and sensors."""
    return np.random.default_rng([int(seed), 0x57494E44])  # "WIND"


class Disturbances:
    """The seeded disturbances of one run (module docstring for the models).

    Args:
        config: which disturbances act and how strongly.
        vessel: the hull (mass and ``hull_length`` for the wave forces).
        waves: the run's wave field (the wave forces use its components; None: no wave forces).
        seed: the run's seed (random directions and the gust noise).

    Raises:
        InputError: wave forces on a hull without ``hull_length``.
    """

    def __init__(
        self,
        config: DisturbanceConfig,
        vessel: VesselParams,
        waves: WaveField | None,
        seed: int,
    ) -> None:
        self.config = config
        rng = disturbance_rng(seed)
        wind, current = config.wind, config.current
        # the two directions are always drawn in this order, so one does not shift the other
        random_wind, random_current = rng.uniform(0.0, 360.0, 2)
        self.wind_direction = math.radians(
            random_wind if wind.direction_deg is None else wind.direction_deg
        )
        self.current_direction = math.radians(
            random_current if current.direction_deg is None else current.direction_deg
        )
        self._rng = rng
        self._noise: list[float] = []
        self.gust = 0.0
        # the per-step constants, looked up once
        self._wind_on, self._current_on = wind.active, current.active
        self._wind_mean, self._gust_std, self._apparent = (
            wind.mean_speed,
            wind.gust_std,
            wind.apparent,
        )
        self._wind_cos, self._wind_sin = (
            math.cos(self.wind_direction),
            math.sin(self.wind_direction),
        )
        self._wind_coefficients = wind.coefficients
        self._gust_dt = self._gust_decay = self._gust_gain = math.nan
        self._current = (
            current.speed * math.cos(self.current_direction),
            current.speed * math.sin(self.current_direction),
        )
        self._wave_terms: list[tuple[float, ...]] = []
        if config.wave_forces.active and waves is not None:
            self._wave_terms = _wave_force_terms(config.wave_forces, vessel, waves)
        self._wave_tau = waves.config.tau if waves is not None else 1.0

    def current_velocity(self, t: float) -> tuple[float, float]:
        """The water velocity (cx, cy) [m/s] in the world frame at time ``t`` [s]."""
        c = self.config.current
        if not c.active:
            return 0.0, 0.0
        if c.variation == 0.0:
            return self._current
        speed = c.speed + c.variation * math.sin(2.0 * math.pi * t / c.variation_period)
        return speed * math.cos(self.current_direction), speed * math.sin(self.current_direction)

    def wind_speed(self) -> float:
        """The wind speed now [m/s]: the mean plus the current gust."""
        return self.config.wind.mean_speed + self.gust

    def sample(
        self, t: float, dt: float, x: float, y: float, heading: float, vx: float, vy: float
    ) -> tuple[float, float, float, float, float]:
        """Disturbance at time ``t`` [s] for a step of ``dt`` [s], hull at (x, y) [m], heading
        [rad], velocity over ground (vx, vy) [m/s] (world): body-frame X [N], Y [N], N [N m] of
        wind and waves, and the world-frame current (cx, cy) [m/s]. Advances the gust by dt."""
        ch, sh = math.cos(heading), math.sin(heading)
        fx = fy = fn = 0.0
        if self._wind_on:
            speed = self._wind_mean + self.gust
            wx, wy = speed * self._wind_cos, speed * self._wind_sin
            if self._apparent:
                wx, wy = wx - vx, wy - vy
            wu, wv = ch * wx + sh * wy, ch * wy - sh * wx
            cx_, cy_, cz_ = self._wind_coefficients
            fx, fy, fn = cx_ * wu * abs(wu), cy_ * wv * abs(wv), -2.0 * cz_ * wu * wv
            if self._gust_std > 0.0:
                self._advance_gust(dt)
        if self._wave_terms:
            wx_, wy_, wn_ = self._wave_force(t, x, y, ch, sh)
            fx, fy, fn = fx + wx_, fy + wy_, fn + wn_
        cx, cy = self.current_velocity(t) if self._current_on else (0.0, 0.0)
        return fx, fy, fn, cx, cy

    def sample_state(self, t: float, dt: float, state) -> tuple[float, float, float, float, float]:
        """:meth:`sample` for a :class:`~curvitrack.sim.vessel.VesselState` (its position,
        heading and body velocity)."""
        c, s = math.cos(state.heading), math.sin(state.heading)
        vx, vy = state.surge * c - state.sway * s, state.surge * s + state.sway * c
        return self.sample(t, dt, state.x, state.y, state.heading, vx, vy)

    def _advance_gust(self, dt: float) -> None:
        """The exact discrete step of the gust's Ornstein-Uhlenbeck process over ``dt``."""
        if not self._noise:
            self._noise = self._rng.standard_normal(_NOISE_BLOCK).tolist()
        if dt != self._gust_dt:
            self._gust_dt = dt
            self._gust_decay = math.exp(-dt / self.config.wind.gust_tau)
            self._gust_gain = self._gust_std * math.sqrt(1.0 - self._gust_decay**2)
        self.gust = self._gust_decay * self.gust + self._gust_gain * self._noise.pop()

    def _wave_force(
        self, t: float, x: float, y: float, ch: float, sh: float
    ) -> tuple[float, float, float]:
        """The Froude-Krylov X, Y, N (module docstring) of every component, ramped in; the
        strip integrals sinc(z) and int x sin(kappa x) dx, z = kappa L / 2, by their series
        near z = 0 where the closed forms lose precision."""
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        sin, cos = math.sin, math.cos
        fx = fy = fn = 0.0
        for gain, kx, ky, w, phi, inv_k, half in self._wave_terms:
            theta = kx * x + ky * y - w * t + phi
            kappa = kx * ch + ky * sh  # k cos(beta): the wave number along the hull
            lateral = (ky * ch - kx * sh) * inv_k  # sin(beta)
            z = kappa * half
            if -1e-4 < z < 1e-4:
                along, arm = 1.0 - z * z / 6.0, kappa * half**3 * (2.0 / 3.0)
            else:
                sz, cz = sin(z), cos(z)
                along, arm = sz / z, 2.0 * (sz - z * cz) / (kappa * kappa)
            f = gain * sin(theta) * along
            fx += f * kappa * inv_k
            fy += f * lateral
            fn += gain * lateral * cos(theta) * arm / (2.0 * half)
        ramp = 1.0 - math.exp(-t / self._wave_tau)
        return ramp * fx, ramp * fy, ramp * fn


def _wave_force_terms(
    config: WaveForceConfig, vessel: VesselParams, waves: WaveField
) -> list[tuple[float, ...]]:
    """Per component: rho V a w^2, kx, ky, w, phase, 1 / |k|, L / 2 (the force's constants)."""
    if vessel.hull_length is None:
        raise InputError(
            f"vessel {vessel.name!r}: wave forces need its hull_length, which is not set"
        )
    volume = vessel.mass / config.water_density
    terms: list[tuple[float, ...]] = []
    columns = (waves.amplitude, waves.kx, waves.ky, waves.omega, waves.phase)
    for a, kx, ky, w, phi in zip(*(c.tolist() for c in columns), strict=True):
        gain = config.water_density * volume * a * w * w
        terms.append((gain, kx, ky, w, phi, 1.0 / math.hypot(kx, ky), 0.5 * vessel.hull_length))
    return terms
