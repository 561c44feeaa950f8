"""Fixtures of the view tests (the trial comes from ``view_trial.py``)."""

from view_trial import trial_dir

__all__ = ["trial_dir"]
