"""Chapter 4: fault-tolerant H-infinity control of the quarter car under Markov actuator faults
(Section 4.4): the standard design (Corollary 4.2), the fault-tolerant designs (Theorem 4.2)
for both fault-mode sets, a sampled mode path, bump responses under thrust loss, Tables 4.1
and 4.2, and a Monte Carlo over random roads and Markov fault paths beyond the thesis."""

from __future__ import annotations

import time

import numpy as np

from .. import thesis as T
from ..analysis import lqr_baseline
from ..controllers import ModeFeedback, Passive, StateFeedback
from ..errors import SynthesisError
from ..faults import MarkovFaults
from ..models import QuarterCar
from ..roads import Bump, RandomRoad, thesis_grade
from ..sim import simulate
from ..synthesis import (
    analyze_fault_tolerant_state_feedback,
    analyze_state_feedback,
    certified_bound_samples,
    fault_tolerant_state_feedback,
    state_feedback,
)
from ..uncertainty import sampled_plants
from .base import (
    RMS_UNITS,
    TOLERANCE,
    ChapterResult,
    Figure,
    Panel,
    Series,
    Table,
    gamma_of,
    monte_carlo,
    response_panels,
    response_summary,
)
from .store import designed, designed_all

LIMITS = dict(u_max=1500.0, stroke_limit=0.08)
JUMP = dict(with_norm=False)  # no single delay-free norm for a Markov jump design
"""Section 4.4: u_max = 1500 N, z_max = 0.08 m."""
BUMP = Bump(0.06, 5.0, 30.0)
"""Section 4.4's bump: 6 cm high, 5 m long, at 30 km/h."""


def _bump_runs(controllers: dict, duration: float, faults=None) -> dict:
    """{label: SimulationResult} on the Section 4.4 bump; ``faults`` per label or shared."""
    out = {}
    for label, ctrl in controllers.items():
        f = faults.get(label) if isinstance(faults, dict) else faults
        out[label] = simulate(
            QuarterCar(), ctrl, BUMP, duration, stroke_limit=LIMITS["stroke_limit"], faults=f
        )
    return out


def _percentiles(values) -> dict:
    v = np.asarray(values, float)
    return {
        "mean": float(np.mean(v)),
        "p5": float(np.percentile(v, 5)),
        "p95": float(np.percentile(v, 95)),
    }


def run(quick: bool = False, seed: int = 2026) -> ChapterResult:
    """Section 4.4: the designs and gammas, Tables 4.1 and 4.2, the bump figures under
    faults, and Monte Carlo tables over roads, fault paths and masses.

    Parameters
    ----------
    quick : bool
        Fewer and shorter Monte Carlo runs.
    seed : int
        The seed of the random roads and the fault paths.

    Returns
    -------
    ChapterResult
    """
    start = time.perf_counter()
    res = ChapterResult(
        "4",
        "Fault-tolerant H-infinity control under Markov actuator faults",
        doc="Chapter 4: notes (values in the generated section)",
    )
    car = QuarterCar()
    standard, faulty, outage = _designs(res, car)
    _tables_4_1_and_4_2(res, car)
    lqr = StateFeedback(lqr_baseline(car.state_space(LIMITS["stroke_limit"]), LIMITS["u_max"]))
    summary = _bump_figures(res, standard, faulty, outage, lqr, seed)
    res.tables.append(
        response_summary(
            "table_4_bump",
            "Bump responses (Figs 4.1, 4.3-4.7): peaks, RMS and W_k",
            summary,
            LIMITS["u_max"],
        )
    )
    res.tables.append(_monte_carlo(standard, faulty, lqr, quick, seed))
    res.tables.append(_mass_uncertainty(standard, lqr, quick, seed))
    res.notes.append(
        "Tables 4.1 and 4.2 and the designs come from the library's own LMI solves "
        "(docs/reproduction.md, Chapter 4); the thesis's printed gamma values are slightly "
        "loose bounds, so ours lie 0.1-2.3 % below them."
    )
    res.seconds = time.perf_counter() - start
    return res


def _designs(res: ChapterResult, car) -> tuple:
    """The standard (Corollary 4.2) and the two fault-tolerant (Theorem 4.2) designs, and
    the analyses of the printed gains, their gammas into ``res``: (standard, faulty, outage)."""
    markov = dict(generator=T.GENERATOR_4_4, **LIMITS)
    ftsf, analyze = fault_tolerant_state_feedback, analyze_fault_tolerant_state_feedback
    standard, faulty, outage, *printed = designed_all(
        [
            (state_feedback, (car,), LIMITS),
            (ftsf, (car,), dict(modes=T.MODES_4_35, **markov)),
            (ftsf, (car,), dict(modes=T.MODES_4_38, **markov)),
            (analyze_state_feedback, (car, T.K_4_33), LIMITS),
            (analyze, (car, T.K_4_35), dict(modes=T.MODES_4_35, **markov)),
            (analyze, (car, T.K_4_38), dict(modes=T.MODES_4_38, **markov)),
        ]
    )
    res.gammas += [
        gamma_of("Corollary 4.2 (4.33), standard K_s", T.GAMMA_4_33, standard),
        gamma_of("Theorem 4.2 (4.35)-(4.37), faulty modes I-III", T.GAMMA_4_35, faulty, **JUMP),
        gamma_of("Theorem 4.2 (4.38)-(4.40), normal/partial/outage", T.GAMMA_4_38, outage, **JUMP),
        gamma_of("Corollary 4.1 on the printed K_s (4.33)", T.GAMMA_4_33, printed[0]),
        gamma_of("Theorem 4.1 on the printed (4.35)-(4.37)", T.GAMMA_4_35, printed[1], **JUMP),
        gamma_of("Theorem 4.1 on the printed (4.38)-(4.40)", T.GAMMA_4_38, printed[2], **JUMP),
    ]
    return standard, faulty, outage


def _tables_4_1_and_4_2(res: ChapterResult, car) -> None:
    """Tables 4.1 and 4.2 into ``res``: gamma_min against the generator's scale and against
    faulty model II's lower bound, each point's gamma beside the thesis's."""
    rows, ftsf = [], fault_tolerant_state_feedback
    designs = designed_all(
        [
            (ftsf, (car,), dict(generator=k * T.GENERATOR_4_4, modes=T.MODES_4_38, **LIMITS))
            for k in T.TABLE_4_1
        ]
    )
    for (k, ref), d in zip(T.TABLE_4_1.items(), designs):
        res.gammas.append(gamma_of(f"Table 4.1, {k} Xi", ref, d, **JUMP))
        rows.append(_gamma_row({"generator": f"{k} Xi"}, ref, d))
    res.tables.append(
        Table(
            "table_4_1",
            "Table 4.1: gamma_min for scaled transition rates",
            _COLUMNS_T,
            rows,
            tolerance=TOLERANCE,
        )
    )
    rows, markov = [], dict(generator=T.GENERATOR_4_4, **LIMITS)
    designs = designed_all(
        [(ftsf, (car,), dict(modes=((1, 1), (lo, 1), (0, 0)), **markov)) for lo in T.TABLE_4_2]
    )
    for (lo, ref), d in zip(T.TABLE_4_2.items(), designs):
        res.gammas.append(gamma_of(f"Table 4.2, lower bound {lo}", ref, d, **JUMP))
        rows.append(_gamma_row({"faulty model II lower bound": lo}, ref, d))
    res.tables.append(
        Table(
            "table_4_2",
            "Table 4.2: gamma_min for faulty model II's lower bound",
            ["faulty model II lower bound", *_COLUMNS_T[1:]],
            rows,
            tolerance=TOLERANCE,
        )
    )


BUMP_DURATION = 2.5
"""The length of Section 4.4's bump runs, s."""


def _bump_figures(res, standard, faulty, outage, lqr, seed: int) -> dict:
    """Figs 4.1-4.7 into ``res``: bump responses healthy and under thrust losses and Markov
    faults, and a sampled mode path; returns every run by label, for the summary table."""
    u_max, passive, ks = LIMITS["u_max"], Passive(), StateFeedback(standard.K)
    runs = _bump_runs({"passive": passive, "standard K_s": ks, "LQR baseline": lqr}, BUMP_DURATION)
    summary = {f"Fig. 4.1, {label}": run for label, run in runs.items()}
    res.figures.append(
        Figure(
            "fig_4_1",
            "Fig. 4.1: bump responses, passive, standard K_s and an LQR baseline",
            response_panels(runs, u_max),
        )
    )
    res.figures.append(_mode_path_figure(seed))
    for number, loss in zip((3, 4, 5, 6), (0.3, 0.4, 0.5, 0.6)):
        m_a = 1.0 - loss
        constant = MarkovFaults(T.GENERATOR_4_4, ((m_a, m_a),) * 3, initial_mode=0, seed=seed)
        runs = _bump_runs(
            {"passive": passive, "standard K_s": ks, "fault-tolerant K_ai": ModeFeedback(faulty.K)},
            BUMP_DURATION,
            faults={"standard K_s": MarkovFaults.fixed(m_a), "fault-tolerant K_ai": constant},
        )
        res.figures.append(
            Figure(
                f"fig_4_{number}",
                f"Fig. 4.{number}: bump responses with {int(loss * 100)} % thrust loss",
                response_panels(runs, u_max),
            )
        )
        summary.update({f"Fig. 4.{number}, {label}": run for label, run in runs.items()})
    chain_b = MarkovFaults(
        T.GENERATOR_4_4, T.MODES_4_38, initial_mode=0, seed=seed, effectiveness="uniform"
    )
    runs = _bump_runs(
        {"passive": passive, "fault-tolerant K_ai (4.38)-(4.40)": ModeFeedback(outage.K)},
        BUMP_DURATION,
        faults={"fault-tolerant K_ai (4.38)-(4.40)": chain_b},
    )
    res.figures.append(
        Figure(
            "fig_4_7",
            "Fig. 4.7: bump responses under normal/partial/outage Markov faults",
            response_panels(runs, u_max),
            note=f"mode path seed {seed}, effectiveness uniform within each sojourn's bounds",
        )
    )
    summary.update({f"Fig. 4.7, {label}": run for label, run in runs.items()})
    return summary


def _mode_path_figure(seed: int) -> Figure:
    """Fig. 4.2: a Markov mode path of the Section 4.4 generator from r_0 = 1."""
    chain = MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, initial_mode=0, seed=seed)
    times, modes = chain.sample_path(10.0)
    t = np.append(times, 10.0)
    r = np.append(modes, modes[-1]) + 1
    return Figure(
        "fig_4_2",
        f"Fig. 4.2: a Markov mode path from r_0 = 1 (Section 4.4 generator, seed {seed})",
        [Panel("mode r_t", [Series("r_t", t, r, style="step")])],
    )


_COLUMNS_T = ["generator", "thesis", "ours", "rel_diff", "verified"]


def _gamma_row(key: dict, thesis: float, d) -> dict:
    return {
        **key,
        "thesis": thesis,
        "ours": round(d.gamma, 4),
        "rel_diff": round((d.gamma - thesis) / thesis, 5),
        "verified": d.verified,
    }


MASS_SPREAD = {"m_s": 0.2, "m_u": 0.1}
"""Beyond the thesis: relative spread of the masses the nominal gains are checked over."""


def _mass_uncertainty(standard, lqr, quick: bool, seed: int) -> Table:
    """The bound Corollary 4.1 certifies for each nominal gain when the sprung and unsprung
    masses are drawn uniformly in +-20 % and +-10 % of their nominal values (the thesis
    designs Chapter 4's gains for the nominal car only): quantiles over the samples, and the
    share of samples for which the gain can be certified at all."""
    car = QuarterCar()
    count = 16 if quick else 200
    intervals = {
        name: (car.params[name] * (1 - r), car.params[name] * (1 + r))
        for name, r in MASS_SPREAD.items()
    }
    plants = sampled_plants(car, intervals, count, seed, stroke_limit=LIMITS["stroke_limit"])
    rows = []
    for label, K in (
        ("standard K_s (ours, Corollary 4.2)", standard.K),
        ("printed K_s (4.33)", T.K_4_33),
        ("LQR baseline", lqr.K),
    ):
        try:
            nominal = designed(analyze_state_feedback, car, K, **LIMITS).gamma
        except SynthesisError:  # a gain the nominal car cannot certify: NaN, not a failure
            nominal = np.nan
        out = certified_bound_samples(plants, K, u_max=LIMITS["u_max"])
        g = out.gamma[out.certified]
        q = np.percentile(g, [0, 5, 50, 95, 100]) if g.size else [np.nan] * 5
        rows.append(
            {
                "gain": label,
                "gamma_nominal": round(nominal, 4),
                **{
                    f"gamma_{k}": round(float(v), 4)
                    for k, v in zip(("min", "p5", "median", "p95", "max"), q, strict=True)
                },
                "certified": f"{int(out.certified.sum())}/{count}",
                "backend": out.backend,
            }
        )
    spread = ", ".join(f"{k} +-{r:.0%}" for k, r in MASS_SPREAD.items())
    return Table(
        "table_4_mass",
        f"Beyond the thesis: gamma certified by Corollary 4.1 over sampled masses ({spread})",
        [
            "gain",
            "gamma_nominal",
            "gamma_min",
            "gamma_p5",
            "gamma_median",
            "gamma_p95",
            "gamma_max",
            "certified",
            "backend",
        ],
        rows,
        note=(
            f"{count} quarter cars with m_s, m_u drawn uniformly (seed {seed}), |u| <= 1500 N, "
            "z_max = 0.08 m; each sample's bound solved and verified "
            "(synthesis.certified_bound_samples)."
        ),
    )


MC_COLUMNS = [
    "case",
    *(f"{w}rms_acc_{k}" for w in ("", "wk_") for k in ("mean", "p5", "p95")),
    "max_applied_force_N",
    "runs",
    "duration_s",
]
"""The columns of the Monte Carlo table (table_4_mc)."""
MC_UNITS = {
    **dict.fromkeys(MC_COLUMNS[1:7], RMS_UNITS["acc"]),
    "max_applied_force_N": "N",
    "duration_s": "s",
}


def _monte_carlo(standard, faulty, lqr, quick: bool, seed: int) -> Table:
    """RMS body acceleration over random roads (thesis grade C, 20 m/s) and Markov fault paths
    (faulty models I-III, effectiveness uniform per sojourn): mean and 5-95 % band."""
    n = 16 if quick else 128
    duration = 20.0 if quick else 100.0
    road = RandomRoad(thesis_grade("C"), 72.0, seed=seed, convention="thesis")
    chain = MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=seed, effectiveness="uniform")
    cases = {
        "passive": (Passive(), None),
        "standard K_s, no fault": (StateFeedback(standard.K), None),
        "standard K_s, Markov faults": (StateFeedback(standard.K), chain),
        "fault-tolerant K_ai, Markov faults": (ModeFeedback(faulty.K), chain),
        "LQR baseline, no fault": (lqr, None),
        "LQR baseline, Markov faults": (lqr, chain),
    }
    rows = []
    for label, (ctrl, faults) in cases.items():
        stats = monte_carlo(
            QuarterCar(),
            ctrl,
            road,
            duration,
            n,
            seed,
            faults=faults,
            stroke_limit=LIMITS["stroke_limit"],
        )
        acc = _percentiles([r["body_acceleration"] for r in stats])
        wk = _percentiles([r["wk_body_acceleration"] for r in stats])
        rows.append(
            {
                "case": label,
                **{f"rms_acc_{k}": round(v, 5) for k, v in acc.items()},
                **{f"wk_rms_acc_{k}": round(v, 5) for k, v in wk.items()},
                "max_applied_force_N": round(max(r["peak_applied_force"] for r in stats), 1),
                "runs": n,
                "duration_s": duration,
            }
        )
    return Table(
        "table_4_mc",
        "Beyond the thesis: RMS body acceleration (m/s^2) over random roads and Markov fault paths",
        MC_COLUMNS,
        rows,
        note="thesis grade C (G_q = 64e-6 m^3, thesis sample convention), 72 km/h; faulty "
        "models I-III with effectiveness uniform per sojourn; run i seeded by batch_seed(seed, i); "
        "wk_: ISO 2631-1 W_k frequency-weighted RMS",
        units=MC_UNITS,
    )
