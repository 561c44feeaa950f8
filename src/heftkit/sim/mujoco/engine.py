"""The physics loop under the MuJoCo robot: servos, stepping, sensing and contact checks.

Each arm joint is driven by an actuator whose torque is the bias forces (the arm's own
gravity and Coriolis terms) plus a PI servo on the reference angle; the velocity feedback
is the joint damping, which ``implicitfast`` integrates implicitly, so stiff gains stay
stable. The proportional term is MuJoCo's own (an affine actuator, every step, in C); the
feed-forward and integral terms are refreshed from Python once per servo tick, so holds
step ``SERVO_TICK_STEPS`` at a time without Python in the loop. The references come from
the motion code as joint paths.

A :class:`Recorder` started on the engine (:meth:`Engine.start_recording`) samples both
wrist sensors on a fixed period as the physics steps, whatever motion code steps it: how
the robot streams EE1's readings during motions of the second hand.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from heftkit.sim.mujoco.config import MujocoConfig
from heftkit.sim.mujoco.scene import ARM_PREFIXES
from heftkit.sim.mujoco.sensors import to_heftkit_wrench
from heftkit.spatial import Transform, rotation_from_orthonormal

__all__ = ["Engine", "Recorder"]

Array = NDArray[np.float64]
#: Joints per arm.
ARM_DOF = 7
#: Physics steps per refresh of the servo's feed-forward and integral terms (10 ms at the
#: default 2 ms step; the proportional term acts every step).
SERVO_TICK_STEPS = 5
#: A sample is due when the clock is within this share of a physics step of its time
#: (floating-point sums of the step).
_DUE_SHARE = 0.5


class Recorder:
    """Noise-free readings of both wrist sensors, one every ``period_s`` of simulated time,
    from the first step after it starts (see :meth:`Engine.start_recording`)."""

    def __init__(self, engine: Engine, period_s: float) -> None:
        self.engine = engine
        self.period_s = period_s
        self.next_t_s = float(engine.data.time) + period_s
        self.t_s: list[float] = []
        self.rows: dict[str, list[tuple[Array, Array, Array]]] = {p: [] for p in ARM_PREFIXES}
        self.touching: dict[str, list[bool]] = {p: [] for p in ARM_PREFIXES}
        """Per sample and arm: whether a geom of the arm other than EE1's hand (its pads
        and fingers) touched the object."""

    def poll(self) -> None:
        """Take a sample when one is due (called after each physics chunk)."""
        eng = self.engine
        now = float(eng.data.time)
        slack = _DUE_SHARE * float(eng.model.opt.timestep)
        if now + slack < self.next_t_s:
            return
        self.t_s.append(now)
        touching = eng.arms_touching()
        for p, rows in self.rows.items():
            rows.append(eng.wrench(p))
            self.touching[p].append(p in touching)
        # on the grid when on time; never two samples in one step when late
        self.next_t_s = max(self.next_t_s + self.period_s, now + self.period_s - slack)

    def arrays(self, prefix: str) -> tuple[Array, Array, Array]:
        """Force (n, 3) N, torque (n, 3) N·m and orientation (n, 4) quaternion (w, x, y, z)
        of the ``prefix`` sensor's samples (heftkit's convention, noise-free)."""
        rows = self.rows[prefix]
        if not rows:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 4))
        f, tau, q = (np.array([r[k] for r in rows]) for k in range(3))
        return f, tau, q


class Engine:
    """A compiled scene and its controller state."""

    def __init__(self, model: mujoco.MjModel, cfg: MujocoConfig) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.cfg = cfg
        jn = [f"{p}j{k}" for p in ARM_PREFIXES for k in range(1, ARM_DOF + 1)]
        self.qadr = np.array([model.joint(n).qposadr[0] for n in jn])
        self.dadr = np.array([model.joint(n).dofadr[0] for n in jn])
        self.act = np.array(
            [model.actuator(f"{p}m{k}").id for p in ARM_PREFIXES for k in range(1, 8)]
        )
        self.slide_qadr = np.array(
            [model.joint(f"a1_finger_{s}_slide").qposadr[0] for s in ("a", "b")]
        )
        self.grip_act = np.array([model.actuator(f"a1_grip_{s}").id for s in ("a", "b")])
        self.q_ref = np.zeros(len(jn))
        self.qd_ref = np.zeros(len(jn))
        self.integral = np.zeros(len(jn))
        self.sites = {p: model.site(f"{p}sensor").id for p in ARM_PREFIXES}
        self.hand_bodies = {p: model.body(f"{p}hand").id for p in ARM_PREFIXES}
        self._sensor_adr = {
            p: (
                model.sensor_adr[model.sensor(f"{p}force").id],
                model.sensor_adr[model.sensor(f"{p}torque").id],
            )
            for p in ARM_PREFIXES
        }
        self.object_body = model.body("object").id
        self.object_qadr = model.joint("object_free").qposadr[0]
        gid = np.arange(model.ngeom)
        self.object_geoms = set(gid[model.geom_bodyid == self.object_body].tolist())
        self.pad_geoms = {
            g
            for g in range(model.ngeom)
            if "_pad" in (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "")
        }
        self.arm_geoms = {
            p: {
                g
                for g in range(model.ngeom)
                if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(p)
            }
            for p in ARM_PREFIXES
        }
        self.support_geom = model.geom("support").id
        self.gravity = np.array(model.opt.gravity, dtype=float)
        self.servo_tick_steps = SERVO_TICK_STEPS
        """Physics steps per servo refresh (1: every step, as in round 2)."""
        self.smooth_paths = True
        """Join a followed path's points by a cubic spline (True, default) or by straight
        lines (False: the set-up's lift, on which the grip ratings of
        :mod:`heftkit.sim.mujoco.rating` were measured)."""
        self.recorder: Recorder | None = None
        """The running recorder, if any (:meth:`start_recording`)."""

    # --- state -----------------------------------------------------------------------
    @property
    def q(self) -> Array:
        """Arm joint angles (14,), rad."""
        return np.array(self.data.qpos[self.qadr])

    def set_q(self, q: Array) -> None:
        """Put the arms at ``q`` (14,) at rest, references included (no dynamics)."""
        self.data.qpos[self.qadr] = q
        self.data.qvel[self.dadr] = 0.0
        self.q_ref[:] = q
        self.qd_ref[:] = 0.0
        self.integral[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def site_pose(self, prefix: str, site: str = "sensor") -> Transform:
        """World pose of the site ``prefix + site``."""
        sid = self.sites[prefix] if site == "sensor" else self.model.site(prefix + site).id
        # MuJoCo's site matrix is orthonormal to rounding: no check, no orthogonalisation
        R = rotation_from_orthonormal(self.data.site_xmat[sid].reshape(3, 3))
        return Transform(R, self.data.site_xpos[sid].copy())

    def object_pose(self) -> Transform:
        """World pose of the object frame."""
        a = self.object_qadr
        return Transform.from_quat_wxyz(self.data.qpos[a + 3 : a + 7], self.data.qpos[a : a + 3])

    def set_grip(self, force_n: float) -> None:
        """Command each jaw's squeeze force, N."""
        self.data.ctrl[self.grip_act] = force_n

    def set_object_torque(self, tau_world_nm: Array) -> None:
        """Apply the external torque (3,) (world, N·m) to the object (zeros: none)."""
        self.data.xfrc_applied[self.object_body, :3] = 0.0
        self.data.xfrc_applied[self.object_body, 3:] = tau_world_nm

    def support_enabled(self, enabled: bool) -> None:
        """Let the support plane collide with the object, or not."""
        self.model.geom_contype[self.support_geom] = 4 if enabled else 0
        self.model.geom_conaffinity[self.support_geom] = 2 if enabled else 0

    # --- stepping --------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """``n`` physics steps under the servos, the servo terms refreshed every
        ``servo_tick_steps`` steps (the P term acts every step inside MuJoCo)."""
        left = n
        while left > 0:
            k = min(left, self.servo_tick_steps)
            self._servo(k)
            mujoco.mj_step(self.model, self.data, nstep=k)
            left -= k
            if self.recorder is not None:
                self.recorder.poll()

    def start_recording(self, period_s: float) -> Recorder:
        """Sample both wrist sensors every ``period_s`` (s) of simulated time from now on,
        as the physics steps (whatever steps it), until :meth:`stop_recording`."""
        self.recorder = Recorder(self, period_s)
        return self.recorder

    def stop_recording(self) -> Recorder | None:
        """Stop the running recorder and return it (None when none ran)."""
        rec, self.recorder = self.recorder, None
        return rec

    def _servo(self, k: int) -> None:
        """Put the servo's feed-forward (bias forces), integral and velocity terms into
        the arm actuators' ctrl for the next ``k`` steps."""
        m, d, c = self.model, self.data, self.cfg
        err = self.q_ref - d.qpos[self.qadr]
        self.integral += err * (k * m.opt.timestep)
        extra = (
            d.qfrc_bias[self.dadr]
            + c.joint_ki_nm_per_rad_s * self.integral
            + c.joint_damping_nms_per_rad * self.qd_ref
        )
        d.ctrl[self.act] = self.q_ref + extra / c.joint_kp_nm_per_rad

    def hold_torque(self, joints: slice) -> None:
        """Put the reference of ``joints`` (a slice of the 14) where they are and move
        their proportional torque into the integral, so the servo goes on applying the
        same torque (a push held against an object) without winding up."""
        c = self.cfg
        if c.joint_ki_nm_per_rad_s <= 0:
            return
        q = self.data.qpos[self.qadr][joints]
        err = self.q_ref[joints] - q
        self.integral[joints] += err * (c.joint_kp_nm_per_rad / c.joint_ki_nm_per_rad_s)
        self.q_ref[joints] = q

    def steps_for(self, duration_s: float) -> int:
        """Physics steps in ``duration_s``."""
        return max(round(duration_s / float(self.model.opt.timestep)), 1)

    def follow(
        self,
        path: Array,
        duration_s: float,
        watch: Callable[[], None] | None = None,
        every: int = 5,
    ) -> None:
        """Track the joint path ``path`` (k, 14) over ``duration_s``, calling ``watch``
        every ``every`` steps (it may raise to abort).

        The path's points are equally spaced in time and joined by a cubic spline with
        zero velocity at both ends: the reference's velocity and acceleration are
        continuous (joined by straight lines, the velocity jumped at every point and the
        arm rang with it: a 20° probe turn of stanchion g0 read up to 17 N·m off the rigid
        load at the wrist, 2-3 N·m when smooth)."""
        n = self.steps_for(duration_s)
        k = len(path)
        t = (np.arange(n) + 1.0) * (duration_s / n)
        if not self.smooth_paths:
            s = np.linspace(0.0, k - 1, n)
            j = np.minimum(np.floor(s).astype(int), k - 1)
            nxt = np.minimum(j + 1, k - 1)
            frac = (s - j)[:, None]
            q_all = (1 - frac) * path[j] + frac * path[nxt]
            qd_all = np.diff(np.vstack([self.q_ref, q_all]), axis=0) / self.model.opt.timestep
        elif k < 2:
            q_all = np.repeat(np.asarray(path, dtype=float).reshape(1, -1), n, axis=0)
            qd_all = np.zeros_like(q_all)
        else:
            spline = CubicSpline(np.linspace(0.0, duration_s, k), path, bc_type="clamped")
            q_all, qd_all = spline(t), spline(t, 1)
        for i in range(n):
            self.qd_ref[:] = qd_all[i]
            self.q_ref[:] = q_all[i]
            self.step()
            if watch is not None and i % every == 0:
                watch()
        self.qd_ref[:] = 0.0

    # --- sensing ---------------------------------------------------------------------
    def wrench(self, prefix: str) -> tuple[Array, Array, Array]:
        """heftkit's (f (3,), τ (3,)) at the ``prefix`` sensor and its orientation
        quaternion (w, x, y, z) in the world, noise-free."""
        d = self.data
        fa, ta = self._sensor_adr[prefix]
        sid = self.sites[prefix]
        R = d.site_xmat[sid].reshape(3, 3)
        body = self.hand_bodies[prefix]
        mass = float(self.model.body_subtreemass[body])
        com_s = R.T @ (d.subtree_com[body] - d.site_xpos[sid])
        f, tau = to_heftkit_wrench(
            d.sensordata[fa : fa + 3], d.sensordata[ta : ta + 3], R.T @ self.gravity, mass, com_s
        )
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, d.site_xmat[sid])
        return f, tau, quat

    def object_contacts(self) -> list[tuple[int, int]]:
        """(robot geom, object geom) pairs in contact now."""
        d = self.data
        out = []
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if g1 in self.object_geoms and g2 not in self.object_geoms:
                out.append((g2, g1))
            elif g2 in self.object_geoms and g1 not in self.object_geoms:
                out.append((g1, g2))
        return out

    def arms_touching(self) -> set[str]:
        """Prefixes of the arms with a geom other than EE1's hand (pads, fingers) in
        contact with the object now."""
        out = set()
        for g, _ in self.object_contacts():
            if g in self.pad_geoms:
                continue
            for p, geoms in self.arm_geoms.items():
                if g in geoms and not self.geom_name(g).startswith("a1_finger"):
                    out.add(p)
        return out

    def pad_seat(self, jaw_axis_world: Array, max_angle_rad: float) -> dict[str, int]:
        """Pad-object contacts now whose normal lies within ``max_angle_rad`` of the jaw
        axis ``jaw_axis_world`` (3,) (either sign), per finger body name (every finger of
        the pads, 0 where none)."""
        d, m = self.data, self.model
        cos_max = float(np.cos(max_angle_rad))
        out = {self.body_name(int(m.geom_bodyid[g])): 0 for g in self.pad_geoms}
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            pad = g1 if g1 in self.pad_geoms else g2 if g2 in self.pad_geoms else -1
            other = g2 if pad == g1 else g1
            if pad < 0 or other not in self.object_geoms:
                continue
            normal = np.asarray(d.contact.frame[i][:3])
            if abs(float(normal @ jaw_axis_world)) >= cos_max:
                out[self.body_name(int(m.geom_bodyid[pad]))] += 1
        return out

    def body_name(self, b: int) -> str:
        """Name of body ``b``."""
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, b) or str(b)

    def geom_name(self, g: int) -> str:
        """Name of geom ``g``."""
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g)
