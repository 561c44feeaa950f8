"""EE2's guarded line (sim/mujoco/cartesian.py) on a scripted double of the engine: a wrist
force that is gone once the arm is held is the tool's own motion, not a contact."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.errors import ReachLimitError
from heftkit.sim.mujoco.cartesian import _UNCONFIRMED_MAX, TICK_S, Ee2Cartesian
from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.hands import TOOL_RADIUS_M
from heftkit.spatial import Transform

Array = NDArray[np.float64]

#: Height of the scripted surface the line moves up to (world z of the sphere front), m.
WALL_Z_M = 0.10
#: Stiffness of that surface, N/m.
WALL_N_PER_M = 5000.0


class _Engine:
    """The few engine calls the line makes: a clock in physics steps and joint arrays."""

    def __init__(self, timestep_s: float) -> None:
        self.timestep_s = timestep_s
        self.steps = 0
        self.q = np.zeros(14)
        self.q_ref = np.zeros(14)

    def steps_for(self, duration_s: float) -> int:
        return max(round(duration_s / self.timestep_s), 1)

    def step(self, n: int = 1) -> None:
        self.steps += n


class _Line(Ee2Cartesian):
    """The tool's sphere centre follows its target exactly; the wrist reads a stiff surface
    at :data:`WALL_Z_M` and, while moving, ``spike_n`` on the ticks in ``spike_ticks``
    (the tool's acceleration at the edge of the arm's reach)."""

    def __init__(self, spike_ticks: set[int], spike_n: float) -> None:
        self.cfg = MujocoConfig()
        self.engine = _Engine(self.cfg.timestep_s)  # type: ignore[assignment]
        self._last_line_w = None
        self._line_start_q = None
        self._lines = []
        self.centre = np.zeros(3)
        self.spike_ticks = spike_ticks
        self.spike_n = spike_n
        self.tracks = 0
        self.watch_slip = lambda: None

    def _check_collisions(self, *, allow_ee1_hand: bool, allow_ee2: bool, what: str) -> None:
        return None

    def _settle(self) -> None:
        return None

    def _track(self, target: Transform) -> None:
        self.tracks += 1
        self.centre = target.translation_m.copy()
        self.moved_at = self.engine.steps

    def _tool_target(self, point_w: Array, d_w: Array) -> Transform:
        return Transform(Rotation.identity(), point_w - TOOL_RADIUS_M * d_w)

    def _ee2_force_world(self) -> Array:
        front_z = float(self.centre[2]) + TOOL_RADIUS_M
        f = np.zeros(3)
        if front_z > WALL_Z_M:
            f[2] = -WALL_N_PER_M * (front_z - WALL_Z_M)
        moving = self.engine.steps == self.moved_at + self.engine.steps_for(TICK_S)
        if moving and self.tracks in self.spike_ticks:
            f = f + np.array([self.spike_n, 0.0, self.spike_n])
        return f

    def site_pose(self, prefix: str, site: str = "sensor") -> Transform:
        return Transform(Rotation.identity(), self.centre)


def _run(line: _Line) -> tuple[Array, Array] | None:
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    start = np.array([0.0, 0.0, 0.0])
    return line.line(start, np.array([0.0, 0.0, 1.0]), 0.3, 3.0)


def test_a_force_gone_once_the_arm_is_held_is_no_contact_and_the_line_goes_on() -> None:
    """Spikes of 4.2 N on two ticks low on the line (the first 2 cm): the old line stopped
    on the first and called it a contact; the line goes on to the surface 0.1 m up."""
    hit = _run(_Line({5, 20}, 3.0))
    assert hit is not None
    point, normal = hit
    assert point[2] > WALL_Z_M - 0.005
    np.testing.assert_allclose(normal, [0.0, 0.0, -1.0], atol=1e-9)


def test_a_force_still_there_once_held_is_the_contact() -> None:
    """Without spikes the surface is met where it is, its normal the settled force's."""
    hit = _run(_Line(set(), 0.0))
    assert hit is not None
    point, normal = hit
    assert abs(point[2] - WALL_Z_M) < 0.005
    np.testing.assert_allclose(normal, [0.0, 0.0, -1.0], atol=1e-9)


def test_a_line_with_only_spikes_meets_nothing() -> None:
    """Spikes but no surface within the distance: free (None), not a contact in the air."""
    line = _Line({3, 30, 60}, 5.0)
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    assert line.line(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.05, 3.0) is None


def test_a_line_the_arm_strains_along_is_given_up_back_at_its_start() -> None:
    """Spikes on every tick (the arm cannot follow its line): after ``_UNCONFIRMED_MAX`` of
    them the line raises ReachLimitError with the tool back at its start, instead of holding
    ``settle_s`` at each of hundreds (seed-0 truss g3: 52 and 82 s of robot time)."""
    line = _Line(set(range(1, 1000)), 5.0)
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    with pytest.raises(ReachLimitError, match="cannot follow its line"):
        line.line(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.3, 3.0)
    # out one tick per spike, each restart ramping up from where the arm was held (so the
    # ten ticks went 1 + 9 · 0.1 ticks' worth of line), and back at a tick a line step
    step = line.cfg.guarded_speed_mps * TICK_S
    assert line.tracks == _UNCONFIRMED_MAX + int(np.ceil(1.0 + 0.1 * (_UNCONFIRMED_MAX - 1)))
    np.testing.assert_allclose(line.centre + TOOL_RADIUS_M * np.array([0, 0, 1.0]), 0.0)
    assert step > 0


class _LaggingLine(_Line):
    """The tool lags its target by ``lag_m`` along the line while the line moves, and catches
    up once the arm is held (a settle): the arm behind its line at the edge of its reach."""

    def __init__(self, lag_m: float) -> None:
        super().__init__(set(), 0.0)
        self.lag_m = lag_m
        self.target = np.zeros(3)
        outer = self

        class _Clock(_Engine):
            def step(self, n: int = 1) -> None:
                super().step(n)
                lag = 0.0 if n > self.steps_for(TICK_S) else outer.lag_m
                outer.centre = outer.target - lag * np.array([0.0, 0.0, 1.0])

        self.engine = _Clock(self.cfg.timestep_s)  # type: ignore[assignment]

    def _track(self, target: Transform) -> None:
        self.tracks += 1
        self.target = target.translation_m.copy()
        self.moved_at = self.engine.steps


def test_a_surface_the_lagging_arm_meets_as_it_settles_at_the_end_is_a_contact() -> None:
    """The line's last target is 2 mm into the surface, but the tool, 10 mm behind it while
    moving, meets it only while the arm settles at the end: the wrist then holds ~10 N.
    Before, the line called that free, and the next motion backed the tool off the object
    (seed-0 hand_truck g3: the holding hand read the load it had carried as a slip)."""
    line = _LaggingLine(0.01)
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    hit = line.line(np.zeros(3), np.array([0.0, 0.0, 1.0]), WALL_Z_M + 0.002, 3.0)
    assert hit is not None
    point, normal = hit
    assert abs(point[2] - (WALL_Z_M + 0.002)) < 1e-9  # the settled front, 2 mm in
    np.testing.assert_allclose(normal, [0.0, 0.0, -1.0], atol=1e-9)


def test_a_line_that_ends_short_of_the_surface_once_settled_is_free() -> None:
    """The same lag, the line's end 5 mm short of the surface: free once settled too."""
    line = _LaggingLine(0.01)
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    assert line.line(np.zeros(3), np.array([0.0, 0.0, 1.0]), WALL_Z_M - 0.005, 3.0) is None


class _HeldWhereItLags(_Line):
    """The tool lags its target by ``lag_m`` at the line's speed (less, slower), and a hold
    keeps it where it is (the reference set to the arm); a target more than 1.5 line steps
    from the last reference jerks the arm: the wrist reads ``jerk_n`` on that tick. A phantom
    force on tick ``spike_tick`` (the tool's own motion) starts the first hold."""

    def __init__(self, lag_m: float, spike_tick: int, jerk_n: float) -> None:
        super().__init__({spike_tick}, 4.0)
        self.lag_m, self.jerk_n = lag_m, jerk_n
        self.step_m = self.cfg.guarded_speed_mps * TICK_S
        # at rest at the line's start (the sphere's front at the origin)
        self.centre = np.array([0.0, 0.0, -TOOL_RADIUS_M])
        self.reference = self.centre.copy()
        self.target = self.centre.copy()
        self.jerked = False
        outer = self

        class _Clock(_Engine):
            def step(self, n: int = 1) -> None:
                super().step(n)
                if n > self.steps_for(TICK_S):  # held: stays, the reference where it is
                    outer.reference = outer.centre.copy()
                    outer.jerked = False
                    return
                jump = float(np.linalg.norm(outer.target - outer.reference))
                outer.jerked = jump > 1.5 * outer.step_m
                speed = min(jump / outer.step_m, 1.0)
                outer.centre = outer.target - outer.lag_m * speed * np.array([0.0, 0.0, 1.0])
                outer.reference = outer.target.copy()

        self.engine = _Clock(self.cfg.timestep_s)  # type: ignore[assignment]

    def _track(self, target: Transform) -> None:
        self.tracks += 1
        self.target = target.translation_m.copy()
        self.moved_at = self.engine.steps

    def _ee2_force_world(self) -> Array:
        f = super()._ee2_force_world()
        if self.jerked:
            f = f + np.array([self.jerk_n, 0.0, 0.0])
        return f


def test_after_a_hold_the_line_resumes_from_the_held_arm_without_a_jerk() -> None:
    """A phantom force 4 cm up holds the arm 2 cm behind its line. Resumed at the line's own
    point, each restart jerked the arm (a 5 N reading), held it again, and the line gave up
    after ten (seed-0 hand_truck g3: a support push after 0.02 m); resumed from the held arm
    and ramped up, it goes on to the surface 0.1 m up."""
    line = _HeldWhereItLags(0.02, 53, 5.0)
    line.engine.site_pose = line.site_pose  # type: ignore[attr-defined]
    hit = line.line(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.3, 3.0)
    assert hit is not None
    point, normal = hit
    assert abs(point[2] - WALL_Z_M) < 0.005
    np.testing.assert_allclose(normal, [0.0, 0.0, -1.0], atol=1e-9)
