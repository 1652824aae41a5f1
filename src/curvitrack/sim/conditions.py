"""The ladder of conditions: ``ideal``, ``vrx``, ``rough``, fixed before any run.

Each rung is a :class:`Conditions`: the waves, the disturbances on the hull
(:mod:`curvitrack.sim.disturbances`) and the UAV's localisation error
(:mod:`curvitrack.sim.localisation`). The values were set in advance and never
tuned; docs/simulator.md ("The ladder of conditions") lists them with their sources. ``ideal`` is
today's world (and the default everywhere), so every earlier number stays reproducible.
Directions are drawn per seed except the wind of ``vrx`` (toward 240 deg, VRX's example world).
"""

from __future__ import annotations

from pydantic import Field

from curvitrack.configbase import Config
from curvitrack.errors import InputError
from curvitrack.sim.disturbances import (
    CurrentConfig,
    DisturbanceConfig,
    WaveForceConfig,
    WindConfig,
)
from curvitrack.sim.localisation import LocalisationErrorConfig
from curvitrack.sim.waves import sea_state as sea_state_config


class Conditions(Config):
    """One rung: waves, disturbances on the hull, and the UAV's localisation error."""

    sea_state: str = Field("vrx-task", description="wave preset (curvitrack.sim.waves)")
    disturbances: DisturbanceConfig = Field(
        default_factory=DisturbanceConfig, description="wind, current, planar wave forces"
    )
    localisation: LocalisationErrorConfig = Field(
        default_factory=LocalisationErrorConfig, description="the UAV state estimate's error"
    )
    meaning: str = Field("", description="one line: what the rung stands for")

    def with_sea_state(self, sea_state: str | None) -> Conditions:
        """This rung with its waves replaced by ``sea_state`` (None: unchanged); an unknown
        sea state is an :class:`InputError` listing the valid ones."""
        if sea_state is None:
            return self
        sea_state_config(sea_state)
        return self.model_copy(update={"sea_state": sea_state})


CONDITIONS: dict[str, Conditions] = {
    "ideal": Conditions(
        sea_state="vrx-task",
        meaning="today's world: VRX task waves move the deck, nothing pushes the hull, the UAV "
        "knows its state exactly",
    ),
    "vrx": Conditions(
        sea_state="vrx-task",
        disturbances=DisturbanceConfig(
            wind=WindConfig(mean_speed=5.0, gust_std=1.0, gust_tau=2.0, direction_deg=240.0),
            current=CurrentConfig(speed=0.2),
            wave_forces=WaveForceConfig(enabled=True),
        ),
        localisation=LocalisationErrorConfig(
            position_sigma=0.2, position_tau=30.0, attitude_sigma_deg=0.3, attitude_tau=5.0
        ),
        meaning="VRX's example world: wind 5 m/s toward 240 deg with 1 m/s gusts, 0.2 m/s "
        "current, wave forces, a GNSS-class UAV estimate",
    ),
    "rough": Conditions(
        sea_state="rough",
        disturbances=DisturbanceConfig(
            wind=WindConfig(mean_speed=10.0, gust_std=2.5, gust_tau=2.0),
            current=CurrentConfig(speed=0.5),
            wave_forces=WaveForceConfig(enabled=True),
        ),
        localisation=LocalisationErrorConfig(
            position_sigma=0.5, position_tau=30.0, attitude_sigma_deg=0.5, attitude_tau=5.0
        ),
        meaning="VRX ocean waves (gain 0.6), wind 10 m/s with 2.5 m/s gusts, 0.5 m/s current, "
        "wave forces, a worse UAV estimate",
    ),
}


def conditions(name: str) -> Conditions:
    """The rung called ``name``; :class:`InputError` listing the valid rungs otherwise."""
    try:
        return CONDITIONS[name]
    except (KeyError, TypeError):
        raise InputError(
            f"unknown conditions {name!r}; valid conditions: {', '.join(CONDITIONS)}"
        ) from None
