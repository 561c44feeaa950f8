"""Share the load after contact: adjust EE2's push until both hands' measured wrench norms
agree (beyond the paper, which stopped after one contact).

At one support point the push magnitude ``s`` is the only free quantity. Each push is
followed by a still reading; the EE1 and EE2 wrenches are fitted, per component, as affine
in the force actually reached (the reading before the first push is ``s = 0``), which is
exact for a frictionless rigid contact and a good local model with friction. On that
*measured* model the next force is, among those whose predicted EE2/EE1 norm ratio lies in
the band, the one that makes the larger of the two loads smallest, within the hand's force
limit. The
loop stops when a reading lies in the band with EE1 reduced enough (success), when the
model says the band cannot be reached below the force limit, when the force would not
change, or after ``max_iterations`` pushes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from heftkit.behaviour.config import BalanceConfig
from heftkit.behaviour.readings import WrenchSummary
from heftkit.behaviour.robot import PushResult, RobotLimits

__all__ = ["BalanceOutcome", "BalanceSession", "balance_at"]

Array = NDArray[np.float64]

#: Forces tried on the fitted model between the smallest push and the limit.
_FORCE_GRID = 400
#: A new force this close to the last one (N) would not change the reading.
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
        First push force, N (clipped to the limits).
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
    for k in range(config.max_iterations):
        res = session.push(point_m, direction, s)
        if not res.in_contact:
            return BalanceOutcome(
                False,
                last,
                reached,
                k + 1,
                "lost_contact",
                f"EE2 found no surface at {np.round(point_m, 3).tolist()} m (EE1 frame)",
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
        if lo <= ratio <= hi and reduction >= config.min_ee1_reduction:
            return BalanceOutcome(True, last, reached, k + 1, "shared", "")
        forces.append(reached)
        readings.append(_vector(last))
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
            return BalanceOutcome(
                False,
                last,
                reached,
                k + 1,
                why,
                f"at this point EE2/EE1 cannot reach [{lo}, {hi}] below "
                f"{s_max:.0f} N (model ratio {r[best]:.2f} at {grid[best]:.0f} N)",
            )
        # In the band, the force that makes the larger hand load smallest.
        larger = np.where(in_band, np.maximum(m1, m2), np.inf)
        best = int(np.argmin(larger))
        best_red = 1.0 - float(m1[best]) / initial_ee1_norm
        if best_red < config.min_ee1_reduction and reduction < config.min_ee1_reduction:
            return BalanceOutcome(
                False,
                last,
                reached,
                k + 1,
                "no_reduction",
                f"balanced here EE1 would drop only {100 * best_red:.0f} % "
                f"(< {100 * config.min_ee1_reduction:.0f} %)",
            )
        if abs(float(grid[best]) - s) < _FORCE_STEP_MIN_N:
            return BalanceOutcome(
                False,
                last,
                reached,
                k + 1,
                "not_converged",
                f"the push stays at {s:.1f} N but EE2/EE1 is {ratio:.2f}",
            )
        s = float(grid[best])
    return BalanceOutcome(
        False,
        last,
        reached,
        config.max_iterations,
        "not_converged",
        f"EE2/EE1 not in [{lo}, {hi}] after {config.max_iterations} pushes",
    )
