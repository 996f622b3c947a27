"""Time of each thesis design, compile (cvxpy) and solve (Clarabel) apart, and of the sweeps.

    python -m suspension.synthesis.bench [--quick]

``--quick`` leaves out the largest problems (Theorem 3.2 with m = 2..4 and its polytopes).
"""

from __future__ import annotations

import sys
import time

from .. import thesis as T
from ..models import HalfCar, QuarterCar
from . import (
    delay_partitioned_state_feedback,
    fault_tolerant_state_feedback,
    fuzzy_state_feedback,
    output_feedback,
    sliding_mode_design,
    state_feedback,
)


def _row(name, make, thesis_value):
    start = time.perf_counter()
    d = make()
    wall = time.perf_counter() - start
    print(
        f"{name:<44}{d.gamma:>10.4f}{thesis_value:>10.4f}{d.compile_time:>10.2f}"
        f"{d.solve_time:>10.2f}{wall:>10.2f}  {'verified' if d.verified else 'UNVERIFIED'}"
    )
    return wall


def main(argv=None) -> int:
    quick = "--quick" in (sys.argv[1:] if argv is None else argv)
    q = dict(u_max=1500, stroke_limit=0.08)
    print(f"{'design':<44}{'gamma':>10}{'thesis':>10}{'compile':>10}{'solve':>10}{'total':>10}")
    print(f"{'':<44}{'':>10}{'':>10}{'s':>10}{'s':>10}{'s':>10}")
    dp = dict(eta_min=1e-3, eta_max=5e-3, tyre_rows="printed")
    for m in (1,) if quick else (1, 2, 3, 4):
        _row(
            f"Theorem 3.2, m = {m}",
            lambda m=m: delay_partitioned_state_feedback(HalfCar(), partitions=m, **dp),
            T.GAMMA_3_2[f"m{m}"],
        )
    if not quick:
        for (f, r), key in (((4, 4.5), "polytope_4"), ((8, 9), "polytope_8")):
            _row(
                f"Theorem 3.2, polytope +-{f}/{r} kg",
                lambda f=f, r=r: delay_partitioned_state_feedback(
                    HalfCar(), intervals={"m_uf": (40 - f, 40 + f), "m_ur": (45 - r, 45 + r)}, **dp
                ),
                T.GAMMA_3_2[key],
            )
    of = dict(u_max=2000, stroke_limit=0.035)
    _row("Corollary 3.2", lambda: output_feedback(QuarterCar(), **of), T.GAMMA_3_77)
    sweep = 0.0
    for ms, ref in T.TABLE_3_1.items():
        sweep += _row(
            f"Table 3.1, d_bar = {ms} ms",
            lambda ms=ms: output_feedback(QuarterCar(), delay_bound=ms * 1e-3, **of),
            ref,
        )
    print(f"{'Table 3.1 sweep':<44}{'':>50}{sweep:>0.2f}")
    _row("Corollary 4.2", lambda: state_feedback(QuarterCar(), **q), T.GAMMA_4_33)
    _row(
        "Theorem 4.2, modes I-III",
        lambda: fault_tolerant_state_feedback(
            QuarterCar(), generator=T.GENERATOR_4_4, modes=T.MODES_4_35, **q
        ),
        T.GAMMA_4_35,
    )
    _row(
        "Theorem 4.2, normal/partial/outage",
        lambda: fault_tolerant_state_feedback(
            QuarterCar(), generator=T.GENERATOR_4_4, modes=T.MODES_4_38, **q
        ),
        T.GAMMA_4_38,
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
    print(f"{'Table 4.1 sweep':<44}{'':>50}{sweep:>0.2f}")
    sweep = 0.0
    for lo, ref in T.TABLE_4_2.items():
        sweep += _row(
            f"Table 4.2, m_lo = {lo}",
            lambda lo=lo: fault_tolerant_state_feedback(
                QuarterCar(), generator=T.GENERATOR_4_4, modes=((1, 1), (lo, 1), (0, 0)), **q
            ),
            ref,
        )
    print(f"{'Table 4.2 sweep':<44}{'':>50}{sweep:>0.2f}")
    _row(
        "Corollary 5.2",
        lambda: fuzzy_state_feedback(
            QuarterCar(), T.RANGES_5_5, delay_bound=0.01, mu=0.1, stroke_limit=0.1
        ),
        T.GAMMA_5_29,
    )
    _row(
        "Theorem 6.1 (printed tyre rows)",
        lambda: sliding_mode_design(HalfCar(), T.RANGES_6_4, tyre_rows="printed"),
        T.GAMMA_6_4,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
