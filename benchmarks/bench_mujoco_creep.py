"""Creep of the MuJoCo hand's grip under the COM probe's wrist turns, per grasp.

Per grasp: build the robot (grip search, seat check, placement, grip, lift), then replay the
behaviour's probe turns — 30° about EE1 x, 42° about EE1 y, −30° about EE1 x (each relative
to the pose before it, at the default carry speed) with the arm still for 0.5 s after each —
and report the object's COM displacement in the hand (truth, m → mm) mid-turn (largest) and
after each turn's still reading: a grip that holds still but creeps with the arm's motion
ratchets out of place over successive turns (docs/benchmarks.md, MuJoCo, session 7).

Run: ``.venv/bin/python benchmarks/bench_mujoco_creep.py [--jobs N] [--grasps truss:1,...]
[--config '{"carry_speed_rad_s": 0.1}']`` (prints a markdown table; 10-40 s per grasp on one
core).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

#: The probe turns replayed (rotation vectors in the EE1 frame, rad), each relative.
TURNS_RAD = ((0.5236, 0.0, 0.0), (0.0, 0.7330, 0.0), (-0.5236, 0.0, 0.0))
#: Still reading after each turn, s.
STILL_S = 0.5
#: The grasps that slipped in the seed-0 sweep of session 6 (round 2).
DEFAULT_GRASPS = "hand_truck:0,hand_truck:1,hand_truck:2,hand_truck:3,stanchion:1,truss:0,truss:1,truss:2,truss:3"

Row = tuple[str, int, int, str, list[tuple[float, float]], float]


def replay(job: tuple[str, int, str]) -> Row:
    """(object, grasp, seat rank, outcome, [(mid-turn mm, after mm) per turn], wall s)."""
    from heftkit.errors import HeftkitError, ReachLimitError
    from heftkit.sim.mujoco import GraspSlipError, MujocoConfig, MujocoRobot

    name, grasp, config_json = job
    t0 = time.perf_counter()
    try:
        robot = MujocoRobot(name, grasp, MujocoConfig(**json.loads(config_json)))
    except (HeftkitError, GraspSlipError) as exc:
        return name, grasp, -1, f"set-up {type(exc).__name__}", [], time.perf_counter() - t0
    peak = [0.0]
    inner = robot.motion.watch_slip

    def watch() -> None:
        peak[0] = max(peak[0], robot.slip_m())
        inner()

    robot.motion.watch_slip = watch
    turns: list[tuple[float, float]] = []
    outcome = "held"
    refused = 0
    try:
        for rv in TURNS_RAD:
            peak[0] = robot.slip_m()
            try:
                robot.turn_wrist(rv)
            except ReachLimitError:
                refused += 1  # nothing moved (out of reach, or the object near the robot)
                continue
            robot.read_wrenches(STILL_S)
            turns.append((1000 * peak[0], 1000 * robot.slip_m()))
    except GraspSlipError:
        outcome = f"slip ({1000 * robot.slip_m():.1f} mm)"
    except HeftkitError as exc:
        outcome = type(exc).__name__
    if refused and outcome == "held":
        outcome = f"held ({refused} turn{'s' * (refused > 1)} refused)"
    return name, grasp, robot.motion.seat_rank, outcome, turns, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--grasps", default=DEFAULT_GRASPS, help="object:grasp,...")
    ap.add_argument("--config", default="{}", help="MujocoConfig fields as JSON")
    args = ap.parse_args()
    picked = [item.split(":") for item in args.grasps.split(",")]
    jobs = [(o, int(g), args.config) for o, g in picked]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(replay, jobs))
    print(
        "| object | grasp | seat | outcome | mid-turn mm (3 turns) | after mm (3 turns) | wall s |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, grasp, rank, outcome, turns, wall in rows:
        mid = " / ".join(f"{m:.1f}" for m, _ in turns) or "–"
        after = " / ".join(f"{a:.1f}" for _, a in turns) or "–"
        print(f"| {name} | {grasp} | {rank} | {outcome} | {mid} | {after} | {wall:.0f} |")
    held = sum(r[3].startswith("held") and r[4] and r[4][-1][1] < 5.0 for r in rows)
    print(f"\n{held}/{len(rows)} grasps held through the turns (< 5 mm after the last)")


if __name__ == "__main__":
    main()
