"""Chapter 3: delay-partitioned robust state feedback of the half car (Section 3.2.3) and
dynamic output feedback of the quarter car with and without an actuator delay (Section 3.3.3).

3.2: gamma for m = 1..4 and the polytopes, bump responses with d(t) = 1 + 4|sin t| ms
(Figs 3.1-3.10). 3.3: controller I (Corollary 3.2) and II (Theorem 3.4), Table 3.1, the exact
delayed frequency responses (Figs 3.11-3.13), bump responses under delays of 1-20 ms (Figs
3.14-3.21), the body-acceleration PSD (Fig. 3.22), random responses (Figs 3.23-3.26) and the
RMS Tables 3.2-3.4, computed exactly from the delayed frequency response for the thesis's
white-noise road (the controllers' fastest poles, near -5e4 rad/s, would need a 20 us step for
a 100 s simulation)."""

from __future__ import annotations

import time

import numpy as np

from .. import thesis as T
from ..analysis import (
    delayed_closed_loop,
    delayed_loop_is_stable,
    frequency_response,
    iso2631_wk,
    lqr_baseline,
)
from ..controllers import Passive, StateFeedback
from ..delays import Constant, Sinusoidal
from ..models import HalfCar, QuarterCar
from ..roads import Bump, RandomRoad, thesis_grade
from ..sim import simulate
from ..synthesis import (
    analyze_delay_partitioned_state_feedback,
    delay_partitioned_state_feedback,
    output_feedback,
)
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

DELAY_3_2 = Sinusoidal(1e-3, 4e-3, 1, absolute=True)
"""Section 3.2.3: d(t) = 1 + 4 ``|sin t|`` ms, in [eta_m, eta_M] = [1, 5] ms."""
BUMP_3_2 = Bump(0.1, 2.0, 10.0)
OF = dict(C=T.MEASUREMENT_3_77, u_max=2000.0, stroke_limit=0.035)
"""Section 3.3.3's measurement y = [1 1 1 0] x and limits: |u| <= 2000 N, |z_s - z_u| <= 35 mm."""
TABLE_3_1_S_BOUND = 1e5
"""S <= 1e5 I (scaled units) for Theorem 3.4's designs (Table 3.1, controller II): at the
default 1e4 the bound binds at the steep 25 ms end (+5.3 % on the thesis); 1e5 is the first
decade at which every point of the table lies within 3 % (docs/reproduction.md)."""
OF_DELAYED = {**OF, "s_bound": TABLE_3_1_S_BOUND}
"""Theorem 3.4's settings: Section 3.3.3's limits and :data:`TABLE_3_1_S_BOUND`."""
_S_BOUND = f"{TABLE_3_1_S_BOUND:.0e}".replace("e+0", "e")  # '1e5', as the docs write it
BUMP_3_3 = Bump(0.06, 5.0, 25.0)
SPEED_3_3 = 25.0
N0 = 0.1


def run(quick: bool = False, seed: int = 2026) -> ChapterResult:
    start = time.perf_counter()
    res = ChapterResult(
        "3",
        "Robust H-infinity control with actuator delay: state and output feedback",
        doc="Chapter 3: sensitivities beyond the report (`tests/test_synthesis.py`)",
    )
    _section_3_2(res, quick)
    _section_3_3(res, quick, seed)
    res.seconds = time.perf_counter() - start
    return res


# ---------------------------------------------------------------------------- Section 3.2


DP = dict(delay_min=1e-3, delay_max=5e-3, tyre_rows="printed")
"""Section 3.2's design settings: 1 ms <= d(t) <= 5 ms, the printed tyre rows of (2.17)."""


def _section_3_2(res: ChapterResult, quick: bool) -> None:
    """Section 3.2 into ``res``: Theorem 3.2's gammas and the half car's bump figures."""
    gains = _partition_gains(res, quick)
    polytope_gains = _polytope_gains(res, quick)
    summary = _nominal_figures(res, gains)
    for (f, r), first in (((4, 4.5), 5), ((8, 9), 8)):
        runs = {}
        for sf in (1, -1):
            car = HalfCar(m_uf=40 + sf * f, m_ur=45 + sf * r)
            tag = f"m_uf {40 + sf * f:g}, m_ur {45 + sf * r:g}"
            runs[f"passive, {tag}"] = simulate(car, Passive(), BUMP_3_2, 3.0, tyre_rows="printed")
            runs[f"K, {tag}"] = simulate(
                car,
                StateFeedback(polytope_gains[f]),
                BUMP_3_2,
                3.0,
                delay=DELAY_3_2,
                tyre_rows="printed",
            )
        _three_figures(res, runs, (first, first + 1, first + 2), f"polytope +-{f} / +-{r} kg")
        figs = f"Figs 3.{first}-3.{first + 2}"
        summary.update({f"{figs}, {label}": run for label, run in runs.items()})
    res.tables.append(
        response_summary(
            "table_3_bump_half_car",
            "Section 3.2 bump responses (Figs 3.2-3.10): peaks, RMS and W_k",
            summary,
            2000.0,
        )
    )


def _partition_gains(res: ChapterResult, quick: bool) -> dict:
    """Theorem 3.2 for m = 1..4 partitions (quick: m = 1) and Theorem 3.1 on the printed
    (3.37), their gammas into ``res``; returns our gains by label."""
    gains, partitions = {}, (1,) if quick else (1, 2, 3, 4)
    *designs, printed = designed_all(
        [
            (delay_partitioned_state_feedback, (HalfCar(),), dict(partitions=m, **DP))
            for m in partitions
        ]
        + [(analyze_delay_partitioned_state_feedback, (HalfCar(), T.K_3_37), DP)]
    )
    for m, d in zip(partitions, designs):
        res.gammas.append(
            gamma_of(
                f"Theorem 3.2, m = {m} (3.{36 + m})",
                T.GAMMA_3_2[f"m{m}"],
                d,
                "printed tyre rows k_s/F, as the thesis computed",
            )
        )
        gains[f"K_m{m} (ours)"] = d.K
    res.gammas.append(
        gamma_of(
            "Theorem 3.1 on the printed K_m1 (3.37)",
            T.GAMMA_3_2["m1"],
            printed,
            "the exact analysis form (no S - 2P bound), so below the synthesis optimum",
        )
    )
    return gains


def _polytope_gains(res: ChapterResult, quick: bool) -> dict:
    """Theorem 3.2 on the two unsprung-mass polytopes, their gammas into ``res`` (quick: the
    thesis's printed gains (3.42)/(3.43) instead); returns the gain by the front half-width."""
    if quick:
        res.notes.append(
            "Quick mode: Theorem 3.2 is solved for m = 1 only and the polytope figures use the "
            "thesis's printed gains (3.42)/(3.43); the full run solves m = 1..4 and both polytopes."
        )
        return {4: T.K_3_42, 8: T.K_3_43}
    polytope_gains, polytopes = {}, (((4, 4.5), "polytope_4"), ((8, 9), "polytope_8"))
    ranges = [{"m_uf": (40 - f, 40 + f), "m_ur": (45 - r, 45 + r)} for (f, r), _ in polytopes]
    designs = designed_all(
        [
            (delay_partitioned_state_feedback, (HalfCar(),), dict(mass_ranges=m, **DP))
            for m in ranges
        ]
    )
    for ((f, r), key), d in zip(polytopes, designs):
        res.gammas.append(
            gamma_of(
                f"Theorem 3.2, polytope +-{f} / +-{r} kg",
                T.GAMMA_3_2[key],
                d,
                "one S (so one set of Y_j, M_j) for all vertices: a restriction, about 0.02 %",
            )
        )
        polytope_gains[f] = d.K
    return polytope_gains


def _nominal_figures(res: ChapterResult, gains: dict) -> dict:
    """Figs 3.1-3.4 into ``res``: the bump's ground velocities and the nominal half car's
    responses under our gains and an LQR baseline; returns the runs by label."""
    passive = simulate(HalfCar(), Passive(), BUMP_3_2, 3.0)
    wheels = [Series(n, passive.t, passive.w[:, k]) for k, n in enumerate(("front", "rear"))]
    res.figures.append(
        Figure(
            "fig_3_1",
            "Fig. 3.1: bump inputs from the ground (front, and rear a wheelbase later)",
            [Panel("ground velocity (m/s)", wheels)],
        )
    )
    runs = {"passive": passive}
    for label, K in gains.items():
        runs[label] = simulate(
            HalfCar(), StateFeedback(K), BUMP_3_2, 3.0, delay=DELAY_3_2, tyre_rows="printed"
        )
    lqr = StateFeedback(lqr_baseline(HalfCar().state_space(0.08, tyre_rows="printed"), 2000.0))
    add_run(
        runs,
        LQR_LABEL,
        lambda: simulate(HalfCar(), lqr, BUMP_3_2, 3.0, delay=DELAY_3_2, tyre_rows="printed"),
        res.notes,
    )
    _three_figures(res, runs, (2, 3, 4), "nominal half car, d(t) = 1 + 4|sin t| ms")
    return {f"Figs 3.2-3.4, {label}": run for label, run in runs.items()}


def _three_figures(res, runs, numbers, where) -> None:
    first = next(iter(runs.values()))

    def panels(group, idx, unit=""):
        return [
            Panel(
                first.names[group][k].replace("_", " ") + unit,
                [Series(label, r.t, getattr(r, group)[:, k]) for label, r in runs.items()],
                limits=(1.0,) if group == "z2" else None,
            )
            for k in idx
        ]

    titles = (
        "heave and pitch accelerations",
        "front and rear suspension stroke ratios",
        "tyre load ratios",
    )
    contents = (panels("z1", (0, 1), " (m/s^2)"), panels("z2", (0, 1)), panels("z2", (2, 3)))
    for n, title, p in zip(numbers, titles, contents):
        res.figures.append(
            Figure(f"fig_3_{n}", f"Fig. 3.{n}: bump responses, {title} ({where})", p)
        )


# ---------------------------------------------------------------------------- Section 3.3


def _thesis_input_psd(g_q: float, f: np.ndarray, dt: float = 1e-3) -> np.ndarray:
    """One-sided PSD (per Hz) of the thesis's ground velocity: a normal sample of standard
    deviation 2 pi n0 sqrt(G_q V) held over each dt (RandomRoad(convention='thesis'))."""
    v = SPEED_3_3 / 3.6
    sigma = 2 * np.pi * N0 * np.sqrt(g_q * v)
    return 2 * sigma**2 * dt * np.sinc(f * dt) ** 2


def _rms_exact(ss, controller, delay, g_q) -> dict:
    """Expected RMS of the body acceleration, stroke (m) and tyre-load ratio on the thesis's
    white-noise road, from the exact delayed frequency response."""
    f = np.concatenate([np.linspace(1e-3, 30, 6000), np.linspace(30, 500, 4000)[1:]])
    w = 2 * np.pi * f
    s_in = _thesis_input_psd(g_q, f)
    z1 = np.abs(frequency_response(ss, controller, w, delay)[:, 0, 0]) ** 2
    z2 = np.abs(frequency_response(ss, controller, w, delay, ss.C2)[:, :, 0]) ** 2
    out = {"acc": np.sqrt(np.trapezoid(z1 * s_in, f))}
    out["wk"] = np.sqrt(np.trapezoid(iso2631_wk(f) ** 2 * z1 * s_in, f))  # ISO 2631-1 W_k
    out["stroke"] = OF["stroke_limit"] * np.sqrt(np.trapezoid(z2[:, 0] * s_in, f))
    out["tyre"] = np.sqrt(np.trapezoid(z2[:, 1] * s_in, f))
    return out


def _fine_step(ss, controller) -> dict:
    """simulate()'s dt and record_every for the loop: an RK4 step safe for its fastest pole,
    the output recorded every 1 ms."""
    a0, ad, *_ = delayed_closed_loop(ss, controller)
    fastest = np.max(np.abs(np.linalg.eigvals(a0 + ad)))
    dt = next((h for h in (1e-3, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6) if fastest * h < 1.0), 2e-6)
    return {"dt": dt, "record_every": max(1, round(1e-3 / dt))}


def _monte_carlo_table(car, ss, columns, stable, exact, quick, seed) -> Table:
    """Beside Tables 3.2-3.4: the spread (mean, 5-95 %) of the RMS over T = 100 s on 100
    roads (quick: 8 of 10 s) under the 20 ms delay, and the exact expectation. Every loop
    is linear (no force clipping) and the thesis's road at grade g is sqrt(G_q) times one
    normal sequence per seed, so each output scales exactly with sqrt(G_q): a stiff loop
    (controller I needs a 20 us step) is simulated on grade B only and scaled; the others
    are simulated on every grade, which checks the scaling."""
    n, duration = (8, 10.0) if quick else (100, 100.0)
    keys = {"acc": "body_acceleration", "stroke": "stroke_ratio", "tyre": "tyre_load_ratio"}
    scale = {"acc": 1.0, "stroke": OF["stroke_limit"], "tyre": 1.0}
    rows = []
    for label, c in columns.items():
        if not stable[label]:
            continue
        step = _fine_step(ss, c)
        simulated = {}
        for g in "BCDE" if step["dt"] >= 1e-3 else "B":
            road = RandomRoad(thesis_grade(g), SPEED_3_3, seed=seed, convention="thesis")
            simulated[g] = monte_carlo(
                car,
                c,
                road,
                duration,
                n,
                seed,
                **step,
                delay=Constant(0.02),
                stroke_limit=OF["stroke_limit"],
            )
        for g in "BCDE":
            if g in simulated:
                runs, k, how = simulated[g], 1.0, "simulated"
            else:
                runs, how = simulated["B"], "grade B scaled by sqrt(G_q / G_q,B)"
                k = float(np.sqrt(thesis_grade(g) / thesis_grade("B")))
            row = {"grade": g, "case": label, "runs": n, "T_s": duration, "how": how}
            for key, name in keys.items():
                v = k * scale[key] * np.array([r[name] for r in runs])
                row[f"{key}_mean"] = float(np.mean(v))
                row[f"{key}_p5"] = float(np.percentile(v, 5))
                row[f"{key}_p95"] = float(np.percentile(v, 95))
                row[f"{key}_exact"] = float(exact[g, label][key])
            row["wk_mean"] = k * float(np.mean([r["wk_body_acceleration"] for r in runs]))
            rows.append(row)
    stats = [f"{key}_{s}" for key in keys for s in ("mean", "p5", "p95", "exact")]
    return Table(
        "table_3_mc",
        "Tables 3.2-3.4 as Monte Carlo: RMS over random roads, 20 ms delay",
        ["grade", "case", "runs", "T_s", *stats, "wk_mean", "how"],
        rows,
        note="acc (m/s^2), stroke (m), tyre (ratio): mean and 5-95 % band of the RMS over T, "
        "beside the exact expectation of Tables 3.2-3.4; roads seeded batch_seed(seed, i)",
        units={"T_s": "s", **{s: RMS_UNITS[s.split("_")[0]] for s in [*stats, "wk_mean"]}},
    )


def _section_3_3(res: ChapterResult, quick: bool, seed: int) -> None:
    """Section 3.3 into ``res``: Corollary 3.2 and Table 3.1, the frequency responses, the
    bump responses under constant delays, and the random-road PSD, tables and responses."""
    car = QuarterCar()
    ss = car.state_space(OF["stroke_limit"])
    one, two = _output_feedback_designs(res, car, quick)
    # unclipped, as the thesis simulates them (its figures show the force within u_max)
    controllers = {
        "controller I": one.controller(u_max=None),
        "controller II (20 ms)": two[20].controller(u_max=None),
    }
    steps = {label: _fine_step(ss, c) for label, c in controllers.items()}
    lqr = StateFeedback(lqr_baseline(ss, OF["u_max"]))
    _frequency_figures(res, ss, controllers, two)
    _delayed_bump_figures(res, car, controllers, steps, lqr)
    _psd_figure(res, ss, controllers["controller II (20 ms)"])
    columns = {**controllers, "passive": Passive(), "LQR": lqr}
    stable = {lab: delayed_loop_is_stable(ss, c, 0.02) for lab, c in columns.items()}
    nan = dict.fromkeys(("acc", "wk", "stroke", "tyre"), float("nan"))
    exact = {
        (g, lab): _rms_exact(ss, c, 0.02, thesis_grade(g)) if stable[lab] else nan
        for g in "BCDE"
        for lab, c in columns.items()
    }
    unstable = [lab for lab, ok in stable.items() if not ok]
    for what in RMS_TABLES:
        res.tables.append(_rms_table(*what, exact, list(controllers), unstable))
    res.tables.append(_monte_carlo_table(car, ss, columns, stable, exact, quick, seed))
    _random_figures(res, car, controllers, steps, quick, seed)


def _output_feedback_designs(res: ChapterResult, car, quick: bool) -> tuple:
    """Corollary 3.2 (controller I) and Theorem 3.4 at each delay bound of Table 3.1 (and,
    unless quick, at 1 ms for the frequency figures), their gammas and the table into
    ``res``: (controller I's design, {d_bar in ms: design})."""
    bounds = list(T.TABLE_3_1) + ([] if quick else [1e-3])
    one, *delayed = designed_all(
        [(output_feedback, (car,), OF)]
        + [(output_feedback, (car,), dict(delay_max=d, **OF_DELAYED)) for d in bounds]
    )
    res.gammas.append(
        gamma_of(
            "Corollary 3.2 (3.77), controller I",
            T.GAMMA_3_77,
            one,
            f"the infimum is not attained: S <= {one.settings.get('s_bound', 1e4):g} I "
            "(scaled units) bounds it",
        )
    )
    two = {round(d_bar * 1e3): d for d_bar, d in zip(bounds, delayed)}
    res.tables.append(_table_3_1(res, two))
    return one, two


def _table_3_1(res: ChapterResult, two: dict) -> Table:
    """Table 3.1 of the designs ``two`` ({d_bar in ms: design}), their gammas into ``res``."""
    rows = []
    for d_bar, ref in T.TABLE_3_1.items():
        ms = round(d_bar * 1e3)
        d = two[ms]
        note = f"theta_R = 1, mu = 0 (not stated), s_bound = {_S_BOUND}"
        if d.settings.get("margin", 0) > 1e-4:
            note += f"; the steep end: strictness margin {d.settings['margin']:g} needed"
        res.gammas.append(gamma_of(f"Table 3.1, Theorem 3.4, d_bar = {ms} ms", ref, d, note))
        rows.append(
            {
                "d_bar_ms": ms,
                "thesis": ref,
                "ours": round(d.gamma, 4),
                "rel_diff": round((d.gamma - ref) / ref, 5),
                "verified": d.verified,
                "margin": d.settings.get("margin"),
            }
        )
    return Table(
        "table_3_1",
        "Table 3.1: gamma_min of Theorem 3.4 against the delay bound",
        ["d_bar_ms", "thesis", "ours", "rel_diff", "verified", "margin"],
        rows,
        note=f"theta_R = 1, mu = 0, s_bound = {_S_BOUND}; the 25 ms point lies "
        "where gamma turns steeply upward (docs/reproduction.md)",
        units={"d_bar_ms": "ms"},
        tolerance=TOLERANCE,
        outside="the steep end: gamma turns sharply upward at 25 ms and moves with the bound "
        "on S and the strictness margin (docs/reproduction.md)",
    )


OMEGA_3_3 = np.logspace(-1, np.log10(2 * np.pi * 50), 600)
"""The frequency grid of Figs 3.11-3.13, rad/s (0.1 rad/s to 50 Hz)."""


def _bode(ss, delay: float, controllers: dict) -> Panel:
    """``|T(jw)|`` from w to z1 at a constant ``delay`` (s), passive and each controller."""
    hz = OMEGA_3_3 / (2 * np.pi)

    def gain(controller, d):
        return np.abs(frequency_response(ss, controller, OMEGA_3_3, d)[:, 0, 0])

    series = [Series("passive", hz, gain(Passive(), 0.0))]
    for label, c in controllers.items():
        series.append(Series(label, hz, gain(c, delay)))
    return Panel(
        f"|T(jw)| at d = {delay * 1e3:g} ms",
        series,
        xlabel="frequency (Hz)",
        logx=True,
        logy=True,
    )


def _frequency_figures(res: ChapterResult, ss, controllers: dict, two: dict) -> None:
    """Figs 3.11-3.13 into ``res``: frequency responses without delay, at 20 ms, and at 1, 5,
    10 and 20 ms for controller I against the design of that delay bound."""
    first = {"controller I": controllers["controller I"]}
    res.figures.append(
        Figure("fig_3_11", "Fig. 3.11: frequency responses without delay", [_bode(ss, 0.0, first)])
    )
    res.figures.append(
        Figure(
            "fig_3_12",
            "Fig. 3.12: frequency responses with a 20 ms delay",
            [_bode(ss, 0.02, controllers)],
        )
    )
    panels = []
    for ms in (1, 5, 10, 20):
        ii = two.get(ms, two[20])  # quick mode: the 20 ms design stands in for 1 ms
        label = f"controller II ({ms if ms in two else 20} ms design)"
        panels.append(_bode(ss, ms * 1e-3, {**first, label: ii.controller(u_max=None)}))
    res.figures.append(
        Figure(
            "fig_3_13", "Fig. 3.13: frequency responses with delays of 1, 5, 10 and 20 ms", panels
        )
    )


def _panel(runs: dict, group: str, i: int, unit: str = "", limits=None) -> Panel:
    """Channel ``i`` of ``group`` in every run, in one panel named after the channel."""
    first = runs["passive"]
    return Panel(
        first.names[group][i].replace("_", " ") + unit,
        [Series(lab, r.t, getattr(r, group)[:, i]) for lab, r in runs.items()],
        limits=limits,
    )


def _delayed_bump_figures(res: ChapterResult, car, controllers, steps, lqr) -> None:
    """Figs 3.14-3.21 and their summary table into ``res``: bump responses under constant
    delays of 1, 5, 10 and 20 ms."""
    summary = {}
    limit = dict(stroke_limit=OF["stroke_limit"])
    for k, ms in enumerate((1, 5, 10, 20)):
        delay = Constant(ms * 1e-3)
        runs = {"passive": simulate(car, Passive(), BUMP_3_3, 2.0, **limit)}
        add_run(
            runs,
            LQR_LABEL,
            lambda d=delay: simulate(car, lqr, BUMP_3_3, 2.0, delay=d, **limit),
            res.notes,
        )
        for label, c in controllers.items():
            runs[label] = simulate(car, c, BUMP_3_3, 2.0, **steps[label], delay=delay, **limit)
        a, b = 14 + 2 * k, 15 + 2 * k
        summary.update({f"Figs 3.{a}/3.{b} ({ms} ms), {lab}": r for lab, r in runs.items()})
        res.figures.append(
            Figure(
                f"fig_3_{a}",
                f"Fig. 3.{a}: body acceleration and stroke, delay {ms} ms",
                [_panel(runs, "z1", 0, " (m/s^2)"), _panel(runs, "z2", 0, limits=(1.0,))],
            )
        )
        res.figures.append(
            Figure(
                f"fig_3_{b}",
                f"Fig. 3.{b}: tyre load and actuator force, delay {ms} ms",
                [
                    _panel(runs, "z2", 1, limits=(1.0,)),
                    _panel(runs, "u_applied", 0, " (N)", (OF["u_max"],)),
                ],
            )
        )
    res.tables.append(
        response_summary(
            "table_3_bump_quarter_car",
            "Section 3.3 bump responses (Figs 3.14-3.21): peaks, RMS and W_k",
            summary,
            OF["u_max"],
        )
    )


def _psd_figure(res: ChapterResult, ss, controller) -> None:
    """Fig. 3.22 into ``res``: the body acceleration's PSD under ``controller`` and a 20 ms
    delay on the thesis's white-noise road of each grade."""
    f = np.logspace(-1, np.log10(50), 500)
    gain = np.abs(frequency_response(ss, controller, 2 * np.pi * f, 0.02)[:, 0, 0]) ** 2
    psd = [Series(f"grade {g}", f, gain * _thesis_input_psd(thesis_grade(g), f)) for g in "BCDE"]
    res.figures.append(
        Figure(
            "fig_3_22",
            "Fig. 3.22: PSD of the body acceleration, controller II, 20 ms delay",
            [Panel("PSD ((m/s^2)^2/Hz)", psd, xlabel="frequency (Hz)", logx=True, logy=True)],
        )
    )


RMS_TABLES = (
    ("table_3_2", "acc", T.TABLE_3_2, "Table 3.2: RMS body acceleration (m/s^2)"),
    ("table_3_3", "stroke", T.TABLE_3_3, "Table 3.3: RMS suspension stroke (m)"),
    ("table_3_4", "tyre", T.TABLE_3_4, "Table 3.4: RMS relative dynamic tyre load"),
)
"""Tables 3.2-3.4: (id, statistic, the thesis's values by grade, title)."""
BASELINES = ("passive", "LQR")


def _rms_table(tid, key, ref, title, exact, controllers, unstable) -> Table:
    """One of Tables 3.2-3.4: the exact expected RMS ``key`` per grade for controllers I and
    II beside the thesis's, and for the baselines; ``exact[grade, label]`` holds them."""
    rows = []
    for g in "BCDE":
        row = {"grade": g, "G_q": thesis_grade(g)}
        for s, lab, tv in zip(("I", "II"), controllers, ref[g]):
            ours = float(exact[g, lab][key])
            row.update({f"{s}_thesis": tv, f"{s}_ours": ours, f"{s}_rel_diff": (ours - tv) / tv})
        for lab in BASELINES:
            row[f"{lab}_ours"] = float(exact[g, lab][key])
        if key == "acc":
            for s, lab in zip(("I", "II"), controllers):
                row[f"{s}_wk"] = float(exact[g, lab]["wk"])
            for lab in BASELINES:
                row[f"{lab}_wk"] = float(exact[g, lab]["wk"])
        rows.append(row)
    wk = ["I_wk", "II_wk", "passive_wk", "LQR_wk"] if key == "acc" else []
    note = (
        "expected RMS from the exact delayed frequency response (d = 20 ms) for the "
        "thesis's white-noise road at 25 km/h; our controllers I and II, the passive car "
        "and the LQR baseline (not in the thesis)"
    )
    if key == "acc":
        note += "; _wk: ISO 2631-1 W_k weighted"
    if unstable:
        note += "; unstable under the 20 ms delay (no steady state): " + ", ".join(unstable)
    columns = ["grade", "G_q", "I_thesis", "I_ours", "I_rel_diff", "II_thesis", "II_ours"]
    columns += ["II_rel_diff", "passive_ours", "LQR_ours", *wk]
    units = {
        "G_q": "m^3",
        **{c: RMS_UNITS["acc" if c.endswith("_wk") else key] for c in columns[2:]},
    }
    return Table(
        tid,
        title,
        columns,
        rows,
        note=note,
        units=units,
        tolerance=TOLERANCE,
        outside=RMS_OUTSIDE,
    )


RMS_OUTSIDE = (
    "controller I is ours, another point of Corollary 3.2's unattained infimum, which "
    "tolerates the 20 ms delay far better than the printed (3.77); controller II's body "
    "acceleration lies about 10-15 % below the thesis's (docs/reproduction.md, The report)"
)
"""Why values of Tables 3.2-3.4 lie beyond the tolerance."""


RANDOM_CHANNELS = (
    ("z1", 0, "body acceleration (m/s^2)"),
    ("z2", 0, "stroke ratio"),
    ("z2", 1, "tyre load ratio"),
    ("u_applied", 0, "actuator force (N)"),
)
"""The channels of Figs 3.23-3.26: (group, index, name)."""


def _random_figures(res: ChapterResult, car, controllers, steps, quick: bool, seed: int) -> None:
    """Figs 3.23-3.26 into ``res``: responses on one random road per grade, 20 ms delay."""
    duration = 5.0 if quick else 10.0
    traces = {}
    for g in "BCDE":
        road = RandomRoad(thesis_grade(g), SPEED_3_3, seed=seed, convention="thesis")
        for lab, c in controllers.items():
            traces[g, lab] = simulate(
                car,
                c,
                road,
                duration,
                **steps[lab],
                delay=Constant(0.02),
                stroke_limit=OF["stroke_limit"],
            )
    for n, (group, i, name) in zip((23, 24, 25, 26), RANDOM_CHANNELS):
        panels = [
            Panel(
                f"{name}, grade {g}",
                [
                    Series(lab, traces[g, lab].t, getattr(traces[g, lab], group)[:, i])
                    for lab in controllers
                ],
            )
            for g in "BCDE"
        ]
        res.figures.append(
            Figure(
                f"fig_3_{n}",
                f"Fig. 3.{n}: random responses, controllers I and II, 20 ms delay",
                panels,
            )
        )
