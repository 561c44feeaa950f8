"""What moves the statics robot's held object besides gravity and the second hand: the
damped wobble after each wrist turn and external kicks.

Both add a force on the object, and the moment of that force about EE1's origin, to the
holding wrist's load; the second hand does not feel them (it pushes under force control).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.sim.statics.config import StaticsConfig
from heftkit.sim.statics.sensor import kick_profile
from heftkit.spatial import Transform

__all__ = ["Disturbances"]

Array = NDArray[np.float64]


class Disturbances:
    """The wobble after the last wrist turn and the drawn kicks of one trial.

    Parameters
    ----------
    config
        The robot's configuration (``settle_share``, ``settle_tau_s``, ``settle_hz`` for the
        wobble; ``kicks`` and ``kick_window_s`` for the kicks).
    com_object_m
        The object's COM (3,) in its own frame, m (kicks land within ``kicks.lever_m`` of it).
    rng
        The stream the kicks are drawn from (all of them now, at construction).
    """

    def __init__(self, config: StaticsConfig, com_object_m: Array, rng: np.random.Generator):
        self.config = config
        self._turn_end_s = -np.inf
        self._wobble_dir = np.zeros(3)
        k = config.kicks
        kicks = []
        for _ in range(k.n_kicks):
            t0 = float(rng.uniform(1.0, config.kick_window_s))
            d = rng.normal(size=3)
            peak = float(rng.uniform(*k.force_range_n))
            point = com_object_m + rng.uniform(-k.lever_m, k.lever_m, size=3)
            kicks.append((t0, peak * d / np.linalg.norm(d), point))
        self._kicks: list[tuple[float, Array, Array]] = sorted(kicks, key=lambda kick: kick[0])
        """(start time s, peak force (3,) in the world N, point (3,) in the object frame m)."""

    @property
    def kick_times_s(self) -> Array:
        """Start times (k,) of the kicks on the robot's clock, s, in order."""
        return np.array([t0 for t0, _, _ in self._kicks], dtype=float)

    def start_wobble(self, t_s: float, direction: Array) -> None:
        """A wrist turn ended at ``t_s``: the object wobbles along the unit ``direction``
        (3,) (EE1) from then on, decaying with ``settle_tau_s``."""
        self._turn_end_s = float(t_s)
        self._wobble_dir = np.asarray(direction, dtype=float)

    def loads(
        self,
        t_s: Array,
        com_ee1_m: Array,
        R_ee1_world: Rotation,
        R_slip: Rotation,
        T_ee1_object_lift: Transform,
        weight_n: float,
    ) -> tuple[Array, Array]:
        """The extra force (n, 3) and its moment (n, 3) about EE1's origin, in EE1.

        Parameters
        ----------
        t_s
            Sample times (n,), s.
        com_ee1_m
            The object's COM (n, 3) in EE1 at those times, m.
        R_ee1_world
            World-to-EE1 rotation (one, or n: the wrist on its way).
        R_slip
            The slips' rotation (n) of the object in the hand at those times.
        T_ee1_object_lift
            The object's pose in EE1 at lift (before the slips).
        weight_n
            The held weight, N (the wobble's amplitude is ``settle_share`` of it).
        """
        cfg = self.config
        n = len(t_s)
        if np.isfinite(self._turn_end_s):
            dt = np.maximum(t_s - self._turn_end_s, 0.0)
            wobble = (
                cfg.settle_share
                * weight_n
                * np.exp(-dt / cfg.settle_tau_s)
                * np.sin(2 * np.pi * cfg.settle_hz * dt)
            )
        else:
            wobble = np.zeros(n)
        force = np.outer(wobble, self._wobble_dir)
        torque = np.cross(com_ee1_m, force)
        for t0, peak_world, point_object in self._kicks:
            share = kick_profile(t_s, t0, cfg.kicks)
            if not np.any(share):
                continue
            F = share[:, None] * R_ee1_world.apply(peak_world)
            force += F
            torque += np.cross(R_slip.apply(T_ee1_object_lift.apply(point_object)), F)
        return force, torque
