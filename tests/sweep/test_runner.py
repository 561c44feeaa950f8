"""Running a sweep: rows as trials finish, event logs with traces, resume after an interrupt
or a kill (only the rest is run; the tables end identical), a process pool."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import sweep_fakes

from heftkit.behaviour.events import read_events
from heftkit.report.writer import load_trace, write_report
from heftkit.sweep.executor import SerialExecutor, make_executor
from heftkit.sweep.runner import event_log_path, run_sweep, submission_order
from heftkit.sweep.spec import ObjectSource, plan_trials
from heftkit.sweep.store import read_trials

HERE = Path(__file__).resolve().parent


def _plan() -> list:
    return plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], seed=0)


@pytest.fixture(autouse=True)
def _reset_fake() -> None:
    sweep_fakes.CALLS.clear()
    sweep_fakes.STOP_AT.clear()
    sweep_fakes.SLEEP_S[0] = 0.0


def _tables(out: Path) -> dict[str, bytes]:
    return {
        n: (out / n).read_bytes() for n in ("trials.csv", "table1.csv", "table1.md", "targets.csv")
    }


def test_sweep_writes_rows_and_event_logs(tmp_path: Path) -> None:
    plan = _plan()
    seen: list[int] = []
    run = run_sweep(
        plan,
        tmp_path,
        sweep_fakes.run_trial,
        on_done=lambda s, r: seen.append(len(read_trials(tmp_path / "trials.csv"))),
    )
    assert seen == list(range(1, len(plan) + 1))  # a row is on disk as each trial finishes
    assert [r.object for r in run.results] == [s.object for s in plan]
    assert run.skipped == 0 and len(run.ran) == len(plan)
    events = read_events(event_log_path(tmp_path, plan[0]))
    assert events[0]["kind"] == "state" and events[-1]["kind"] == "trace"
    trace = load_trace(tmp_path, plan[0])
    assert trace.initial_ee1_norm == 100.0 and len(trace.contacts_m) == 12


def test_second_run_redoes_nothing(tmp_path: Path) -> None:
    plan = _plan()
    run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    sweep_fakes.CALLS.clear()
    skipped: list[int] = []
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial, on_skip=skipped.append)
    assert sweep_fakes.CALLS == [] and run.ran == () and skipped == [len(plan)]


def test_interrupted_sweep_resumes_with_only_the_rest(tmp_path: Path) -> None:
    plan = _plan()
    full = tmp_path / "full"
    res = run_sweep(plan, full, sweep_fakes.run_trial)
    write_report(full, plan, res.results, sweep_fakes.FAKE, figures=False)

    part = tmp_path / "part"
    sweep_fakes.CALLS.clear()
    sweep_fakes.STOP_AT.append(4)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(plan, part, sweep_fakes.run_trial, SerialExecutor())
    assert len(read_trials(part / "trials.csv")) == 3
    sweep_fakes.STOP_AT.clear()
    sweep_fakes.CALLS.clear()
    res2 = run_sweep(plan, part, sweep_fakes.run_trial)
    rest = submission_order(plan)[3:]
    assert sweep_fakes.CALLS == [s.name for s in rest]  # the interrupted one and the rest
    assert res2.skipped == 3
    write_report(part, plan, res2.results, sweep_fakes.FAKE, figures=False)
    assert _tables(part) == _tables(full)


KILLABLE = """
import sys
sys.path.insert(0, {here!r})
import sweep_fakes
from heftkit.sweep.runner import run_sweep
from heftkit.sweep.spec import ObjectSource, plan_trials
sweep_fakes.SLEEP_S[0] = 0.25
plan = plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], seed=0)
run_sweep(plan, {out!r}, sweep_fakes.run_trial)
"""


def test_killed_sweep_resumes_and_ends_identical(tmp_path: Path) -> None:
    plan = _plan()
    full = tmp_path / "full"
    run_sweep(plan, full, sweep_fakes.run_trial)
    out = tmp_path / "killed"
    code = KILLABLE.format(here=str(HERE), out=str(out))
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if (out / "trials.csv").exists() and len(read_trials(out / "trials.csv")) >= 2:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = len(read_trials(out / "trials.csv"))
    assert 2 <= done < len(plan)
    sweep_fakes.CALLS.clear()
    res = run_sweep(plan, out, sweep_fakes.run_trial)
    assert len(res.ran) == len(plan) - done == len(sweep_fakes.CALLS)
    assert (out / "trials.csv").read_bytes() == (full / "trials.csv").read_bytes()


def test_process_pool_gives_the_serial_results(tmp_path: Path) -> None:
    plan = _plan()
    serial = run_sweep(plan, tmp_path / "serial", sweep_fakes.run_trial)
    pool = make_executor(2)
    try:
        par = run_sweep(plan, tmp_path / "pool", sweep_fakes.run_trial, pool, max_in_flight=4)
    finally:
        pool.shutdown()
    assert [r.as_row() for r in par.results] == [r.as_row() for r in serial.results]
    order = [s.name for s in submission_order(plan)]
    assert sweep_fakes.CALLS == order  # the pool's workers ran the pool's
    assert (tmp_path / "pool" / "trials.csv").read_bytes() == (
        tmp_path / "serial" / "trials.csv"
    ).read_bytes()


def test_a_crashing_trial_is_recorded_and_the_sweep_goes_on(tmp_path: Path) -> None:
    plan = _plan()
    calls = []

    def boom(spec, events):
        calls.append(spec)
        if len(calls) == 2:
            raise RuntimeError("bug in trial")
        return sweep_fakes.run_trial(spec, events)

    run = run_sweep(plan, tmp_path, boom)
    assert len(run.results) == len(plan)
    second = submission_order(plan)[1]
    bad = run.results[plan.index(second)]
    assert (
        bad.failure_reason == "internal_error"
        and "RuntimeError: bug in trial" in bad.failure_detail
    )
    events = read_events(event_log_path(tmp_path, second))
    assert events[0]["kind"] == "crash" and "Traceback" in events[0]["traceback"]
    from heftkit.report.targets import check_targets

    assert {c.name: c.passed for c in check_targets(run.results)}["failures_explained"] is False


def test_executor_jobs_must_be_positive() -> None:
    from heftkit.errors import ConfigError

    with pytest.raises(ConfigError, match="--jobs must be >= 1, got 0"):
        make_executor(0)


def test_longer_policies_run_first_and_rows_keep_the_plan_order(tmp_path: Path) -> None:
    plan = _plan()
    assert {s.policy for s in plan} == {"heftkit", "symmetric"}
    run = run_sweep(plan, tmp_path, sweep_fakes.run_trial)
    ran = [s.policy for s in run.ran]
    n = sum(p == "heftkit" for p in ran)
    assert ran == ["heftkit"] * n + ["symmetric"] * (len(ran) - n)  # submitted first
    assert sweep_fakes.CALLS == [s.name for s in submission_order(plan)]
    assert [s.name for s in submission_order(plan) if s.policy == "heftkit"] == [
        s.name for s in plan if s.policy == "heftkit"
    ]
    rows = read_trials(tmp_path / "trials.csv")
    assert [(r.object, r.grasp, r.policy) for r in rows] == [
        (s.object, s.grasp, s.policy) for s in plan
    ]
