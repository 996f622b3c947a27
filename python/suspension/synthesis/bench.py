"""Time of each thesis design implemented so far, compile (cvxpy) and solve (Clarabel) apart,
and of the Chapter 4 sweeps.

    python -m suspension.synthesis.bench
"""

from __future__ import annotations

import time

from .. import thesis as T
from ..models import HalfCar, QuarterCar
from . import fault_tolerant_state_feedback, sliding_mode_design, state_feedback


def _row(name, make, thesis_value):
    start = time.perf_counter()
    d = make()
    wall = time.perf_counter() - start
    print(
        f"{name:<44}{d.gamma:>10.4f}{thesis_value:>10.4f}{d.compile_time:>10.2f}"
        f"{d.solve_time:>10.2f}{wall:>10.2f}  {'verified' if d.verified else 'UNVERIFIED'}"
    )
    return wall


def main() -> int:
    q = dict(u_max=1500, stroke_limit=0.08)
    print(f"{'design':<44}{'gamma':>10}{'thesis':>10}{'compile':>10}{'solve':>10}{'total':>10}")
    print(f"{'':<44}{'':>10}{'':>10}{'s':>10}{'s':>10}{'s':>10}")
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
        "Theorem 6.1 (printed tyre rows)",
        lambda: sliding_mode_design(HalfCar(), T.RANGES_6_4, tyre_rows="printed"),
        T.GAMMA_6_4,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
