"""The COM probe of Figs. 3 and 4c records heftkit's default estimator beside the paper's
model, and the kicked run knows when its kick was (the band Fig. 4c shades)."""

from __future__ import annotations

import numpy as np

from heftkit.sweep import TrialSpec
from heftkit.sweep.statics import _com_probe


def test_the_probe_records_both_estimators_and_the_kick() -> None:
    spec = TrialSpec("chair", 0, 0, "heftkit", False)
    clean, kicked = _com_probe(spec, False), _com_probe(spec, True)
    probe = clean.probe
    assert probe.joint_com_norm_m is not None and probe.joint_com_std_m is not None
    assert probe.joint_com_norm_m.shape == probe.com_norm_m.shape == probe.t_s.shape
    assert probe.true_com_m is not None
    true_norm = float(np.linalg.norm(probe.true_com_m))
    # The default estimator models the sensor's bias: it ends near the truth (the paper's
    # bias-free model need not), with a spread that shrank over the probe.
    assert abs(probe.joint_com_norm_m[-1] - true_norm) < 0.02
    assert probe.joint_com_std_m[-1] < 0.1 * probe.joint_com_std_m[0]
    assert clean.kick_span_s is None
    assert kicked.kick_span_s is not None  # was always None: the band was never drawn
    start, end = kicked.kick_span_s
    assert kicked.probe.t_s[0] <= start < end <= kicked.probe.t_s[-1]
