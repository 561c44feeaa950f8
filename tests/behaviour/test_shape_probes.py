"""First touches of a thin frame hanging from the hand (heftkit.behaviour.shape_probes), on
a scripted double: a cross bar beside the vertical plane through the hand and the COM, and
a plate at the bottom of the arm's reach."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from doubles import DoubleRobot, Solid
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from heftkit.behaviour import BehaviourConfig, EventLog
from heftkit.behaviour.shape_probes import (
    _aim_after_slip,
    _beside_targets,
    initial_shape_probes,
)
from heftkit.behaviour.trial import Trial
from heftkit.estimation import PayloadEstimate

Array = NDArray[np.float64]

#: The COM of the scripted frame (EE1, m): EE1's z points down, so 0.85 m below the hand
#: and 0.17 m beside it.
COM = np.array([0.008, 0.17, 0.85])
#: The cross bar's axis lies this far from the COM's vertical plane through the hand, m
#: (hand_truck grasp 1 after its slip: 16–33 mm), its radius 12 mm.
BAR_OFFSET_M = 0.025


def _frame(*, plate: bool, offset_m: float = BAR_OFFSET_M) -> Solid:
    """A 24 mm bar along y, 0.55 m below the hand, ``offset_m`` off the COM's vertical plane
    through the hand (x ≈ 0.008), and optionally a plate 0.87–0.95 m below the hand under
    the COM, where every lowest start the arm reaches lies (a hand-truck's nose plate at
    the bottom of the reach)."""
    x_bar = float(COM[0] - offset_m)
    bar = [[x_bar, -0.05, 0.55], [x_bar, 0.35, 0.55]]
    parts = [trimesh.creation.cylinder(0.012, segment=bar)]
    if plate:
        box = trimesh.creation.box(extents=[0.24, 0.4, 0.08])
        box.apply_translation([COM[0] + 0.06, COM[1], 0.91])
        parts.append(box)
    return Solid(trimesh.util.concatenate(parts))


def _trial(solid: Solid) -> Trial:
    """A trial on the frame held with EE1's z down; the arm reaches 0.92 m down under the
    COM; the COM estimate known to a millimetre (after a COM probe)."""
    robot = DoubleRobot(
        solid=solid,
        mass_kg=14.6,
        com_ee1_m=COM,
        R_world_ee1=Rotation.from_euler("x", 180, degrees=True),
        reach_center_ee1_m=np.array([COM[0], COM[1], 0.32]),
        reach_radius_m=0.6,
    )
    trial = Trial(robot, BehaviourConfig(), EventLog())
    trial.estimate = PayloadEstimate(
        mass_kg=14.6,
        mass_std_kg=0.05,
        com_m=COM.copy(),
        com_cov_m2=np.diag([1e-3, 1e-3, 1e-3]) ** 2,
        force_bias_n=np.zeros(3),
        torque_bias_nm=np.zeros(3),
        gravity_mps2=9.81,
        n_used=300,
    )
    return trial


def test_rows_beside_the_first_aims_lie_across_the_plane_through_hand_and_com() -> None:
    trial = _trial(_frame(plate=False))
    aims = np.array(_beside_targets(trial, trial.estimate))  # type: ignore[arg-type]
    up = np.array([0.0, 0.0, -1.0])
    c_h = COM - (COM @ up) * up
    across = np.cross(up, c_h / np.linalg.norm(c_h))
    # three first aims (under the COM first), two steps on each side, at the COM's height
    assert aims.shape == (12, 3)
    np.testing.assert_allclose(aims[:, 2], COM[2])
    off = aims[:4] - np.array([c_h[0], c_h[1], COM[2]])
    np.testing.assert_allclose(np.abs(off @ across), [0.015, 0.015, 0.03, 0.03], atol=1e-12)
    np.testing.assert_allclose(off @ (c_h / np.linalg.norm(c_h)), 0.0, atol=1e-12)


def test_a_cross_bar_beside_the_aimed_columns_is_met_from_below() -> None:
    # Every aimed column passes 25 mm beside a 24 mm bar (13 mm clear of its surface), and
    # the side touches at the COM's height pass under it: before the rows beside the
    # first columns, no touch met the frame.
    trial = _trial(_frame(plate=False))
    found = initial_shape_probes(trial)
    assert found >= 1
    pts, nrm = trial.contact_arrays()
    up = np.array([0.0, 0.0, -1.0])
    below = [p for p, n in zip(pts, nrm, strict=True) if float(-n @ up) > 0.5]
    assert below, "no contact from below on the bar"
    assert all(abs(p[2] - 0.55) < 0.013 for p in below)
    assert trial.touches <= trial.config.max_touches


def test_a_column_starting_inside_a_plate_restarts_above_it() -> None:
    # The lowest start the arm reaches under the COM lies inside the plate: the start is
    # moved up (there is no room below; before, it was moved down, out of reach, and the
    # column was given up) and the column goes on to the bar above.
    trial = _trial(_frame(plate=True))
    found = initial_shape_probes(trial)
    kinds = [e["kind"] for e in trial.log.events]
    assert "touch_collision" in kinds
    assert found >= 1
    pts, _ = trial.contact_arrays()
    assert np.any(np.abs(pts[:, 2] - 0.55) < 0.013)


@pytest.mark.parametrize("offset", [0.0, 0.03])
def test_no_rows_beside_once_a_column_from_below_met_the_object(offset: float) -> None:
    # A bar in the COM's plane (offset 0: the first aimed columns meet it) or 30 mm off
    # (a row meets it): once one column from below met it, no further row is tried.
    trial = _trial(_frame(plate=False, offset_m=offset))
    initial_shape_probes(trial)
    starts = [np.asarray(e["start_m"]) for e in trial.log.of_kind("touch_start")]
    first_hit = next(
        i for i, e in enumerate(trial.log.of_kind("touch")) if e["outcome"] == "contact"
    )
    later = starts[first_hit + 1 :]
    aims = np.array(_beside_targets(trial, trial.estimate))  # type: ignore[arg-type]
    for s in later:  # refining touches may follow, but not the rows' columns
        assert not np.any(np.linalg.norm(aims[:, :2] - s[:2], axis=1) < 1e-9)


def _after_slip(trial: Trial, before: Array | None) -> PayloadEstimate:
    """The trial after a slip whose one-pose estimate knows the COM across gravity only
    (its height along gravity at the hand's, σ 1 m), with ``before`` (3,) as the COM
    estimated before the slip (None: no estimate before it)."""
    up = np.array([0.0, 0.0, -1.0])
    c_h = COM - (COM @ up) * up
    trial.slip_recoveries = 1
    trial.com_before_slip = None if before is None else (before, np.eye(3) * 1e-6)
    est = PayloadEstimate(
        mass_kg=14.6,
        mass_std_kg=0.5,
        com_m=c_h,
        com_cov_m2=np.diag([1e-6, 1e-6, 1.0]),
        gravity_mps2=9.81,
        n_used=150,
    )
    trial.estimate = est
    return est


def test_after_a_slip_the_aims_take_the_com_height_from_before_the_slip() -> None:
    trial = _trial(_frame(plate=False))
    shift = np.array([0.01, -0.02, 0.02])  # what the slip moved the COM by, m
    est = _after_slip(trial, COM + shift)
    aimed = _aim_after_slip(trial, est)
    # on the one-pose estimate's line (along gravity), at the height before the slip
    np.testing.assert_allclose(aimed.com_m[:2], est.com_m[:2], atol=1e-12)
    assert aimed.com_m[2] == pytest.approx(COM[2] + shift[2], abs=1e-3)
    assert float(np.sqrt(aimed.com_cov_m2[2, 2])) == pytest.approx(0.03)
    # and the first touches meet the bar from below (the columns aimed at the hand's
    # height instead start above the bar when the height is taken as known)
    found = initial_shape_probes(trial)
    assert found >= 1
    assert [e for e in trial.log.of_kind("probe_aim_after_slip")]
    pts, _ = trial.contact_arrays()
    assert np.any(np.abs(pts[:, 2] - 0.55) < 0.013)


@pytest.mark.parametrize("case", ["no_slip", "no_estimate_before", "same_line"])
def test_the_aims_keep_the_estimate_where_the_slip_says_nothing(case: str) -> None:
    trial = _trial(_frame(plate=False))
    est = _after_slip(trial, None if case == "no_estimate_before" else COM)
    if case == "no_slip":
        trial.slip_recoveries = 0
    if case == "same_line":  # unknown along gravity before the slip too
        trial.com_before_slip = (COM, np.diag([1e-6, 1e-6, 1.0]))
    assert _aim_after_slip(trial, est) is est


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
    st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
)
def test_the_aim_after_a_slip_lies_on_the_line_of_the_estimate(
    before: list[float], across: list[float]
) -> None:
    trial = _trial(_frame(plate=False))
    est = _after_slip(trial, np.asarray(before))
    est = dataclasses.replace(est, com_m=np.array([across[0], across[1], 0.0]))
    aimed = _aim_after_slip(trial, est)
    np.testing.assert_allclose(aimed.com_m[:2], est.com_m[:2], atol=1e-9)
    # the point of the line nearest the COM before the slip (isotropic spread)
    assert aimed.com_m[2] == pytest.approx(before[2], abs=1e-6)
