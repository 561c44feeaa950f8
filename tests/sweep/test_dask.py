"""Sweeps on Dask (issue 12 §2): a LocalCluster started here gives the local pool's results
for the same seeds, streams rows as trials finish, resumes, survives a lost worker and
records a raising trial; bad executor options are one-line errors."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import sweep_fakes

from heftkit.behaviour.events import EventLog, read_events
from heftkit.errors import ConfigError
from heftkit.sweep.executor import DaskExecutor, make_dask_executor, make_executor
from heftkit.sweep.runner import event_log_path, run_sweep
from heftkit.sweep.spec import ObjectSource, TrialSpec, plan_trials
from heftkit.sweep.statics import STATICS
from heftkit.sweep.trace import TrialOutput

distributed = pytest.importorskip("distributed", reason="Dask is the optional [cluster] extra")

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def cluster() -> Iterator[object]:
    """Two single-threaded worker processes; they import the fakes from this folder."""
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(HERE), *sys.path])
    try:
        with distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0"
        ) as c:
            yield c
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old


@pytest.fixture
def dask_executor(cluster: object) -> Iterator[DaskExecutor]:
    ex = make_dask_executor(cluster.scheduler_address)  # type: ignore[attr-defined]
    try:
        yield ex
    finally:
        ex.shutdown()


def _fake_plan() -> list[TrialSpec]:
    return plan_trials([ObjectSource("cube", 3), ObjectSource("rod", 2)], seed=0)


def dies_once(spec: TrialSpec, events: EventLog) -> TrialOutput:
    """Kills its worker process the first time it runs ``cube`` grasp 1 (a lost worker)."""
    assert events.path is not None
    marker = events.path.with_suffix(".died")
    if spec.object == "cube" and spec.grasp == 1 and not marker.exists():
        marker.write_text("the worker running this trial was killed\n")
        os._exit(1)
    return sweep_fakes.run_trial(spec, events)


def raises_on_rod(spec: TrialSpec, events: EventLog) -> TrialOutput:
    if spec.object == "rod":
        raise RuntimeError(f"bug in {spec.name}")
    return sweep_fakes.run_trial(spec, events)


@pytest.mark.slow
def test_local_cluster_gives_the_local_pool_results_for_the_same_seeds(
    tmp_path: Path, dask_executor: DaskExecutor
) -> None:
    objects = [STATICS.builtin_object("chair"), STATICS.builtin_object("stanchion")]
    plan = plan_trials(objects, seed=3, policies=("heftkit",), max_grasps=2)
    pool = make_executor(2)
    try:
        local = run_sweep(plan, tmp_path / "local", STATICS.run_trial, pool, max_in_flight=4)
    finally:
        pool.shutdown()
    finished: list[str] = []
    dask = run_sweep(
        plan,
        tmp_path / "dask",
        STATICS.run_trial,
        dask_executor,
        max_in_flight=4,
        on_done=lambda spec, _: finished.append(spec.name),
    )
    assert [r.as_row() for r in dask.results] == [r.as_row() for r in local.results]
    assert (tmp_path / "dask" / "trials.csv").read_bytes() == (
        tmp_path / "local" / "trials.csv"
    ).read_bytes()
    for spec in plan:  # the very same event logs, trace included
        assert read_events(event_log_path(tmp_path / "dask", spec)) == read_events(
            event_log_path(tmp_path / "local", spec)
        )
    assert sorted(finished) == sorted(s.name for s in plan)  # streamed back, one by one


def test_dask_sweep_resumes_without_redoing_finished_trials(
    tmp_path: Path, dask_executor: DaskExecutor
) -> None:
    plan = _fake_plan()
    first = run_sweep(plan[:3], tmp_path, sweep_fakes.run_trial, dask_executor)
    assert len(first.ran) == 3
    again = run_sweep(plan, tmp_path, sweep_fakes.run_trial, dask_executor)
    assert again.skipped == 3 and sorted(s.name for s in again.ran) == sorted(
        s.name for s in plan[3:]
    )
    run_sweep(plan, tmp_path / "serial", sweep_fakes.run_trial)
    assert (tmp_path / "trials.csv").read_bytes() == (
        tmp_path / "serial" / "trials.csv"
    ).read_bytes()


@pytest.mark.slow
def test_a_lost_worker_loses_no_trial_and_leaves_one_event_log(
    tmp_path: Path, dask_executor: DaskExecutor
) -> None:
    plan = _fake_plan()
    run = run_sweep(plan, tmp_path / "dask", dies_once, dask_executor, max_in_flight=4)
    lost = next(s for s in plan if s.object == "cube" and s.grasp == 1)
    assert event_log_path(tmp_path / "dask", lost).with_suffix(".died").exists()  # it died
    serial = run_sweep(plan, tmp_path / "serial", sweep_fakes.run_trial)
    assert [r.as_row() for r in run.results] == [r.as_row() for r in serial.results]
    kinds = [e["kind"] for e in read_events(event_log_path(tmp_path / "dask", lost))]
    assert kinds == ["state", "trace"]  # the rerun replaced the half-written log


def test_a_raising_trial_on_dask_is_recorded_with_its_error(
    tmp_path: Path, dask_executor: DaskExecutor
) -> None:
    plan = _fake_plan()
    run = run_sweep(plan, tmp_path, raises_on_rod, dask_executor)
    rods = [r for r in run.results if r.object == "rod"]
    assert rods and all(r.failure_reason == "internal_error" for r in rods)
    assert all(f"RuntimeError: bug in rod_g{r.grasp}" in r.failure_detail for r in rods)
    cubes = [r for r in run.results if r.object == "cube"]
    assert all(r.failure_reason is None for r in cubes)


def test_no_scheduler_at_the_address_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match=r"--scheduler tcp://127.0.0.1:9: no Dask scheduler"):
        make_dask_executor("tcp://127.0.0.1:9", timeout_s=0.5)


def test_workers_with_a_scheduler_and_bad_workers_are_refused() -> None:
    with pytest.raises(ConfigError, match="has its own workers"):
        make_dask_executor("tcp://127.0.0.1:9", 2)
    with pytest.raises(ConfigError, match="--workers must be >= 1, got 0"):
        make_dask_executor(None, 0)


def test_missing_dask_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import raises ImportError
    with pytest.raises(ConfigError, match=r'pip install "heftkit\[cluster\]"'):
        make_dask_executor()
