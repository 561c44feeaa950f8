"""Share the load after contact: adjust EE2's push until both hands' measured wrench norms
agree (beyond the paper, which stopped after one contact).

At one support point the push magnitude ``s`` is the only free quantity. Each push is
followed by a still reading; the EE1 and EE2 wrenches are fitted, per component, as affine
in the force actually reached (the reading before the first push is ``s = 0``), which is
exact for a frictionless rigid contact and a good local model with friction. On that
*measured* model the next force is, among those whose predicted EE2/EE1 norm ratio lies in
the band, the one that makes the larger of the two loads smallest, within the hand's force
limit; when the last reading was in the band with EE1 not reduced enough (a verifying
reading that sagged), the force in the band that leaves EE1 the least instead. The
loop stops when a reading lies in the band with EE1 reduced enough (success), when the
model says the band cannot be reached below the force limit, when the force would not
change, or after ``max_iterations`` pushes.

The model is in the force *reached*; a robot whose force control misses the command
(MuJoCo seed-0 chair g4: 142.5 N commanded, 130.8 N reached, EE2/EE1 0.79 with the model's
best force at the cap) is commanded the model's force scaled by the last command over what
it reached, up to the hand's force limit, so the push gets to where the model says. A
balance may go on from an earlier one's pushes (``history``: the supports' re-balance when
the verifying reading drifted out of the band).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.config import BalanceConfig
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.robot import PushResult, RobotLimits

__all__ = ["BalanceOutcome", "BalanceSession", "balance_at", "with_reading"]

Array = NDArray[np.float64]

#: Forces tried on the fitted model between the smallest push and the limit.
_FORCE_GRID = 400
#: A new force this close to the last one (N) would not change the reading; a push that
#: reached within this of its command needs no correction of the next command.
_FORCE_STEP_MIN_N = 0.25


class BalanceSession(Protocol):
    """What the balance loop needs from the running trial."""

    @property
    def limits(self) -> RobotLimits:
        """The robot's limits."""
        ...

    def push(self, point_m: Array, direction: Array, force_n: float) -> PushResult:
        """Push (raises the robot's errors)."""
        ...

    def read(self, duration_s: float) -> WrenchSummary:
        """Read and summarise both sensors (logged)."""
        ...

    def emit(self, kind: str, **data: Any) -> None:
        """Log an event in the current state."""
        ...


@dataclass(frozen=True)
class BalanceOutcome:
    """How balancing at one support point ended."""

    shared: bool
    """Both norms within the band and EE1 reduced enough."""
    summary: WrenchSummary | None
    """The last reading with the push on (None when no push reached the object)."""
    force_n: float
    """Last push force reached, N."""
    pushes: int
    """Pushes made."""
    reason: str
    """``"shared"``, ``"lost_contact"``, ``"force_limit"``, ``"no_reduction"`` or
    ``"not_converged"``."""
    detail: str
    """One line on why."""
    forces_n: tuple[float, ...] = ()
    """Forces reached by the pushes made, N, in order (k,)."""
    readings: tuple[Array, ...] = ()
    """The still reading after each push (k,) of (12,): f1, τ1, f2, τ2 (N, N·m)."""
    command_n: float = 0.0
    """Last push force commanded, N (0 when none was)."""


def with_reading(outcome: BalanceOutcome, reading: WrenchSummary) -> BalanceOutcome:
    """``outcome`` with one more still reading at its last force (the verification),
    as the ``history`` a re-balance at the same point starts from."""
    return replace(
        outcome,
        summary=reading,
        forces_n=(*outcome.forces_n, outcome.force_n),
        readings=(*outcome.readings, _vector(reading)),
    )


def _norm_pair(s: WrenchSummary, limits: RobotLimits, norm: str) -> tuple[float, float]:
    return s.norms(limits, norm)


def _predict(forces: Array, readings: Array, s: Array) -> Array:
    """Affine fit of each reading component (k, 12) in the force (k,), evaluated at s (q,)."""
    A = np.column_stack([np.ones_like(forces), forces])
    coef, *_ = np.linalg.lstsq(A, readings, rcond=None)
    out: Array = np.column_stack([np.ones_like(s), s]) @ coef
    return out


def _model_norms(w: Array, limits: RobotLimits, norm: str) -> tuple[Array, Array]:
    f1, t1, f2, t2 = (np.linalg.norm(w[:, i : i + 3], axis=1) for i in (0, 3, 6, 9))
    if norm == "limits":
        return (
            f1 / limits.ee1_max_force_n + t1 / limits.ee1_max_torque_nm,
            f2 / limits.ee2_max_force_n + t2 / limits.ee2_max_torque_nm,
        )
    return f1 + t1, f2 + t2


def _vector(s: WrenchSummary) -> Array:
    return np.concatenate([s.f1_n, s.tau1_nm, s.f2_n, s.tau2_nm])


def _command(target_n: float, commanded_n: float, reached_n: float, cap_n: float) -> float:
    """The command (N) expected to reach ``target_n``: scaled by how the last push of
    ``commanded_n`` fell short of or passed it (``reached_n``), when it missed by more than
    ``_FORCE_STEP_MIN_N``; at most ``cap_n`` (the hand's limit)."""
    if reached_n > 0 and abs(reached_n - commanded_n) > _FORCE_STEP_MIN_N:
        return float(min(target_n * commanded_n / reached_n, cap_n))
    return target_n


def balance_at(
    session: BalanceSession,
    point_m: Array,
    direction: Array,
    force_n: float,
    before: WrenchSummary,
    initial_ee1_norm: float,
    config: BalanceConfig,
    dwell_s: float,
    max_ee1_torque_nm: float = float("inf"),
    history: BalanceOutcome | None = None,
) -> BalanceOutcome:
    """Push at ``point_m`` (3,) along ``direction`` (3,) (EE1 frame) and adjust the force
    until the measured load is shared (module docstring).

    Parameters
    ----------
    session
        The running trial (pushes, readings, log).
    point_m, direction
        Support point, m, and unit push direction into the object.
    force_n
        First push force, N (clipped to the limits); with ``history``, the force of the
        push still on (its last command).
    before
        The reading with EE2 off the object (``s = 0``).
    initial_ee1_norm
        EE1's norm holding alone (in ``config.norm``), the reduction's reference.
    config
        Band, norm, iteration cap, force limits.
    dwell_s
        Reading after each push, s.
    max_ee1_torque_nm
        Forces whose modelled EE1 torque exceeds this are not commanded (the grip's known
        hold, :attr:`~heftkit.behaviour.trial.Trial.torque_ceiling_nm`), N·m.
    history
        An earlier balance at this point whose pushes (``forces_n``, ``readings``) the
        model starts from; the first force is then the model's, not ``force_n``.

    Raises
    ------
    RobotError
        A child raised by the robot's push other than ForceLimitError (the caller maps it).
    """
    limits = session.limits
    s_max = config.force_fraction_limit * limits.ee2_max_force_n
    lo, hi = config.ratio_band
    s = float(np.clip(force_n, config.min_force_n, s_max))
    forces: list[float] = [0.0]
    readings: list[Array] = [_vector(before)]
    last: WrenchSummary | None = None
    reached = 0.0
    if history is not None and history.forces_n:
        forces += list(history.forces_n)
        readings += list(history.readings)
        reached = history.forces_n[-1]
        last = history.summary
        s = history.command_n or float(force_n)
        n1, n2 = _norm_pair(last, limits, config.norm) if last is not None else (1.0, 0.0)
        step = _next_force(
            forces, readings, s, reached, initial_ee1_norm, config, limits, max_ee1_torque_nm,
            (n2 / n1 if n1 > 0 else float("inf"), 1.0 - n1 / initial_ee1_norm),
        )  # fmt: skip
        if isinstance(step, tuple):
            return _outcome(False, last, reached, 0, step, forces, readings, s)
        s = step
    commanded = s
    for k in range(config.max_iterations):
        res = session.push(point_m, direction, s)
        commanded = s
        lost = None
        if res.slid:
            # the hand slid along the surface: the point does not hold the push (a robot
            # reports it; MuJoCo seed-0 hand_truck g3 ran 0.21 m up a wheel's face and jammed)
            lost = (
                f"EE2 slid along the surface from {np.round(point_m, 3).tolist()} m to "
                f"{np.round(res.point_m, 3).tolist()} m (EE1 frame) at "
                f"{float(res.force_n):.0f} N of {s:.0f} N"
            )
        elif not res.in_contact:
            lost = f"EE2 found no surface at {np.round(point_m, 3).tolist()} m (EE1 frame)"
        if lost is not None:
            return _outcome(
                False, last, reached, k + 1, ("lost_contact", lost), forces, readings, s
            )
        reached = float(res.force_n)
        last = session.read(dwell_s)
        n1, n2 = _norm_pair(last, limits, config.norm)
        ratio = n2 / n1 if n1 > 0 else float("inf")
        reduction = 1.0 - n1 / initial_ee1_norm
        session.emit(
            "balance",
            iteration=k,
            force_cmd_n=s,
            force_n=reached,
            point_m=res.point_m,
            norm_ee1=n1,
            norm_ee2=n2,
            ratio=ratio,
            ee1_reduction=reduction,
        )
        forces.append(reached)
        readings.append(_vector(last))
        if lo <= ratio <= hi and reduction >= config.min_ee1_reduction:
            return _outcome(True, last, reached, k + 1, ("shared", ""), forces, readings, s)
        step = _next_force(
            forces, readings, s, reached, initial_ee1_norm, config, limits, max_ee1_torque_nm,
            (ratio, reduction),
        )  # fmt: skip
        if isinstance(step, tuple):
            return _outcome(False, last, reached, k + 1, step, forces, readings, s)
        s = step
    return _outcome(
        False,
        last,
        reached,
        config.max_iterations,
        ("not_converged", f"EE2/EE1 not in [{lo}, {hi}] after {config.max_iterations} pushes"),
        forces,
        readings,
        commanded,
    )


def _outcome(
    shared: bool,
    last: WrenchSummary | None,
    reached: float,
    pushes: int,
    why: tuple[str, str],
    forces: list[float],
    readings: list[Array],
    command_n: float,
) -> BalanceOutcome:
    """The outcome with the pushes made (the ``s = 0`` reading left out)."""
    return BalanceOutcome(
        shared,
        last,
        reached,
        pushes,
        why[0],
        why[1],
        tuple(forces[1:]),
        tuple(readings[1:]),
        command_n,
    )


def _next_force(
    forces: list[float],
    readings: list[Array],
    commanded_n: float,
    reached_n: float,
    initial_ee1_norm: float,
    config: BalanceConfig,
    limits: RobotLimits,
    max_ee1_torque_nm: float,
    measured: tuple[float, float],
) -> float | tuple[str, str]:
    """The next command, N, on the affine model of ``readings`` (k, 12) in ``forces``
    (k,) (the module docstring's rule), or (reason, detail) when the loop should stop:
    ``force_limit``/``not_converged`` (no force below the cap is modelled in the band),
    ``no_reduction`` (balanced, EE1 would not drop enough, nor did it at the last
    reading), ``not_converged`` (the command would not change). ``measured`` is the last
    reading's (EE2/EE1 ratio, EE1 reduction)."""
    ratio, reduction = measured
    s_max = config.force_fraction_limit * limits.ee2_max_force_n
    lo, hi = config.ratio_band
    grid = np.linspace(config.min_force_n, s_max, _FORCE_GRID)
    model = _predict(np.array(forces), np.array(readings), grid)
    m1, m2 = _model_norms(model, limits, config.norm)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(m1 > 0, m2 / m1, np.inf)
    in_band = (r >= lo) & (r <= hi)
    in_band &= np.linalg.norm(model[:, 3:6], axis=1) <= max_ee1_torque_nm
    if not np.any(in_band):
        best = int(np.argmin(np.abs(np.log(np.maximum(r, 1e-12)))))
        why = "force_limit" if r[-1] < lo else "not_converged"
        change = _change_text(reduction)
        return (
            why,
            f"at this point EE2/EE1 cannot reach [{lo}, {hi}] below "
            f"{s_max:.0f} N (model ratio {r[best]:.2f} at {grid[best]:.0f} N; measured "
            f"{ratio:.2f} and EE1 {change} at {reached_n:.0f} N)",
        )
    if lo <= ratio <= hi and reduction < config.min_ee1_reduction:
        # The load is shared but EE1 is not reduced enough: the model is optimistic on
        # EE1 here (a verifying reading that sagged), so the force in the band that
        # leaves EE1 the least (MuJoCo seed-0 stanchion g0: 41.3 % on the push, 35.6 %
        # verified at EE2/EE1 1.00, where the band allowed up to 1.25).
        larger = np.where(in_band, m1, np.inf)
    else:
        # In the band, the force that makes the larger hand load smallest.
        larger = np.where(in_band, np.maximum(m1, m2), np.inf)
    best = int(np.argmin(larger))
    best_red = 1.0 - float(m1[best]) / initial_ee1_norm
    if best_red < config.min_ee1_reduction and reduction < config.min_ee1_reduction:
        return (
            "no_reduction",
            f"balanced here EE1 would drop only {100 * best_red:.0f} % "
            f"(< {100 * config.min_ee1_reduction:.0f} %)",
        )
    command = _command(float(grid[best]), commanded_n, reached_n, limits.ee2_max_force_n)
    if abs(command - commanded_n) < _FORCE_STEP_MIN_N:
        return (
            "not_converged",
            f"the push stays at {commanded_n:.1f} N but EE2/EE1 is {ratio:.2f}",
        )
    return command


def _change_text(reduction: float) -> str:
    """A share by which EE1's load fell (negative: rose), as words: "35 % lower", "87 %
    higher" (a negative reduction read "EE1 -87 % lower")."""
    return f"{abs(100 * reduction):.0f} % {'lower' if reduction >= 0 else 'higher'}"
