"""The exported C of every law compiles with -std=c99 -Wall -Wextra -Werror, its header on its
own too, and, driven by a recorded state sequence, gives the native law's commands (to 1e-12
of their scale); the discretised output feedback follows scipy's discrete simulation of the
same matrices, its delay line included."""

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
import scipy.signal

import suspension as s
from suspension import roads, synthesis
from suspension import thesis as T
from suspension.c_export import _discretised, export_c

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
DOUBLES = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


def compiled(header, source):
    """The source built as a shared library (after the header alone compiles)."""
    check = header.with_name("header_alone.c")
    check.write_text(f'#include "{header.name}"\nint main(void) {{ return 0; }}\n')
    subprocess.run([CC, *FLAGS, "-fsyntax-only", str(check)], check=True, cwd=header.parent)
    library = source.with_suffix(".so")
    subprocess.run(
        [CC, *FLAGS, "-fPIC", "-shared", "-o", str(library), str(source), "-lm"],
        check=True,
        capture_output=True,
        text=True,
    )
    return ctypes.CDLL(str(library))


def close(c_values, native_values):
    scale = max(np.max(np.abs(native_values)), 1.0)
    return np.max(np.abs(np.asarray(c_values) - native_values)) <= 1e-12 * scale


def test_state_feedback_of_a_design(tmp_path):
    design = synthesis.state_feedback(s.QuarterCar(), u_max=1500.0)
    lib = compiled(*design.export_c(tmp_path / "sf"))
    lib.sf_command.argtypes = [DOUBLES, DOUBLES]
    run = design.simulate(roads.Bump(0.1, 2.0, 20.0), 2.0)
    assert np.max(np.abs(run.u)) == 1500.0  # the limit is reached: the clip is exercised
    u = np.zeros(1)
    commands = []
    for x in run.x:
        lib.sf_command(np.ascontiguousarray(x), u)
        commands.append(u[0])
    assert close(commands, run.u[:, 0])
    assert "u: force (N)" in (tmp_path / "sf.h").read_text()


def test_mode_feedback_of_a_fault_tolerant_design(tmp_path):
    design = synthesis.fault_tolerant_state_feedback(
        s.QuarterCar(),
        generator=[[-3.0, 3.0], [2.0, -2.0]],
        modes=[(0.1, 0.9), (0.5, 1.0)],
        u_max=1500.0,
    )
    lib = compiled(*design.export_c(tmp_path / "modes"))
    lib.modes_command.argtypes = [ctypes.c_int, DOUBLES, DOUBLES]
    run = design.simulate(roads.Bump(0.06, 5.0, 30.0), 3.0)
    assert set(run.mode) == {0, 1}
    u = np.zeros(1)
    commands = []
    for mode, x in zip(run.mode, run.x):
        assert lib.modes_command(int(mode), np.ascontiguousarray(x), u) == 0
        commands.append(u[0])
    assert close(commands, run.u[:, 0])
    assert lib.modes_command(2, np.zeros(4), u) == -1


def varying(model_cls, **schedules):
    return model_cls(**{k: s.SinusoidalMass(*v) for k, v in schedules.items()})


def premises(model, names, t):
    return np.array([[model.schedules[n](ti) for n in names] for ti in t])


def test_fuzzy_law_with_varying_masses(tmp_path):
    car = varying(s.QuarterCar, m_s=(973.0, 90.0, 1.0), m_u=(114.0, 9.0, 3.0))
    # rule gains that differ (the thesis prints four equal gains in (5.29))
    gains = [np.array(T.K_4_33) * (1.0 + 0.2 * r) for r in range(4)]
    law = s.FuzzyStateFeedback(gains, T.RANGES_5_5, u_max=1200.0)
    lib = compiled(*export_c(law, tmp_path / "fuzzy", plant=car))
    lib.fuzzy_command.argtypes = [DOUBLES, DOUBLES, DOUBLES]
    run = s.simulate(car, law, roads.Bump(0.1, 2.0, 20.0), 3.0)
    masses = premises(car, ("m_s", "m_u"), run.t)
    u = np.zeros(1)
    commands = []
    for x, m in zip(run.x, masses):
        assert lib.fuzzy_command(np.ascontiguousarray(x), m, u) == 0
        commands.append(u[0])
    assert close(commands, run.u[:, 0])
    assert lib.fuzzy_command(np.zeros(4), np.array([800.0, 114.0]), u) == 1  # outside


def sliding_derivative(law, model, x, m, xc):
    """sigma' and delta_hat' of (6.4), (6.17) in numpy, from the rule vertices."""
    base = s.controllers.rule_base(law.mass_ranges, law.rules, law.clamp, model)
    h = []
    ga = gb = 0.0
    gain = 0.0
    for rule, K in zip(base["rules"], law.gains):
        weight = 1.0
        masses = dict(model.params)
        for (index, lo, hi), which, value in zip(base["premises"], rule, m):
            m1 = np.clip((1 / value - 1 / hi) / (1 / lo - 1 / hi), 0.0, 1.0)
            weight *= m1 if which == 0 else 1.0 - m1
            masses[model.mass_names[index]] = lo if which == 0 else hi
        ss = type(model)(**masses).state_space()
        h.append(weight)
        ga, gb, gain = ga + weight * law.G @ ss.A, gb + weight * law.G @ ss.B, gain + weight * K
    n_u = law.G.shape[0]
    sigma_dot = ga @ x + gb @ (gain @ x)
    surface = law.G @ x - xc[:n_u]
    return np.append(sigma_dot, law.eta * np.linalg.norm(surface) * np.linalg.norm(x))


def test_sliding_mode_law_and_its_derivative(tmp_path):
    car = varying(s.HalfCar, m_s=(690.0, 60.0, 1.0), m_uf=(40.0, 0.35, 2.0), m_ur=(45.0, 0.4, 3.0))
    law = s.SlidingMode(T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18, u_max=2000.0)
    lib = compiled(*export_c(law, tmp_path / "sliding", plant=car))
    lib.sliding_command.argtypes = [DOUBLES, DOUBLES, DOUBLES, DOUBLES]
    lib.sliding_derivative.argtypes = [DOUBLES, DOUBLES, DOUBLES, DOUBLES]
    run = s.simulate(car, law, roads.Bump(0.05, 2.0, 10.0), 1.0, substeps=20)
    masses = premises(car, ("m_s", "m_uf", "m_ur"), run.t)
    u, dxc = np.zeros(2), np.zeros(3)
    commands = []
    for k, (x, m, xc) in enumerate(zip(run.x, masses, run.xc)):
        x, xc = np.ascontiguousarray(x), np.ascontiguousarray(xc)
        assert lib.sliding_command(x, m, xc, u) == 0
        commands.append(u.copy())
        if k % 50 == 0:
            lib.sliding_derivative(x, m, xc, dxc)
            expected = sliding_derivative(law, car, x, m, xc)
            assert np.allclose(dxc, expected, rtol=1e-9, atol=1e-12 * np.max(np.abs(expected)))
    assert close(np.array(commands), run.u)


def discrete_reference(law, sample_time, k, y):
    """scipy's dlsim of the controller with its delay line as states: z = [x_c[n], x_c[n-1],
    ..., x_c[n-k]]."""
    Ad, Add, Bd = _discretised(law, sample_time)
    nc = Ad.shape[0]
    size = nc * (k + 1)
    A = np.zeros((size, size))
    A[:nc, :nc] = Ad
    A[:nc, k * nc : (k + 1) * nc] += Add
    for j in range(k):
        A[(j + 1) * nc : (j + 2) * nc, j * nc : (j + 1) * nc] = np.eye(nc)
    B = np.zeros((size, Bd.shape[1]))
    B[:nc] = Bd
    C = np.hstack([law.Cc, np.zeros((law.Cc.shape[0], k * nc))])
    D = np.zeros((C.shape[0], B.shape[1]))
    _, out, _ = scipy.signal.dlsim((A, B, C, D, sample_time), y)
    return out


@pytest.mark.parametrize("delay", [None, 0.02])
def test_output_feedback_discretised(tmp_path, delay):
    design = synthesis.output_feedback(
        s.QuarterCar(), C=T.MEASUREMENT_3_77, u_max=2000.0, stroke_limit=0.035, delay_max=delay
    )
    law = design.controller()
    sample_time, k = 1e-3, (0 if delay is None else 20)
    if delay is not None:
        with pytest.raises(s.SettingsError, match="^delay_samples"):
            design.export_c(tmp_path / "of", sample_time=sample_time)
    with pytest.raises(s.SettingsError, match="^sample_time"):
        design.export_c(tmp_path / "of")
    header, source = design.export_c(
        tmp_path / "of", sample_time=sample_time, delay_samples=None if delay is None else k
    )
    lib = compiled(header, source)
    for f in (lib.of_reset, lib.of_command, lib.of_update):
        f.argtypes = [ctypes.c_void_p] + ([DOUBLES] if f is not lib.of_reset else [])
    lib.of_state_size.restype = ctypes.c_size_t
    run = design.simulate(roads.Bump(0.02, 5.0, 30.0), 1.0, dt=sample_time)
    y = run.x @ law.C.T
    state = ctypes.create_string_buffer(lib.of_state_size())
    lib.of_reset(state)
    u = np.zeros(1)
    commands = []
    for yn in y:
        lib.of_command(state, u)
        commands.append(u[0])
        lib.of_update(state, np.ascontiguousarray(yn))
    reference = discrete_reference(law, sample_time, k, y)[:, 0]
    assert np.max(np.abs(reference)) < 2000.0  # not clipped: comparable with dlsim
    assert close(commands, reference)


def test_what_cannot_be_exported_is_refused(tmp_path):
    with pytest.raises(s.SettingsError, match="^name"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "bad-name")
    with pytest.raises(s.ControllerError, match="^law"):
        export_c(s.Passive(), tmp_path / "passive")
    with pytest.raises(s.SettingsError, match="^sample_time"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "sf", sample_time=1e-3)
    with pytest.raises(s.SettingsError, match="^plant"):
        export_c(s.FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5), tmp_path / "fz")


def test_a_delay_line_longer_than_the_certified_delay_is_refused(tmp_path):
    design = synthesis.output_feedback(
        s.QuarterCar(), C=T.MEASUREMENT_3_77, u_max=2000.0, stroke_limit=0.035, delay_max=0.02
    )
    with pytest.raises(s.SettingsError, match=r"^delay_samples: 21 samples .* outside \[0, 0.02\]"):
        design.export_c(tmp_path / "of", sample_time=1e-3, delay_samples=21)
    header, _ = design.export_c(tmp_path / "of", sample_time=1e-3, delay_samples=20)
    assert header.exists()
