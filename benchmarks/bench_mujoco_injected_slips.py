"""The injected-slip MuJoCo trials of one seed: how soon the behaviour's slip watch finds
each injected slip (issue 10, "a forced slip detected and reported").

Builds the seed's trials the way ``heftkit reproduce --sim mujoco --full --policy heftkit`` does
(:func:`heftkit.sweep.spec.plan_trials` over the paper objects), keeps the ones with an
injected slip (one per object: 5), runs them on the MuJoCo backend
(:data:`heftkit.sweep.mujoco.MUJOCO`) in parallel processes and prints per trial: the
detection delay from the slip's start (s; the robot's own slip stop counts when the
behaviour found nothing), the outcome, the failure reason and detail, the false alarms and
the ground-truth slips, the robot-clock duration, the watch that made the behaviour's
first detection (``by``: ``turn``, ``motion``, ``stream``, ``prediction``, ...); then how many were found within
``--within`` (default 0.5 s), of all and of those whose object really slipped (a trial the
behaviour stopped before the slip's start, e.g. ``grip_limit`` at the lift, has none).

``--events DIR`` writes each trial's event log there (``<trial>.jsonl``); ``--trials
object:grasp,...`` runs those trials of the seed instead (clean ones too, for false alarms).

Run: ``nice -n 5 .venv/bin/python benchmarks/bench_mujoco_injected_slips.py [--seed 0]
[--workers 2]`` (about 1-3 min per trial on one core).
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from heftkit.behaviour.events import EventLog
from heftkit.behaviour.result import TrialResult
from heftkit.sweep.spec import TrialSpec, plan_trials

#: Detections within this long after the slip's start count as prompt, s (the issue's bar).
PROMPT_S = 0.5


def injected_specs(seed: int, policy: str = "heftkit", trials: str = "") -> list[TrialSpec]:
    """The seed's trials with an injected slip, in sweep order; with ``trials``
    (``object:grasp,...``) those trials instead, each as the sweep plans it (with or
    without its injected slip)."""
    from heftkit.sweep.mujoco import MUJOCO

    objects = [MUJOCO.builtin_object(name) for name in MUJOCO.object_names()]
    specs = plan_trials(objects, seed=seed, policies=(policy,))
    if trials:
        wanted = {(o, int(g)) for o, g in (item.split(":") for item in trials.split(","))}
        return [s for s in specs if (s.object, s.grasp) in wanted]
    return [s for s in specs if s.slip_injected]


def run_one(spec: TrialSpec, events_dir: str | None) -> tuple[TrialResult, float, str]:
    """One trial on the MuJoCo backend; its result, wall time (s) and the source of the
    behaviour's first slip detection (``turn``, ``motion``, ``stream``, ``prediction``,
    ...; "–" when it detected none)."""
    from heftkit.sweep.mujoco import MUJOCO

    path = None if events_dir is None else Path(events_dir) / f"{spec.name}.jsonl"
    if path is not None and path.exists():
        path.unlink()
    log = EventLog(path)
    t0 = time.perf_counter()
    try:
        out = MUJOCO.run_trial(spec, log)
    finally:
        log.close()
    slips = log.of_kind("slip")
    source = str(slips[0].get("source", "?")) if slips else "–"
    return out.result, time.perf_counter() - t0, source


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--within", type=float, default=PROMPT_S, help="prompt detection bar, s")
    ap.add_argument("--events", default=None, help="folder for the trials' event logs")
    ap.add_argument("--trials", default="", help="object:grasp,... instead of the injected")
    args = ap.parse_args()
    specs = injected_specs(args.seed, trials=args.trials)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(run_one, s, args.events) for s in specs]
        done = [f.result() for f in futures]
    wall = time.perf_counter() - t0
    what = "chosen" if args.trials else "injected-slip"
    print(f"seed {args.seed}: {len(specs)} {what} trials, {args.workers} workers")
    print(
        "| trial | detected after s | by | outcome | reason | true slips | false alarms "
        "| duration s | wall s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    prompt = slipped = 0
    for (res, w, source), spec in zip(done, specs, strict=True):
        delay = res.slip_detected_s
        prompt += int(math.isfinite(delay) and delay <= args.within)
        slipped += int(res.slips_true > 0)
        if math.isfinite(delay):
            shown = f"{delay:.2f}"
        else:
            shown = "not found" if res.slips_true > 0 else "no slip (stopped before it)"
        reason = res.failure_reason or "–"
        print(
            f"| {spec.object} g{spec.grasp} | {shown} | {source} | {res.outcome} | {reason} | "
            f"{res.slips_true} | {res.false_alarms} | {res.duration_s:.1f} | {w:.0f} |"
        )
        if res.failure_detail:
            print(f"|   | {res.failure_detail} | | | | | | | |")
    print(
        f"found within {args.within:g} s: {prompt}/{len(specs)} trials "
        f"({prompt}/{slipped} of those whose object slipped); wall {wall:.0f} s"
    )


if __name__ == "__main__":
    main()
