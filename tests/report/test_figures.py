"""Fig. 4c says what it plots: ‖r_s‖ defined, the kick band in the legend, no line hidden,
heftkit's default estimator beside the paper's model."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import heftkit.report.figures as figures
from heftkit.report.com_probe import ComProbe


def _probe(kick: bool) -> ComProbe:
    t = np.linspace(0.0, 9.0, 91)
    com = np.array([0.2, 0.1, -0.3])
    return ComProbe(
        t_s=t,
        com_norm_m=np.full_like(t, np.linalg.norm(com)),  # the two runs agree exactly
        com_std_m=0.1 * np.exp(-t) + (0.01 if kick else 0.0),
        dwell_com_m=np.tile(com, (3, 1)),
        dwell_cov_m2=np.tile(np.eye(3) * 1e-3, (3, 1, 1)),
        dwell_gravity_ee1=np.array([[0, 0, -1.0], [0, -0.5, -0.866], [0.5, 0, -0.866]]),
        true_com_m=com,
        joint_com_norm_m=np.full_like(t, np.linalg.norm(com)),
        joint_com_std_m=0.05 * np.exp(-t),
    )


def test_fig4c_defines_r_s_labels_the_kick_and_hides_no_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn: list[Any] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.append(fig))
    figures.plot_fig4c(tmp_path / "f.png", _probe(False), _probe(True), (6.0, 6.5))
    (fig,) = drawn
    assert "distance of the COM estimate" in fig._suptitle.get_text()
    paper, joint = fig.axes[0], fig.axes[1]  # the top row: paper's model, heftkit's default
    assert "paper" in paper.get_title() and "default" in joint.get_title()
    for top in (paper, joint):
        labels = [t.get_text() for t in top.get_legend().get_texts()]
        assert any("kick" in label and label != "kicked" for label in labels), labels
        lines = {line.get_label(): line for line in top.get_lines()}
        clean, kicked = lines["undisturbed"], lines["kicked"]
        # equal values: the kicked line thin and dashed on top of the wide clean one
        assert kicked.get_linestyle() == "--" and kicked.get_zorder() > clean.get_zorder()
        assert clean.get_linewidth() > 1.5 * kicked.get_linewidth()


def test_fig4c_without_the_default_estimators_series_draws_one_column(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn: list[Any] = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.append(fig))
    bare = dataclasses.replace(_probe(False), joint_com_norm_m=None, joint_com_std_m=None)
    figures.plot_fig4c(tmp_path / "f.png", bare)
    assert len(drawn[0].axes) == 2  # ‖r_s‖ and σ of the paper's model only
