"""The landing MPC: condensed per-axis QPs with the sigmoid landing term, soft state bounds, qpmad.

Problem (paper eq. 8-10), for the state x_0 (12,) and the reference rows r_1 .. r_Mp (row m-1 of
``reference`` is the desired state at t_0 + m dt_p)::

    min_U  J1 + J2 + slack penalty
    J1 = sum_m (r_m - x_m)' S (r_m - x_m) + sum_k (u_k - u_{k-1})' T (u_k - u_{k-1})
    J2 = sum_m alpha_L f(h_m) (vz_deck_m - vz_m)^2
    x_{m+1} = D x_m + E u_min(m, Mc-1),   |u_k| <= jerk bound (hard),
    |v_m| <= speed + s_v,  |a_m| <= acceleration + s_a  (per axis, every predicted step)

The dynamics, S and T are block diagonal per axis (x, y, z, heading), so the problem splits into
four QPs of Mc jerks (``MPCConfig.split_axes``, the default), or is solved as the condensed QP of
4 Mc jerks: the same four axis QPs stacked block-diagonally. An axis group whose hard QP is
infeasible is re-solved with the two slacks s_v, s_a >= 0 per axis, penalised by an exact L1 plus
a small L2 weight. The QPs' layout, their parts built once and their solution per axis group are
:class:`~curvitrack.control.mpc_qp.AxisQPs`; per solve only the linear terms and bounds change,
and the z-axis Hessian while J2 is on. This module poses and checks the problem, evaluates J2's
f, and falls back to the braking line when a QP fails. f is evaluated on the
heights above the deck of a rollout of the previous solution's inputs from the current state, so
every solve stays a QP; while f is negligible at every step (``landing_weight_floor``) J2 is left
out, and an unchanged f keeps the z Hessian already in the solver. The per-solve vectors (the free
response, the linear terms, the row bounds, the plan's rollout and violation) are compiled
recursions over the horizon (:mod:`curvitrack.control.horizon_kernels`), O(Mp) per axis.

Heading references are unwrapped along the horizon, starting next to the current heading, so a
reference across +-pi turns the short way. ``u_{-1}`` is the first input of the previous solution.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from curvitrack.checks import as_finite
from curvitrack.control.horizon_kernels import (
    plan_violation,
    qp_terms,
    roll_plan,
    rollout,
)
from curvitrack.control.landing_cost import landing_cost, landing_weight
from curvitrack.control.mission_references import braking_line
from curvitrack.control.mpc_config import MPCConfig
from curvitrack.control.mpc_qp import Z_AXIS, AxisQPs
from curvitrack.control.uav_model import (
    ACCELERATION,
    AXES,
    N_AXES,
    N_INPUTS,
    N_STATES,
    POSITION,
    VELOCITY,
    TripleIntegratorModel,
)
from curvitrack.errors import InputError
from curvitrack.geometry import unwrap_headings

_HEADING = POSITION[AXES.index("heading")]
_Z_POSITION = POSITION[Z_AXIS]
_VELOCITY_COMMAND = np.array(VELOCITY[:3])  # x, y, z velocity in the state
_ACCELERATION_3 = np.array(ACCELERATION[:3])  # x, y, z acceleration in the state
_HEADING_RATE = int(VELOCITY[3])


@dataclass(frozen=True)
class MPCResult:
    """One MPC solution (world frame ENU, SI units).

    Attributes:
        inputs: (Mc, 4) jerks [m/s^3, rad/s^3]; the last one is held until Mp.
        states: (Mp, 12) predicted states x_1 .. x_Mp (a rollout of ``inputs`` from the state).
        velocity_command: (3,) the velocity command [m/s] for the vehicle: at the plan's step
            ``command_lookahead_steps`` + the command delay (in whole steps), the predicted
            velocity plus the response time times the predicted acceleration, c = v + lag a
            (the command a first-order-lag vehicle needs to fly the plan; the velocity itself
            for a zero response time).
        heading_rate_command: desired heading rate [rad/s] at the same step.
        status: ``"optimal"``; ``"relaxed"`` (the speed / acceleration bounds cannot all be met
            from this state: the soft QP took the least violation); or ``"fallback: <why>"``
            (solver failure: the braking line, states of :func:`~curvitrack.control.
            mission_references.braking_line` and zero inputs).
        solve_time_s: wall time of the whole ``solve`` call [s].
        qp_time_s: the part of it spent inside the QP solver (data update and solve) [s]; the
            rest is validation, building the QP's vectors and the rollout, the same for every
            solver.
        max_violation: largest violation of a speed / acceleration / jerk bound by the predicted
            states and inputs [SI units of the bound].
        previous_input: (4,) the u_{-1} this solution's input-change cost started from.
    """

    inputs: NDArray[np.float64]
    states: NDArray[np.float64]
    velocity_command: NDArray[np.float64]
    heading_rate_command: float
    status: str
    solve_time_s: float
    qp_time_s: float
    max_violation: float
    previous_input: NDArray[np.float64]

    @property
    def is_fallback(self) -> bool:
        return self.status.startswith("fallback")


class LandingMPC:
    """Follow-and-land MPC (paper section "UAV Prediction and Control Model").

    Args:
        config: horizons, weights, constraints, solver.
        response_times: (4,) [s] the first-order lag of the vehicle's velocity (x, y, z) and
            heading rate behind its command (docs/mpc.md, "The vehicle's response"): the
            constraint rows bound the command c = v + lag a and its rate a + lag j instead of
            the planned velocity and acceleration, and the command sent is c. Zeros: the
            paper's MPC.
        command_delays: (4,) [s] per axis (x, y, z, heading), the vehicle acts on a command
            this much later: that axis' command is taken that many steps (rounded) further
            along the plan (one number: the same for every axis).

    ``solve`` remembers the previous solution (input-change anchor, J2 heights, solver warm start);
    :meth:`reset` forgets it. Not thread-safe: one instance per control loop.
    """

    def __init__(
        self,
        config: MPCConfig | None = None,
        response_times: ArrayLike = (0.0, 0.0, 0.0, 0.0),
        command_delays: ArrayLike = 0.0,
    ) -> None:
        self.config = config if config is not None else MPCConfig()
        cfg = self.config
        self._response = as_finite("response_times", response_times, (N_AXES,)).copy()
        if (self._response < 0.0).any():
            raise InputError(f"response_times must be >= 0 s, got {self._response.tolist()}")
        delays = np.broadcast_to(np.asarray(command_delays, dtype=float), (N_AXES,))
        if not (np.isfinite(delays).all() and (delays >= 0.0).all()):
            raise InputError(f"command_delays must be finite times >= 0 s, got {delays.tolist()}")
        #: per axis, the plan's step whose command is sent: the lookahead plus the delay (whole
        #: steps); as rows of the plan's states
        steps = cfg.command_lookahead_steps + np.round(delays / cfg.dt_p).astype(int)
        if steps.max() > cfg.prediction_horizon:
            raise InputError(
                f"command_lookahead_steps + command_delays / dt_p = {steps.max()} steps "
                f"exceeds the prediction horizon ({cfg.prediction_horizon} steps)"
            )
        self._command_rows = steps - 1
        self.model = TripleIntegratorModel(cfg.dt_p)
        mp = self._mp = cfg.prediction_horizon
        self._mc = cfg.control_horizon
        self._tau = cfg.dt_p * np.arange(1, mp + 1, dtype=np.float64)  # reference rows ahead [s]
        self._buffers()
        self._qp = AxisQPs(cfg, self._response, self._plan_inputs)
        self._speed, self._acc, self._jerk = self._qp.speed, self._qp.acc, self._qp.jerk
        self.reset()

    def _buffers(self) -> None:
        """Per-solve buffers (the 12-state layout, (Mp, 12)), so that ``solve`` allocates
        little."""
        mp, mc = self._mp, self._mc
        self._frees = np.empty((mp, N_STATES))  # the free response x_free,1 .. x_free,Mp
        self._residual = np.empty((mp, N_STATES))  # the per-step weights y of the linear terms
        self._headings = np.empty(mp)  # the reference's headings, unwrapped
        self._previous_plan = np.empty((mp, N_STATES))  # the previous jerks' rollout (J2's f)
        self._no_deck_vz = np.zeros(mp)  # deck_vz with J2 off (never written)
        self._plan_inputs = np.empty((mc, N_INPUTS))  # the jerks the QPs return

    # ----------------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the previous solution: zero previous input, cold solvers."""
        self._previous_inputs = np.zeros((self._mc, N_INPUTS))  # u_{-1} is the first row
        self._qp.reset()

    def set_previous_solution(self, inputs: ArrayLike) -> None:
        """Take ``inputs`` (Mc, 4) [m/s^3, rad/s^3] as the previous solution: the next ``solve``
        starts the input-change cost from ``inputs[0]`` and freezes J2's f on their rollout.
        Warm starts are kept. Lets another instance pose exactly the problem this one solves."""
        self._previous_inputs = as_finite("inputs", inputs, (self._mc, N_INPUTS)).copy()

    @property
    def previous_input(self) -> NDArray[np.float64]:
        """(4,) the u_{-1} that the next ``solve`` (and ``cost`` by default) starts from."""
        return self._previous_inputs[0].copy()

    @property
    def previous_inputs(self) -> NDArray[np.float64]:
        """(Mc, 4) the previous solution the next ``solve`` starts from (zeros after a reset or
        a fallback); :meth:`set_previous_solution` of another instance poses the same problem."""
        return self._previous_inputs.copy()

    def warm_up(self) -> None:
        """Load (the first time on a machine: compile) the compiled kernels of :meth:`solve`'s
        fallback, which a flight reaches only at its first solver failure: the braking plan and
        its violation, on this MPC's buffers (they hold no state between solves). The solve
        itself is loaded by the first solve, or by :meth:`Autopilot.warm_up
        <curvitrack.control.autopilot.Autopilot.warm_up>`'s synthetic flight."""
        states = self._braking_plan(np.zeros(N_STATES))
        plan_violation(
            states, self._plan_inputs, self._speed, self._acc, self._jerk, self._response
        )

    # ----------------------------------------------------------------------------------------
    def solve(
        self,
        state: ArrayLike,
        reference: ArrayLike,
        deck_z: ArrayLike | None = None,
        deck_vz: ArrayLike | None = None,
    ) -> MPCResult:
        """Solve one MPC step.

        Args:
            state: (12,) current UAV state (layout in :mod:`curvitrack.control.uav_model`).
            reference: (Mp, 12) desired states x*_1 .. x*_Mp; what S weighs: see docs/mpc.md.
            deck_z, deck_vz: (Mp,) predicted deck height [m] and vertical velocity [m/s];
                given together, they switch J2 on.

        Raises:
            InputError: wrong shapes or non-finite values (a ValueError), naming the argument
                and index. Solver failures never raise: they return the braking line's command.
        """
        start = time.perf_counter()
        state, reference, deck = self._validate(state, reference, deck_z, deck_vz)
        unwrap_headings(float(state[_HEADING]), reference[:, _HEADING], out=self._headings)
        previous_input = self._previous_inputs[0].copy()
        self._qp.qp_time_s = 0.0
        try:
            solved, status = self._solve_axes(state, reference, deck, previous_input)
        except Exception as error:
            solved, status = False, f"{type(error).__name__}: {error}"
        states = np.empty((self._mp, N_STATES))  # the result's own array
        if solved:
            violation = roll_plan(
                self.model.d_axis, self.model.e_axis, state, self._plan_inputs,
                self._speed, self._acc, self._jerk, self._response, states,
            )  # fmt: skip
            if not violation < math.inf:  # NaN: a non-finite jerk or predicted state
                solved, status = False, "non-finite solver output"
        if not solved:
            status = f"fallback: {status}"
            self.reset()
            states = self._braking_plan(state)
            violation = plan_violation(
                states, self._plan_inputs, self._speed, self._acc, self._jerk, self._response
            )
        inputs = self._plan_inputs.copy()
        if solved:
            self._previous_inputs = inputs.copy()
        rows = self._command_rows
        velocity = states[rows[:3], _VELOCITY_COMMAND]
        acceleration = states[rows[:3], _ACCELERATION_3]
        return MPCResult(
            inputs=inputs,
            states=states,
            velocity_command=velocity + self._response[:3] * acceleration,
            heading_rate_command=float(states[rows[3], _HEADING_RATE]),
            status=status,
            solve_time_s=time.perf_counter() - start,
            qp_time_s=self._qp.qp_time_s,
            max_violation=max(violation, 0.0),
            previous_input=previous_input,
        )

    def cost(
        self,
        state: ArrayLike,
        reference: ArrayLike,
        inputs: ArrayLike,
        deck_z: ArrayLike | None = None,
        deck_vz: ArrayLike | None = None,
        previous_input: ArrayLike | None = None,
    ) -> float:
        """J1 + J2 of the input sequence ``inputs`` (Mc, 4) from ``state`` (paper eq. 8).

        f in J2 is evaluated on the heights of this rollout (the paper's cost); ``previous_input``
        (4,) is u_{-1}, by default the one the next ``solve`` starts from.
        """
        state, reference, deck = self._validate(state, reference, deck_z, deck_vz)
        reference = reference.copy()
        reference[:, _HEADING] = unwrap_headings(float(state[_HEADING]), reference[:, _HEADING])
        inputs = as_finite("inputs", inputs, (self._mc, N_INPUTS))
        u_prev = (
            self._previous_inputs[0]
            if previous_input is None
            else as_finite("previous_input", previous_input, (N_INPUTS,))
        )
        states = self.model.rollout(state, inputs, self._mp)
        weights = np.concatenate(self.config.state_weights.per_axis())
        j1_states = float(np.sum(weights * (reference - states) ** 2))
        changes = np.diff(np.vstack([u_prev, inputs]), axis=0)
        j1_inputs = float(np.sum(self._qp.changes * changes**2))
        j2 = 0.0
        if deck is not None:
            z = states[:, POSITION[Z_AXIS]]
            j2 = landing_cost(
                z - deck[0], states[:, VELOCITY[Z_AXIS]], deck[1], self.config.landing
            )
        return j1_states + j1_inputs + j2

    # ----------------------------------------------------------------------------------------

    def _solve_axes(
        self,
        state: NDArray[np.float64],
        reference: NDArray[np.float64],
        deck: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
        previous_input: NDArray[np.float64],
    ) -> tuple[bool, str]:
        """The QPs' per-solve vectors for ``state`` and ``reference`` (its headings unwrapped
        in ``_headings``), J2's weights, and the QPs solved (:meth:`AxisQPs.solve`): the jerks
        go to ``_plan_inputs``. Returns (solved, status), the status naming the failure when
        not solved."""
        qp = self._qp
        landing_weights = self._landing_weights(state, deck)
        model = self.model
        qp_terms(
            model.d_axis, model.e_axis, state, reference, self._headings, qp.state_weights,
            landing_weights, self._no_deck_vz if deck is None else deck[1], qp.changes,
            previous_input, self._speed, self._acc, self._response,
            self._frees, self._residual, qp.linear, qp.row_bounds,
        )  # fmt: skip
        return qp.solve(self._frees, qp.set_landing_weights(landing_weights))

    def _landing_weights(
        self,
        state: NDArray[np.float64],
        deck: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
    ) -> NDArray[np.float64]:
        """J2's weights 2 alpha_L f(h_m) (Mp,) (paper eq. 9-10), with f frozen at the heights h
        above ``deck``'s z of the previous solution's jerks rolled out from ``state``; the zero
        weights (J2 off) without a deck or while f is below ``landing_weight_floor`` at every
        step."""
        if deck is None:
            return self._qp.zero_weights
        model, plan = self.model, self._previous_plan
        rollout(model.d_axis, model.e_axis, state, self._previous_inputs, plan)
        heights = plan[:, _Z_POSITION] - deck[0]
        f = landing_weight(heights, self.config.landing)
        if f.max() < self.config.landing_weight_floor:
            return self._qp.zero_weights
        return 2.0 * self.config.landing.alpha_l * f

    def _braking_plan(self, state: NDArray[np.float64]) -> NDArray[np.float64]:
        """The fallback plan: the braking line (:func:`~curvitrack.control.mission_references.
        braking_line`, the project's one braking rule) from ``state`` at the horizontal
        acceleration bound, height and heading held, as its states (Mp, 12); zero jerks."""
        deceleration = float(self._acc[AXES.index("x")])
        self._plan_inputs.fill(0.0)
        return braking_line(state, self._tau, deceleration, 0.0, float(state[_Z_POSITION]))

    def _validate(
        self,
        state: ArrayLike,
        reference: ArrayLike,
        deck_z: ArrayLike | None,
        deck_vz: ArrayLike | None,
    ) -> tuple[
        NDArray[np.float64],
        NDArray[np.float64],
        tuple[NDArray[np.float64], NDArray[np.float64]] | None,
    ]:
        """The arguments of ``solve`` and ``cost`` checked (the reference's headings as given)."""
        state = as_finite("state", state, (N_STATES,))
        reference = as_finite("reference", reference, (self._mp, N_STATES))
        if (deck_z is None) != (deck_vz is None):
            raise InputError("deck_z and deck_vz must be given together (both switch J2 on)")
        if deck_z is None or deck_vz is None:  # both or neither (just checked)
            return state, reference, None
        deck = (
            as_finite("deck_z", deck_z, (self._mp,)),
            as_finite("deck_vz", deck_vz, (self._mp,)),
        )
        return state, reference, deck
