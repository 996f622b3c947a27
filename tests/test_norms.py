"""The H-infinity norm without Fortran (Bruinsma-Steinbuch level sets, scipy): equal to
SLICOT's AB13DD (python-control's linfnorm, slycot in the test extra) to 1e-8 on the thesis's
closed loops and on random stable systems, attained at the frequency it returns and never
below a dense frequency sweep."""

import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import suspension as s
from suspension import analysis, norms
from suspension import thesis as T

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

control = pytest.importorskip("control")
pytest.importorskip("slycot")


def linfnorm(A, B, C, D=None):
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else D
    return float(control.linfnorm(control.ss(A, B, C, D), tol=1e-12)[0])


def thesis_loops():
    """(label, (A, B, C, D)) of every printed gain on its plant (at each vertex of a mass box)."""
    quarter, half = s.QuarterCar(), s.HalfCar()
    yield "K_4_33", analysis.closed_loop(quarter, T.K_4_33)
    for name, gains in (("K_4_35", T.K_4_35), ("K_4_38", T.K_4_38)):
        for i, K in enumerate(gains):
            yield f"{name}[{i}]", analysis.closed_loop(quarter, K)
    for name in ("K_3_37", "K_3_38", "K_3_39", "K_3_40", "K_3_42", "K_3_43"):
        yield name, analysis.closed_loop(half, getattr(T, name))
    for (m_s, m_u), K in itertools.product(itertools.product(*T.RANGES_5_5.values()), T.K_5_32):
        yield f"K_5_32 at {m_s}, {m_u}", analysis.closed_loop(s.QuarterCar(m_s=m_s, m_u=m_u), K)


@pytest.mark.parametrize("label, loop", list(thesis_loops()), ids=lambda v: str(v)[:30])
def test_the_thesis_loops_agree_with_slicot(label, loop):
    ours = analysis.hinf_norm(*loop)
    assert np.isfinite(ours), label
    assert ours == pytest.approx(linfnorm(*loop), rel=1e-8), label


def random_stable(rng, feedthrough: bool):
    n, m, p = rng.integers(1, 14), rng.integers(1, 4), rng.integers(1, 4)
    A = rng.normal(size=(n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(1e-3, 1.0)) * np.eye(n)
    B, C = rng.normal(size=(n, m)), rng.normal(size=(p, n))
    D = rng.normal(size=(p, m)) if feedthrough else np.zeros((p, m))
    return A, B, C, D


def test_random_strictly_proper_systems_agree_with_slicot():
    rng = np.random.default_rng(2026)
    for _ in range(300):
        system = random_stable(rng, feedthrough=False)
        assert norms.hinf_norm(*system) == pytest.approx(linfnorm(*system), rel=1e-8)


def test_with_feedthrough_the_norm_is_attained_and_above_a_dense_sweep():
    rng = np.random.default_rng(7)
    for _ in range(100):
        A, B, C, D = random_stable(rng, feedthrough=True)
        gamma, peak = norms.hinf_norm_and_peak(A, B, C, D)
        assert norms.largest_singular_value(A, B, C, D, peak) == pytest.approx(gamma, rel=1e-12)
        assert gamma >= sweep(A, B, C, D) * (1 - 1e-12)


def sweep(A, B, C, D, points=3000, omega=None):
    """The largest singular value on ``omega`` (rad/s; by default a grid from 0 to ten times
    the fastest pole's size)."""
    if omega is None:
        omega = np.linspace(0, 10 * np.max(np.abs(np.linalg.eigvals(A))), points)
    points = len(omega)
    resolvent = 1j * omega[:, None, None] * np.eye(len(A)) - A
    G = C @ np.linalg.solve(resolvent, np.broadcast_to(B, (points, *B.shape))) + D
    return float(np.max(np.linalg.svd(G, compute_uv=False)))


@pytest.fixture(scope="module")
def stiff_loops():
    """The vertex loops of Theorem 6.1 designed with the physical tyre rows: poles from 3 to
    2e7 rad/s, A's condition number about 2e9."""
    from suspension import synthesis as syn
    from suspension.uncertainty import fuzzy_model

    design = syn.sliding_mode_design(s.HalfCar(), T.RANGES_6_4, stroke_limit=0.1)
    vertices = fuzzy_model(s.HalfCar(), T.RANGES_6_4, stroke_limit=0.1)
    return [analysis.closed_loop(v, K) for v, K in zip(vertices, design.K)]


def test_on_stiff_loops_the_norm_is_attained_and_above_a_dense_log_sweep(stiff_loops):
    """Where the Hamiltonian of the plain coordinates lost the crossings (the norm fell 2e-4
    short of this sweep), the balanced realization finds the peak."""
    omega = np.geomspace(1e-2, 1e5, 20000)
    fastest = []
    for A, B, C, D in stiff_loops:
        fastest.append(np.max(np.abs(np.linalg.eigvals(A))))
        gamma, peak = norms.hinf_norm_and_peak(A, B, C, D)
        assert norms.largest_singular_value(A, B, C, D, peak) == pytest.approx(gamma, rel=1e-9)
        assert gamma >= sweep(A, B, C, D, omega=omega) * (1 - 1e-10)
    assert min(fastest) > 1e7  # the loops are as stiff as the docstring says


def test_states_that_do_not_reach_the_output_leave_the_norm_alone():
    """An uncontrollable and an unobservable state (singular Gramians) are dropped."""
    rng = np.random.default_rng(3)
    A, B, C, D = random_stable(rng, feedthrough=True)
    n = len(A)
    A2 = np.zeros((n + 2, n + 2))
    A2[:n, :n], A2[n, n], A2[n + 1, n + 1] = A, -2.0, -5.0
    A2[n, :n] = rng.normal(size=n)  # driven by x, reaches no output
    B2 = np.vstack([B, rng.normal(size=(1, B.shape[1])), np.zeros((1, B.shape[1]))])
    C2 = np.hstack([C, np.zeros((C.shape[0], 1)), rng.normal(size=(C.shape[0], 1))])
    assert norms.hinf_norm(A2, B2, C2, D) == pytest.approx(norms.hinf_norm(A, B, C, D), rel=1e-10)
    assert len(norms.balanced_realization(A2, B2, C2, D)[0]) == n


def test_a_lightly_damped_peak_is_found():
    zeta, w0 = 1e-4, 30.0  # a resonance 1 / (2 zeta) = 5000 high and 6e-3 rad/s wide
    A = np.array([[0.0, 1.0], [-(w0**2), -2 * zeta * w0]])
    B, C = np.array([[0.0], [w0**2]]), np.array([[1.0, 0.0]])
    gamma, peak = norms.hinf_norm_and_peak(A, B, C)
    exact = 1 / (2 * zeta * np.sqrt(1 - zeta**2))
    assert gamma == pytest.approx(exact, rel=1e-9)
    assert peak == pytest.approx(w0 * np.sqrt(1 - 2 * zeta**2), rel=1e-9)


def test_unstable_and_zero_systems():
    A = np.array([[0.5]])
    assert norms.hinf_norm(A, [[1.0]], [[1.0]]) == np.inf
    assert norms.hinf_norm([[-1.0]], [[0.0]], [[1.0]]) == 0.0
    with pytest.raises(ValueError, match="Hurwitz"):
        norms.hinf_norm_and_peak(A, [[1.0]], [[1.0]])


def test_norms_and_the_lqr_baseline_need_no_slycot():
    """With slycot's import blocked, the analyses that used it run (and it is not a
    dependency of the package)."""
    slicot = linfnorm(*analysis.closed_loop(s.QuarterCar(), T.K_4_33))
    code = (
        "import sys; sys.modules['slycot'] = None\n"
        "import suspension as s; from suspension import analysis, thesis as T\n"
        "norm = analysis.state_feedback_hinf_norm(s.QuarterCar(), T.K_4_33)\n"
        f"assert abs(norm - {slicot!r}) < 1e-8 * norm, norm\n"
        "assert analysis.lqr_baseline(s.HalfCar(), 2000.0).shape == (2, 8)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert not [d for d in pyproject["project"]["dependencies"] if d.startswith("slycot")]
