"""Survey of the MuJoCo hand over every operator grasp of the five paper objects.

Per grasp: build the robot (grip search, placement IK with clearance along the lift and the
checked turns, grip, lift), then turn the wrist +20/-20 deg about EE1 x and about y (back to
the start between axes) and dwell 1 s. Reported: the set-up time, the outcome (``held``, or
the error class and message of the set-up or a turn), the object's largest in-hand motion
(truth: COM displacement in the EE1 frame since the lift) and the mean wall time per 2 ms
physics step over the turns (the machine's load included).

Run: ``.venv/bin/python benchmarks/bench_mujoco_grasps.py [--jobs N] [--grasps truss:1,...]
[--config '{"noslip_iterations": 40}']`` (prints a markdown table; about a minute per grasp
on a loaded 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

TURNS_RAD = ((0.35, 0.0, 0.0), (-0.7, 0.0, 0.0), (0.35, 0.35, 0.0), (0.0, -0.7, 0.0))
OBJECTS = ("chair", "hand_truck", "pallet", "stanchion", "truss")


def survey(job: tuple[str, int, str]) -> tuple[str, int, float, str, float, float]:
    from heftkit.errors import HeftkitError
    from heftkit.sim.mujoco import GraspSlipError, MujocoConfig, MujocoRobot

    name, grasp, config_json = job
    t0 = time.perf_counter()
    try:
        robot = MujocoRobot(name, grasp, MujocoConfig(**json.loads(config_json)))
    except (HeftkitError, GraspSlipError) as exc:
        return name, grasp, time.perf_counter() - t0, f"set-up {type(exc).__name__}: {exc}", 0, 0
    setup_s = time.perf_counter() - t0
    eng = robot.motion.engine
    worst, outcome = 0.0, "held"
    t1, steps0 = time.perf_counter(), eng.data.time
    try:
        for rv in TURNS_RAD:
            # turns are relative: +x, -x (from +x), back to start and +y, -y
            robot.turn_wrist(rv)
            robot.read_wrenches(1.0)
            worst = max(worst, robot.slip_m())
    except (HeftkitError, GraspSlipError) as exc:
        outcome = f"{type(exc).__name__}: {exc}"
    worst = max(worst, robot.slip_m())
    n_steps = (eng.data.time - steps0) / eng.model.opt.timestep
    step_us = 1e6 * (time.perf_counter() - t1) / max(n_steps, 1.0)
    return name, grasp, setup_s, outcome, 1000 * worst, step_us


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--grasps", default="", help="object:grasp,... (overrides --objects)")
    ap.add_argument("--config", default="{}", help="MujocoConfig fields as JSON")
    args = ap.parse_args()
    from heftkit.sim.objects import get_object

    if args.grasps:
        picked = [item.split(":") for item in args.grasps.split(",")]
        jobs = [(o, int(g), args.config) for o, g in picked]
    else:
        jobs = [
            (o, g, args.config)
            for o in args.objects.split(",")
            for g in range(len(get_object(o).grasps))
        ]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(survey, jobs))
    print("| object | grasp | set-up s | outcome | in-hand mm | µs/step (turns) |")
    print("|---|---|---|---|---|---|")
    for name, grasp, setup_s, outcome, slip_mm, step_us in rows:
        short = outcome if len(outcome) < 110 else outcome[:107] + "..."
        print(f"| {name} | {grasp} | {setup_s:.1f} | {short} | {slip_mm:.2f} | {step_us:.0f} |")
    held = sum(r[3] == "held" for r in rows)
    print(f"\n{held}/{len(rows)} grasps held through the turns")


if __name__ == "__main__":
    main()
