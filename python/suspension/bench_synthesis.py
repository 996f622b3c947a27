"""Time of each thesis design, compile (cvxpy) and solve (Clarabel, or SDPA) apart, and of
the sweeps.

    python -m suspension.bench_synthesis [--quick]

Every design takes the settings ``suspension reproduce`` takes (read from the chapters of
:mod:`suspension.experiments`), so its gamma is the report's. ``--quick`` leaves out the
largest problems (Theorem 3.2 with m = 2..4 and its polytopes). Theorem 3.2 and the fuzzy
designs are timed with each installed solver (SDPA is the optional extra).
"""

from __future__ import annotations

import sys
import time

from . import thesis as T
from .experiments import chapter3, chapter4, chapter5, chapter6
from .models import HalfCar, QuarterCar
from .synthesis import (
    analyze_fuzzy_state_feedback,
    analyze_state_feedback,
    delay_partitioned_state_feedback,
    fault_tolerant_state_feedback,
    fuzzy_state_feedback,
    output_feedback,
    sliding_mode_design,
    state_feedback,
)
from .synthesis.lmi import sdpa_installed
from .uncertainty import sampled_plants


def _row(name, make, thesis_value):
    start = time.perf_counter()
    d = make()
    wall = time.perf_counter() - start
    print(
        f"{name:<50}{d.gamma:>10.4f}{thesis_value:>10.4f}{d.compile_time:>10.2f}"
        f"{d.solve_time:>10.2f}{wall:>10.2f}  {'verified' if d.verified else 'UNVERIFIED'}"
    )
    return wall


def main(argv=None) -> int:
    """Times every thesis design and prints its gamma beside the thesis's.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``sys.argv[1:]`` when None); ``--quick`` times fewer designs.

    Returns
    -------
    int
        The exit status.
    """
    quick = "--quick" in (sys.argv[1:] if argv is None else argv)
    print(f"{'design':<50}{'gamma':>10}{'thesis':>10}{'compile':>10}{'solve':>10}{'total':>10}")
    print(f"{'':<50}{'':>10}{'':>10}{'s':>10}{'s':>10}{'s':>10}")
    solvers = ("sdpa", "clarabel") if sdpa_installed() else ("clarabel",)
    for solver in solvers:
        _chapter_3_2(solver, quick)
    _chapter_3_3()
    _chapter_4()
    for solver in solvers:
        _chapter_5(solver)
    _row(
        "Theorem 6.1 (printed tyre rows)",
        lambda: sliding_mode_design(HalfCar(), T.RANGES_6_4, **chapter6.PRINTED_ROWS),
        T.GAMMA_6_4,
    )
    _sampled_analysis(quick)
    return 0


def _chapter_3_2(solver: str, quick: bool) -> None:
    """Theorem 3.2 for m = 1..4 (quick: m = 1) and on both polytopes (not quick)."""
    dp = dict(chapter3.DP, solver=solver)
    for m in (1,) if quick else (1, 2, 3, 4):
        _row(
            f"Theorem 3.2, m = {m} ({solver})",
            lambda m=m: delay_partitioned_state_feedback(HalfCar(), partitions=m, **dp),
            T.GAMMA_3_2[f"m{m}"],
        )
    if quick:
        return
    for (f, r), key in (((4, 4.5), "polytope_4"), ((8, 9), "polytope_8")):
        _row(
            f"Theorem 3.2, polytope +-{f}/{r} kg ({solver})",
            lambda f=f, r=r: delay_partitioned_state_feedback(
                HalfCar(),
                mass_ranges={"m_uf": (40 - f, 40 + f), "m_ur": (45 - r, 45 + r)},
                **dp,
            ),
            T.GAMMA_3_2[key],
        )


def _chapter_5(solver: str) -> None:
    """Corollary 5.2, Theorem 5.2 (J_a = 0.8) and Theorem 5.1 on the printed reliable gains."""
    kw = dict(chapter5.DESIGN, solver=solver)
    fault = dict(fault=chapter5.FAULT, fault_ratio=0.8)
    car, ranges = QuarterCar(), T.RANGES_5_5
    _row(
        f"Corollary 5.2 ({solver})",
        lambda: fuzzy_state_feedback(car, ranges, **kw),
        T.GAMMA_5_29,
    )
    _row(
        f"Theorem 5.2, J_a = 0.8 ({solver})",
        lambda: fuzzy_state_feedback(car, ranges, **fault, **kw),
        T.GAMMA_5_32,
    )
    _row(
        f"Theorem 5.1, printed (5.32), J_a = 0.8 ({solver})",
        lambda: analyze_fuzzy_state_feedback(car, T.K_5_32, ranges, **fault, **kw),
        T.GAMMA_5_32,
    )


def _chapter_3_3() -> None:
    """Corollary 3.2 and the Table 3.1 sweep of Theorem 3.4."""
    OF, OF_DELAYED = chapter3.OF, chapter3.OF_DELAYED
    _row("Corollary 3.2", lambda: output_feedback(QuarterCar(), **OF), T.GAMMA_3_77)
    sweep = 0.0
    for d_bar, ref in T.TABLE_3_1.items():
        sweep += _row(
            f"Table 3.1, d_bar = {d_bar * 1e3:g} ms",
            lambda d_bar=d_bar: output_feedback(QuarterCar(), delay_max=d_bar, **OF_DELAYED),
            ref,
        )
    print(f"{'Table 3.1 sweep':<50}{'':>50}{sweep:>0.2f}")


def _chapter_4() -> None:
    """Corollary 4.2, Theorem 4.2 for both mode sets, and the Tables 4.1 and 4.2 sweeps."""
    q = chapter4.LIMITS
    _row("Corollary 4.2", lambda: state_feedback(QuarterCar(), **q), T.GAMMA_4_33)
    for name, modes, ref in (
        ("Theorem 4.2, modes I-III", T.MODES_4_35, T.GAMMA_4_35),
        ("Theorem 4.2, normal/partial/outage", T.MODES_4_38, T.GAMMA_4_38),
    ):
        _row(
            name,
            lambda modes=modes: fault_tolerant_state_feedback(
                QuarterCar(), generator=T.GENERATOR_4_4, modes=modes, **q
            ),
            ref,
        )
    sweep = 0.0
    for k, ref in T.TABLE_4_1.items():
        sweep += _row(
            f"Table 4.1, {k} Xi",
            lambda k=k: fault_tolerant_state_feedback(
                QuarterCar(), generator=k * T.GENERATOR_4_4, modes=T.MODES_4_38, **q
            ),
            ref,
        )
    print(f"{'Table 4.1 sweep':<50}{'':>50}{sweep:>0.2f}")
    sweep = 0.0
    for lo, ref in T.TABLE_4_2.items():
        sweep += _row(
            f"Table 4.2, m_lo = {lo}",
            lambda lo=lo: fault_tolerant_state_feedback(
                QuarterCar(), generator=T.GENERATOR_4_4, modes=((1, 1), (lo, 1), (0, 0)), **q
            ),
            ref,
        )
    print(f"{'Table 4.2 sweep':<50}{'':>50}{sweep:>0.2f}")


def _sampled_analysis(quick: bool) -> None:
    """Corollary 4.1 of a fixed gain over sampled masses: ms per sample of each backend, the
    ratio against the cvxpy loop that reuses one compiled DPP problem, and the per-sample
    analyze_state_feedback call (the thesis form, compiled every time)."""
    from .synthesis.samples import certified_bound_samples, native_available

    cases = (
        (
            "quarter car, gain (4.33)",
            QuarterCar(),
            {"m_s": (200, 360), "m_u": (35, 45)},
            T.K_4_33,
            1500.0,
            40 if quick else 200,
        ),
        (
            "half car, Corollary 4.2 gain",
            HalfCar(),
            {"m_s": (600, 760), "m_uf": (36, 44), "m_ur": (40.5, 49.5)},
            None,
            2000.0,
            10 if quick else 50,
        ),
    )
    print(f"\n{'Corollary 4.1 over sampled masses':<64}{'ms/sample':>12}{'x cvxpy DPP':>14}")
    for name, car, masses, K, u_max, count in cases:
        if K is None:
            K = state_feedback(car, u_max=u_max, stroke_limit=0.08).K
        plants = sampled_plants(car, masses, count, seed=1)
        runs = [("cvxpy DPP", dict(backend="cvxpy"))]
        if native_available():
            runs += [
                (f"native, {t} thread{'s' * (t > 1)}", dict(backend="native", threads=t))
                for t in (1, 2)
            ]
        per = {}
        for label, options in runs:
            out = certified_bound_samples(plants, K, u_max=u_max, **options)
            per[label] = out.solve_time / count
            if label == "cvxpy DPP":
                per["  of which Clarabel's own solve"] = out.solver_time / count
        calls = max(count // 10, 3)
        start = time.perf_counter()
        for p in plants[:calls]:
            analyze_state_feedback(p, K, u_max=u_max)
        per["analyze_state_feedback (compiled per call)"] = (time.perf_counter() - start) / calls
        for label, t in per.items():
            ratio = per["cvxpy DPP"] / t
            print(f"{name + ': ' + label:<64}{t * 1e3:>12.3f}{ratio:>14.2f}")


if __name__ == "__main__":
    raise SystemExit(main())
