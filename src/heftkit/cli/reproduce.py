"""``heftkit reproduce``: run the paper's experiment in simulation and write Table I and figures.

The paper's objects under heftkit's planner and the paper's symmetric policy, on MuJoCo
physics by default (a RoboSimian-like robot; the short sweep, the first operator grasp of
each object; ``--full`` runs every grasp) or on the statics simulator (``--sim statics``,
every operator grasp); ``--grasps N`` runs the first N. Writes ``trials.csv``,
``table1.csv``/``table1.md`` (beside the paper's values), ``targets.csv``, the figures
(Figs. 3, 4c, 6, 9) and the event logs to ``--out``. An interrupted sweep resumes: trials
already in ``trials.csv`` are not redone.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import TYPE_CHECKING, Any

from heftkit.cli._common import fail

if TYPE_CHECKING:
    from heftkit.sweep.backend import Backend
    from heftkit.sweep.spec import TrialSpec

__all__ = [
    "DEFAULT_SIM",
    "SHORT_SWEEP_GRASPS",
    "SIMULATORS",
    "grasps_per_object",
    "load_backend",
    "plan_sweep",
    "register",
    "run",
]

#: ``--sim`` choices (the default first) and the module attribute holding each one's backend.
SIMULATORS: dict[str, str] = {
    "mujoco": "heftkit.sweep.mujoco:MUJOCO",
    "statics": "heftkit.sweep.statics:STATICS",
}
#: The ``--sim`` a plain ``heftkit reproduce`` runs: MuJoCo, since it met issue 10 §4's
#: targets on the dev and the held-out seed (session 14, docs/benchmarks.md; a third seed
#: misses the failure count by one).
DEFAULT_SIM = "mujoco"
#: Grasps per object that a simulator runs when neither ``--grasps`` nor ``--full`` is given
#: (its short sweep); a simulator not named here runs every grasp.
SHORT_SWEEP_GRASPS: dict[str, int] = {"mujoco": 1}
#: Default output folder.
DEFAULT_OUT = "reproduce-out"


def register(sub: Any) -> None:
    """Add the ``reproduce`` sub-command."""
    p: argparse.ArgumentParser = sub.add_parser(
        "reproduce",
        help="run the paper's experiment in simulation (MuJoCo by default, one grasp per "
        "object, or --full; --sim statics); write Table I, figures, trials.csv",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    p.add_argument(
        "--sim",
        choices=tuple(SIMULATORS),
        default=DEFAULT_SIM,
        help="simulator: mujoco, a RoboSimian-like robot on MuJoCo physics, or statics, the "
        f"statics robot (default: {DEFAULT_SIM})",
    )
    p.add_argument(
        "--objects",
        metavar="A,B,…",
        help="built-in objects to run, comma-separated (default: all five of the paper's, "
        "or none when --object-file is given)",
    )
    p.add_argument(
        "--object-file",
        action="append",
        default=[],
        metavar="OBJ.json",
        help="also run the object described in OBJ.json (docs/formats-object.md); repeatable",
    )
    grasps = p.add_mutually_exclusive_group()
    grasps.add_argument(
        "--grasps",
        type=int,
        metavar="N",
        help="run at most N grasps per object, the first N (default: mujoco 1, the short "
        "sweep; statics all)",
    )
    grasps.add_argument(
        "--full",
        action="store_true",
        help="run every grasp of each object (mujoco's full sweep; statics does by default)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of every trial (default 0)")
    p.add_argument(
        "--policy",
        default="heftkit,symmetric",
        metavar="P,…",
        help="policies, comma-separated: heftkit, symmetric (default both)",
    )
    p.add_argument("--jobs", type=int, help="worker processes (default: the cores, at most 2)")
    _register_executor(p)
    p.add_argument(
        "--out", default=DEFAULT_OUT, metavar="DIR", help=f"output folder ({DEFAULT_OUT})"
    )
    p.add_argument("--no-figures", action="store_true", help="write the tables only")
    p.add_argument(
        "--render",
        action="store_true",
        help="MuJoCo: write an offscreen frame of each trial's scene at every state change "
        "to DIR/frames/<trial>/ (EGL; skipped with a message where it is not available)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def load_backend(name: str) -> Backend:
    """The backend registered for ``--sim name``."""
    import importlib

    module, attr = SIMULATORS[name].split(":")
    backend: Backend = getattr(importlib.import_module(module), attr)
    return backend


def _split(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def run(args: argparse.Namespace) -> int:
    """Plan, run (resuming), report; prints Table I and the targets. Exit status 0."""
    from heftkit.sweep.executor import default_jobs

    if args.grasps is not None and args.grasps < 1:
        fail(f"--grasps must be >= 1, got {args.grasps}")
    jobs = _jobs(args, default_jobs)
    backend, plan = plan_sweep(args)
    return _sweep(args, backend, plan, jobs)


def grasps_per_object(args: argparse.Namespace) -> int | None:
    """The most grasps per object the sweep runs.

    Parameters
    ----------
    args
        The parsed ``reproduce`` options (``sim``, ``grasps``, ``full``).

    Returns
    -------
    int or None
        ``--grasps N``: N; ``--full``: None (every grasp); otherwise the simulator's short
        sweep (:data:`SHORT_SWEEP_GRASPS`: MuJoCo's first grasp of each object), or None
        on a simulator without one (statics).
    """
    if args.grasps is not None:
        return int(args.grasps)
    if args.full:
        return None
    return SHORT_SWEEP_GRASPS.get(args.sim)


def plan_sweep(args: argparse.Namespace) -> tuple[Backend, list[TrialSpec]]:
    """The backend of ``--sim`` and the trials the command would run, in plan order.

    No trial runs (with ``--render``, the offscreen probe does): the objects are looked up
    and the trials planned (:func:`heftkit.sweep.spec.plan_trials`) with
    :func:`grasps_per_object`'s cap, so a plain MuJoCo run plans the short sweep.

    Parameters
    ----------
    args
        The parsed ``reproduce`` options.

    Returns
    -------
    tuple of Backend and list of TrialSpec
        The simulator's backend and the planned trials.

    Raises
    ------
    SystemExit
        Status 2 with one line on stderr for an unknown policy or object, or no object.
    """
    from heftkit.sweep.spec import POLICIES, plan_trials

    policies = _split(args.policy)
    bad = [p for p in policies if p not in POLICIES]
    if bad or not policies:
        what = repr(bad[0]) if bad else repr(args.policy)
        fail(f"--policy: unknown policy {what}; valid: {', '.join(POLICIES)}")
    backend = load_backend(args.sim)
    render = _render(args)
    if args.objects is not None:
        from heftkit.sim.objects import canonical_object_name

        names = [canonical_object_name(n) for n in _split(args.objects)]
    else:
        names = [] if args.object_file else list(backend.object_names())
    if not names and not args.object_file:
        fail(f"--objects: no object given; valid: {', '.join(backend.object_names())}")
    sources = [backend.builtin_object(n) for n in names]
    sources += [backend.file_object(path) for path in args.object_file]
    plan = plan_trials(
        sources,
        seed=args.seed,
        policies=policies,
        max_grasps=grasps_per_object(args),
        render=render,
    )
    return backend, plan


#: Runs in a fresh interpreter: why offscreen frames cannot be made there ("" if they can).
_PROBE = (
    "from heftkit.sim.offscreen import offscreen_problem, use_offscreen_gl\n"
    "use_offscreen_gl()\n"
    "print(offscreen_problem() or '')\n"
)


def _render(args: argparse.Namespace) -> bool:
    """Whether the trials render frames: ``--render`` on a simulator with a scene, where
    offscreen rendering works (probed in a fresh interpreter, so this process and the
    workers it forks start no GL context); else a one-line message and no frames."""
    if not args.render:
        return False
    if args.sim != "mujoco":
        fail(f"--render needs --sim mujoco (the {args.sim} simulator has no scene to render)")
    import subprocess

    from heftkit.sim.offscreen import use_offscreen_gl

    use_offscreen_gl()  # inherited by the workers
    probe = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, check=False
    )
    lines = probe.stdout.strip().splitlines()
    problem = lines[-1] if lines else ""
    if probe.returncode != 0:
        err = probe.stderr.strip().splitlines()
        problem = err[-1] if err else f"the probe exited with status {probe.returncode}"
    if problem:
        sys.stderr.write(f"heftkit reproduce: --render: {problem}; frames skipped\n")
        return False
    return True


def _sweep(args: argparse.Namespace, backend: Backend, plan: list[Any], jobs: int) -> int:
    from heftkit.report.writer import write_report
    from heftkit.sweep.progress import SweepProgress
    from heftkit.sweep.runner import run_sweep

    start = time.perf_counter()
    executor, jobs = _executor(args, jobs)
    show = not args.quiet and sys.stderr.isatty()
    try:
        with SweepProgress(len(plan), enabled=show) as progress:
            sweep = run_sweep(
                plan,
                args.out,
                backend.run_trial,
                executor,
                max_in_flight=2 * jobs,
                on_done=progress.advance,
                on_skip=progress.skip,
            )
    except KeyboardInterrupt:
        executor.shutdown(wait=False, cancel_futures=True)
        sys.stderr.write(
            f"heftkit: interrupted; finished trials are kept in {args.out}/trials.csv; "
            "run the same command again to resume\n"
        )
        return 130
    elapsed_trials = time.perf_counter() - start
    try:
        # the figures' simulator runs (true meshes, COM probes) go to the same workers
        report = write_report(
            args.out, plan, sweep.results, backend, figures=not args.no_figures, executor=executor
        )
    finally:
        executor.shutdown(wait=True)
    elapsed = time.perf_counter() - start
    sys.stdout.write(report.markdown)
    sys.stdout.write(
        f"\n{len(plan)} trials ({len(sweep.ran)} run, {sweep.skipped} already finished) on "
        f"{jobs} worker(s): {elapsed_trials:.1f} s for the trials, {elapsed:.1f} s in all; "
        f"wrote {len(report.files)} files and {len(plan)} event logs to {args.out}\n"
    )
    return 0


# ---------------------------------------------------------------- where trials run (issue 12)
#: ``--executor`` choices (as :data:`heftkit.sweep.executor.EXECUTORS`, kept here so that
#: building the parser imports nothing).
EXECUTOR_CHOICES: tuple[str, ...] = ("local", "dask")


def _register_executor(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--executor",
        choices=EXECUTOR_CHOICES,
        default="local",
        help="local: a process pool here (default); dask: a Dask cluster "
        '(--scheduler, or a LocalCluster of --workers processes; pip install "heftkit[cluster]")',
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local pool or LocalCluster (default: the cores, at "
        "most 2; the same as --jobs)",
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="address of a running Dask scheduler (with --executor dask)",
    )


def _jobs(args: argparse.Namespace, default_jobs: Any) -> int:
    """Workers asked for: ``--workers``, else ``--jobs``, else the default."""
    if args.workers is not None and args.jobs is not None and args.workers != args.jobs:
        fail(f"--workers {args.workers} and --jobs {args.jobs} disagree; give one")
    asked = args.workers if args.workers is not None else args.jobs
    if asked is not None and asked < 1:
        fail(f"{'--workers' if args.workers is not None else '--jobs'} must be >= 1, got {asked}")
    if args.scheduler is not None and args.executor != "dask":
        fail(f"--scheduler {args.scheduler} needs --executor dask (got --executor {args.executor})")
    if args.scheduler is not None and asked is not None:
        fail(f"--workers {asked}: the scheduler at {args.scheduler} has its own workers")
    return int(default_jobs() if asked is None else asked)


def _executor(args: argparse.Namespace, jobs: int) -> tuple[Any, int]:
    """The executor for ``--executor`` and the number of workers it runs."""
    from heftkit.sweep.executor import make_dask_executor, make_executor

    if args.executor == "dask":
        asked = None if args.scheduler is not None else jobs
        executor = make_dask_executor(args.scheduler, asked)
        return executor, executor.n_workers
    return make_executor(jobs), jobs
