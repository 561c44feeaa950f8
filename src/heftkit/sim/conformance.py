"""A conformance check for any :class:`heftkit.behaviour.robot.Robot` driver.

``check_robot(robot).raise_if_failed()`` exercises what the behaviour relies on
(``docs/robot-interface.md``): sane limits; wrench streams of the right shapes on a
monotonic clock, with the load's sign and the quaternion order (w, x, y, z) consistent with
gravity; the reach query; guarded moves from outside that find contact with an opposing
normal and free paths; a start inside the object raising CollisionError; a push above the
force limit raising ForceLimitError and one within it reaching the commanded force; retract;
wrist turns and their limit. It needs only the robot holding an object in EE1, and finds
the object by moving toward the COM line the wrench reveals (τ = c × f).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour.robot import GuardedMove, PushResult, Robot, RobotLimits, WrenchStream
from heftkit.errors import CollisionError, ForceLimitError, InvalidValueError, RobotError

__all__ = ["Check", "ConformanceReport", "check_robot"]

Array = NDArray[np.float64]

#: Gravity magnitudes accepted as Earth's, m/s².
GRAVITY_RANGE_MPS2 = (9.0, 10.5)
#: Share of ``duration · rate`` a stream's length may differ by.
SAMPLE_COUNT_TOLERANCE = 0.1
#: Smallest cosine between the EE1 force and gravity in the sensor frame (sign, quaternion).
GRAVITY_ALIGNMENT_MIN_COS = 0.9
#: Largest disagreement between the stream's quaternion and T_world_ee1, rad.
ORIENTATION_TOLERANCE_RAD = 0.02
#: How far outside the COM line the searching moves start, m.
SEARCH_STANDOFF_M = (0.45, 0.35, 0.25)
#: Depths along gravity below the COM line's foot where the sideways searches aim, m.
SEARCH_DEPTHS_M = (0.1, 0.25, 0.4, 0.55, 0.0)
#: How deep into the object the inside-start probe goes, m.
INSIDE_DEPTH_M = 0.005
#: A contact must lie on the commanded line within this, m.
LINE_TOLERANCE_M = 0.005
#: Share of the commanded push force the EE2 reading must show (within).
PUSH_FORCE_TOLERANCE = 0.2
#: The small wrist turn used, rad.
TEST_TURN_RAD = 0.05


@dataclass(frozen=True)
class Check:
    """One conformance check."""

    name: str
    """What was checked."""
    passed: bool
    """Whether the robot did what the contract says."""
    detail: str = ""
    """What was seen (on failure: what went wrong)."""


@dataclass(frozen=True)
class ConformanceReport:
    """Every check run on a robot."""

    checks: tuple[Check, ...]
    """The checks in order."""

    @property
    def ok(self) -> bool:
        """True when every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> tuple[Check, ...]:
        """The checks that failed."""
        return tuple(c for c in self.checks if not c.passed)

    def raise_if_failed(self) -> None:
        """Raise AssertionError listing the failed checks (for tests)."""
        if not self.ok:
            lines = [f"- {c.name}: {c.detail}" for c in self.failures]
            raise AssertionError("robot does not conform:\n" + "\n".join(lines))


class _Run:
    def __init__(self) -> None:
        self.checks: list[Check] = []

    def check(self, name: str, passed: bool, detail: str = "") -> bool:
        self.checks.append(Check(name, bool(passed), detail))
        return bool(passed)

    def attempt(self, name: str, fn: Callable[[], object]) -> object | None:
        try:
            return fn()
        except Exception as exc:
            self.check(name, False, f"raised {type(exc).__name__}: {exc}")
            return None


def _median_wrench(w: WrenchStream) -> tuple[Array, Array, Rotation]:
    f = np.nanmedian(w.ee1.force_n, axis=0)
    tau = np.nanmedian(w.ee1.torque_nm, axis=0)
    q = w.ee1.quat_world_sensor_wxyz[np.isfinite(w.ee1.quat_world_sensor_wxyz).all(axis=1)]
    return f, tau, Rotation.from_quat(q[-1], scalar_first=True)


def _check_stream(run: _Run, w: object, duration_s: float, rate_hz: float) -> bool:
    if not run.check("read_wrenches returns a WrenchStream", isinstance(w, WrenchStream)):
        return False
    assert isinstance(w, WrenchStream)
    n, want = len(w.t_s), duration_s * rate_hz
    run.check(
        "read_wrenches length ≈ duration · sample_rate_hz",
        abs(n - want) <= max(1.0, SAMPLE_COUNT_TOLERANCE * want),
        f"{n} samples for {duration_s} s at {rate_hz} Hz",
    )
    for name, s in (("EE1", w.ee1), ("EE2", w.ee2)):
        q = s.quat_world_sensor_wxyz
        good = np.isfinite(q).all(axis=1)
        norms = np.linalg.norm(q[good], axis=1)
        run.check(
            f"{name} quaternions are unit (w, x, y, z)",
            bool(good.any()) and bool(np.all(np.abs(norms - 1.0) < 1e-3)),
            f"norms {norms.min() if len(norms) else float('nan'):.4g}..",
        )
    return True


def check_robot(robot: Robot, *, read_s: float = 0.5) -> ConformanceReport:
    """Exercise ``robot`` against the Robot contract; the report lists every check.

    The robot must hold an object in EE1 with the second hand clear. The check moves the
    second hand (guarded moves, one push, retract) and turns the wrist by
    ``TEST_TURN_RAD`` and back.
    """
    run = _Run()
    run.check("is a heftkit.behaviour.Robot", isinstance(robot, Robot))
    limits = robot.limits
    if not run.check("limits is a RobotLimits", isinstance(limits, RobotLimits)):
        return ConformanceReport(tuple(run.checks))
    g_norm = float(np.linalg.norm(limits.gravity_world_mps2))
    run.check(
        "gravity is Earth's", GRAVITY_RANGE_MPS2[0] <= g_norm <= GRAVITY_RANGE_MPS2[1], f"{g_norm}"
    )
    rate = limits.sample_rate_hz
    w1 = run.attempt("read_wrenches", lambda: robot.read_wrenches(read_s))
    w2 = run.attempt("read_wrenches (again)", lambda: robot.read_wrenches(read_s))
    if not (_check_stream(run, w1, read_s, rate) and _check_stream(run, w2, read_s, rate)):
        return ConformanceReport(tuple(run.checks))
    assert isinstance(w1, WrenchStream) and isinstance(w2, WrenchStream)
    run.check(
        "the clock runs on across reads",
        bool(w2.t_s[0] > w1.t_s[-1]),
        f"{w1.t_s[-1]} then {w2.t_s[0]}",
    )
    f, tau, R_stream = _median_wrench(w2)
    g_s = R_stream.inv().apply(limits.gravity_world_mps2)
    cos = float(f @ g_s / (np.linalg.norm(f) * np.linalg.norm(g_s) + 1e-300))
    run.check(
        "EE1 force is the load on the sensor along gravity (sign, quaternion order)",
        cos >= GRAVITY_ALIGNMENT_MIN_COS,
        f"cos(f, g_sensor) = {cos:.3f}",
    )
    R_pose = robot.T_world_ee1().rotation
    diff = float((R_pose.inv() * R_stream).magnitude())
    run.check(
        "EE1 stream orientation equals T_world_ee1", diff < ORIENTATION_TOLERANCE_RAD, f"{diff}"
    )
    mask = np.asarray(robot.reachable(np.zeros((2, 3))))
    run.check(
        "reachable returns a (k,) bool mask, the holding hand excluded",
        mask.shape == (2,) and mask.dtype == bool and not mask.any(),
        f"{mask!r}",
    )
    # Find the object: the COM lies on the line c⊥ + s f̂, c⊥ = f × τ / ‖f‖².
    c_perp = np.cross(f, tau) / float(f @ f)
    move, u = _search_contact(robot, limits, c_perp)
    if not run.check("a guarded move from outside finds contact", move is not None):
        return ConformanceReport(tuple(run.checks))
    assert move is not None and move.normal is not None
    run.check("the contact normal opposes the travel", float(move.normal @ u) < 0, f"{move.normal}")
    off_line = move.end_m - move.start_m - (move.end_m - move.start_m) @ u * u
    run.check(
        "the contact lies on the commanded line",
        float(np.linalg.norm(off_line)) < LINE_TOLERANCE_M,
        f"{np.linalg.norm(off_line):.4g} m off",
    )
    short = move.travelled_m - 2 * LINE_TOLERANCE_M
    if short > 0:
        free = run.attempt(
            "guarded move short of the contact",
            lambda: robot.guarded_move(move.start_m, u, short, limits.min_contact_force_n),
        )
        if isinstance(free, GuardedMove):
            run.check(
                "a guarded move short of the surface is free, to its distance",
                free.outcome == "free" and abs(free.travelled_m - short) < LINE_TOLERANCE_M,
                f"{free.outcome}, {free.travelled_m:.4g} of {short:.4g} m",
            )
    inside = move.end_m - INSIDE_DEPTH_M * move.normal
    try:
        robot.guarded_move(inside, u, 0.05, limits.min_contact_force_n)
        run.check("a start inside the object raises CollisionError", False, "it moved")
    except CollisionError:
        run.check("a start inside the object raises CollisionError", True)
    except Exception as exc:
        run.check("a start inside the object raises CollisionError", False, repr(exc))
    before = robot.read_wrenches(read_s)
    try:
        robot.push(move.end_m, u, 1.5 * limits.ee2_max_force_n)
        run.check("a push above ee2_max_force_n raises ForceLimitError", False, "it pushed")
    except ForceLimitError:
        run.check("a push above ee2_max_force_n raises ForceLimitError", True)
    except Exception as exc:
        run.check("a push above ee2_max_force_n raises ForceLimitError", False, repr(exc))
    force = float(min(max(5 * limits.min_contact_force_n, 10.0), 0.2 * limits.ee2_max_force_n))
    push = run.attempt("push within the limit", lambda: robot.push(move.end_m, u, force))
    if isinstance(push, PushResult):
        run.check("the push is in contact", push.in_contact, repr(push))
        after = robot.read_wrenches(read_s)
        e2 = np.nanmedian(after.ee2.force_n, axis=0) - np.nanmedian(before.ee2.force_n, axis=0)
        run.check(
            "EE2 reads the push force",
            abs(float(np.linalg.norm(e2)) - push.force_n) <= PUSH_FORCE_TOLERANCE * force,
            f"{np.linalg.norm(e2):.3g} N read, {push.force_n:.3g} N reported",
        )
    run.attempt("retract", robot.retract)
    cleared = robot.read_wrenches(read_s)
    e2 = np.nanmedian(cleared.ee2.force_n, axis=0) - np.nanmedian(before.ee2.force_n, axis=0)
    run.check(
        "after retract EE2 carries nothing",
        float(np.linalg.norm(e2)) <= PUSH_FORCE_TOLERANCE * force,
        f"{np.linalg.norm(e2):.3g} N",
    )
    R0 = robot.T_world_ee1().rotation
    turned = run.attempt("turn_wrist", lambda: robot.turn_wrist([TEST_TURN_RAD, 0.0, 0.0]))
    if turned is None and run.checks[-1].name != "turn_wrist":
        rel = (R0.inv() * robot.T_world_ee1().rotation).as_rotvec()
        run.check(
            "turn_wrist turns by the relative rotation in EE1",
            bool(np.allclose(rel, [TEST_TURN_RAD, 0.0, 0.0], atol=0.1 * TEST_TURN_RAD)),
            f"turned by {rel}",
        )
        run.attempt("turn back", lambda: robot.turn_wrist([-TEST_TURN_RAD, 0.0, 0.0]))
    try:
        robot.turn_wrist([1.5 * limits.max_wrist_turn_rad, 0.0, 0.0])
        run.check("a turn beyond max_wrist_turn_rad raises InvalidValueError", False, "turned")
    except InvalidValueError:
        run.check("a turn beyond max_wrist_turn_rad raises InvalidValueError", True)
    except Exception as exc:
        run.check("a turn beyond max_wrist_turn_rad raises InvalidValueError", False, repr(exc))
    return ConformanceReport(tuple(run.checks))


def _search_contact(
    robot: Robot, limits: RobotLimits, c_perp: Array
) -> tuple[GuardedMove | None, Array]:
    """Guarded moves toward the COM line (from below it, then sideways at several depths
    along it) until one makes contact."""
    g = limits.gravity_world_mps2 / np.linalg.norm(limits.gravity_world_mps2)
    down = np.asarray(robot.T_world_ee1().rotation.inv().apply(g), dtype=float)
    a = np.cross(down, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(down, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(down, a)
    sideways = [np.cos(k) * a + np.sin(k) * b for k in np.linspace(0, 2 * np.pi, 8, endpoint=False)]
    tries: list[tuple[Array, Array]] = []
    for standoff in SEARCH_STANDOFF_M:
        tries += [(c_perp + (depth + standoff) * down, -down) for depth in SEARCH_DEPTHS_M]
    for depth in SEARCH_DEPTHS_M:
        for standoff in SEARCH_STANDOFF_M:
            tries += [(c_perp + depth * down + standoff * d, -d) for d in sideways]
    for start, u in tries:
        try:
            move = robot.guarded_move(
                start, u, limits.max_guarded_distance_m, limits.min_contact_force_n
            )
        except RobotError:
            continue
        if move.contact:
            return move, u
    return None, tries[-1][1]
