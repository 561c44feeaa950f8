"""``heftkit view``: the web operator view (viser) of a replayed trial or of one plan.

``heftkit view DIR [--trial NAME]`` replays a trial that ``heftkit reproduce`` wrote to DIR
(its event log) with a time slider, play/pause and a jump to the next behaviour state;
``heftkit view --contacts CONTACTS.csv --estimate EST.json [--plan PLAN.json]
[--gravity=gx,gy,gz]`` shows one plan. Everything is drawn in the holding hand's (EE1)
frame. It binds to 127.0.0.1 (``--host`` to bind elsewhere), prints the URL and serves until
Ctrl-C. Needs the ``[view]`` extra (viser).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from heftkit.cli._common import fail, parse_floats

__all__ = ["register", "run"]

#: Default address and port (as :mod:`heftkit.view.server`, kept here so that building the
#: parser imports nothing).
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
#: Largest TCP port.
MAX_PORT = 65535


def register(sub: Any) -> None:
    """Add the ``view`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "view",
        help="web operator view of a replayed trial or of one plan (viser)",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    p.add_argument("dir", nargs="?", metavar="DIR", help="a `heftkit reproduce` output folder")
    p.add_argument("--trial", metavar="NAME", help="trial to replay (default: the first)")
    p.add_argument("--list", action="store_true", help="list DIR's trials and exit")
    p.add_argument("--contacts", metavar="CONTACTS.csv", help="touches and free space")
    p.add_argument("--estimate", metavar="EST.json", help="mass and COM (heftkit estimate)")
    p.add_argument("--plan", metavar="PLAN.json", help="the plan to show (heftkit plan)")
    p.add_argument(
        "--gravity",
        metavar="gx,gy,gz",
        help="gravity in EE1, m/s²: draws it and the wrenches; without --plan the view plans "
        "here and shows the particles (write --gravity=-9.81,0,0 for negatives)",
    )
    p.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=f"address to bind (default {DEFAULT_HOST}: this machine only; 0.0.0.0 for all)",
    )
    p.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; 0: any)"
    )
    p.add_argument(
        "--for-s",
        type=float,
        metavar="S",
        help="stop after S seconds (default: serve until Ctrl-C)",
    )
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    if args.dir is not None and args.contacts is not None:
        fail("give either a reproduce folder DIR or --contacts/--estimate, not both")
    if args.dir is None and args.contacts is None:
        fail("nothing to show: give a reproduce folder DIR, or --contacts and --estimate")
    if args.dir is None:
        if args.estimate is None:
            fail("--contacts needs --estimate EST.json")
        if args.trial is not None or args.list:
            fail("--trial and --list are for a reproduce folder DIR")
    elif args.plan is not None or args.estimate is not None or args.gravity is not None:
        fail("--estimate, --plan and --gravity are for --contacts, not a reproduce folder")
    if not 0 <= args.port <= MAX_PORT:
        fail(f"--port must be in 0..{MAX_PORT}, got {args.port}")
    if args.for_s is not None and not args.for_s >= 0:
        fail(f"--for-s must be >= 0, got {args.for_s}")


def run(args: argparse.Namespace) -> int:
    """Start the view, print its URL, serve. Exit status 0 (2 on bad input)."""
    _check(args)
    if args.dir is not None:
        from heftkit.view.replay import list_trials, load_trial

        if args.list:
            sys.stdout.write("\n".join(list_trials(args.dir)) + "\n")
            return 0
        replay = load_trial(args.dir, args.trial)
        what = f"trial {replay.name} ({len(replay.frames)} events)"
        frames = replay.frames
    else:
        frames = (_plan_scene(args),)
        what = f"the plan of {args.contacts}"
    from heftkit.view.server import ViewServer

    server = ViewServer(args.host, args.port, title="heftkit view")
    try:
        if len(frames) > 1 or args.dir is not None:
            server.set_timeline(frames)
        else:
            server.show(frames[0])
        sys.stdout.write(f"heftkit view: {what} at {server.url} (Ctrl-C to stop)\n")
        sys.stdout.flush()
        _serve(args.for_s)
    finally:
        server.close()
    return 0


def _serve(for_s: float | None) -> None:
    end = None if for_s is None else time.monotonic() + for_s
    try:
        while end is None or time.monotonic() < end:
            time.sleep(0.2 if end is None else max(0.0, min(0.2, end - time.monotonic())))
    except KeyboardInterrupt:
        pass


def _plan_scene(args: argparse.Namespace) -> Any:
    import json

    import numpy as np

    from heftkit.errors import DataFormatError
    from heftkit.io._contacts import read_contacts
    from heftkit.io._estimate import read_estimate_json
    from heftkit.view.single import plan_scene

    gravity = None
    if args.gravity is not None:
        gravity = np.asarray(parse_floats(args.gravity, 3, "--gravity"), dtype=float)
        if not (np.all(np.isfinite(gravity)) and np.linalg.norm(gravity) > 0):
            fail(f"--gravity must be finite and non-zero, got {args.gravity!r}")
    plan = None
    if args.plan is not None:
        try:
            with open(args.plan, encoding="utf-8") as fh:
                plan = json.load(fh)
        except json.JSONDecodeError as exc:
            raise DataFormatError(f"{args.plan}: not JSON ({exc.msg})") from None
        if not isinstance(plan, dict):
            raise DataFormatError(f"{args.plan}: expected a JSON object (PLAN.json)")
    return plan_scene(
        read_contacts(args.contacts), read_estimate_json(args.estimate), plan, gravity
    )
