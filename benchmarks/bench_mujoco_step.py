"""Step cost of the MuJoCo robot while it holds an object, per contact-solver setting.

For each setting (no-slip iterations; physics steps per refresh of the servo's Python
terms): build the robot (grip, lift), time 500 physics steps of a still hold
(wall clock per 2 ms step, the machine's load included), then turn the wrist 20 deg about
EE1 x and back and report the object's in-hand motion (truth: COM displacement in the EE1
frame since the lift) and the static-hold wrench error against rigid-body statics.

Run: ``.venv/bin/python benchmarks/bench_mujoco_step.py [object grasp] [--default-only]``
(``--default-only``: the default setting alone, e.g. to compare two hands back to back with
``PYTHONPATH`` pointing at each tree).
"""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

from heftkit.sim.logs import SensorNoise
from heftkit.sim.mujoco import MujocoConfig, MujocoRobot
from heftkit.sim.statics.config import WristSensorConfig

QUIET = WristSensorConfig(
    noise=SensorNoise(force_std_n=1e-9, torque_std_nm=1e-9),
    force_bias_max_n=0.0,
    torque_bias_max_nm=0.0,
    force_drift_max_n_s=0.0,
    torque_drift_max_nm_s=0.0,
)
STEPS = 500
TURN_RAD = 0.35


def measure(name: str, grasp: int, cfg: MujocoConfig, tick: int) -> dict[str, float]:
    t0 = time.perf_counter()
    robot = MujocoRobot(name, grasp, cfg, ee1_sensor=QUIET, ee2_sensor=QUIET, raise_on_slip=False)
    setup_s = time.perf_counter() - t0
    eng = robot.motion.engine
    eng.servo_tick_steps = tick
    ncon = eng.data.ncon
    t0 = time.perf_counter()
    eng.step(STEPS)
    step_us = 1e6 * (time.perf_counter() - t0) / STEPS
    w = robot.read_wrenches(0.5)
    g_s = robot.T_world_ee1().rotation.inv().apply(robot.limits.gravity_world_mps2)
    m, c = robot.obj.mass_kg, robot.truth_com_ee1_m()
    df = float(np.linalg.norm(w.ee1.force_n.mean(0) - m * g_s))
    dtau = float(np.linalg.norm(w.ee1.torque_nm.mean(0) - np.cross(c, m * g_s)))
    robot.turn_wrist([TURN_RAD, 0.0, 0.0])
    robot.turn_wrist([-TURN_RAD, 0.0, 0.0])
    return {
        "setup_s": setup_s,
        "contacts": float(ncon),
        "step_us": step_us,
        "hold_df_n": df,
        "hold_dtau_nm": dtau,
        "slip_mm": 1000 * robot.slip_m(),
    }


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    name = args[0] if args else "stanchion"
    grasp = int(args[1]) if len(args) > 1 else 0
    base = MujocoConfig()
    ns50 = dataclasses.replace(base, noslip_iterations=50)
    variants = {
        "noslip 50, servo every step (round 2)": (ns50, 1),
        "noslip 50, servo tick 5": (ns50, 5),
        "noslip 10, servo every step": (base, 1),
        "noslip 10, servo tick 5 (round 3)": (base, 5),
        "noslip 0, servo tick 5": (dataclasses.replace(base, noslip_iterations=0), 5),
    }
    if "--default-only" in sys.argv:
        variants = {"default (noslip 10, servo tick 5)": (base, 5)}
    print(f"{name} grasp {grasp}")
    print("| setting | set-up s | contacts | µs/step | hold |Δf| N | hold |Δτ| N·m | in-hand mm |")
    print("|---|---|---|---|---|---|---|")
    for label, (cfg, tick) in variants.items():
        r = measure(name, grasp, cfg, tick)
        print(
            f"| {label} | {r['setup_s']:.1f} | {r['contacts']:.0f} | {r['step_us']:.0f} | "
            f"{r['hold_df_n']:.3f} | {r['hold_dtau_nm']:.3f} | {r['slip_mm']:.2f} |"
        )


if __name__ == "__main__":
    main()
