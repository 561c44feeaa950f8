"""Measure the MuJoCo hand's grip rating at every operator grasp of the paper objects.

Per grasp: build the robot (grip search, placement, grip, lift), then turn gravity slowly
about 8 axes across it with the arm still (``heftkit.sim.mujoco.rating``) and report the EE1
torque at which the grip gave in each direction, the hold's torque and the rating. The
last lines are the table ``heftkit.sim.mujoco.rating.GRIP_RATINGS_NM`` ships (paste them
there after a change of the hand, the scene or the grip search; the table is valid for the
hand of ``RATED_CONFIG`` only).

Run: ``.venv/bin/python benchmarks/bench_mujoco_grip_ratings.py [--grasps truss:1,...]``
(about 5-12 s per grasp on one core).
"""

from __future__ import annotations

import argparse
import time

OBJECTS = ("chair", "hand_truck", "pallet", "stanchion", "truss")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--grasps", default="", help="object:grasp,... (overrides --objects)")
    args = ap.parse_args()
    from heftkit.errors import HeftkitError
    from heftkit.sim.mujoco import GraspSlipError, MujocoConfig, MujocoRobot
    from heftkit.sim.mujoco.rating import RATED_CONFIG, measure_grip_rating
    from heftkit.sim.objects import get_object

    # the table is the best grip's rating (a re-seated hand is rated nominal by the robot)
    cfg = MujocoConfig(reseat_grips=0)
    assert all(getattr(cfg, k) == v for k, v in RATED_CONFIG.items()), "not the rated hand"
    if args.grasps:
        jobs = [(o, int(g)) for o, g in (item.split(":") for item in args.grasps.split(","))]
    else:
        jobs = [(o, g) for o in args.objects.split(",") for g in range(len(get_object(o).grasps))]
    print("| object | grasp | hold N·m | gave at N·m (8 axes; – held) | rating N·m | wall s |")
    print("|---|---|---|---|---|---|")
    table: dict[tuple[str, int], float] = {}
    for name, grasp in jobs:
        t0 = time.perf_counter()
        try:
            robot = MujocoRobot(name, grasp, cfg, raise_on_slip=False)
        except (HeftkitError, GraspSlipError) as exc:
            print(f"| {name} | {grasp} | – | set-up {type(exc).__name__} | – | – |")
            continue
        res = measure_grip_rating(robot)
        gave = ", ".join("–" if v is None else f"{v:.0f}" for v in res.gave_nm)
        rating = "nominal" if res.rating_nm is None else f"{res.rating_nm:.1f}"
        wall = time.perf_counter() - t0
        print(f"| {name} | {grasp} | {res.hold_nm:.1f} | {gave} | {rating} | {wall:.1f} |")
        if res.rating_nm is not None:
            table[(name, grasp)] = round(res.rating_nm, 1)
    print()
    for key, value in table.items():
        print(f"    {key!r}: {value},")


if __name__ == "__main__":
    main()
