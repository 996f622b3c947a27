"""No hard disturbance inside a design's energy budget breaks its certificate.

For every synthesis function, on the thesis's case and on two cars of a user (seeded random
parameters), :func:`suspension.falsification.falsify` runs the certified loop with the
unclipped certified law under the peak-frequency sinusoid, the worst-peak input of every
constrained output and applied force, a bump and a random road (all of energy rho / gamma^2),
over the delays, fault paths and mass vertices the design certifies, and must find no bound
broken. The thesis's designs go through a saved and reloaded design file; the state-feedback
laws also through their exported C, in a loop closed here. The mutations show the suite
fails: a gain scaled until its true H-infinity norm exceeds gamma, and force limits set around
the fault-tolerant loop's applied (not commanded) force.

The assertions' slack is falsification.TOLERANCE (1e-3 relative), a hundredfold the
simulator's error measured in tests/test_falsification.py.
"""

import ctypes
import math
import shutil
import subprocess
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

import suspension as s
from suspension import falsification as F
from suspension import synthesis as syn
from suspension import thesis as T

Z_MAX = 0.1
U_MAX = 1000.0
LIMITS = dict(u_max=U_MAX, stroke_limit=Z_MAX)
OF_SETTINGS = dict(C=T.MEASUREMENT_3_77, **LIMITS)
FUZZY_SETTINGS = dict(delay_max=0.01, mu=0.1, stroke_limit=Z_MAX)
FAULTS = dict(generator=T.GENERATOR_4_4, modes=T.MODES_4_35)
DELAYS = dict(delay_min=2e-3, delay_max=6e-3, stroke_limit=Z_MAX)
RELIABLE = (0.1, 0.5)
CASES = ("thesis", "user seed 1", "user seed 2")
SLIDING_THEOREMS = ("Theorem 6.1",)
CC = shutil.which("cc") or shutil.which("gcc")
C_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]


def user_quarter(seed: int) -> s.QuarterCar:
    """A quarter car of plausible parameters drawn with numpy's default_rng(seed)."""
    u = np.random.default_rng(seed).uniform
    return s.QuarterCar(
        m_s=u(800, 1200), m_u=u(90, 140), k_s=u(30e3, 55e3), k_t=u(150e3, 250e3), c_s=u(800, 2500)
    )


def user_half(seed: int) -> s.HalfCar:
    """A half car of plausible parameters drawn with numpy's default_rng(seed)."""
    u = np.random.default_rng(seed).uniform
    return s.HalfCar(
        m_s=u(600, 900),
        I_phi=u(1000, 1600),
        m_uf=u(35, 50),
        m_ur=u(38, 55),
        k_sf=u(15e3, 30e3),
        k_sr=u(15e3, 30e3),
        k_tf=u(150e3, 250e3),
        k_tr=u(150e3, 250e3),
        c_sf=u(800, 2000),
        c_sr=u(800, 2000),
        l1=u(1.1, 1.5),
        l2=u(1.3, 1.7),
    )


def around(car, spreads: dict) -> dict:
    """Mass ranges of ``car``: each named mass +- its relative spread."""
    return {k: (car.params[k] * (1 - r), car.params[k] * (1 + r)) for k, r in spreads.items()}


def case_data(case: str) -> dict:
    """The plants, ranges and analysed gains of a case."""
    if case == "thesis":
        return dict(
            quarter=s.QuarterCar(),
            half=s.HalfCar(),
            ranges=T.RANGES_5_5,
            half_ranges=T.RANGES_6_4,
            half_rows="printed",
        )
    seed = int(case.split()[-1])
    quarter, half = user_quarter(seed), user_half(seed)
    return dict(
        quarter=quarter,
        half=half,
        ranges=around(quarter, {"m_s": 0.1, "m_u": 0.08}),
        half_ranges=around(half, {"m_s": 0.1, "m_uf": 0.01, "m_ur": 0.01}),
        half_rows=None,
    )


def analysed_gain(case: str, thesis_gain, synthesis: str):
    """The thesis's printed gain, or on a user's car the gain the synthesis gave there."""
    return thesis_gain if case == "thesis" else solved(synthesis, case).K


def _designs(case: str) -> dict:
    c = case_data(case)
    q, h = c["quarter"], c["half"]
    fuzzy = dict(mass_ranges=c["ranges"], **FUZZY_SETTINGS)
    return {
        "Corollary 4.2": lambda: syn.state_feedback(q, u_max=U_MAX, stroke_limit=Z_MAX),
        "Corollary 4.1": lambda: syn.analyze_state_feedback(
            q, analysed_gain(case, T.K_4_33, "Corollary 4.2"), u_max=1500, stroke_limit=Z_MAX
        ),
        "Theorem 3.2": lambda: syn.delay_partitioned_state_feedback(q, **DELAYS),
        "Theorem 3.1": lambda: syn.analyze_delay_partitioned_state_feedback(
            q, analysed_gain(case, T.K_4_33, "Theorem 3.2"), **DELAYS
        ),
        "Corollary 3.2": lambda: syn.output_feedback(q, **OF_SETTINGS),
        "Theorem 3.4": lambda: syn.output_feedback(q, delay_max=5e-3, **OF_SETTINGS),
        "Corollary 3.1": lambda: syn.analyze_output_feedback(
            q, solved("Corollary 3.2", case).K, **LIMITS
        ),
        "Theorem 4.2": lambda: syn.fault_tolerant_state_feedback(
            q, u_max=U_MAX, stroke_limit=Z_MAX, **FAULTS
        ),
        "Theorem 4.1": lambda: syn.analyze_fault_tolerant_state_feedback(
            q,
            analysed_gain(case, T.K_4_35, "Theorem 4.2"),
            u_max=1500,
            stroke_limit=Z_MAX,
            **FAULTS,
        ),
        "Corollary 5.2": lambda: syn.fuzzy_state_feedback(q, **fuzzy),
        "Theorem 5.2": lambda: syn.fuzzy_state_feedback(q, fault=RELIABLE, **fuzzy),
        "Corollary 5.1": lambda: syn.analyze_fuzzy_state_feedback(
            q, analysed_gain(case, T.K_5_29, "Corollary 5.2"), **fuzzy
        ),
        "Theorem 5.1": lambda: syn.analyze_fuzzy_state_feedback(
            q, solved("Theorem 5.2", case).K, fault=RELIABLE, **fuzzy
        ),
        "Theorem 6.1": lambda: syn.sliding_mode_design(
            h, c["half_ranges"], stroke_limit=Z_MAX, tyre_rows=c["half_rows"]
        ),
    }


THEOREMS = tuple(_designs("thesis"))
SOLVED = {}


def solved(theorem: str, case: str):
    """Each design solved once for the module."""
    key = (theorem, case)
    if key not in SOLVED:
        SOLVED[key] = _designs(case)[theorem]()
    return SOLVED[key]


SLIDING = dict(vertices=False, roads=False, tail=0.5)
"""The check of a sliding-mode law: its gains of 1e6-1e7 need 113 RK4 steps per 0.1 ms on
the thesis's half car, so the nominal car only and no roads."""

STIFF = dict(SLIDING, horizon=0.25, tail=0.05, sinusoid_duration=0.8)
"""The shorter check of a sliding-mode law on a user's half car (about 2000 RK4 steps per
0.1 ms): a 0.25 s horizon and a 0.8 s sinusoid keep it within the suite's time."""


def check(design, **options):
    """The falsification report, asserted free of violations (its text names the design,
    every violation's bound, value and input)."""
    if design.theorem in SLIDING_THEOREMS:
        options = {**SLIDING, **options}
    report = F.falsify(design, **options)
    assert report.ok, f"certificate broken:\n{report}"
    return report


@pytest.mark.parametrize("theorem", THEOREMS)
def test_no_hard_input_breaks_a_thesis_design_read_back_from_its_file(theorem, tmp_path):
    design = solved(theorem, "thesis")
    loaded = syn.load_design(design.save(tmp_path / "design.json"))
    assert loaded == design and loaded.verified
    check(loaded)


@pytest.mark.parametrize("case", CASES[1:])
@pytest.mark.parametrize("theorem", THEOREMS)
def test_no_hard_input_breaks_a_design_of_a_user_car(theorem, case):
    check(solved(theorem, case), **(STIFF if theorem in SLIDING_THEOREMS else {}))


def test_no_hard_input_breaks_the_sliding_mode_design_at_its_mass_vertices():
    """Theorem 6.1 certifies the T-S model of its mass ranges: the thesis's design at each of
    its eight vertex cars, on the shorter horizon of :data:`STIFF` (on the users' cars, whose
    laws are stiffer, the vertices would take minutes: those run the nominal car)."""
    design = solved("Theorem 6.1", "thesis")
    plants = {repr(scenario.plant) for scenario in F.scenarios(design, vertices=True)}
    assert len(plants) == 8
    check(design, **{**STIFF, "vertices": True})


@pytest.mark.parametrize("case", CASES)
def test_no_hard_input_breaks_the_certified_bound_samples(case):
    """certified_bound_samples: each sampled plant's Corollary 4.1 bound for one gain."""
    c = case_data(case)
    gain = solved("Corollary 4.2", case).K
    plants = [
        c["quarter"].__class__(**{**c["quarter"].params, "m_s": c["quarter"].params["m_s"] * f})
        for f in (0.9, 1.1)
    ]
    samples = syn.certified_bound_samples(plants, gain, u_max=1500.0, stroke_limit=Z_MAX)
    assert np.all(samples.verified)
    for plant, gamma in zip(plants, samples.gamma):
        settings = dict(u_max=1500.0, stroke_limit=Z_MAX, tyre_rows="physical", rho=1.0)
        check(syn.Design("Corollary 4.1", gain, float(gamma), plant, settings))


# --- the exported C law, in a loop closed here ---------------------------------------------

LOOP_DT = 1e-4
"""The C loop's step, s: the plant advanced exactly with the force held over each step (a
sample-and-hold, as on an embedded controller) and the road by its step average."""


def c_library(design, tmp_path):
    """The design's exported law built as a shared library."""
    header, source = design.export_c(tmp_path / "law")
    library = source.with_suffix(".so")
    subprocess.run(
        [CC, *C_FLAGS, "-fPIC", "-shared", "-o", str(library), str(source), "-lm"], check=True
    )
    lib = ctypes.CDLL(str(library))
    lib.law_command.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    return lib


def c_loop(design, lib, hard, duration):
    """The plant under the C law: x_{k+1} = Phi x_k + Gamma (B u_k + B1 w_k), u_k = law(x_k)."""
    ss = s.models.as_state_space(design.plant, design.settings["stroke_limit"])
    n, m = ss.A.shape[0], ss.B.shape[1]
    block = np.zeros((n + n, n + n))
    block[:n, :n], block[:n, n:] = ss.A * LOOP_DT, np.eye(n) * LOOP_DT
    e = scipy.linalg.expm(block)
    phi, gamma = e[:n, :n], e[:n, n:]
    t = np.arange(0.0, duration + LOOP_DT / 2, LOOP_DT)
    w = np.stack([np.interp(t, hard.t, hard.w[:, k], right=0.0) for k in range(hard.w.shape[1])], 1)
    road = 0.5 * (w[:-1] + w[1:]) @ (gamma @ ss.B1).T
    force = gamma @ ss.B
    xs, us = np.zeros((len(t), n)), np.zeros((len(t), m))
    x, u = np.zeros(n), np.zeros(m)
    x_ptr, u_ptr = x.ctypes.data, u.ctypes.data
    for k in range(len(t)):
        lib.law_command(x_ptr, u_ptr)
        xs[k], us[k] = x, u
        if k < len(t) - 1:
            x[:] = phi @ x + force @ u + road[k]
    z1 = xs @ ss.C1.T + us @ ss.D1.T
    names = {"z2": ss.constraint_names, "u": ("force",), "u_applied": ("applied_force",)}
    return SimpleNamespace(t=t, z1=z1, z2=xs @ ss.C2.T, u=us, u_applied=us, names=names)


@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("theorem", ["Corollary 4.2", "Corollary 4.1"])
def test_the_exported_c_law_keeps_the_certificate(theorem, case, tmp_path):
    """The worst-peak inputs of the nominal loop (each constrained output and the force), run
    through the C law (with its force clip: inside the budget the certified force never
    reaches it). The sample-and-hold acts as a delay of
    half a step, LOOP_DT / 2 = 50 us: beside the loop's fastest pole its effect on every bound
    is below |lambda| LOOP_DT, added to the slack."""
    design = solved(theorem, case)
    lib = c_library(design, tmp_path)
    fastest = s.analysis.fastest_pole(design.plant, s.StateFeedback(design.K))
    slack = F.TOLERANCE + fastest * LOOP_DT
    assert slack < 0.02
    scenario = F.scenarios(design)[0]
    for hard in F.hard_inputs(design, scenario)[1:4]:
        assert hard.name.startswith("worst")
        duration = hard.t[-1] + 0.2
        run = c_loop(design, lib, hard, duration)
        for bound, limit, measured in F.measured_bounds(design, run, hard):
            assert measured <= limit * (1 + slack), (F.describe(design), hard.name, bound)


# --- the mutations: the suite does find a broken certificate -------------------------------


def test_a_gain_whose_true_norm_exceeds_gamma_is_caught():
    design = solved("Corollary 4.2", "thesis")
    for scale in (0.5, 0.25, 0.1, 0.05, 0.02, 0.0):
        norm = s.analysis.state_feedback_hinf_norm(design.plant, scale * design.K)
        if norm > 1.05 * design.gamma:
            break
    assert math.isfinite(norm) and norm > 1.05 * design.gamma
    report = F.falsify(replace(design, K=scale * design.K))
    broken = [v for v in report.violations if v.bound == F.GAIN_BOUND]
    assert broken and broken[0].input.startswith("sinusoid")
    assert max(v.measured / v.limit for v in broken) > 1.02
    assert F.describe(design) in str(report) and "VIOLATED" in str(report)


def test_the_applied_force_of_a_fault_tolerant_loop_is_what_is_checked():
    """m_a <= 0.9: the applied force m_a K x stays below the commanded K x (by 10 % at
    least), and only the applied one is held to u_max. A limit just below its peak is broken;
    just above (still below the commanded peak), kept."""
    design = solved("Theorem 4.2", "thesis")
    force = "|applied_force| <= u_max"
    worst = F.falsify(design).worst[force]
    peak = worst.measured
    scenario = next(sc for sc in F.scenarios(design) if sc.name == worst.scenario)
    base = scenario.reference or scenario
    hard = next(h for h in F.hard_inputs(design, base) if h.name == worst.input)
    run = F.run_scenario(design, scenario, hard, hard.t[-1] + F.TAIL)
    assert peak == np.max(np.abs(run.u_applied))
    assert np.max(np.abs(run.u)) > 1.05 * peak  # the commanded force is larger
    below = F.falsify(replace(design, settings={**design.settings, "u_max": 0.99 * peak}))
    assert any(v.bound == force for v in below.violations)
    above = F.falsify(replace(design, settings={**design.settings, "u_max": 1.01 * peak}))
    assert not any(v.bound == force for v in above.violations)
