"""Run a sweep's trials through an executor, writing each row as its trial finishes.

:func:`run_sweep` reads ``DIR/trials.csv``, skips the trials already in it, submits the
rest to an :class:`~concurrent.futures.Executor` a few at a time, and rewrites
``trials.csv`` (atomically) after each one, so an interrupted sweep resumes where it
stopped. Each trial writes its event log to ``DIR/events/<trial>.jsonl``, ending with its
:class:`~heftkit.sweep.trace.TrialTrace`.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path

from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import FailureReason, TrialResult
from heftkit.errors import ConfigError
from heftkit.sweep.executor import SerialExecutor
from heftkit.sweep.spec import TrialSpec
from heftkit.sweep.store import TRIALS_CSV, read_trials, result_key, write_trials
from heftkit.sweep.trace import TRACE_KIND, TrialOutput, not_run

__all__ = [
    "CRASH_KIND",
    "CRASH_REASON",
    "EVENTS_DIR",
    "SweepRun",
    "TrialFn",
    "crashed",
    "event_log_path",
    "execute_trial",
    "run_sweep",
    "submission_order",
]

#: Policies whose trials are submitted first, in this order (others follow in plan order):
#: the behaviour probes, plans and balances, the symmetric baseline pushes once, so its
#: trials are the short ones.
SUBMIT_FIRST: tuple[str, ...] = ("heftkit",)

#: Folder of the event logs inside a sweep's output folder.
EVENTS_DIR = "events"

#: Event kind logged when a trial's code raised.
CRASH_KIND = "crash"
#: Failure reason of a trial whose code raised (a bug, not a robot outcome).
CRASH_REASON: FailureReason = "internal_error"

#: A trial: runs one spec, logging to the event log, and returns its row and trace.
TrialFn = Callable[[TrialSpec, EventLog], TrialOutput]


def event_log_path(out_dir: str | os.PathLike[str], spec: TrialSpec) -> Path:
    """``DIR/events/<object>_g<grasp>_s<seed>_<policy>.jsonl``."""
    return Path(out_dir) / EVENTS_DIR / f"{spec.name}.jsonl"


def execute_trial(trial_fn: TrialFn, spec: TrialSpec, out_dir: str) -> TrialResult:
    """Run one trial with a fresh event log (a log left by an interrupted run is replaced).

    This is the function shipped to the workers: it and ``trial_fn`` must be picklable
    (module-level functions are).
    """
    path = event_log_path(out_dir, spec)
    path.unlink(missing_ok=True)
    with EventLog(path) as log:
        try:
            output = trial_fn(spec, log)
        except Exception as exc:  # a bug in one trial must not end the sweep: record it
            log.emit(CRASH_KIND, 0.0, "crashed", error=type(exc).__name__,
                     message=str(exc), traceback=traceback.format_exc())  # fmt: skip
            output = crashed(spec, exc)
        result = output.result
        if result_key(result) != spec.key:
            raise ConfigError(f"trial function answered {result_key(result)} for {spec.key}")
        log.emit(TRACE_KIND, float(result.duration_s), "done", **output.trace.as_event())
    return result


def crashed(spec: TrialSpec, exc: Exception) -> TrialOutput:
    """The row of a trial whose code raised: a failure ``internal_error`` naming the error
    (the targets count it as unexplained; the event log holds the traceback)."""
    detail = f"the trial raised {type(exc).__name__}: {exc} (a bug; see its event log)"
    return not_run(spec, CRASH_REASON, detail)


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_sweep` did."""

    results: tuple[TrialResult, ...]
    """Results of every planned trial, in plan order."""
    ran: tuple[TrialSpec, ...]
    """The trials run this time, in the order they finished."""
    skipped: int
    """Planned trials found finished in ``trials.csv`` and not redone."""


def submission_order(plan: Sequence[TrialSpec]) -> list[TrialSpec]:
    """The trials in the order a sweep submits them: those of :data:`SUBMIT_FIRST`'s
    policies first, then the rest, each group in plan order.

    Longest first: the short trials then fill the workers at the end of a sweep instead of
    one long trial running alone (the MuJoCo full sweep of seed 0, in plan order, ended
    with truss g4 of heftkit alone on a worker for its last 60 s). The rows and their
    order in ``trials.csv`` stay the plan's.
    """
    rank = {p: i for i, p in enumerate(SUBMIT_FIRST)}
    return sorted(plan, key=lambda s: rank.get(s.policy, len(rank)))


def run_sweep(
    plan: Sequence[TrialSpec],
    out_dir: str | os.PathLike[str],
    trial_fn: TrialFn,
    executor: Executor | None = None,
    *,
    max_in_flight: int = 4,
    on_done: Callable[[TrialSpec, TrialResult], None] | None = None,
    on_skip: Callable[[int], None] | None = None,
) -> SweepRun:
    """Run the planned trials not yet in ``out_dir/trials.csv``.

    Parameters
    ----------
    plan
        The trials (:func:`~heftkit.sweep.spec.plan_trials`).
    out_dir
        Output folder (created); ``trials.csv`` and ``events/`` go there.
    trial_fn
        Runs one trial (module-level, so a process pool can pickle it).
    executor
        Where trials run; None runs them here, one after the other. The caller owns it
        (shuts it down).
    max_in_flight
        Trials submitted but not finished at any time (≥ 1): enough to keep the workers
        busy, few enough that an interrupt wastes little. A :class:`SerialExecutor` runs
        a trial inside ``submit``, so it gets 1 (each row is written before the next
        trial starts).
    on_done
        Called in this process with each finished trial (a progress bar).
    on_skip
        Called once, before any trial runs, with the number of planned trials already
        finished.

    Returns
    -------
    SweepRun
        Every planned result (finished earlier or now), what ran, what was skipped.

    Raises
    ------
    DataFormatError
        An existing ``trials.csv`` that is not one (see :func:`read_trials`).
    ConfigError
        ``max_in_flight`` < 1.
    """
    if max_in_flight < 1:
        raise ConfigError(f"max_in_flight must be >= 1, got {max_in_flight}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trials_path = out / TRIALS_CSV
    results = {result_key(r): r for r in read_trials(trials_path)}
    todo = [s for s in plan if s.key not in results]
    skipped = len(plan) - len(todo)
    if on_skip is not None:
        on_skip(skipped)
    ex = executor if executor is not None else SerialExecutor()
    window = 1 if isinstance(ex, SerialExecutor) else max_in_flight
    pending: dict[Future[TrialResult], TrialSpec] = {}
    ran: list[TrialSpec] = []
    queue = list(reversed(submission_order(todo)))
    try:
        while queue or pending:
            while queue and len(pending) < window:
                spec = queue.pop()
                pending[ex.submit(execute_trial, trial_fn, spec, str(out))] = spec
            done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            errors: list[BaseException] = []
            for future in [f for f in pending if f in done]:
                spec = pending.pop(future)
                error = future.exception()
                if error is not None:
                    errors.append(error)
                    continue
                result = future.result()
                results[spec.key] = result
                write_trials(trials_path, results.values(), plan)
                ran.append(spec)
                if on_done is not None:
                    on_done(spec, result)
            if errors:  # the other finished rows are written first, so a resume keeps them
                raise errors[0]
    finally:
        for future in pending:
            future.cancel()
    planned = tuple(results[s.key] for s in plan)
    return SweepRun(results=planned, ran=tuple(ran), skipped=skipped)
