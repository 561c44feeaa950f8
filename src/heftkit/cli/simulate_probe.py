"""``heftkit simulate-probe OBJECT``: touch a catalogue object and write CONTACTS.csv."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from heftkit.cli._common import add_deprecated_alias, fail

__all__ = ["register"]

FRAMES = ("ee1", "object")


def register(sub: Any) -> None:
    """Add the ``simulate-probe`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "simulate-probe",
        help="probe a catalogue object by ray casting and write CONTACTS.csv",
        description="Touch one of the project's objects from random directions (ray casting "
        "on its mesh): hits become contacts with outward normals, misses free-space points. "
        "Writes CONTACTS.csv (the `heftkit shape` format) and optionally the ground truth.",
    )
    p.add_argument(
        "object",
        metavar="OBJECT",
        help="catalogue name (e.g. chair, pallet, hand_truck; hyphens accepted)",
    )
    p.add_argument("--contacts", type=int, default=30, help="number of contacts (default 30)")
    p.add_argument("--free-rays", type=int, default=10, help="missed probes kept as free space")
    p.add_argument("--normal-noise-deg", type=float, default=0.0, help="normal tilt noise, deg")
    p.add_argument(
        "--position-noise-m",
        type=float,
        default=0.0,
        metavar="M",
        help="contact position noise std, m (default 0)",
    )
    # heftkit 0.1 took millimetres; kept one release (docs/cli.md).
    add_deprecated_alias(
        p, "--position-noise-mm", "--position-noise-m (metres)", "position_noise_mm", type=float
    )
    p.add_argument(
        "--frame",
        choices=FRAMES,
        default="ee1",
        help="ee1: the holding hand's frame at the object's grasp (default); object: its own",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--out", metavar="CONTACTS.csv", required=True, help="contacts to write")
    p.add_argument("--truth", metavar="TRUTH.json", help="ground truth (mass, COM, frame)")
    p.add_argument(
        "--mesh",
        metavar="MESH.ply",
        help="also export the true mesh (CSV frame; a .glb is y-up, as heftkit shape's)",
    )
    p.set_defaults(func=run)


def _position_noise_m(args: argparse.Namespace) -> float:
    """The contact noise in metres, from --position-noise-m or the deprecated -mm alias."""
    mm = getattr(args, "position_noise_mm", None)
    return float(args.position_noise_m) if mm is None else float(mm) / 1000.0


def check_args(args: argparse.Namespace) -> None:
    """Refuse out-of-range options in the user's own terms (flag and typed value), before
    they become :class:`~heftkit.sim.probe.ProbeConfig` fields in other units."""
    if args.contacts < 1:
        fail(f"--contacts must be >= 1, got {args.contacts}")
    if args.free_rays < 0:
        fail(f"--free-rays must be >= 0, got {args.free_rays}")
    noise_flag = (
        "--position-noise-mm"
        if getattr(args, "position_noise_mm", None) is not None
        else "--position-noise-m"
    )
    noise_value = getattr(args, "position_noise_mm", None)
    if noise_value is None:
        noise_value = args.position_noise_m
    for flag, value in (
        ("--normal-noise-deg", args.normal_noise_deg),
        (noise_flag, noise_value),
    ):
        if not (np.isfinite(value) and value >= 0):
            fail(f"{flag} must be finite and >= 0, got {value:g}")


def run(args: argparse.Namespace) -> int:
    """Run ``simulate-probe``."""
    from heftkit.io._atomic import atomic_write_json
    from heftkit.sim.objects import get_object
    from heftkit.sim.probe import ProbeConfig, probe_object, write_probe_set

    check_args(args)
    obj = get_object(args.object)
    config = ProbeConfig(
        n_contacts=args.contacts,
        n_free_rays=args.free_rays,
        normal_noise_rad=float(np.deg2rad(args.normal_noise_deg)),
        position_noise_m=_position_noise_m(args),
    )
    T = obj.T_ee1_object() if args.frame == "ee1" else None
    result = probe_object(obj, config, seed=args.seed, T_frame_object=T)
    write_probe_set(
        result,
        args.out,
        args.truth,
        obj=obj,
        T_frame_object=T,
        mesh_path=args.mesh,
        seed=args.seed,
        config=config,
    )
    if args.truth:
        # The truth in the CSV's frame too, so `simulate-log --com` can take it directly.
        import json

        with open(args.truth, encoding="utf-8") as fh:
            truth = json.load(fh)
        com = obj.com_m if T is None else T.apply(obj.com_m)
        truth["frame_name"] = args.frame
        truth["com_m"] = np.asarray(com).tolist()
        atomic_write_json(args.truth, truth)
    return 0
