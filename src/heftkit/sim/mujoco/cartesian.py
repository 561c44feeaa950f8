"""EE2's Cartesian motions under force: the guarded line that stops on the wrist force (and
the trace of where it went, :class:`LineTrace`), the admittance push, the force-held hold of
a push and its letting go, and the back-off from a contact, each a straight line of the tool
tracked by differential IK one control tick (:data:`TICK_S`) at a time.

:class:`Ee2Cartesian` is a base of :class:`~heftkit.sim.mujoco.motion.Motion`, which sets
the scene's attributes and implements the watches and the settling these call.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import CollisionError, ForceLimitError, ReachLimitError
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.engine import ARM_DOF, Engine
from heftkit.sim.mujoco.hands import TOOL_RADIUS_M
from heftkit.sim.mujoco.ik import ArmIK
from heftkit.sim.mujoco.roadmap import Roadmap
from heftkit.spatial import Transform

__all__ = ["A2_LINKS", "LINE_SAMPLE_M", "TICK_S", "Ee2Cartesian", "LineTrace", "frame"]

Array = NDArray[np.float64]

#: Control tick of the Cartesian loops (differential IK, force checks), s.
TICK_S = 0.01
#: Spacing (m) of the joint samples kept along each guarded line since EE1 last moved
#: (:class:`LineTrace`: an approach may come the way a line went).
LINE_SAMPLE_M = 0.03
#: EE2 backs off a contact at most this far (m), then this much farther (m), and settles
#: (s), before an approach.
_LEAVE_CONTACT_MAX_M = 0.08
_LEAVE_CONTACT_EXTRA_M = 0.04
_LEAVE_CONTACT_SETTLE_S = 0.1

#: IK iterations per tick of a Cartesian loop.
_TICK_IK_ITERS = 3
#: Admittance of the push, m/s per N of force error, its speed cap (m/s), tolerance (N),
#: and how long the force must stay within tolerance (s) / may take at most (s).
_ADMITTANCE_MPS_PER_N = 0.002
_PRESS_SPEED_MPS = 0.05
_PRESS_TOL_N = 1.5
_PRESS_HOLD_S = 0.5
_PRESS_MAX_S = 6.0
#: Admittance of the push across its direction while it builds up, m/s per N of sideways
#: force (the tool yields to it, so the contact force lines up with the push), and the
#: farthest the tool may so move sideways, m.
_LATERAL_ADMITTANCE_MPS_PER_N = 0.001
_LATERAL_MAX_M = 0.03
#: Farthest the press may advance along the push while the tool touches the object (the
#: whole contact force at least ``min_contact_force_n``) short of its force, measured in
#: the holding hand's frame (the arm holding the object rises as the push unloads it), m:
#: beyond it the tool is sliding along the surface (seed-0 hand_truck g3: a push 32.6° off
#: a measured normal ran 0.21 m up the wheel's outer face, a vertical face whose normal the
#: touch had measured 35° off by friction, and jammed on the frame, 148 N at 76° to the
#: push, EE1's load 87 % higher), and the push stops there, reported as slid. Pushes
#: that hold advance up to ~0.06 m so (the object turns in the compliant grip: chair g1's
#: slanted face, pushed 50° off its push in four directions, 0.035-0.059 m, all reaching
#: their force); advancing free (the line met the object on a graze) does not count.
_PRESS_MAX_ADVANCE_M = 0.1
#: A held push is let go by ramping its force down to zero over this long, s, the tool
#: following the object under the hold's admittance, before EE2 backs off.
_UNLOAD_S = 0.5
#: Wrist forces over a guarded line's threshold that are gone once the arm is held
#: (:meth:`Ee2Cartesian.line`) after which the line is given up as one the arm cannot
#: follow. Lines that ended free or on a contact read up to 7 such forces near the edge of
#: the reach (seed-0 truss g3); lines that ran into the object after 75 and 116 had spent
#: 52 and 82 s of robot time on them.
_UNCONFIRMED_MAX = 10
#: Ticks over which a guarded line's reference ramps back up to the line's speed after the
#: arm was held on a force that was gone (0.1 s: the tool's acceleration then stays well
#: under the line's thresholds).
_RESUME_TICKS = 10
#: Spacing (rad, largest joint) of the nodes the roadmap keeps along EE2's Cartesian ticks
#: (``Roadmap.trail``): about a line sample's (:data:`LINE_SAMPLE_M`) worth of joint motion.
ROADMAP_TRAIL_RAD = 0.05
#: Key of the IK collision limit that keeps EE2's links (not its rod and tool) off the
#: object: the Cartesian lines (guarded moves, pushes) track with it, so the tool may
#: touch. The rod in it too was tried (session 8): stanchion g4 of seed 0 was supported
#: (its rod collisions gone), but truss g4 and chair g5 failed, each run alone.
A2_LINKS = "a2_links"


def frame(z: Array, x_hint: Array) -> Rotation:
    """The rotation whose z axis is ``z`` (3,) and whose x axis is ``x_hint`` (3,) made
    normal to it (any normal axis when they are parallel)."""
    z = z / np.linalg.norm(z)
    x = x_hint - (x_hint @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    # SciPy's checked conversion: with x_hint nearly along z, x keeps a cancellation error
    # and the matrix is orthonormal only to ~1e-12 (rotation_from_orthonormal would differ)
    return Rotation.from_matrix(np.column_stack([x, np.cross(z, x), z]))


@dataclass(frozen=True)
class LineTrace:
    """Where one guarded line of EE2 went (world, while EE1 held still)."""

    start_w: Array
    """Start of the sphere front (3,), m."""
    d_w: Array
    """Direction of the line (3,), unit."""
    q_start: Array
    """Both arms' joint angles (14,) at the start, rad."""
    samples: tuple[tuple[Array, Array], ...]
    """Sphere-front position (3,) (m) and joint angles (14,) (rad) every
    :data:`LINE_SAMPLE_M` along the line, until it met the object or ended."""


class Ee2Cartesian(ABC):
    """EE2's guarded line, push and held push (a base of ``Motion``, which sets these
    attributes when it builds the scene and implements the watches below)."""

    cfg: MujocoConfig
    engine: Engine
    ik: ArmIK
    watch_slip: Callable[[], None]
    #: Whether EE2's arm, at its reference, keeps the routes' clearance from the object
    #: (``Ee2Routes._arm_clear``).
    _arm_clear: Callable[[], bool]
    _last_line_w: Array | None
    _push_hold: tuple[Array, float, Array] | None
    #: Where the tool centre was when the held push began to press (world, m): the
    #: sideways yield of :meth:`hold` counts from it, as :meth:`press`'s does.
    _push_start_w: Array | None = None
    #: Whether the last press stopped sliding (:data:`_PRESS_MAX_ADVANCE_M`).
    push_slid: bool = False
    _line_start_q: Array | None
    _lines: list[LineTrace]
    _roadmap: Roadmap

    @abstractmethod
    def _check_collisions(self, *, allow_ee1_hand: bool, allow_ee2: bool, what: str) -> None:
        """Raise ``CollisionError`` for a robot-object contact not allowed now."""

    @abstractmethod
    def _settle(self) -> None:
        """Settle where the robot is (adaptive, see ``Motion``)."""

    def _tool_target(self, point_w: Array, d_w: Array) -> Transform:
        """Tool-centre pose whose sphere touches ``point_w`` when moving along ``d_w``."""
        R_now = self.engine.site_pose("a2_").rotation
        R = frame(d_w, R_now.apply([1.0, 0.0, 0.0]))
        return Transform(R, point_w - TOOL_RADIUS_M * d_w)

    def _ee2_force_world(self) -> Array:
        f, _, _ = self.engine.wrench("a2_")
        return self.engine.site_pose("a2_").rotation.apply(f)

    def line(
        self, start_w: Array, d_w: Array, distance_m: float, threshold_n: float
    ) -> tuple[Array, Array] | None:
        """Move EE2's sphere front from ``start_w`` along ``d_w`` until the wrist force
        exceeds ``threshold_n`` (returns contact point and outward normal, world) or
        ``distance_m`` is travelled (returns None; a contact, should the wrist read over
        ``threshold_n`` once the arm has settled at the end).

        A contact is the wrist force over ``threshold_n`` still there once the arm is held
        where it is for ``MujocoConfig.settle_s``: the wrist reads the tool's own
        acceleration too (its weight alone is taken out), and near the edge of its reach,
        where the arm lags its line by a few cm and its joints whip, that read 3-5 N with
        nothing touched (seed-0 hand_truck g3: four of its eight contacts, each 0.1-0.3 N
        once held, their "normals" that noise; the first, 0.19 m under the nose plate,
        looked like the underside that balances the object). A force that is gone once
        held is no contact, and the line goes on; after :data:`_UNCONFIRMED_MAX` such
        forces on one line the arm strains along all of it (it cannot follow the line) and
        the line raises ReachLimitError, after going back to ``start_w`` as below (seed-0
        truss g3: two lines read 75 and 116 such forces, each held for ``settle_s``, 52 and
        82 s of robot time, before a link ran into the truss).

        A link running into the object raises CollisionError after EE2 has gone back along
        the line to ``start_w`` and settled (the protocol's "settled where it was": left
        pressing its rod on the object, the holding hand read that push, 5 N·m, as a slip
        in the next still reading)."""
        eng = self.engine
        self._last_line_w = d_w
        tick = eng.steps_for(TICK_S)
        step = self.cfg.guarded_speed_mps * TICK_S
        every = max(round(LINE_SAMPLE_M / step), 1)
        samples: list[tuple[Array, Array]] = []
        unconfirmed = 0
        # the reference's distance along the line: ``base_m`` plus ``step`` a tick from
        # tick ``base_i``, ramped up over ``ramp`` ticks after a hold (none at the start)
        base_m, base_i, ramp = 0.0, 0, 0
        i, s_m = 0, 0.0
        while s_m < distance_m:
            i += 1
            s_m = min(base_m + step * _ramped_ticks(i - base_i, ramp), distance_m)
            p = start_w + s_m * d_w
            self._track(self._tool_target(p, d_w))
            eng.step(tick)
            try:
                self._check_collisions(allow_ee1_hand=True, allow_ee2=True, what="the guarded move")
            except CollisionError:
                self._back_to_start(start_w, d_w, s_m, step)
                raise
            self.watch_slip()
            f = self._ee2_force_world()
            if np.linalg.norm(f) > threshold_n:
                eng.q_ref[:] = eng.q
                eng.step(eng.steps_for(self.cfg.settle_s))
                hit = self._held_contact(threshold_n)
                if hit is not None:
                    self.remember_line(start_w, d_w, samples)
                    return hit
                # held still the wrist reads nothing: it read the tool's own motion (see the
                # docstring), not a contact; the line goes on from where the arm is
                unconfirmed += 1
                if unconfirmed >= _UNCONFIRMED_MAX:
                    self._back_to_start(start_w, d_w, s_m, step)
                    raise ReachLimitError(
                        f"EE2 cannot follow its line from {np.round(start_w, 3).tolist()} "
                        f"(world) along {np.round(d_w, 3).tolist()}: {unconfirmed} wrist "
                        f"forces over {threshold_n:g} N in {s_m:.2f} m were gone once "
                        "the arm was held (the arm straining at the edge of its reach)"
                    )
                # ... and from where the held arm is, its reference ramping back up to the
                # line's speed: restarted at the line's own point, a few cm ahead of the
                # lagging arm, the first tick's jump was itself a force over the threshold
                # (seed-0 hand_truck g3: a support push gave up after 0.02 m of ten such)
                front = eng.site_pose("a2_", "tool_center").translation_m + TOOL_RADIUS_M * d_w
                base_m = float(np.clip((front - start_w) @ d_w, 0.0, distance_m))
                base_i, ramp = i, _RESUME_TICKS
            if i % every == 0:
                samples.append((p.copy(), eng.q_ref.copy()))
        self.remember_line(start_w, d_w, samples)
        eng.step(eng.steps_for(self.cfg.settle_s))
        # the arm lags its line (a few cm at the edge of its reach) and catches up while it
        # settles at the end: a surface just past the last tick's reach is met then, and
        # the wrist holds that force (seed-0 hand_truck g3: a "free" line ended pressing
        # the frame; the next motion backed the tool off it, and the holding hand read
        # the load it had carried, 7 N·m, as a slip)
        return self._held_contact(threshold_n)

    def _held_contact(self, threshold_n: float) -> tuple[Array, Array] | None:
        """The contact point and outward normal (each (3,), world) the held arm's wrist
        reads now, when its force is over ``threshold_n`` N; else None."""
        f = self._ee2_force_world()
        fn = float(np.linalg.norm(f))
        if not fn > threshold_n:
            return None
        normal = f / fn
        centre = self.engine.site_pose("a2_", "tool_center").translation_m
        return centre + TOOL_RADIUS_M * (-normal), normal

    def _back_to_start(self, start_w: Array, d_w: Array, s_m: float, step: float) -> None:
        """Go back along a guarded line from ``s_m`` (m along it) to ``start_w`` (3,),
        along ``d_w`` (3,), ``step`` m a tick, and settle there."""
        eng = self.engine
        tick = eng.steps_for(TICK_S)
        for k in range(int(np.ceil(s_m / step - 1e-9)) - 1, -1, -1):
            self._track(self._tool_target(start_w + min(k * step, s_m) * d_w, d_w))
            eng.step(tick)
        self._settle()

    def _track(self, target: Transform) -> None:
        eng = self.engine
        q = eng.q_ref.copy()
        res = self.ik.solve(
            q,
            "a2_tool_center",
            target,
            avoid=A2_LINKS,
            orientation=False,
            max_iters=_TICK_IK_ITERS,
        )
        new = res.q
        new[:ARM_DOF] = q[:ARM_DOF]
        eng.q_ref[:] = new
        self._roadmap.trail(new, ROADMAP_TRAIL_RAD)

    def press(self, d_w: Array, force_n: float) -> tuple[Array, float]:
        """Admittance push along ``d_w`` to ``force_n``; returns contact point (world) and
        the force reached along the push, N. A press that advances more than
        :data:`_PRESS_MAX_ADVANCE_M` short of its force stops there and sets
        :attr:`push_slid` (held at the force it had).

        Raises
        ------
        ForceLimitError
            When the push ends short of ``force_n`` along its line with the whole contact
            force on EE2 at ``MujocoConfig.max_push_force_n``: the push never presses
            the whole force past that limit (a face steep to the push takes most of it
            across the line: chair g4 of seed 0, 149 N along the push and 428 N in all);
            a transient over it while the tool still yields sideways only holds the push
            back (chair g1 of seed 0: 159 N in all at 121 N along, then aligned). The push
            is then held where it is, to be let go by the retract."""
        eng = self.engine
        tick = eng.steps_for(TICK_S)
        centre = eng.site_pose("a2_", "tool_center").translation_m
        start = centre.copy()
        self._push_start_w = start
        self.push_slid = False
        advance_m = 0.0  # along the push while touching, in EE1's frame, from the start
        T0_ee1 = eng.site_pose("a1_")
        d_ee1 = T0_ee1.rotation.inv().apply(d_w)
        start_ee1 = T0_ee1.inverse().apply(centre[None])[0]
        held = 0.0
        cap_n = self.cfg.max_push_force_n
        f_push = total_n = 0.0
        for _ in range(int(_PRESS_MAX_S / TICK_S)):
            f = self._ee2_force_world()
            f_push = -float(f @ d_w)
            total_n = float(np.linalg.norm(f))
            # toward the force along the push, but no farther in while the whole force is
            # at the limit (the sideways yield may still line it up)
            err = force_n - f_push
            if total_n >= cap_n:
                err = min(err, 0.0)
            held = held + TICK_S if abs(err) < _PRESS_TOL_N else 0.0
            if held >= _PRESS_HOLD_S:
                break
            if err > _PRESS_TOL_N and advance_m > _PRESS_MAX_ADVANCE_M:
                self.push_slid = True  # touching, the surface gives way along the push
                break
            v = np.clip(_ADMITTANCE_MPS_PER_N * err, -_PRESS_SPEED_MPS, _PRESS_SPEED_MPS)
            if total_n >= self.cfg.min_contact_force_n:  # touching: how far in, held-hand frame
                now_ee1 = (
                    eng.site_pose("a1_")
                    .inverse()
                    .apply(eng.site_pose("a2_", "tool_center").translation_m[None])[0]
                )
                advance_m = max(advance_m, float((now_ee1 - start_ee1) @ d_ee1))
            centre = centre + v * TICK_S * d_w + self._yield_sideways(d_w, centre - start)
            self._track(self._tool_target(centre + TOOL_RADIUS_M * d_w, d_w))
            eng.step(tick)
            self._check_collisions(allow_ee1_hand=True, allow_ee2=True, what="the push")
            self.watch_slip()
        if f_push < force_n - _PRESS_TOL_N and total_n >= cap_n - _PRESS_TOL_N:
            eng.hold_torque(slice(ARM_DOF, 2 * ARM_DOF))
            self._push_hold = (d_w, max(f_push, 0.0), centre)
            raise ForceLimitError(
                f"the push reached {f_push:.1f} N of the {force_n:.1f} N asked along its "
                f"line with the whole contact force on EE2 at {total_n:.1f} N, the limit "
                f"max_push_force_n {cap_n:g} N (a face steep to the push)"
            )
        # hold the force: the reference where the arm is, so the servo's integral stops
        # winding up against the object (the push crept ~1-3 N/s and the behaviour's slip
        # watch read the load moving on EE1 as a slip)
        eng.hold_torque(slice(ARM_DOF, 2 * ARM_DOF))
        self._push_hold = (d_w, max(f_push, 0.0) if self.push_slid else force_n, centre)
        self._settle()  # the holding arm settles under its lighter load too
        f = self._ee2_force_world()
        fn = float(np.linalg.norm(f))
        normal = f / fn if fn > 0 else -d_w
        point = eng.site_pose("a2_", "tool_center").translation_m - TOOL_RADIUS_M * normal
        return point, max(-float(f @ d_w), 0.0)

    def _yield_sideways(self, d_w: Array, moved_w: Array) -> Array:
        """One tick's sideways step (3,) of the tool, m: along the sideways part of the
        force the object puts on it (the push on a slanted face, the object swinging under
        the changing load, held by friction), capped at :data:`_PRESS_SPEED_MPS`, while the
        tool has moved less than :data:`_LATERAL_MAX_M` sideways (``moved_w`` (3,), since
        the push began, m). Position-held sideways, the tool had loaded EE1 with it: chair
        g1 of the seed-0 sweep read 55 N across the push on EE1, 37 % reduction instead of
        the ≥ 40 % an upright push gives there."""
        f = self._ee2_force_world()
        lateral = f - (f @ d_w) * d_w
        across = moved_w - (moved_w @ d_w) * d_w
        if float(np.linalg.norm(across)) >= _LATERAL_MAX_M:
            return np.zeros(3)
        v = _LATERAL_ADMITTANCE_MPS_PER_N * lateral
        speed = float(np.linalg.norm(v))
        if speed > _PRESS_SPEED_MPS:
            v = v * (_PRESS_SPEED_MPS / speed)
        step: Array = v * TICK_S
        return step

    def hold(self, n_steps: int) -> None:
        """``n_steps`` physics steps holding still; a push EE2 holds stays force
        controlled along its direction (the admittance of :meth:`press`, one tick per
        10 ms), so the push does not creep while the wrists are read (position-held it
        crept: 4.8 N·m on EE1 over 2 s with the object still in the hand; force-held
        about 1 N·m of wander remains, the sideways friction load settling; relieving it
        too made it ring)."""
        eng = self.engine
        if self._push_hold is None:
            eng.step(n_steps)
            return
        d_w, force_n, centre = self._push_hold
        tick = eng.steps_for(TICK_S)
        left = n_steps
        while left > 0:
            k = min(tick, left)
            f = self._ee2_force_world()
            # along the push to its force, but never past the limit on the whole force
            err = min(
                force_n + float(f @ d_w), self.cfg.max_push_force_n - float(np.linalg.norm(f))
            )
            v = np.clip(_ADMITTANCE_MPS_PER_N * err, -_PRESS_SPEED_MPS, _PRESS_SPEED_MPS) * d_w
            centre = centre + v * (k * eng.model.opt.timestep)
            if self._push_start_w is not None:
                centre = centre + self._yield_sideways(d_w, centre - self._push_start_w) * (
                    k / tick
                )
            self._track(self._tool_target(centre + TOOL_RADIUS_M * d_w, d_w))
            eng.step(k)
            left -= k
        self._push_hold = (d_w, force_n, centre)

    def unload(self) -> Array | None:
        """Let go of a held push: its force ramps down to zero over :data:`_UNLOAD_S`
        under the admittance of :meth:`hold` (the tool follows the object back instead
        of the object springing back onto the arm), watched for slip; returns the
        direction (3,) (world, unit) of the contact force on EE2 measured before, when
        it was at least ``min_contact_force_n`` (the way out of the contact), else None;
        None as well, and nothing done, when no push is held."""
        if self._push_hold is None:
            return None
        f = self._ee2_force_world()
        fn = float(np.linalg.norm(f))
        d_w, force_n, centre = self._push_hold
        tick = self.engine.steps_for(TICK_S)
        ticks = max(round(_UNLOAD_S / TICK_S), 1)
        for i in range(1, ticks + 1):
            self._push_hold = (d_w, force_n * (1.0 - i / ticks), centre)
            self.hold(tick)
            centre = self._push_hold[2]
            self.watch_slip()
        self._push_hold = None
        if fn < self.cfg.min_contact_force_n:
            return None
        out: Array = f / fn
        return out

    def remember_line(self, start_w: Array, d_w: Array, samples: list[tuple[Array, Array]]) -> None:
        """Keep where a guarded line from ``start_w`` (3,) along ``d_w`` (3,) went
        (``samples``: sphere front (3,), joint angles (14,)), for
        :meth:`_earlier_line_route`, and as a path of the roadmap (the arm went along it
        clear of the object); nothing before the first approach."""
        if self._line_start_q is not None and samples:
            self._lines.append(
                LineTrace(start_w.copy(), d_w.copy(), self._line_start_q.copy(), tuple(samples))
            )
            self._roadmap.add_path([self._line_start_q, *(q for _, q in samples)])

    def _a2_touching(self) -> bool:
        eng = self.engine
        return any(eng.geom_name(g).startswith("a2_") for g, _ in eng.object_contacts())

    def _leave_contact(self) -> None:
        """Back EE2 off the object along the last line's direction while it touches it,
        or while its arm is nearer the object than the routes' clearance: a free line may
        end beside a member, and no route of the next approach starts clear from there
        (seed-0 truss g2: a shape probe's free line ended with the arm 5 mm off the truss,
        and every support push after it was refused as unroutable)."""
        d_w = self._last_line_w
        if d_w is None or (not self._a2_touching() and self._arm_clear()):
            return
        eng = self.engine
        tick = eng.steps_for(TICK_S)
        step = self.cfg.guarded_speed_mps * TICK_S
        centre = eng.site_pose("a2_", "tool_center").translation_m
        p = centre
        for i in range(1, int(np.ceil(_LEAVE_CONTACT_MAX_M / step)) + 1):
            p = centre - i * step * d_w
            self._track(self._tool_target(p + TOOL_RADIUS_M * d_w, d_w))
            eng.step(tick)
            self.watch_slip()
            if not self._a2_touching() and self._arm_clear():
                break
        for _ in range(int(np.ceil(_LEAVE_CONTACT_EXTRA_M / step))):
            p = p - step * d_w
            self._track(self._tool_target(p + TOOL_RADIUS_M * d_w, d_w))
            eng.step(tick)
        eng.q_ref[:] = eng.q
        eng.step(eng.steps_for(_LEAVE_CONTACT_SETTLE_S))


def _ramped_ticks(k: int, ramp: int) -> float:
    """Ticks' worth of line travelled ``k`` ticks after a start whose speed ramps up
    linearly over ``ramp`` ticks: ``sum(min(1, m / ramp) for m in 1..k)`` (``k`` when
    ``ramp`` is 0)."""
    if ramp <= 0:
        return float(k)
    if k <= ramp:
        return k * (k + 1) / (2.0 * ramp)
    return (ramp + 1) / 2.0 + (k - ramp)
