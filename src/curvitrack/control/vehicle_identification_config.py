"""Search ranges and acceptance thresholds of the vehicle identification
(:func:`curvitrack.control.vehicle_identification.identify_vehicle`,
docs/vehicle-identification.md)."""

from __future__ import annotations

from pydantic import Field

from curvitrack.configbase import Config


class IdentificationConfig(Config):
    """Search ranges and acceptance thresholds of :func:`~curvitrack.control.
    vehicle_identification.identify_vehicle`."""

    max_response_time: float = Field(
        5.0,
        gt=0.0,
        description="upper bound of the fitted response time tau [s]; VehicleLimits accepts up "
        "to 5 s",
    )
    max_delay: float = Field(
        0.5,
        ge=0.0,
        le=1.0,
        description="upper bound of the fitted delay d [s]; VehicleLimits.command_delay accepts "
        "up to 1 s, and a multicopter's velocity loop with mavros transport is tens of ms "
        "(chosen here with a wide margin)",
    )
    max_delay_grid_points: int = Field(
        201,
        ge=2,
        description="most delay grid points: the grid steps by the log's sample time, or by "
        "max_delay / (points - 1) when that is coarser, so a 1 kHz log costs no more than a "
        "100 Hz one (chosen here)",
    )
    response_time_tolerance: float = Field(
        1e-4,
        gt=0.0,
        description="absolute tolerance of the bounded minimisation over tau [s] (chosen here, "
        "well below the printed 1 ms)",
    )
    delay_tolerance: float = Field(
        1e-4,
        gt=0.0,
        description="absolute tolerance of the refining minimisation over d [s] (chosen here, "
        "well below the printed 1 ms)",
    )
    bound_margin: float = Field(
        1e-3,
        gt=0.0,
        description="a fitted tau or d within this of its upper search bound counts as at the "
        "bound: the true value may lie beyond it [s] (chosen here)",
    )
    min_command_change: float = Field(
        0.2,
        gt=0.0,
        description="an axis whose command never moves more than this from its smallest to its "
        "largest value is not excited: nothing to fit [m/s] (chosen here, several times the "
        "noise of a multicopter's velocity estimate)",
    )
    min_r_squared: float = Field(
        0.9,
        ge=0.0,
        le=1.0,
        description="a fit explaining less than this fraction of the measured velocity's "
        "variance is reported as poor, not as numbers [fraction] (chosen here; measured fits of "
        "step tests: docs/vehicle-identification.md)",
    )
    max_horizontal_mismatch: float = Field(
        0.2,
        ge=0.0,
        description="warn when the x and y response times differ by more than this fraction of "
        "their mean: one horizontal_response_time does not describe both (chosen here)",
    )
    max_delay_spread: float = Field(
        0.05,
        ge=0.0,
        description="warn when the x and y delays differ by more than this: the one horizontal "
        "command_delay (their larger) then makes the faster axis act earlier than the plan "
        "assumes [s] (chosen here: several samples of a 50-100 Hz log, far beyond the fit's "
        "scatter; docs/results/vehicle-identification.md)",
    )
    uniform_step_tolerance: float = Field(
        0.01,
        gt=0.0,
        lt=0.5,
        description="a log whose time steps all lie within this fraction of their median is "
        "fitted on its own samples; otherwise it is resampled on a uniform grid of the median "
        "step (velocity interpolated linearly, command held) [fraction] (chosen here)",
    )
    min_samples: int = Field(
        20,
        ge=3,
        description="fewest samples a log must have (chosen here; a useful step test has "
        "thousands)",
    )
