"""``heftkit simulate-log``: write a synthetic wrist F/T log and its ground truth."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from heftkit.cli._common import fail, parse_floats
from heftkit.io._atomic import atomic_write_json
from heftkit.io._wrench_log import write_wrench_log
from heftkit.sim.logs import KickConfig, PayloadTruth, PoseSchedule, SensorNoise, simulate_log

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add the ``simulate-log`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "simulate-log",
        help="write a simulated wrist F/T log (LOG.csv) and its ground truth",
        description="Simulate a payload held in one hand and probed through tilted dwell "
        "poses, with inertial effects, noise, bias, kicks, spikes and dropped rows.",
    )
    p.add_argument(
        "--sim",
        choices=("analytic", "mujoco"),
        default="analytic",
        help="analytic rigid-body log (default) or the MuJoCo robot holding a catalogue "
        "object by friction (--object, --grasp; dwells at --poses wrist turns of --tilt-deg; "
        "its own sensor model; --mass/--com/biases/noise/kicks do not apply)",
    )
    p.add_argument("--object", default="stanchion", help="catalogue object (--sim mujoco)")
    p.add_argument("--grasp", type=int, default=0, help="operator grasp (--sim mujoco)")
    p.add_argument("--mass", type=float, default=12.0, help="payload mass, kg")
    p.add_argument(
        "--com",
        default="0.10,0.05,-0.20",
        help="COM in the sensor frame, m: x,y,z (write --com=-0.1,0,0.2 for negatives)",
    )
    p.add_argument("--force-bias", default="1.5,-2.0,0.8", help="force bias, N: x,y,z")
    p.add_argument("--torque-bias", default="0.10,-0.05,0.15", help="torque bias, N·m: x,y,z")
    p.add_argument(
        "--poses", type=int, help="dwell poses incl. the start pose (default 6; mujoco 5)"
    )
    p.add_argument(
        "--tilt-deg", type=float, help="tilt of the other poses, deg (default 35; mujoco 20)"
    )
    p.add_argument("--dwell-s", type=float, default=3.0, help="time per pose, s")
    p.add_argument("--move-s", type=float, default=2.0, help="time per move, s")
    p.add_argument("--rate-hz", type=float, default=100.0, help="sample rate, Hz")
    p.add_argument("--force-noise", type=float, default=0.3, help="force noise std, N")
    p.add_argument("--torque-noise", type=float, default=0.02, help="torque noise std, N·m")
    p.add_argument("--kicks", type=int, default=0, help="number of kicks (20-60 N, 0.2 s)")
    p.add_argument("--spike-rate", type=float, default=0.0, help="share of garbage samples")
    p.add_argument("--nan-rate", type=float, default=0.0, help="share of dropped (NaN) rows")
    p.add_argument(
        "--gravity",
        default="0,0,-9.80665",
        metavar="gx,gy,gz",
        help="gravity in the world frame, m/s² (default 0,0,-9.80665; one number g means "
        "0,0,-g); the log's orientations are in that world frame",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--out", metavar="LOG.csv", required=True, help="log to write")
    p.add_argument("--truth", metavar="TRUTH.json", help="ground truth to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``simulate-log``."""
    if args.sim == "mujoco":
        return _run_mujoco(args)
    from heftkit.cli.estimate import _gravity

    gravity = _gravity(args.gravity)
    if not args.mass > 0:
        fail(f"--mass must be > 0, got {args.mass}")
    payload = PayloadTruth(
        mass_kg=args.mass,
        com_m=np.array(parse_floats(args.com, 3, "--com")),
        force_bias_n=np.array(parse_floats(args.force_bias, 3, "--force-bias")),
        torque_bias_nm=np.array(parse_floats(args.torque_bias, 3, "--torque-bias")),
    )
    log = simulate_log(
        payload,
        PoseSchedule(
            n_poses=6 if args.poses is None else args.poses,
            tilt_deg=35.0 if args.tilt_deg is None else args.tilt_deg,
            dwell_s=args.dwell_s,
            move_s=args.move_s,
            rate_hz=args.rate_hz,
        ),
        SensorNoise(
            force_std_n=args.force_noise,
            torque_std_nm=args.torque_noise,
            spike_rate=args.spike_rate,
            nan_rate=args.nan_rate,
        ),
        KickConfig(n_kicks=args.kicks),
        gravity_mps2=gravity.magnitude_mps2,
        seed=args.seed,
    )
    # simulated in the frame whose −z is gravity; orientations written in the world frame
    write_wrench_log(args.out, gravity.unalign(log.samples))
    if args.truth:
        atomic_write_json(args.truth, log.truth.to_json_dict())
    return 0


def _run_mujoco(args: argparse.Namespace) -> int:
    from heftkit.sim.mujoco.logs import MujocoLogSchedule, simulate_mujoco_log

    schedule = MujocoLogSchedule(
        n_poses=5 if args.poses is None else args.poses,
        tilt_deg=20.0 if args.tilt_deg is None else args.tilt_deg,
        dwell_s=args.dwell_s,
    )
    log = simulate_mujoco_log(args.object, args.grasp, schedule, seed=args.seed)
    write_wrench_log(args.out, log.samples)
    if args.truth:
        atomic_write_json(args.truth, log.to_json_dict())
    return 0
