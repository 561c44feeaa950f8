"""GPIS speed and memory, side by side with scikit-learn's GaussianProcessRegressor (issue 3 §4).

At n = 500 training points (56 boundary points + 74 contacts × 6 rows, ``GPISConfig`` defaults
otherwise) and 10,000 query points, in one run:

* peak float64 / float32 matrix-multiply GFLOP/s of this machine (best of repeated 2000² GEMMs;
  float64 measured before and again right after the cold query, the larger kept);
* adding one contact to the Cholesky factor (6 rows by default; 3 rows in the paper's
  ``tangent_points=False`` mode), heftkit vs a scikit-learn refit -- contacts are added one by
  one to a live model growing through n = 500 (median of the adds around n = 500, best of a
  few such runs);
* a watched 10,000-point set (``GPIS.watch``) updated after each new contact, vs a
  scikit-learn refit + predict;
* a cold mean + variance query at 10,000 points, with GFLOP/s (the n² q triangular product plus
  the O(n q) terms) as a share of the measured peak; float32 variance as an option;
* the mean alone on a 64³ grid (the model's part of a mesh extraction);
* memory: mean + variance over a 128³ grid at n = 2,000 in a child process (peak RSS and
  tracemalloc peak); the full variance there is ~8·10¹² flops, so the child times a 128²×8
  slab with the same chunking (the peak memory does not depend on the grid length) and the
  mean over the whole grid.

scikit-learn gets the same points, targets and noise, the same thin-plate kernel (a custom
``Kernel``), ``optimizer=None`` and ``predict(return_std=True)``. Each figure is the median
of repeated runs (best of a few medians would be fairer on a shared machine: run it twice).

Issue 13 §5 asks for ratios that hold on a shared machine, all from the same run
(:data:`RATIO_TARGETS`): the watched pass over V against a bare two-thread read of a V of
the same size (<= 1.5), the cold query's share of the DGEMM peak (>= 60 %) and its speed-up
over scikit-learn (>= 6; the two medians' ratio, with alternated pairs reported beside),
and adding a contact against its factor append alone (<= 1.2).
Stages reported beside them (no targets): the cold query on one thread, and the minor page
faults per cold query and per add (a fresh mapping faults once per 4 KiB page, inside the
timed call).

Run:  .venv/bin/python benchmarks/bench_gpis_speed.py [--repeats 15] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
import tracemalloc
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.table import Table
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import Kernel

from heftkit.shape import GPIS, GPISConfig, ThinPlateKernel, _engine
from heftkit.shape._model.cache import QueryCache
from heftkit.shape._model.factor import IncrementalCholesky

N_QUERY = 10_000
N_CONTACTS = 74  # 56 boundary points + 74 × 6 rows = 500 training points
N_BOUNDARY = 56
HALF_AXES_M = np.array([0.3, 0.2, 0.15])


class SklearnThinPlate(Kernel):  # type: ignore[misc]
    """The thin-plate kernel as a scikit-learn ``Kernel`` with a fixed R (no hyperparameters)."""

    def __init__(self, R: float = 1.0) -> None:
        self.R = R

    def __call__(
        self,
        X: NDArray[np.float64],
        Y: NDArray[np.float64] | None = None,
        eval_gradient: bool = False,
    ) -> Any:
        K = ThinPlateKernel(self.R)(X, Y, check=False)
        if eval_gradient:
            return K, np.empty((X.shape[0], X.shape[0], 0))
        return K

    def diag(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.full(X.shape[0], self.R**3 / 12.0)

    def is_stationary(self) -> bool:
        return True


def ellipsoid_contacts(n: int, seed: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points on an ellipsoid with their outward unit normals, m."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    x = u * HALF_AXES_M
    nrm = x / HALF_AXES_M**2
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return x, nrm


def median_ms(fn: Callable[[], Any], repeats: int, setup: Callable[[], Any] | None = None) -> float:
    """Median wall time of ``fn`` in ms; ``setup`` (untimed) runs before each call."""
    times = []
    for _ in range(repeats):
        if setup is not None:
            setup()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def minor_faults(fn: Callable[[], Any], repeats: int) -> float:
    """Median minor page faults of ``fn`` (Linux ``getrusage``), after one untimed call."""
    fn()
    counts = []
    for _ in range(repeats):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        fn()
        counts.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    return float(np.median(counts))


def peak_gflops(dtype: type[np.floating[Any]], repeats: int) -> float:
    rng = np.random.default_rng(0)
    a = rng.standard_normal((2000, 2000)).astype(dtype)
    b = rng.standard_normal((2000, 2000)).astype(dtype)
    a @ b
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return 2 * 2000**3 / best / 1e9


def bare_read_ms(V: NDArray[np.float64], n_threads: int, repeats: int) -> float:
    """Median ms of a bare read of V (n, q) on ``n_threads`` threads (each sums its share of
    the rows; numpy's reduction releases the GIL): the memory-bandwidth floor of any exact
    watched update, which must stream V once."""
    from concurrent.futures import ThreadPoolExecutor

    bounds = np.linspace(0, V.shape[0], n_threads + 1).astype(int)
    with ThreadPoolExecutor(n_threads) as pool:

        def read() -> None:
            list(pool.map(lambda i: V[bounds[i] : bounds[i + 1]].sum(), range(n_threads)))

        read()
        return median_ms(read, repeats)


#: Issue 13 §5: speed as ratios within one run (the host is shared; absolute times drift).
RATIO_TARGETS: dict[str, tuple[str, float, str]] = {
    "watch_pass_vs_bare_read": ("<=", 1.5, "watched pass over V / bare 2-thread read of V"),
    "cold_share_of_dgemm_peak": (">=", 0.60, "cold mean+var 10k GFLOP/s / DGEMM peak"),
    "cold_speedup_vs_sklearn": (">=", 6.0, "sklearn predict(return_std) / cold mean+var"),
    "add_contact_vs_append": ("<=", 1.2, "add one contact / its factor append alone"),
}


def ratios(res: dict[str, Any]) -> dict[str, float]:
    """The issue 13 §5 ratios from one run's figures, plus (no target) adding a contact
    against the compiled append loop alone (``add_contact_vs_append_kernel``) and the
    scikit-learn speed-up from alternated pairs (``…_pairs``: each heftkit query right
    after a scikit-learn one, so its threads and caches start cold)."""
    return {
        "watch_pass_vs_bare_read": res["watch_pass_ms"] / res["bare_read_ms"],
        "cold_share_of_dgemm_peak": res["cold_gflops"] / res["peak_f64_gflops"],
        "cold_speedup_vs_sklearn": res["sklearn_cold_ms"] / res["cold_ms"],
        "cold_speedup_vs_sklearn_pairs": res["sklearn_pair_ratio"],
        "add_contact_vs_append": res["add_contact_ms"] / res["append_ms"],
        "add_contact_vs_append_kernel": res["add_contact_ms"] / res["append_kernel_ms"],
    }


def sklearn_model(gp: GPIS) -> GaussianProcessRegressor:
    X = gp.training_points_m_
    noise = gp.training_noise_
    return GaussianProcessRegressor(
        kernel=SklearnThinPlate(gp.R_), alpha=noise, optimizer=None, normalize_y=False
    ), X


def factor_append_vs_scipy(gp: GPIS, repeats: int) -> dict[str, float]:
    """The compiled 6-row factor append against the library route for the same rows.

    scipy has no row append; its equivalent is ``solve_triangular(L, K12)`` and the Cholesky
    of the Schur complement (on a contiguous L, without extending L or keeping L⁻¹ -- less
    work than heftkit's append does). Both on the factor of the fitted model's n = 500 rows,
    best of 5 medians.

    ``append_ms`` (the denominator of the ``add_contact_vs_append`` ratio) is the same
    operation as in every earlier session: ``IncrementalCholesky.append(K12, K22, noise)``
    with the covariance rows given (its Python around the compiled loop included: the
    buffer check, two ``ascontiguousarray`` and the numpy pivot check). Since session 6
    ``GPIS.add_contacts`` no longer calls it (one compiled call does the checks, the rows,
    the covariance rows and the same compiled append); ``append_kernel_ms`` is that compiled
    loop alone (``_engine.append_rows``, no Python around it), the floor of any add."""
    import scipy.linalg as sla

    X = gp.training_points_m_ - gp.center_m_
    noise = gp.training_noise_
    kern = ThinPlateKernel(gp.R_)
    K = kern(X, check=False)
    K[np.diag_indices_from(K)] += noise
    f = IncrementalCholesky(gp.config.pivot_tolerance, kern.variance)
    f.reset(K, noise)
    n = f.n
    rng = np.random.default_rng(7)
    X_new = X[-1] + 0.01 * rng.standard_normal((6, 3))
    K12 = kern(X, X_new, check=False)
    K22 = kern(X_new, check=False) + 1e-4 * np.eye(6)
    L = np.ascontiguousarray(f.L)

    def ours() -> None:
        f.append(K12, K22, np.full(6, 1e-4))
        f.truncate(n)  # roll back: the next call writes the same rows again

    K12c, K22c = np.ascontiguousarray(K12), np.ascontiguousarray(K22)

    def kernel_only() -> None:
        # rows past n of buffers ours() has grown (it runs first): nothing to undo
        _engine.append_rows(f._buf, f._inv, n, K12c, K22c)

    def theirs() -> None:
        W = sla.solve_triangular(L, K12, lower=True, check_finite=False)
        sla.cholesky(K22 - W.T @ W, lower=True, check_finite=False)

    out = {}
    jobs = (("append_ms", ours), ("append_kernel_ms", kernel_only), ("append_scipy_ms", theirs))
    for name, fn in jobs:
        fn()
        out[name] = min(median_ms(fn, repeats) for _ in range(5))
    return out


def speed(repeats: int) -> dict[str, Any]:
    res: dict[str, Any] = {}
    res["peak_f64_gflops"] = peak_gflops(np.float64, repeats)
    res["peak_f32_gflops"] = peak_gflops(np.float32, repeats)
    x, nrm = ellipsoid_contacts(N_CONTACTS + 1, seed=1)
    cfg = GPISConfig(n_boundary=N_BOUNDARY)
    gp_full = GPIS(cfg).fit(x[:N_CONTACTS], nrm[:N_CONTACTS])
    n = gp_full.n_train_
    res["n_train"] = n
    rng = np.random.default_rng(2)
    lo, hi = gp_full.bounds_m_
    Q = rng.uniform(lo, hi, (N_QUERY, 3))

    # -- cold mean + variance ------------------------------------------------------
    gp_full.predict(Q)  # JIT load, L⁻¹ cached
    cold_times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        gp_full.predict(Q)
        cold_times.append(time.perf_counter() - t0)
    res["cold_ms"] = 1e3 * float(np.median(cold_times))
    res["cold_best_ms"] = 1e3 * float(np.min(cold_times))
    # The peak is the best GEMM time, measured before and again right after the cold query
    # (the host's share of the cores drifts), so the share below is conservative.
    res["peak_f64_gflops"] = max(res["peak_f64_gflops"], peak_gflops(np.float64, repeats))
    flops = n * n * N_QUERY + 4 * n * N_QUERY
    res["cold_gflops"] = flops / (res["cold_ms"] * 1e-3) / 1e9
    res["cold_best_gflops"] = flops / (res["cold_best_ms"] * 1e-3) / 1e9
    # Stages (no targets): the same query on one thread (how much the second thread
    # gives), and the minor page faults per query (fresh mappings cost a fault per page,
    # inside the query; 0 since session 12).
    gp_one = GPIS(GPISConfig(n_boundary=N_BOUNDARY, n_threads=1)).fit(
        x[:N_CONTACTS], nrm[:N_CONTACTS]
    )
    gp_one.predict(Q)
    res["cold_1thread_ms"] = median_ms(lambda: gp_one.predict(Q), max(3, repeats // 3))
    res["cold_minor_faults"] = minor_faults(lambda: gp_full.predict(Q), 5)
    gp32 = GPIS(GPISConfig(n_boundary=N_BOUNDARY, float32_variance=True)).fit(
        x[:N_CONTACTS], nrm[:N_CONTACTS]
    )
    p32 = gp32.predict(Q)
    res["cold_f32_ms"] = median_ms(lambda: gp32.predict(Q), repeats)
    p64 = gp_full.predict(Q)
    assert p64.var is not None and p32.var is not None
    res["f32_max_abs_var_err"] = float(np.max(np.abs(p32.var - p64.var)))
    res["max_var"] = float(np.max(p64.var))

    # -- scikit-learn on the same data -------------------------------------------
    skl, X = sklearn_model(gp_full)
    y = gp_full.training_values_
    skl.fit(X, y)
    mean_s, std_s = skl.predict(Q, return_std=True)
    res["sklearn_max_abs_mean_diff"] = float(np.max(np.abs(mean_s - p64.mean)))
    res["sklearn_max_abs_std_diff"] = float(np.max(np.abs(std_s - np.sqrt(p64.var))))
    sk_reps = max(3, repeats // 3)
    res["sklearn_cold_ms"] = median_ms(lambda: skl.predict(Q, return_std=True), sk_reps)
    # The speed-up from alternated pairs too (heftkit's query, then scikit-learn's, back to
    # back; the median of the pairs' ratios; no target): the two medians above are taken
    # tens of seconds apart, but in a pair each heftkit query starts after scikit-learn's
    # (its threads asleep, its caches evicted), which session 14 measured 1.4-1.8x lower.
    pair_ratios = []
    for _ in range(sk_reps):
        t0 = time.perf_counter()
        gp_full.predict(Q)
        t1 = time.perf_counter()
        skl.predict(Q, return_std=True)
        t2 = time.perf_counter()
        pair_ratios.append((t2 - t1) / (t1 - t0))
    res["sklearn_pair_ratio"] = float(np.median(pair_ratios))
    res["sklearn_fit_ms"] = median_ms(lambda: skl.fit(X, y), sk_reps)

    def sk_refit_predict() -> None:
        skl.fit(X, y)
        skl.predict(Q, return_std=True)

    res["sklearn_refit_predict_ms"] = median_ms(sk_refit_predict, sk_reps)

    # -- new contacts, one at a time, on a growing model (n = 451 ... 549) -----------
    pass_times: list[float] = []
    original_extend = QueryCache.extend

    def timed_extend(self: QueryCache, *args: Any, **kwargs: Any) -> None:
        t0 = time.perf_counter()
        original_extend(self, *args, **kwargs)
        pass_times.append(time.perf_counter() - t0)

    def sequential(
        config: GPISConfig, watch: bool, faults: list[float] | None = None
    ) -> list[float]:
        """Add 14 contacts one by one from 60 below N_CONTACTS; times of the adds around
        n = 500 (the middle 9). Each add on the live model, as in the probing loop. With a
        watched set, the pass over V alone (``QueryCache.extend``) goes to ``pass_times``;
        with ``faults``, the minor page faults of those adds go there (then the times are
        of a run that also counted faults)."""
        xs, ns = ellipsoid_contacts(N_CONTACTS + 8, seed=4)
        gp = GPIS(config).fit(xs[: N_CONTACTS - 6], ns[: N_CONTACTS - 6])
        gp.predict(Q[:10])
        if watch:
            gp.watch(Q)
        times = []
        passes: list[float] = []
        for i in range(N_CONTACTS - 6, N_CONTACTS + 8):
            pass_times.clear()
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0 = time.perf_counter()
            gp.add_contacts(xs[i : i + 1], ns[i : i + 1])
            if watch:
                gp.watched_prediction()
            times.append(time.perf_counter() - t0)
            passes.append(sum(pass_times))
            if faults is not None and 3 <= len(times) <= 11:  # the adds of times[2:11]
                faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
        if watch:
            pass_log.append(passes[2:11])
        return times[2:11]

    pass_log: list[list[float]] = []
    QueryCache.extend = timed_extend  # type: ignore[method-assign]

    def med(ts: list[float]) -> float:
        return 1e3 * float(np.median(ts))

    runs = max(1, repeats // 5)
    res["add_contact_ms"] = min(med(sequential(cfg, False)) for _ in range(runs))
    fault_log: list[float] = []
    sequential(cfg, False, fault_log)
    res["add_minor_faults"] = float(np.median(fault_log))
    paper_cfg = GPISConfig(n_boundary=N_BOUNDARY + 3 * N_CONTACTS, tangent_points=False)
    res["add_contact_3rows_ms"] = min(med(sequential(paper_cfg, False)) for _ in range(runs))
    res.update(factor_append_vs_scipy(gp_full, repeats))
    res["watch_update_ms"] = min(med(sequential(cfg, True)) for _ in range(runs))
    res["watch_pass_ms"] = min(med(p) for p in pass_log)
    pass_log.clear()
    res["watch_update_3rows_ms"] = min(med(sequential(paper_cfg, True)) for _ in range(runs))
    res["watch_pass_3rows_ms"] = min(med(p) for p in pass_log)
    QueryCache.extend = original_extend  # type: ignore[method-assign]
    checks = {}
    for label, c in (("default", cfg), ("paper mode", paper_cfg)):
        w_gp = GPIS(c).fit(x[:N_CONTACTS], nrm[:N_CONTACTS]).watch(Q)
        xs, ns = ellipsoid_contacts(20, seed=5)
        for i in range(20):
            w_gp.add_contacts(xs[i : i + 1] * 0.95, ns[i : i + 1])
        w, p = w_gp.watched_prediction(), w_gp.predict(Q)
        assert w.var is not None and p.var is not None
        checks[label] = (
            float(np.max(np.abs(w.mean - p.mean))),
            float(np.max(np.abs(w.var - p.var))),
        )
    res["watch_err_after_20"] = checks
    # The bandwidth floor of the watched pass: a bare read of a V of the same size.
    V = np.random.default_rng(8).standard_normal((n, N_QUERY))
    res["bare_read_ms"] = bare_read_ms(V, 2, repeats)
    del V

    # -- mean only on a 64³ grid -------------------------------------------------
    axes = [np.linspace(lo[i], hi[i], 64) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    grid = grid[gp_full.in_domain(grid)]
    res["grid64_points"] = int(grid.shape[0])
    res["grid64_mean_ms"] = median_ms(
        lambda: gp_full.predict(grid, return_var=False), max(3, repeats // 3)
    )
    return res


def memory_child() -> None:
    """Mean + variance over a 128³ grid at n = 2,000: peak memory (run in a fresh process)."""
    x, nrm = ellipsoid_contacts(324, seed=3)
    gp = GPIS(GPISConfig(n_boundary=56)).fit(x, nrm)  # 56 + 324 × 6 = 2000 rows
    lo, hi = gp.bounds_m_
    axes = [np.linspace(lo[i], hi[i], 128) for i in range(3)]
    tracemalloc.start()
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    t0 = time.perf_counter()
    mean = gp.predict(grid, return_var=False).mean
    t_mean = time.perf_counter() - t0
    slab = grid[: 128 * 128 * 8]
    t0 = time.perf_counter()
    pred = gp.predict(slab)
    t_slab = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    assert np.all(np.isfinite(mean)) and pred.var is not None
    print(
        json.dumps(
            {
                "mem_n_train": gp.n_train_,
                "grid128_points": int(grid.shape[0]),
                "grid128_mean_s": t_mean,
                "slab_points": int(slab.shape[0]),
                "slab_mean_var_s": t_slab,
                "grid128_mean_var_s_extrapolated": t_slab * grid.shape[0] / slab.shape[0],
                "tracemalloc_peak_mib": peak / 2**20,
                "peak_rss_mib": rss / 2**20,
            }
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15, help="timed runs per figure (15)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    parser.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_child:
        memory_child()
        return
    res = speed(args.repeats)
    out = subprocess.run(
        [sys.executable, __file__, "--memory-child"], capture_output=True, text=True, check=True
    )
    res.update(json.loads(out.stdout.strip().splitlines()[-1]))

    table = Table(title=f"GPIS speed, n = {res['n_train']}, {N_QUERY} queries (median ms)")
    for col in ("figure", "heftkit", "scikit-learn", "target", "met"):
        table.add_column(col)

    def row(name: str, ours: float, theirs: str, target: float | None) -> None:
        met = "" if target is None else ("yes" if ours <= target else "NO")
        table.add_row(name, f"{ours:.3g}", theirs, "" if target is None else f"<= {target}", met)

    row(
        "add one contact (6 rows), ms",
        res["add_contact_ms"],
        f"{res['sklearn_fit_ms']:.3g} (refit)",
        0.5,
    )
    row("add one contact (3 rows, paper mode), ms", res["add_contact_3rows_ms"], "", 0.5)
    row(
        "  the factor append alone (6 rows), ms",
        res["append_ms"],
        f"{res['append_scipy_ms']:.3g} (scipy trsm + chol)",
        None,
    )
    row("  the compiled append loop alone (6 rows), ms", res["append_kernel_ms"], "", None)
    row(
        "watched 10k mean+var after a contact, ms",
        res["watch_update_ms"],
        f"{res['sklearn_refit_predict_ms']:.3g} (refit+predict)",
        2.0,
    )
    row("  same, 3 rows (paper mode)", res["watch_update_3rows_ms"], "", 2.0)
    row("  the pass over V alone (6 rows), ms", res["watch_pass_ms"], "", 2.0)
    row("  the pass over V alone (3 rows), ms", res["watch_pass_3rows_ms"], "", 2.0)
    row("cold mean+var 10k, ms", res["cold_ms"], f"{res['sklearn_cold_ms']:.3g}", 40.0)
    row("cold mean+var 10k, float32 variance, ms", res["cold_f32_ms"], "", 40.0)
    row(
        f"mean on 64³ grid ({res['grid64_points']} pts in domain), ms",
        res["grid64_mean_ms"],
        "",
        None,
    )
    table.add_row(
        "128³ grid n=2000 peak RSS, MiB",
        f"{res['peak_rss_mib']:.0f}",
        "",
        "<= 2048",
        "yes" if res["peak_rss_mib"] <= 2048 else "NO",
    )
    Console().print(table)
    share = res["cold_gflops"] / res["peak_f64_gflops"]
    print(
        f"peak GEMM f64 {res['peak_f64_gflops']:.0f} GFLOP/s, f32 {res['peak_f32_gflops']:.0f}; "
        f"cold query median {res['cold_gflops']:.0f} GFLOP/s = {100 * share:.0f}% of f64 peak, "
        f"best {res['cold_best_ms']:.1f} ms = {res['cold_best_gflops']:.0f} GFLOP/s = "
        f"{100 * res['cold_best_gflops'] / res['peak_f64_gflops']:.0f}% (goal 60%)"
    )
    print(
        f"cold query on one thread {res['cold_1thread_ms']:.1f} ms "
        f"({res['cold_1thread_ms'] / res['cold_ms']:.2f}x the two-thread median); minor page "
        f"faults: {res['cold_minor_faults']:.0f} per cold query, "
        f"{res['add_minor_faults']:.0f} per add (medians)"
    )
    print(
        f"agreement with scikit-learn: max |Δmean| {res['sklearn_max_abs_mean_diff']:.2e} m, "
        f"max |Δstd| {res['sklearn_max_abs_std_diff']:.2e} m; watched vs fresh after 20 "
        f"updates (|Δmean| m, |Δvar| m²): {res['watch_err_after_20']}; float32 variance max error "
        f"{res['f32_max_abs_var_err']:.2e} m² (max variance {res['max_var']:.2e})"
    )
    print(
        f"128³ grid at n={res['mem_n_train']}: mean {res['grid128_mean_s']:.1f} s, mean+var "
        f"≈ {res['grid128_mean_var_s_extrapolated']:.0f} s (extrapolated from a "
        f"{res['slab_points']}-point slab), tracemalloc peak {res['tracemalloc_peak_mib']:.0f} MiB"
    )
    res["ratios"] = ratios(res)
    for key, (op, target, what) in RATIO_TARGETS.items():
        value = res["ratios"][key]
        ok = value <= target if op == "<=" else value >= target
        print(
            f"ratio {key} = {value:.3g} (target {op} {target:g}: {'met' if ok else 'NOT met'})"
            f"  [{what}]"
        )
    print(
        f"ratio add_contact_vs_append_kernel = {res['ratios']['add_contact_vs_append_kernel']:.3g}"
        "  [add one contact / the compiled append loop alone; no target]"
    )
    print(
        "ratio cold_speedup_vs_sklearn_pairs = "
        f"{res['ratios']['cold_speedup_vs_sklearn_pairs']:.3g}"
        "  [alternated pairs, each heftkit query right after a scikit-learn one; no target]"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
