"""Reproduce the paper's Fig. 4c: ‖r_s‖ and its uncertainty over a COM probe, with and
without a kick, using the paper's heteroscedastic COM model with stochastic precision.

Usage::

    python benchmarks/fig4c_com_probe.py [--out docs/figures/fig4c_com_probe.png]

A 14.2 kg pallet-like payload (tared sensor) is rotated through three orientations 30°
apart; the quasi-static wrenches stream into :class:`HeteroscedasticCOMEstimator` at
20 Hz. In the second run a 40 N kick hits the object during the third dwell. Prints the
COM std √tr Λ before, at the peak of, and after the kick.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

from heftkit.estimation import HeteroscedasticCOMEstimator
from heftkit.io._atomic import atomic_path

COM = np.array([0.25, 0.10, -0.35])
WEIGHT_N = 14.2 * 9.80665
RATE_HZ = 20
DWELL_S = 6.0


def probe(
    kick: bool, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, float]]:
    rng = np.random.default_rng(seed)
    poses = [
        Rotation.identity(),
        Rotation.from_euler("x", 30, degrees=True),
        Rotation.from_euler("xy", [30, 30], degrees=True),
    ]
    est = HeteroscedasticCOMEstimator()
    t, norm, std = [], [], []
    n = int(DWELL_S * RATE_HZ)
    kick_span = (2 * DWELL_S + 1.5, 2 * DWELL_S + 2.0)
    for k, rot in enumerate(poses):
        f0 = rot.inv().apply([0.0, 0.0, -WEIGHT_N])
        for i in range(n):
            ti = k * DWELL_S + i / RATE_HZ
            f = f0 + rng.normal(scale=0.3, size=3)
            tau = np.cross(COM, f0) + rng.normal(scale=0.02, size=3)
            if kick and kick_span[0] <= ti < kick_span[1]:
                push = (
                    40.0
                    * np.sin(np.pi * (ti - kick_span[0]) / (kick_span[1] - kick_span[0])) ** 2
                    * np.array([0.6, 0.0, 0.8])
                )
                f, tau = f + push, tau + np.cross([0.4, 0.2, -0.1], push)
            est.update(f, tau)
            mu, cov = est.com_m_, est.com_cov_m2_
            t.append(ti)
            norm.append(np.linalg.norm(mu))
            std.append(np.sqrt(np.trace(cov)))
    return np.array(t), np.array(norm), np.array(std), kick_span


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/figures/fig4c_com_probe.png"))
    args = ap.parse_args()
    t, n_clean, s_clean, _ = probe(False)
    _, n_kick, s_kick, span = probe(True)
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    axes[0].plot(t, n_clean, "b", label="undisturbed")
    axes[0].plot(t, n_kick, "r", label="kicked")
    axes[0].axhline(np.linalg.norm(COM), color="k", ls=":", label="true ‖r_COM‖")
    axes[0].set_ylabel("‖r_s‖ (m)")
    axes[0].legend(loc="lower right")
    axes[1].semilogy(t, s_clean, "b")
    axes[1].semilogy(t, s_kick, "r")
    axes[1].set_ylabel("COM std √tr Λ (m)")
    axes[1].set_xlabel("time (s); orientation changes every 6 s (30° each)")
    for ax in axes:
        ax.axvspan(*span, color="r", alpha=0.15)
    fig.suptitle("COM probe (paper Fig. 4c): heteroscedastic model, stochastic precision")
    fig.tight_layout()
    with atomic_path(args.out) as tmp:
        fig.savefig(tmp, dpi=120)
    i_before = np.searchsorted(t, span[0]) - 1
    i_after = len(t) - 1
    print(
        f"std before kick {s_kick[i_before] * 1000:.3f} mm, peak {s_kick[i_before:].max() * 1000:.3f} mm, "
        f"end {s_kick[i_after] * 1000:.3f} mm (undisturbed end {s_clean[i_after] * 1000:.3f} mm)"
    )
    print(
        f"‖r_s‖ error at end: undisturbed {abs(n_clean[-1] - np.linalg.norm(COM)) * 1000:.3f} mm, "
        f"kicked {abs(n_kick[-1] - np.linalg.norm(COM)) * 1000:.3f} mm"
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
