"""Sweeps: many behaviour trials (objects × grasps × policies) through an executor.

At the edge of the data flow, like :mod:`heftkit.sim` and :mod:`heftkit.cli`: it drives the
behaviour on a simulator. :mod:`~heftkit.sweep.spec` plans the trials,
:mod:`~heftkit.sweep.runner` runs them through any :class:`concurrent.futures.Executor`
(:mod:`~heftkit.sweep.executor`) and keeps ``trials.csv`` (:mod:`~heftkit.sweep.store`)
current so a sweep resumes, :mod:`~heftkit.sweep.statics` wires the statics simulator in.
"""

from heftkit.sweep.executor import SerialExecutor, default_jobs, make_executor
from heftkit.sweep.runner import SweepRun, TrialFn, execute_trial, run_sweep
from heftkit.sweep.spec import POLICIES, ObjectSource, TrialSpec, plan_trials, slip_grasp
from heftkit.sweep.store import read_trials, write_trials
from heftkit.sweep.trace import TrialOutput, TrialTrace

__all__ = [
    "POLICIES",
    "ObjectSource",
    "SerialExecutor",
    "SweepRun",
    "TrialFn",
    "TrialOutput",
    "TrialSpec",
    "TrialTrace",
    "default_jobs",
    "execute_trial",
    "make_executor",
    "plan_trials",
    "read_trials",
    "run_sweep",
    "slip_grasp",
    "write_trials",
]
