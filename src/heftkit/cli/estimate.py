"""``heftkit estimate RECORDING``: mass, COM and sensor bias from a wrist F/T recording.

RECORDING is LOG.csv (optionally gzip-compressed), a wrench-stream CSV with ``--poses
POSES.csv``, or a ROS bag (ROS 1 ``.bag``; ROS 2 directory, sqlite3 or MCAP). Gravity is a
vector in the recording's world frame; the hand's own mass can be subtracted (given, or
calibrated from an empty-hand log) and the payload reported in the sensor or hand frame.
Every option's default and unit is in ``--help`` and docs/formats-log.md.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from heftkit.cli._common import emit_json, fail, parse_floats, stdout_is_terminal
from heftkit.errors import (
    HeftkitError,
    ImplausibleEstimateError,
    InsufficientDataError,
    PlausibilityError,
)

__all__ = ["register"]

_DEFAULT_GRAVITY = "0,0,-9.80665"
_FRAMES = ("sensor", "hand")


def register(sub: Any) -> None:
    """Add the ``estimate`` sub-command."""
    # Defaults are read from the configuration classes, so help and code cannot disagree.
    from heftkit.estimation import PayloadConfig, PayloadPrior, QuasiStaticConfig, RobustConfig
    from heftkit.estimation._config import BIAS_MODES
    from heftkit.io._align import DEFAULT_MAX_POSE_GAP_S

    pc, pr, qs, rb = PayloadConfig(), PayloadPrior(), QuasiStaticConfig(), RobustConfig()
    p: argparse.ArgumentParser = sub.add_parser(
        "estimate",
        help="estimate mass, COM and F/T bias from a wrist log or ROS bag",
        description="Estimate a held payload's mass, COM and the F/T sensor bias from a "
        "recording: LOG.csv (columns t,fx,fy,fz,tx,ty,tz,qw,qx,qy,qz; .gz read too), a "
        "wrench CSV (t,fx,fy,fz,tx,ty,tz) with --poses POSES.csv (t,qw,qx,qy,qz), or a ROS "
        "bag (ROS 1 .bag, ROS 2 directory with sqlite3 or MCAP storage). "
        "See docs/formats-log.md.",
    )
    p.add_argument("log", metavar="RECORDING", help="LOG.csv, WRENCH.csv (with --poses) or bag")
    p.add_argument(
        "--out",
        metavar="EST.json",
        help="write EST.json here (default: stdout; on a terminal a short summary instead)",
    )
    p.add_argument(
        "--figure",
        metavar="FILE.png",
        help="also draw the COM with its 3σ ellipsoid and each dwell's gravity direction",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print EST.json on stdout even on a terminal (the default into a pipe or file)",
    )
    g = p.add_argument_group("recording")
    g.add_argument("--poses", metavar="POSES.csv", help="pose stream for a wrench-only CSV")
    g.add_argument(
        "--wrench-topic", help="bag: geometry_msgs/WrenchStamped topic (default: the only one)"
    )
    g.add_argument(
        "--world-frame", help="bag: TF frame gravity is given in (default: the TF tree's root)"
    )
    g.add_argument(
        "--sensor-frame", help="bag: frame of the wrench (default: the header's frame_id)"
    )
    g.add_argument(
        "--max-pose-gap",
        type=float,
        default=DEFAULT_MAX_POSE_GAP_S,
        metavar="S",
        help=f"longest pose/TF gap interpolated across, s (default {DEFAULT_MAX_POSE_GAP_S})",
    )
    m = p.add_argument_group("model")
    m.add_argument(
        "--gravity",
        default=_DEFAULT_GRAVITY,
        metavar="gx,gy,gz",
        help="gravity in the world frame, m/s² (default 0,0,-9.80665; write "
        "--gravity=0,-9.81,0 for negatives; one number g means 0,0,-g)",
    )
    m.add_argument(
        "--bias",
        choices=BIAS_MODES,
        default=pc.bias,
        help=f"estimate the F/T offsets, or none for a tared sensor (default {pc.bias})",
    )
    m.add_argument(
        "--force-noise",
        type=float,
        default=pc.force_noise_n,
        metavar="N",
        help=f"starting force noise σ per axis, N (re-estimated; default {pc.force_noise_n})",
    )
    m.add_argument(
        "--torque-noise",
        type=float,
        default=pc.torque_noise_nm,
        metavar="NM",
        help=f"starting torque noise σ per axis, N·m (default {pc.torque_noise_nm})",
    )
    m.add_argument(
        "--mass-prior",
        default=f"{pr.mass_mean_kg:g},{pr.mass_std_kg:g}",
        metavar="MEAN,STD",
        help=f"Gaussian prior of the mass, kg (default {pr.mass_mean_kg:g},{pr.mass_std_kg:g})",
    )
    m.add_argument(
        "--com-prior-std",
        type=float,
        default=pr.com_std_m,
        metavar="M",
        help=f"prior std of each COM coordinate, m (default {pr.com_std_m})",
    )
    m.add_argument(
        "--force-bias-prior-std",
        type=float,
        default=pr.force_bias_std_n,
        metavar="N",
        help=f"prior std of each force-bias component, N (default {pr.force_bias_std_n})",
    )
    m.add_argument(
        "--torque-bias-prior-std",
        type=float,
        default=pr.torque_bias_std_nm,
        metavar="NM",
        help=f"prior std of each torque-bias component, N·m (default {pr.torque_bias_std_nm})",
    )
    m.add_argument(
        "--max-rate",
        type=float,
        default=qs.max_angular_rate_rad_s,
        metavar="RAD_S",
        help="quasi-static: largest wrist angular rate, rad/s "
        f"(default {qs.max_angular_rate_rad_s})",
    )
    m.add_argument(
        "--settle",
        type=float,
        default=qs.settle_s,
        metavar="S",
        help=f"quasi-static: the rate must stay low this long either side, s "
        f"(default {qs.settle_s})",
    )
    m.add_argument(
        "--reject-sigma",
        type=float,
        default=rb.reject_sigma,
        metavar="K",
        help=f"reject samples whose residual exceeds K σ (default {rb.reject_sigma})",
    )
    m.add_argument(
        "--segment",
        choices=("first", "last", "longest"),
        default="last",
        help="after a payload change mid-log, estimate this payload (default last)",
    )
    m.add_argument(
        "--accept-implausible",
        action="store_true",
        help="write the estimate even if it is physically implausible (mass <= 0, COM out "
        "of reach...); by default such a log exits 2 naming the likely cause",
    )
    m.add_argument(
        "--sensor-range",
        metavar="FMAX,TMAX",
        help="sensor range, N and N·m: samples at or beyond it are clipped and left out "
        "(default: inferred from flat extremes)",
    )
    t = p.add_argument_group("hand (tool) compensation and report frame")
    t.add_argument("--hand-mass", type=float, metavar="KG", help="hand's own mass, kg")
    t.add_argument(
        "--hand-com",
        default="0,0,0",
        metavar="x,y,z",
        help="hand's COM in the hand frame, m (default 0,0,0)",
    )
    t.add_argument(
        "--hand-log",
        metavar="EMPTY",
        help="recording with the hand empty, to calibrate the hand's mass and COM "
        "(read like RECORDING, same options)",
    )
    t.add_argument(
        "--hand-pose",
        default="0,0,0,1,0,0,0",
        metavar="x,y,z,qw,qx,qy,qz",
        help="pose of the hand (grasp) frame in the sensor frame, m and unit quaternion "
        "(w, x, y, z) (default identity)",
    )
    t.add_argument(
        "--frame",
        choices=_FRAMES,
        default="sensor",
        help="frame of the reported COM: sensor or hand (default sensor)",
    )
    p.set_defaults(func=run)


def _positive(value: float, flag: str) -> float:
    if not (np.isfinite(value) and value > 0):
        fail(f"{flag} must be a finite number > 0, got {value}")
    return value


def _gravity(text: str) -> Any:
    from heftkit.estimation import GravityFrame

    parts = text.split(",")
    if len(parts) == 1:  # a magnitude along −z (the form of heftkit ≤ 0.1)
        g = _positive(parse_floats(text, 1, "--gravity")[0], "--gravity")
        vec = [0.0, 0.0, -g]
    else:
        vec = parse_floats(text, 3, "--gravity")
    if not (np.all(np.isfinite(vec)) and np.linalg.norm(vec) > 0):
        fail(f"--gravity must be a finite, non-zero vector, got {text!r}")
    return GravityFrame(vec)


def _config(args: argparse.Namespace, magnitude_mps2: float) -> Any:
    from heftkit.estimation import (
        PayloadConfig,
        PayloadPrior,
        PlausibilityConfig,
        QuasiStaticConfig,
        RobustConfig,
    )

    mass_mean, mass_std = parse_floats(args.mass_prior, 2, "--mass-prior")
    kwargs: dict[str, Any] = {
        "gravity_mps2": magnitude_mps2,
        "bias": args.bias,
        "force_noise_n": _positive(args.force_noise, "--force-noise"),
        "torque_noise_nm": _positive(args.torque_noise, "--torque-noise"),
        "prior": PayloadPrior(
            mass_mean_kg=mass_mean,
            mass_std_kg=_positive(mass_std, "--mass-prior (std)"),
            com_std_m=_positive(args.com_prior_std, "--com-prior-std"),
            force_bias_std_n=_positive(args.force_bias_prior_std, "--force-bias-prior-std"),
            torque_bias_std_nm=_positive(args.torque_bias_prior_std, "--torque-bias-prior-std"),
        ),
        "quasi_static": dataclasses.replace(
            QuasiStaticConfig(),
            max_angular_rate_rad_s=_positive(args.max_rate, "--max-rate"),
            settle_s=args.settle,
        ),
        "robust": dataclasses.replace(
            RobustConfig(), reject_sigma=_positive(args.reject_sigma, "--reject-sigma")
        ),
    }
    kwargs["segment"] = args.segment
    kwargs["plausibility"] = PlausibilityConfig(check=not args.accept_implausible)
    if args.sensor_range is not None:
        f_max, t_max = parse_floats(args.sensor_range, 2, "--sensor-range")
        fields = {f.name for f in dataclasses.fields(PayloadConfig)}
        if "force_range_n" not in fields:  # until the estimator's saturation model lands
            fail("--sensor-range is not supported by this estimator version")
        kwargs["force_range_n"] = _positive(f_max, "--sensor-range (force)")
        kwargs["torque_range_nm"] = _positive(t_max, "--sensor-range (torque)")
    return PayloadConfig(**kwargs)


def _hand_pose(text: str) -> Any:
    from heftkit.spatial import Transform

    v = parse_floats(text, 7, "--hand-pose")
    if not np.all(np.isfinite(v)):
        fail(f"--hand-pose must be finite, got {text!r}")
    return Transform.from_quat_wxyz(v[3:], v[:3])


def _fit(path: str, args: argparse.Namespace, gravity: Any, config: Any) -> tuple[Any, Any]:
    """The estimate and the recording's ``source``. A LOG.csv is streamed in chunks (bounded
    memory however long); streams and bags are read whole."""
    from heftkit.estimation import JointPayloadEstimator
    from heftkit.io._bag import is_bag
    from heftkit.io._recording import RecordingOptions, read_recording
    from heftkit.io._wrench_log import iter_wrench_log

    def fit(cfg: Any) -> Any:
        return JointPayloadEstimator(cfg).fit_chunks(chunks)

    if args.poses is None and not is_bag(path):

        def chunks() -> Any:
            return (gravity.align(c) for c in iter_wrench_log(path))

        source: dict[str, Any] = {"kind": "csv", "path": str(path)}
    else:
        options = RecordingOptions(
            pose_path=args.poses,
            wrench_topic=args.wrench_topic,
            world_frame=args.world_frame,
            sensor_frame=args.sensor_frame,
            max_pose_gap_s=_positive(args.max_pose_gap, "--max-pose-gap"),
        )
        recording = read_recording(path, options)
        samples = gravity.align(recording.samples)
        source = recording.source

        def chunks() -> Any:
            return iter((samples,))

    try:
        fitted = fit(config)
    except np.linalg.LinAlgError as exc:
        fail(f"{path}: the fit failed numerically ({exc}); the data do not determine a payload")
    except (InsufficientDataError, ImplausibleEstimateError, PlausibilityError) as exc:
        # an untared sensor with --bias none: every sample rejected, or dwells that disagree
        if config.bias == "none":
            _explain_untared(path, fit, config, exc)
        raise
    return gravity.estimate_to_world(fitted.estimate_), source


def _explain_untared(path: str, fit: Any, config: Any, error: Exception) -> None:
    """With ``--bias none`` a fit that rejects everything usually means an untared sensor.

    Refit with the offsets estimated: if that fit works and finds a force or torque offset
    beyond the noise the model assumed, say so, with the offsets, instead of the bare
    "only 0 samples remain".
    """
    try:
        with_bias = fit(dataclasses.replace(config, bias="estimate"))
    except (HeftkitError, np.linalg.LinAlgError):
        return
    est = with_bias.estimate_
    if est.force_bias_n is None or est.torque_bias_nm is None:
        return
    f_bias, t_bias = np.asarray(est.force_bias_n), np.asarray(est.torque_bias_nm)
    k = config.robust.reject_sigma
    if np.linalg.norm(f_bias) > k * config.force_noise_n or (
        np.linalg.norm(t_bias) > k * config.torque_noise_nm
    ):
        fail(
            f"{path}: the sensor looks untared: with --bias none {error}; fitted with the "
            f"offsets estimated (the default --bias estimate), the force offset is "
            f"{np.round(f_bias, 2).tolist()} N and the torque offset "
            f"{np.round(t_bias, 3).tolist()} N·m; drop --bias none or tare the sensor"
        )


def run(args: argparse.Namespace) -> int:
    """Run ``estimate``."""
    from heftkit.estimation import ToolModel, com_in_frame, subtract_tool

    gravity = _gravity(args.gravity)
    config = _config(args, gravity.magnitude_mps2)
    T_sensor_hand = _hand_pose(args.hand_pose)
    if args.hand_log is not None and args.hand_mass is not None:
        fail("give the hand as --hand-mass/--hand-com or as --hand-log, not both")
    if args.hand_log is not None and args.poses is not None:
        fail("--hand-log with --poses is not supported; merge the empty-hand streams first")
    estimate, source = _fit(args.log, args, gravity, config)
    tool = None
    if args.hand_log is not None:
        empty, _ = _fit(args.hand_log, args, gravity, config)
        tool = ToolModel.from_estimate(empty)
    elif args.hand_mass is not None:
        if not (np.isfinite(args.hand_mass) and args.hand_mass >= 0):
            fail(f"--hand-mass must be a finite number >= 0, got {args.hand_mass}")
        hand_com = parse_floats(args.hand_com, 3, "--hand-com")
        tool = ToolModel.from_mass_com(args.hand_mass, hand_com, T_sensor_hand)
    if tool is not None:
        estimate = subtract_tool(estimate, tool)
    out = estimate.to_json_dict()
    out["gravity_world_mps2"] = gravity.gravity_world_mps2.tolist()
    out["source"] = source
    out["frame"] = {"name": "sensor"}
    if tool is not None:
        out["hand"] = {
            "mass_kg": tool.mass_kg,
            "com_sensor_m": tool.com_sensor_m.tolist(),
            "source": tool.source,
        }
    if args.frame == "hand":
        com, cov = com_in_frame(estimate, T_sensor_hand)
        out["com_m"], out["com_cov_m2"] = com.tolist(), cov.tolist()
        out["frame"] = {
            "name": "hand",
            "T_sensor_frame": {
                "translation_m": T_sensor_hand.translation_m.tolist(),
                "quat_wxyz": T_sensor_hand.quat_wxyz().tolist(),
            },
            "note": "com_m and com_cov_m2 are in the hand frame; posterior, bias and "
            "dwell orientations stay in the sensor frame",
        }
    if args.out is not None:
        emit_json(out, args.out)
    if args.figure is not None:
        from heftkit.cli._figures import estimate_figure

        estimate_figure(out, args.figure)
    if args.json or (args.out is None and not stdout_is_terminal()):
        emit_json(out, None)  # machine output: stable, docs/formats-log.md
    elif stdout_is_terminal():
        print_summary(out, args.out)
    return 0


def summary_lines(doc: dict[str, Any]) -> list[tuple[str, str]]:
    """The human summary of an EST.json document: (quantity, value ± σ) rows."""
    rows: list[tuple[str, str]] = []
    rows.append(("mass", f"{doc['mass_kg']:.3f} ± {doc['mass_std_kg']:.3f} kg"))
    com = np.asarray(doc["com_m"], dtype=np.float64)
    sd = np.sqrt(np.clip(np.diag(np.asarray(doc["com_cov_m2"], dtype=np.float64)), 0, None))
    frame = doc.get("frame", {}).get("name", "sensor")
    for axis, c, s in zip("xyz", com, sd, strict=True):
        rows.append((f"COM {axis} ({frame})", f"{1000 * c:+.1f} ± {1000 * s:.2g} mm"))
    for key, unit, label in (
        ("force_bias_n", "N", "force bias"),
        ("torque_bias_nm", "N·m", "torque bias"),
    ):
        value = doc.get(key)
        rows.append((label, "not estimated (--bias none)" if value is None else
                     "(" + ", ".join(f"{v:+.3f}" for v in value) + f") {unit}"))  # fmt: skip
    rows.append(("samples used", f"{doc['n_used']} of {doc['n_samples']}"))
    return rows


def print_summary(doc: dict[str, Any], out: str | None) -> None:
    """Print the estimate for a person: a table, the warnings, where the JSON went."""
    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table(title="payload estimate", show_header=False)
    for name, value in summary_lines(doc):
        table.add_row(name, value)
    console.print(table)
    for warning in doc.get("warnings", []):
        console.print(f"[yellow]warning:[/yellow] {warning}", highlight=False)
    console.print(
        f"EST.json written to {out}" if out is not None else "full EST.json: add --json or --out"
    )
