"""``heftkit simulate-probe OBJECT``: touch a catalogue object and write CONTACTS.csv."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from heftkit.cli._common import fail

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
    p.add_argument("object", metavar="OBJECT", help="catalogue name (e.g. chair, pallet, box)")
    p.add_argument("--contacts", type=int, default=30, help="number of contacts (default 30)")
    p.add_argument("--free-rays", type=int, default=10, help="missed probes kept as free space")
    p.add_argument("--normal-noise-deg", type=float, default=0.0, help="normal tilt noise, deg")
    p.add_argument("--position-noise-mm", type=float, default=0.0, help="contact noise, mm")
    p.add_argument(
        "--frame",
        choices=FRAMES,
        default="ee1",
        help="ee1: the holding hand's frame at the object's grasp (default); object: its own",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--out", metavar="CONTACTS.csv", required=True, help="contacts to write")
    p.add_argument("--truth", metavar="TRUTH.json", help="ground truth (mass, COM, frame)")
    p.add_argument("--mesh", metavar="MESH.ply", help="also export the true mesh (CSV frame)")
    p.set_defaults(func=run)


def check_args(args: argparse.Namespace) -> None:
    """Refuse out-of-range options in the user's own terms (flag and typed value), before
    they become :class:`~heftkit.sim.probe.ProbeConfig` fields in other units."""
    if args.contacts < 1:
        fail(f"--contacts must be >= 1, got {args.contacts}")
    if args.free_rays < 0:
        fail(f"--free-rays must be >= 0, got {args.free_rays}")
    for flag, value in (
        ("--normal-noise-deg", args.normal_noise_deg),
        ("--position-noise-mm", args.position_noise_mm),
    ):
        if not (np.isfinite(value) and value >= 0):
            fail(f"{flag} must be finite and >= 0, got {value:g}")


def run(args: argparse.Namespace) -> int:
    """Run ``simulate-probe``."""
    from heftkit.io.atomic import atomic_write_json
    from heftkit.sim.objects import get_object
    from heftkit.sim.probe import ProbeConfig, probe_object, write_probe_set

    check_args(args)
    obj = get_object(args.object)
    config = ProbeConfig(
        n_contacts=args.contacts,
        n_free_rays=args.free_rays,
        normal_noise_rad=float(np.deg2rad(args.normal_noise_deg)),
        position_noise_m=args.position_noise_mm / 1000.0,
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
