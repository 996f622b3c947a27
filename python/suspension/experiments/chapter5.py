"""Chapter 5: fuzzy and reliable fuzzy H-infinity control of the quarter car with time-varying
masses, an actuator delay and a partial actuator fault (Section 5.5): the designs (Corollary
5.2, Theorem 5.2), the sine-road and bump responses (Figs 5.2-5.9) and the random-road RMS
Tables 5.2-5.4, as Monte Carlo means over road seeds."""

from __future__ import annotations

import time

import numpy as np

from .. import thesis as T
from ..analysis import lqr_baseline
from ..controllers import FuzzyStateFeedback, Passive, StateFeedback
from ..delays import Sinusoidal
from ..faults import MarkovFaults
from ..models import QuarterCar, SinusoidalMass
from ..roads import Bump, RandomRoad, SineSum, thesis_grade
from ..sim import simulate
from ..synthesis import analyze_fuzzy_state_feedback, fuzzy_state_feedback
from .base import (
    LQR_LABEL,
    RMS_UNITS,
    TOLERANCE,
    ChapterResult,
    Figure,
    Panel,
    Series,
    Table,
    add_run,
    gamma_of,
    monte_carlo,
    response_summary,
)
from .store import designed_all

Z_MAX = 0.1
DELAY = Sinusoidal(5e-3, 5e-3, 20)
"""d(t) = 5 + 5 sin(t/50) ms with t in ms (docs/reproduction.md): bound 10 ms, mu = 0.1."""
FAULT = (0.1, 0.5)
"""Section 5.5's effectiveness interval m_a in [0.1, 0.5]."""
SPEED_KMH = 35.0


def varying_car() -> QuarterCar:
    """m_s(t) = 973 + 100 sin t kg, m_u(t) = 114 + 10 cos t kg (Section 5.5)."""
    return QuarterCar(m_s=SinusoidalMass(973, 100), m_u=SinusoidalMass.cosine(114, 10))


def _split_panels(runs: dict, u_max=None) -> tuple[list[Panel], list[Panel]]:
    """(a) body acceleration and (b) force; then (a) stroke and (b) tyre-load ratios."""
    first = next(iter(runs.values()))

    def panel(group, k, ylabel, limits=None):
        return Panel(
            ylabel,
            [Series(label, r.t, getattr(r, group)[:, k]) for label, r in runs.items()],
            limits=limits,
        )

    motion = [panel("z1", 0, "body acceleration (m/s^2)"), panel("u_applied", 0, "force (N)")]
    constraints = [
        panel("z2", k, name.replace("_", " "), (1.0,)) for k, name in enumerate(first.names["z2"])
    ]
    return motion, constraints


def run(quick: bool = False, seed: int = 2026) -> ChapterResult:
    """Section 5.5: the designs and gammas, the sine-road and bump figures, Tables 5.2-5.4.

    Parameters
    ----------
    quick : bool
        Shorter Monte Carlo runs.
    seed : int
        The seed of the random roads.

    Returns
    -------
    ChapterResult
    """
    start = time.perf_counter()
    res = ChapterResult(
        "5",
        "Reliable fuzzy H-infinity control with delay and actuator fault",
        doc="Chapter 5: the J_a readings (the report computes 0.667 and 0.8)",
    )
    res.gammas += _gammas(DESIGN)
    res.notes.append(
        "Section 5.5 states J_a = 0.2 for m_a in [0.1, 0.5], whose definition gives 0.667; the "
        "printed 28.6991 is what J_a = 0.8 gives (docs/reproduction.md). The simulations use "
        "the thesis's printed gains (5.29) and (5.32), as its figures and tables do, under "
        "the delay 5 + 5 sin(20 t) ms and a constant effectiveness m_a = 0.1 for the faulty "
        "runs (the value that reproduces the tables; not stated in the text)."
    )
    car = varying_car()
    fault = MarkovFaults.fixed(FAULT[0])
    controllers = {
        "fuzzy K_si (5.29)": FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5, clamp=True),
        "reliable fuzzy K_ai (5.32)": FuzzyStateFeedback(T.K_5_32, T.RANGES_5_5, clamp=True),
    }
    # the LQR baseline on the nominal masses (973 kg, 114 kg), |u| weighted against 1500 N
    lqr = StateFeedback(lqr_baseline(QuarterCar().state_space(Z_MAX), 1500.0))
    summary = _responses(res, car, controllers, lqr, fault)
    res.tables.append(
        response_summary(
            "table_5_responses",
            "Sine-road and bump responses (Figs 5.2-5.9): peaks, RMS and W_k",
            summary,
            1500.0,
        )
    )
    res.tables += _rms_tables(car, controllers, lqr, fault, quick, seed)
    res.seconds = time.perf_counter() - start
    return res


DESIGN = dict(delay_max=0.01, mu=0.1, stroke_limit=Z_MAX)
"""Section 5.5's design settings: d(t) <= 10 ms, d'(t) <= 0.1, z_max."""


def _margin_note(design) -> str:
    """What the J_a = 0.8 design's margin says: Clarabel's point at the default 1e-6 fails the
    rebuilt check (the optimum lies on the boundary), SDPA's does not (docs/reproduction.md)."""
    margin, solver = design.settings["margin"], design.settings["solver"]
    if margin > 1e-6:
        return f"{solver}, strictness margin {margin:g}: the optimum lies on the boundary"
    return f"{solver}, strictness margin {margin:g}"


def _gammas(kw: dict) -> list:
    """The designs of Section 5.5 (Corollary 5.2, Theorem 5.2 at both readings of J_a) and
    the analyses of the printed gains, each beside the thesis's gamma."""
    car, ranges, analyze = QuarterCar(), T.RANGES_5_5, analyze_fuzzy_state_feedback
    fault = dict(fault=FAULT, **kw)
    fuzzy, reliable, reliable_08, *printed = designed_all(
        [
            (fuzzy_state_feedback, (car, ranges), kw),
            (fuzzy_state_feedback, (car, ranges), fault),
            (fuzzy_state_feedback, (car, ranges), dict(fault_ratio=0.8, **fault)),
            (analyze, (car, T.K_5_29, ranges), kw),
            (analyze, (car, T.K_5_32, ranges), fault),
            (analyze, (car, T.K_5_32, ranges), dict(fault_ratio=0.8, **fault)),
        ]
    )
    printed = dict(zip(("5.29", 0.667, 0.8), printed))
    return [
        gamma_of("Corollary 5.2 (5.29), fuzzy", T.GAMMA_5_29, fuzzy),
        gamma_of(
            "Theorem 5.2, m_a in [0.1, 0.5], J_a = 0.667 (its definition)",
            T.GAMMA_5_32,
            reliable,
            "the case study prints J_a = 0.2 against its own definition (docs/reproduction.md)",
        ),
        gamma_of(
            "Theorem 5.2, J_a = 0.8 (the reading the printed value matches)",
            T.GAMMA_5_32,
            reliable_08,
            _margin_note(reliable_08),
        ),
        gamma_of(
            "Corollary 5.1 on the printed (5.29)",
            T.GAMMA_5_29,
            printed["5.29"],
            "the exact analysis form (no R - 2P bound)",
        ),
        gamma_of(
            "Theorem 5.1 on the printed (5.32), J_a = 0.667",
            T.GAMMA_5_32,
            printed[0.667],
            "the printed gains do not certify the printed gamma at this reading",
        ),
        gamma_of(
            "Theorem 5.1 on the printed (5.32), J_a = 0.8",
            T.GAMMA_5_32,
            printed[0.8],
            "the printed gains do not certify the printed gamma at this reading either",
        ),
    ]


def _responses(res: ChapterResult, car, controllers: dict, lqr, fault) -> dict:
    """Figs 5.2-5.9 into ``res``: the sine road and the bump, without and with delay and
    fault; returns {label: SimulationResult} of every run, for the summary table."""
    sine, bump = SineSum(), Bump(0.05, 6.0, SPEED_KMH)
    sim = dict(stroke_limit=Z_MAX, delay=DELAY)
    summary = {}
    for road, (fa, fb), duration in ((sine, (2, 3), 5.0), (bump, (4, 5), 3.0)):
        runs = {"passive": simulate(car, Passive(), road, duration, stroke_limit=Z_MAX)}
        runs["fuzzy K_si (5.29)"] = simulate(
            car, controllers["fuzzy K_si (5.29)"], road, duration, **sim
        )
        add_run(
            runs,
            LQR_LABEL,
            lambda r=road, d=duration: simulate(car, lqr, r, d, **sim),
            res.notes,
        )
        motion, constr = _split_panels(runs)
        name = "sine road (5.30)" if road is sine else "bump (5.31)"
        res.figures.append(Figure(f"fig_5_{fa}", f"Fig. 5.{fa}: {name}, passive and fuzzy", motion))
        res.figures.append(Figure(f"fig_5_{fb}", f"Fig. 5.{fb}: {name}, constraint ratios", constr))
        summary.update({f"Figs 5.{fa}/5.{fb}, {lab}": r for lab, r in runs.items()})
    for road, (fa, fb), duration in ((sine, (6, 7), 5.0), (bump, (8, 9), 3.0)):
        runs = {"passive": simulate(car, Passive(), road, duration, stroke_limit=Z_MAX)}
        for label, ctrl in {**controllers, LQR_LABEL: lqr}.items():
            add_run(
                runs,
                label,
                lambda c=ctrl, r=road, d=duration: simulate(car, c, r, d, faults=fault, **sim),
                res.notes,
            )
        motion, constr = _split_panels(runs)
        name = "sine road (5.30)" if road is sine else "bump (5.31)"
        res.figures.append(
            Figure(f"fig_5_{fa}", f"Fig. 5.{fa}: {name} with delay and fault m_a = 0.1", motion)
        )
        res.figures.append(
            Figure(f"fig_5_{fb}", f"Fig. 5.{fb}: {name} with delay and fault, constraints", constr)
        )
        summary.update({f"Figs 5.{fa}/5.{fb}, {lab}": r for lab, r in runs.items()})
    return summary


def _rms_tables(car, controllers, lqr, fault, quick: bool, seed: int) -> list[Table]:
    """Tables 5.2-5.4: RMS over T = 100 s (quick: 20 s), Monte Carlo over road seeds."""
    n = 8 if quick else 128
    duration = 20.0 if quick else 100.0
    cases = {
        "passive": (Passive(), None, None),
        **{k: (c, DELAY, fault) for k, c in {**controllers, LQR_LABEL: lqr}.items()},
    }
    stats = {}
    for grade in T.TABLE_5_2:
        road = RandomRoad(thesis_grade(grade), SPEED_KMH, seed=seed, convention="thesis")
        for label, (ctrl, delay, faults) in cases.items():
            runs = monte_carlo(
                car, ctrl, road, duration, n, seed, faults=faults, delay=delay, stroke_limit=Z_MAX
            )
            stats[grade, label] = {
                "acc": [r["body_acceleration"] for r in runs],
                "wk": [r["wk_body_acceleration"] for r in runs],
                "stroke": [Z_MAX * r["stroke_ratio"] for r in runs],
                "tyre": [r["tyre_load_ratio"] for r in runs],
            }
    runs = f"{n} road seeds of {duration:g} s (run i seeded by batch_seed({seed}, i))"
    return [
        _rms_table(tid, key, ref, title, stats, list(cases), runs)
        for tid, key, ref, title in RMS_TABLES
    ]


RMS_TABLES = (
    ("table_5_2", "acc", T.TABLE_5_2, "Table 5.2: RMS body acceleration (m/s^2)"),
    ("table_5_3", "stroke", T.TABLE_5_3, "Table 5.3: RMS suspension stroke (m)"),
    ("table_5_4", "tyre", T.TABLE_5_4, "Table 5.4: RMS relative dynamic tyre load"),
)
"""Tables 5.2-5.4: (id, statistic, the thesis's values by grade, title)."""


def _rms_table(tid, key, ref, title, stats: dict, labels: list, runs: str) -> Table:
    """One of Tables 5.2-5.4 from ``stats[grade, label][key]`` (the runs' RMS values): mean,
    5-95 % band and difference to the thesis of the passive, fuzzy and reliable columns."""
    rows, short = [], ["passive", "fuzzy", "reliable"]
    for grade, thesis_values in ref.items():
        row = {"grade": grade}
        for s, label, tv in zip(short, labels, thesis_values):
            v = np.asarray(stats[grade, label][key])
            row[f"{s}_thesis"] = tv
            row[f"{s}_ours"] = float(np.mean(v))
            row[f"{s}_p5"] = float(np.percentile(v, 5))
            row[f"{s}_p95"] = float(np.percentile(v, 95))
            row[f"{s}_rel_diff"] = float((np.mean(v) - tv) / tv)
            if key == "acc":
                row[f"{s}_wk"] = float(np.mean(stats[grade, label]["wk"]))
        row["lqr_ours"] = float(np.mean(stats[grade, LQR_LABEL][key]))
        rows.append(row)
    fields = ("thesis", "ours", "p5", "p95", "rel_diff") + (("wk",) if key == "acc" else ())
    columns = ["grade"] + [f"{s}_{c}" for s in short for c in fields] + ["lqr_ours"]
    return Table(
        tid,
        title,
        columns,
        rows,
        note=f"mean and 5-95 % band over {runs}; thesis sample convention of the road; "
        "varying masses; controllers under the delay and the fault m_a = 0.1"
        + ("; _wk: mean ISO 2631-1 W_k weighted RMS" if key == "acc" else "")
        + "; lqr_ours: the LQR baseline under the same delay and fault",
        units={c: RMS_UNITS["acc" if c.endswith("_wk") else key] for c in columns[1:]},
        tolerance=TOLERANCE,
        outside=RMS_OUTSIDE,
    )


RMS_OUTSIDE = (
    "the thesis simulates one random road per grade, we average many (128 in the full run): "
    "one road's RMS spreads by about 8 % (its grade E is 2.1-2.3 times its grade D, ours "
    "exactly 2: the loop is linear in the road; docs/reproduction.md, The report)"
)
"""Why values of Tables 5.2-5.4 lie beyond the tolerance."""
