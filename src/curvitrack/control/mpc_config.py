"""The typed configuration of the landing MPC: horizons, weights, constraints, solver, fallback.

Paper values (section "UAV Prediction and Control Model"): dt_p = 0.01 s, Mp = 100, Mc = 40,
alpha_L = 1200, h_d = 1.1. The paper leaves S and T "configurable"; the defaults below were tuned
here on a 5 m step and the figure-8 chase of ``curvitrack bench mpc`` (docs/mpc.md).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator, model_validator

from curvitrack.configbase import Config
from curvitrack.control.constraints import ConstraintSet, constraint_set
from curvitrack.control.landing_cost import LandingCostConfig


class AxisWeights(Config):
    """Diagonal of S for one axis: weights on the error of the position, velocity, acceleration."""

    position: float = Field(
        ge=0.0, description="weight on position error [1/m^2] (heading: [1/rad^2])"
    )
    velocity: float = Field(
        ge=0.0, description="weight on velocity error [s^2/m^2] (heading: [s^2/rad^2])"
    )
    acceleration: float = Field(
        ge=0.0, description="weight on acceleration error [s^4/m^2] (heading: [s^4/rad^2])"
    )


class StateWeights(Config):
    """S (paper eq. 8): per-step weights on ``reference - predicted state``; x, y share a set."""

    horizontal: AxisWeights = AxisWeights(position=100.0, velocity=20.0, acceleration=0.5)
    vertical: AxisWeights = AxisWeights(position=100.0, velocity=20.0, acceleration=0.5)
    heading: AxisWeights = AxisWeights(position=50.0, velocity=5.0, acceleration=0.1)

    def per_axis(self) -> NDArray[np.float64]:
        """(4, 3) weights: rows x, y, z, heading; columns position, velocity, acceleration."""
        rows = (self.horizontal, self.horizontal, self.vertical, self.heading)
        return np.array([[w.position, w.velocity, w.acceleration] for w in rows])


class InputChangeWeights(Config):
    """T (paper eq. 8): weights on the change of the jerk between steps, per axis group."""

    horizontal: float = Field(1e-3, gt=0.0, description="x and y jerk change weight [s^6/m^2]")
    vertical: float = Field(1e-3, gt=0.0, description="z jerk change weight [s^6/m^2]")
    heading: float = Field(1e-3, gt=0.0, description="heading jerk change weight [s^6/rad^2]")

    def per_axis(self) -> NDArray[np.float64]:
        """(4,) weights in axis order x, y, z, heading."""
        return np.array([self.horizontal, self.horizontal, self.vertical, self.heading])


class SoftConstraintConfig(Config):
    """Penalty of the soft QP, solved for an axis only when its hard QP is infeasible (e.g. the
    initial state already breaks a bound). One slack per axis and bound kind (speed,
    acceleration), shared by all steps, relaxes the bound; the heavy linear (L1) weight makes the
    solver take the least violation, the quadratic weight keeps the QP strictly convex."""

    linear_weight: float = Field(
        1e6, gt=0.0, description="L1 penalty per unit of bound violation [1/(m/s) or 1/(m/s^2)]"
    )
    quadratic_weight: float = Field(
        1e2, gt=0.0, description="L2 penalty per squared unit of violation"
    )


class MPCConfig(Config):
    """Everything the landing MPC needs; ``constraints`` is an MRS set name or a ConstraintSet."""

    dt_p: float = Field(0.01, gt=0.0, description="prediction step [s] (paper: 0.01)")
    prediction_horizon: int = Field(100, ge=2, description="Mp, predicted steps (paper: 100)")
    control_horizon: int = Field(
        40, ge=1, description="Mc, free inputs; the last is held (paper: 40)"
    )
    constraints: ConstraintSet = Field(
        default_factory=lambda: constraint_set("fast"),
        description="speed/acceleration/jerk bounds: 'slow', 'medium', 'fast' (MRS) "
        "or a ConstraintSet",
    )
    state_weights: StateWeights = StateWeights()
    input_change_weights: InputChangeWeights = InputChangeWeights()
    landing: LandingCostConfig = LandingCostConfig()
    soft_constraints: SoftConstraintConfig = SoftConstraintConfig()
    command_lookahead_steps: int = Field(
        5,
        ge=1,
        description="predicted step whose velocity / heading rate is the inner-loop command "
        "(5 x 0.01 s = one 20 Hz control period: the velocity to reach by the next solve)",
    )
    landing_weight_floor: float = Field(
        1e-4,
        ge=0.0,
        le=1.0,
        description="J2 is left out of the QP while the sigmoid f is below this at every "
        "predicted step (far above the deck, after touchdown): alpha_L f < 0.12 s^2/m^2 against "
        "S's vertical velocity weight 20; saves the z Hessian update. 0: never left out",
    )
    solver: Literal["daqp", "osqp"] = Field("daqp", description="QP backend")
    split_axes: bool = Field(
        True,
        description="solve the four axis QPs (Mc jerks each) separately; False: the condensed "
        "QP (4 Mc jerks: the axis QPs stacked block-diagonally) as one problem",
    )
    solver_time_limit_s: float = Field(
        0.02, gt=0.0, description="time limit per QP solve [s] (20 Hz loop: 50 ms)"
    )
    daqp_primal_tol: float = Field(1e-9, gt=0.0, description="DAQP primal feasibility tolerance")
    daqp_iter_limit: int = Field(1000, ge=1, description="DAQP iteration limit per QP solve")
    osqp_eps: float | None = Field(
        None, gt=0.0, description="OSQP eps_abs = eps_rel; None: OSQP defaults"
    )

    @field_validator("constraints", mode="before")
    @classmethod
    def _named_set(cls, value: object) -> object:
        return constraint_set(value) if isinstance(value, str) else value

    @model_validator(mode="after")
    def _horizons(self) -> MPCConfig:
        if self.control_horizon > self.prediction_horizon:
            raise ValueError(
                f"control_horizon ({self.control_horizon}) must not exceed prediction_horizon "
                f"({self.prediction_horizon})"
            )
        if self.command_lookahead_steps > self.prediction_horizon:
            raise ValueError(
                f"command_lookahead_steps ({self.command_lookahead_steps}) must not exceed "
                f"prediction_horizon ({self.prediction_horizon})"
            )
        return self
