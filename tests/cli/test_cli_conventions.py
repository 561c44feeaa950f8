"""The conventions every command shares (docs/cli.md): help, errors, inputs, defaults."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from heftkit.cli import build_parser, main
from heftkit.cli._common import HelpFormatter, plain_text


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


COMMANDS = sorted(_subparsers())


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_no_rest_markup(command: str) -> None:
    text = _subparsers()[command].format_help()
    assert "``" not in text and not re.search(r":(func|mod|class|meth):`", text), text


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_every_default(command: str) -> None:
    parser = _subparsers()[command]
    for action in parser._actions:
        if not action.option_strings or action.help == argparse.SUPPRESS:
            continue
        if action.default in (None, argparse.SUPPRESS) or isinstance(action.default, bool):
            continue
        formatted = HelpFormatter("x")._get_help_string(action) % {"default": action.default}
        assert "default" in formatted or f"({action.default})" in formatted, (
            f"{command} {action.option_strings[0]}: default {action.default!r} hidden"
        )


def test_simulate_log_shows_its_sensor_bias() -> None:
    text = " ".join(_subparsers()["simulate-log"].format_help().split())
    assert "1.5,-2.0,0.8" in text and "0.10,-0.05,0.15" in text


def test_plain_text_strips_roles_and_literals() -> None:
    assert plain_text("see :func:`~heftkit.shape.next_touches` and ``docs/x.md``") == (
        "see heftkit.shape.next_touches and docs/x.md"
    )


@pytest.mark.parametrize("command", COMMANDS)
def test_usage_errors_have_one_prefix(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([command, "--no-such-option"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("heftkit: error: ")
    assert err.count("heftkit") == 1, err


def test_next_pose_error_names_the_option_typed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    est = tmp_path / "est.json"
    est.write_text("{}")
    with pytest.raises(SystemExit):
        main(["next-pose", str(est), "--max-tilt-deg", "120"])
    err = capsys.readouterr().err
    assert "--max-tilt-deg" in err and "NextPoseConfig" not in err and "120" in err


def test_untared_log_with_bias_none_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    log = tmp_path / "log.csv"
    assert main(["simulate-log", "--force-bias=15,-20,8", "--out", str(log)]) == 0
    with pytest.raises(SystemExit) as exc:
        main(["estimate", str(log), "--bias", "none"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "looks untared" in err and "--bias none" in err and err.count("\n") == 1
    assert "15.0" in err  # the fitted force offset, as simulated


def test_tared_log_with_bias_none_fits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "log.csv"
    assert (
        main(["simulate-log", "--force-bias=0,0,0", "--torque-bias=0,0,0", "--out", str(log)]) == 0
    )
    assert main(["estimate", str(log), "--bias", "none", "--out", str(tmp_path / "e.json")]) == 0


def test_position_noise_in_metres_and_the_old_millimetre_alias_agree(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    new, old = tmp_path / "m.csv", tmp_path / "mm.csv"
    base = ["simulate-probe", "box", "--contacts", "5", "--seed", "3"]
    assert main([*base, "--position-noise-m", "0.002", "--out", str(new)]) == 0
    assert capsys.readouterr().err == ""
    assert main([*base, "--position-noise-mm", "2", "--out", str(old)]) == 0
    err = capsys.readouterr().err
    assert err.startswith("heftkit: warning: --position-noise-mm is deprecated")
    assert new.read_text() == old.read_text()


def test_object_names_accept_hyphens_on_the_command_line(tmp_path: Path) -> None:
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["simulate-probe", "hand-truck", "--contacts", "3", "--out", str(a)]) == 0
    assert main(["simulate-probe", "hand_truck", "--contacts", "3", "--out", str(b)]) == 0
    assert a.read_text() == b.read_text()


def test_estimate_on_a_terminal_prints_a_summary_not_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import json

    import heftkit.cli.estimate as estimate_cli

    log = tmp_path / "log.csv"
    assert main(["simulate-log", "--mass", "12", "--com=0.1,0.05,-0.2", "--out", str(log)]) == 0
    capsys.readouterr()
    monkeypatch.setattr(estimate_cli, "stdout_is_terminal", lambda: True)
    assert main(["estimate", str(log)]) == 0
    text = capsys.readouterr().out
    assert "mass" in text and "kg" in text and "+100.0" in text and "--json" in text
    assert len(text.splitlines()) < 25
    assert main(["estimate", str(log), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mass_kg"] == pytest.approx(12.0, rel=1e-3)
    # into a pipe the JSON stays the default (machine output is stable)
    monkeypatch.setattr(estimate_cli, "stdout_is_terminal", lambda: False)
    assert main(["estimate", str(log)]) == 0
    assert "mass_kg" in json.loads(capsys.readouterr().out)


def test_summary_rows_name_units_and_sigmas() -> None:
    from heftkit.cli.estimate import summary_lines

    doc = {
        "mass_kg": 10.0, "mass_std_kg": 0.01, "com_m": [0.1, 0.0, -0.2],
        "com_cov_m2": [[1e-6, 0, 0], [0, 4e-6, 0], [0, 0, 9e-6]],
        "force_bias_n": None, "torque_bias_nm": [0.1, 0.0, 0.0],
        "n_used": 90, "n_samples": 100,
    }  # fmt: skip
    rows = dict(summary_lines(doc))
    assert rows["mass"] == "10.000 ± 0.010 kg"
    assert rows["COM y (sensor)"] == "+0.0 ± 2 mm" and rows["COM z (sensor)"] == "-200.0 ± 3 mm"
    assert "not estimated" in rows["force bias"] and rows["samples used"] == "90 of 100"


def test_estimate_and_plan_draw_figures(tmp_path: Path) -> None:
    log, est = tmp_path / "log.csv", tmp_path / "est.json"
    contacts, fig_e, fig_p = tmp_path / "c.csv", tmp_path / "est.png", tmp_path / "plan.png"
    assert main(["simulate-log", "--out", str(log)]) == 0
    assert main(["estimate", str(log), "--out", str(est), "--figure", str(fig_e)]) == 0
    assert main(["simulate-probe", "box", "--out", str(contacts)]) == 0
    truth_free = ["plan", str(est), str(contacts), "--gravity=0,0,-9.80665"]
    assert main([*truth_free, "--out", str(tmp_path / "p.json"), "--figure", str(fig_p)]) == 0
    for fig in (fig_e, fig_p):
        data = fig.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not list(tmp_path.glob(".*.png"))  # atomic: no temporary left behind
