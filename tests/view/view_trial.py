"""The view tests' trial: one real trial on the statics simulator, run once per session
(imported by tests/view/conftest.py and tests/cli/test_cli_view.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from heftkit.sweep.runner import run_sweep
from heftkit.sweep.spec import TrialSpec
from heftkit.sweep.statics import STATICS

#: A trial whose behaviour touches the object (contacts, free space, estimates).
TRIAL = TrialSpec(object="pallet", grasp=0, seed=0, policy="heftkit", slip_injected=False)


@pytest.fixture(scope="session")
def trial_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A `heftkit reproduce`-style folder holding :data:`TRIAL` (trials.csv + its event log)."""
    out = tmp_path_factory.mktemp("reproduce")
    run_sweep([TRIAL], out, STATICS.run_trial)
    return out
