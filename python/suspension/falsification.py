"""Falsification of a design's certificate: hard disturbances inside its energy budget, run on
the certified loop with the unclipped certified law, and the bounds they break.

Every design of :mod:`suspension.synthesis` promises, from a zero initial state (V(0) = 0),
for every disturbance of energy ``||w||_2^2 <= w_max = rho / gamma^2`` (Theorem 4.1 (2); the
same budget in Chapters 3, 5 and 6)::

    ||z1||_2 <= gamma ||w||_2,   |z2_q(t)| <= 1,   |applied force| <= u_max (where given),

for every delay of its interval, fault path of its fault process and mass of its ranges. This
module builds the disturbances that come closest to each bound and checks them:

- the sinusoid at the closed loop's H-infinity peak frequency, along the peak's input
  direction (the z1 bound);
- for each constrained output and each applied force, the input that drives it to its largest
  value at a time T: the time-reversed impulse response from w to that output. For a linear
  time-invariant loop ``x' = A x + B1 w``, ``y = c x``, the Cauchy-Schwarz inequality gives
  ``max y(T) = sqrt(w_max c Wc(T) c^T)`` over ``||w||_2^2 <= w_max``, attained by
  ``w(t) = B1^T e^{A^T (T - t)} c^T`` scaled, with ``Wc(T) = int_0^T e^{A s} B1 B1^T e^{A^T s}
  ds`` the finite-horizon controllability Gramian;
- a bump (3.41) and an ISO 8608 random road (3.80), scaled to the budget;

under the worst delays (constant at each end of the interval, a sinusoid over it, a triangle
wave as fast as the rate bound allows), sampled and permanent fault paths, and the vertices of
the mass ranges. :func:`falsify` runs them all and returns the violations found.

A user stress-tests a design with ``falsify(design)``; ``report.ok`` is True when no input
broke a bound.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from . import analysis, interrupts
from .controllers import (
    FuzzyStateFeedback,
    ModeFeedback,
    OutputFeedback,
    Passive,
    SlidingMode,
    StateFeedback,
)
from .delays import Constant, Sampled
from .errors import SettingsError
from .faults import MarkovFaults
from .linear import StateSpace
from .models import Car, as_state_space
from .roads import Bump, RandomRoad, SampledRoad
from .synthesis.design import MODE_THEOREMS

DT = 1e-4
"""The output step of the runs under the exact discretisation, s (a linear law on a fixed
plant): the road is read linearly between samples on this grid, which the exact method
integrates without error."""

RK4_DT = 1e-3
"""The output step of the other runs (fuzzy, output-feedback and sliding-mode laws), s: RK4
with as many substeps as the loop's fastest pole needs
(:func:`suspension.analysis.stable_substeps`), a local error of order ``(|lambda| h)^5 / 120``; a
peak between two samples is missed by at most (omega RK4_DT)^2 / 8 relative, below 1e-4 up
to 28 rad/s."""

HORIZON = 3.0
"""T, s: the time at which the worst-peak inputs drive their output to its largest value (the
impulse responses are taken over [0, T]; the loops' slowest modes decay within it)."""

TAIL = 1.0
"""Simulated time after a disturbance ends, s: the output energy it leaves behind counts."""

SINUSOID_PERIODS = 20
"""Periods of the peak-frequency sinusoid (at least :data:`SINUSOID_MIN_DURATION`): its energy
ratio tends to the peak gain as the periods grow, within about one period's transient."""

SINUSOID_MIN_DURATION = 4.0
"""The shortest peak-frequency sinusoid, s."""

SINUSOID_MAX_DURATION = 10.0
"""The longest peak-frequency sinusoid, s (a slow peak is cut to this many seconds)."""

TOLERANCE = 1e-3
"""Relative slack on every bound: the simulator's discretisation error. The exact method is
exact for the piecewise-linear road and second order in the step for the force of a continuous
law; RK4 is fourth order. At :data:`DT` the worst-peak inputs reproduce the Gramian peak
sqrt(w_max c Wc(T) c^T) of a delay-free loop to about 1e-5 relative
(tests/test_falsification.py), so 1e-3 is a hundredfold above the integration error and far
below any broken certificate worth the name."""

BUMP = Bump(0.1, 2.0, 20.0)
"""The bump of the road inputs (its shape; the height is rescaled to the budget)."""

RANDOM_GRADE, RANDOM_SPEED_KMH = "C", 72.0
"""The ISO 8608 class and speed of the random-road input (shape only; rescaled)."""

ROAD_NAMES = ("bump", "ISO")
"""How the names of the road inputs begin."""

ROAD_DURATION = 3.0
"""The bump's and the random road's segment, s."""

FAST_DELAY_RATE = 0.5
"""The slope ``|d'(t)|`` of the fastest delay profile where the theorem bounds no rate (Theorems
3.1, 3.2): any slope below 1 keeps the delayed time t - d(t) increasing."""

EFFECTIVENESS_FREQUENCY = 2 * math.pi * 1.5
"""rad/s: the sinusoidal actuator effectiveness of a permanent fault's stress path."""

FAULT_SEEDS = (0,)
"""The seeds of the sampled Markov fault paths."""

GAIN_BOUND = "||z1||_2 <= gamma ||w||_2"

HELD = " held, m_a = "
"""What the name of a configuration with one fault mode held throughout holds."""


@dataclass(frozen=True, eq=False)
class HardInput:
    """A disturbance w as samples on a uniform grid (one column per column of B1).

    Attributes
    ----------
    name : str
        What it is ('sinusoid at 8.3 rad/s', 'worst stroke_ratio at T = 3 s', ...).
    t : numpy.ndarray
        Times, s, from 0, uniform.
    w : numpy.ndarray
        Shape (len(t), disturbances).
    """

    name: str
    t: np.ndarray
    w: np.ndarray

    @property
    def energy(self) -> float:
        """||w||_2^2 of the piecewise-linear signal through the samples (exact).

        Returns
        -------
        float
            The energy (m^2/s for a road velocity).
        """
        return piecewise_linear_energy(self.t, self.w)

    def scaled_to(self, energy: float) -> HardInput:
        """The same shape with energy ``energy``.

        Parameters
        ----------
        energy : float
            The target ||w||_2^2.

        Returns
        -------
        HardInput
        """
        own = self.energy
        if not own > 0:
            raise SettingsError(f"w: the input {self.name!r} has no energy to scale")
        return HardInput(self.name, self.t, self.w * math.sqrt(energy / own))

    def road(self, duration: float) -> SampledRoad:
        """The input as a road spanning ``duration`` s (zero after its last sample).

        Parameters
        ----------
        duration : float
            The run's length, s.

        Returns
        -------
        SampledRoad
        """
        t, w = self.t, self.w
        if duration > t[-1]:  # zero from one step after its end (or at the run's end)
            after = t[-1] + (t[1] - t[0])
            ends = [after, duration] if after < duration else [duration]
            t = np.append(t, ends)
            w = np.vstack([w, np.zeros((len(ends), w.shape[1]))])
        return SampledRoad(t, w)


def piecewise_linear_energy(t, w) -> float:
    """int w^T w dt of the piecewise-linear signal through samples ``w`` at times ``t``.

    Parameters
    ----------
    t : array_like
        Times, s, increasing.
    w : array_like
        Samples, shape (len(t),) or (len(t), channels).

    Returns
    -------
    float
        The integral: each interval contributes h (a^2 + a b + b^2) / 3.
    """
    w = np.asarray(w, float).reshape(len(t), -1)
    a, b = w[:-1], w[1:]
    return float(np.sum(np.diff(t)[:, None] * (a * a + a * b + b * b)) / 3.0)


@dataclass(frozen=True, eq=False)
class Scenario:
    """One configuration of the certified loop: a plant (a vertex of the mass ranges), the
    unclipped law, a delay profile and a fault process.

    Attributes
    ----------
    name : str
        The configuration, for messages.
    plant : car or StateSpace
    law : control law
        The certified law without its force clip.
    delay : Constant, VaryingDelay or None
    faults : MarkovFaults or None
    reference : Scenario or None
        The time-invariant configuration whose hard inputs this one is run with (None: its
        own; a varying delay or a switching fault path has no impulse response of its own).
    linear_law : StateFeedback or OutputFeedback or None
        The time-invariant equivalent of the loop for frequency analysis (the gain times a
        constant effectiveness), None where the law is not linear (fuzzy, sliding mode).
    """

    name: str
    plant: object
    law: object
    delay: object = None
    faults: MarkovFaults | None = None
    reference: Scenario | None = None
    linear_law: object = None

    @property
    def constant_delay(self) -> float:
        """The delay of a time-invariant configuration, s (0 without one)."""
        return 0.0 if self.delay is None else float(self.delay.delay)


@dataclass(frozen=True)
class Violation:
    """A bound an input broke.

    Attributes
    ----------
    bound : str
        The bound: GAIN_BOUND, a constraint output's name (``|z2_q| <= 1``) or an applied
        force's name (``|u| <= u_max``).
    limit : float
        The bound's value (gamma ||w||_2, 1, u_max).
    measured : float
        The value reached.
    input : str
        The input's name.
    scenario : str
        The configuration's name.
    """

    bound: str
    limit: float
    measured: float
    input: str
    scenario: str

    def __str__(self) -> str:
        return (
            f"{self.bound}: {self.measured:.6g} > {self.limit:.6g} "
            f"(ratio {self.measured / self.limit:.6f}) under {self.input!r} in {self.scenario}"
        )


@dataclass
class FalsificationReport:
    """What :func:`falsify` found.

    Attributes
    ----------
    design : str
        The design: theorem, gamma and settings.
    violations : list of Violation
        Every bound broken beyond the tolerance.
    worst : dict
        Bound -> the Violation-shaped record of its largest measured / limit ratio, broken or
        not (how close the hardest input came).
    runs : int
        The simulations run.
    """

    design: str
    violations: list = field(default_factory=list)
    worst: dict = field(default_factory=dict)
    runs: int = 0

    @property
    def ok(self) -> bool:
        """No bound was broken."""
        return not self.violations

    def __str__(self) -> str:
        lines = [f"{self.design}: {self.runs} runs, {len(self.violations)} violations"]
        lines += [f"  VIOLATED {v}" for v in self.violations[:20]]
        lines += [
            f"  closest {b}: {r.measured:.6g} of {r.limit:.6g} under {r.input!r} in {r.scenario}"
            for b, r in self.worst.items()
        ]
        return "\n".join(lines)


def describe(design) -> str:
    """The design as a line: theorem, gamma and its settings (arrays abridged).

    Parameters
    ----------
    design : Design

    Returns
    -------
    str
    """
    shown = {
        k: (f"array{np.shape(v)}" if isinstance(v, np.ndarray) else v)
        for k, v in design.settings.items()
    }
    return f"{design.theorem} (gamma = {design.gamma:.6g}, settings {shown})"


def disturbance_budget(design) -> float:
    """w_max = (rho - V(0)) / gamma^2 with V(0) = 0: the energy the certificate covers
    (:attr:`Design.certified_energy`).

    Parameters
    ----------
    design : Design

    Returns
    -------
    float
        ||w||_2^2 bound.
    """
    return design.certified_energy


# --- configurations ---------------------------------------------------------------------


def _plants(design, vertices: bool = True) -> list[tuple[str, object]]:
    """(name, plant) of the plants the certificate covers to run: each vertex of a polytope,
    each corner of the mass ranges (where one rule acts alone), or the nominal car (the first
    vertex of a polytope) unless ``vertices``."""
    plant = design.plant
    if isinstance(plant, list | tuple):
        named = [(f"vertex {i + 1}", p) for i, p in enumerate(plant)]
        return named if vertices else named[:1]
    ranges = design.settings.get("mass_ranges")
    if not ranges or not isinstance(plant, Car) or not vertices:
        return [("nominal plant", plant)]
    out = []
    for corner in itertools.product(*ranges.values()):
        masses = dict(zip(ranges, corner))
        text = ", ".join(f"{k}={v:g}" for k, v in masses.items())
        out.append((f"masses {text}", type(plant)(**{**plant.params, **masses})))
    return out


def _interval(design) -> tuple[float, float] | None:
    """(d_min, d_max) of a delay design, s, or None."""
    d_max = design.settings.get("delay_max")
    if d_max is None:
        return None
    return float(design.settings.get("delay_min") or 0.0), float(d_max)


def _delay_rate(design) -> float:
    """The largest |d'| the design allows: ``mu``, or :data:`FAST_DELAY_RATE` unbounded."""
    mu = design.settings.get("mu")
    return FAST_DELAY_RATE if mu is None else float(mu)


def reference_delays(design) -> list[tuple[str, object]]:
    """(name, Constant or None): the constant delays at each end of the certified interval.

    Parameters
    ----------
    design : Design

    Returns
    -------
    list of (str, Constant or None)
    """
    interval = _interval(design)
    if interval is None:
        return [("no delay", None)]
    lo, hi = interval
    ends = [(f"delay {hi * 1e3:g} ms", Constant(hi))]
    if lo < hi:
        ends.append(
            ("no delay" if lo == 0 else f"delay {lo * 1e3:g} ms", Constant(lo) if lo else None)
        )
    return ends


@dataclass(frozen=True)
class VaryingDelay:
    """A delay profile over the certified interval [lo, hi] whose slope is at most ``rate``:
    a sinusoid (``shape='sinusoid'``) or a triangle wave between the ends (``'triangle'``),
    sampled for each run's length.

    Attributes
    ----------
    shape : {'sinusoid', 'triangle'}
    lo, hi : float
        The interval, s.
    rate : float
        The largest ``|d'(t)|``.
    """

    shape: str
    lo: float
    hi: float
    rate: float

    @property
    def name(self) -> str:
        """The profile, for messages."""
        return f"delay {self.shape} {self.lo * 1e3:g}-{self.hi * 1e3:g} ms, rate {self.rate:g}"

    def profile(self, duration: float) -> Sampled:
        """The profile sampled over [0, ``duration``].

        Parameters
        ----------
        duration : float
            The run's length, s.

        Returns
        -------
        suspension.delays.Sampled
        """
        t = np.linspace(0.0, duration, int(math.ceil(duration / 1e-3)) + 1)
        mid, half = (self.lo + self.hi) / 2, (self.hi - self.lo) / 2
        if self.shape == "sinusoid":
            values = mid + half * np.sin(self.rate / half * t)  # |d'| = rate
        else:
            period = 2 * (self.hi - self.lo) / self.rate
            phase = np.mod(t, period) / period
            values = self.lo + (self.hi - self.lo) * (1 - np.abs(2 * phase - 1))
        return Sampled(t, np.clip(values, self.lo, self.hi), self.hi)


def varying_delays(design) -> list[VaryingDelay]:
    """The varying delays over the certified interval at the largest allowed rate: a sinusoid
    and a triangle wave between its ends (none for a constant delay, mu = 0).

    Parameters
    ----------
    design : Design

    Returns
    -------
    list of VaryingDelay
    """
    interval, rate = _interval(design), _delay_rate(design)
    if interval is None or rate <= 0 or interval[0] == interval[1]:
        return []
    return [VaryingDelay(shape, *interval, rate) for shape in ("sinusoid", "triangle")]


def _linear(law, scale: float = 1.0):
    """The time-invariant law for frequency analysis, the force scaled by ``scale``."""
    if isinstance(law, StateFeedback):
        return StateFeedback(scale * law.K)
    if isinstance(law, OutputFeedback) and scale == 1.0:
        return law
    return None


def _fault_configurations(design, law) -> list[tuple[str, object, object, float]]:
    """(name, law, faults, effectiveness for analysis) of the permanent fault configurations."""
    if design.theorem in MODE_THEOREMS:
        out = []
        for i, (lo, hi) in enumerate(design.settings["modes"]):
            gain = StateFeedback(design.K[i])
            for which, m in (("low", lo), ("high", hi)):
                name = f"mode {i + 1}{HELD}{m:g}"
                out.append((name, gain, MarkovFaults.fixed(lo, hi, which), m))
        return out
    fault = design.settings.get("fault")
    if fault is None:
        return [("no fault", law, None, 1.0)]
    lo, hi = fault
    return [
        (f"permanent fault m_a = {lo:g}", law, MarkovFaults.fixed(lo, hi, "low"), lo),
        (f"permanent fault m_a = {hi:g}", law, MarkovFaults.fixed(lo, hi, "high"), hi),
    ]


def _switching_faults(design, reference_by_mode) -> list[tuple[str, object, object]]:
    """(name, law, faults) of the stress fault paths: sampled Markov paths from each mode, or a
    permanent fault whose effectiveness oscillates over its interval."""
    law = design.controller(u_max=None)
    if design.theorem in MODE_THEOREMS:
        gen, modes = design.settings["generator"], tuple(design.settings["modes"])
        return [
            (
                f"Markov path from mode {i + 1}, m_a {e}, seed {seed}",
                law,
                MarkovFaults(gen, modes, i, seed, e),
                reference_by_mode[i],
            )
            for i in range(len(modes))
            for e in ("low", "uniform")
            for seed in FAULT_SEEDS
        ]
    fault = design.settings.get("fault")
    if fault is None:
        return []
    effectiveness = ("sinusoid", EFFECTIVENESS_FREQUENCY)
    return [
        (
            "permanent fault, m_a sinusoid over its interval",
            law,
            MarkovFaults.fixed(*fault, effectiveness=effectiveness),
            reference_by_mode[0],
        )
    ]


def scenarios(design, vertices: bool = True) -> list[Scenario]:
    """Every configuration :func:`falsify` runs: the time-invariant ones (each plant, each end
    of the delay interval, each permanent fault or fault mode at each end of its
    effectiveness) and the varying ones (delay profiles, switching fault paths), each of those
    with the time-invariant configuration whose inputs it is run with.

    Parameters
    ----------
    design : Design
    vertices : bool
        Every vertex of the mass ranges or polytope; False runs the nominal plant only (a
        quicker check of a stiff law).

    Returns
    -------
    list of Scenario
    """
    law = design.controller(u_max=None)
    out = []
    for (plant_name, plant), (delay_name, delay) in itertools.product(
        _plants(design, vertices), reference_delays(design)
    ):
        by_mode = []
        for fault_name, fault_law, faults, m in _fault_configurations(design, law):
            base = Scenario(
                f"{plant_name}, {delay_name}, {fault_name}",
                plant,
                fault_law,
                delay,
                faults,
                linear_law=_linear(fault_law, m),
            )
            out.append(base)
            by_mode.append(base)
        if design.theorem in MODE_THEOREMS:  # each mode at its low effectiveness
            by_mode = by_mode[::2]
        for name, stress_law, faults, reference in _switching_faults(design, by_mode):
            out.append(
                Scenario(
                    f"{plant_name}, {delay_name}, {name}",
                    plant,
                    stress_law,
                    delay,
                    faults,
                    reference,
                )
            )
        if delay is not None and delay.delay == _interval(design)[1]:
            for profile in varying_delays(design):
                for base in by_mode[:1] if design.settings.get("fault") else by_mode:
                    out.append(
                        Scenario(
                            f"{plant_name}, {profile.name}, {base.name.split(', ')[-1]}",
                            plant,
                            base.law,
                            profile,
                            base.faults,
                            base,
                        )
                    )
    return out


# --- the hard inputs ----------------------------------------------------------------------


def run_scenario(design, scenario, hard, duration: float, x0=None):
    """One run of the scenario's loop under ``hard``: the exact method at :data:`DT` for a
    linear law on a fixed plant, RK4 at :data:`RK4_DT` otherwise (a sliding-mode law at
    :data:`DT`: its substeps would exceed the simulator's limit).

    Parameters
    ----------
    design : Design
    scenario : Scenario
    hard : HardInput or None
        The disturbance (None: no road).
    duration : float
        s, rounded up to whole output steps.
    x0 : array_like, optional
        The initial plant state.

    Returns
    -------
    SimulationResult
    """
    linear = isinstance(scenario.law, StateFeedback | ModeFeedback | Passive)
    fixed = not getattr(scenario.plant, "time_varying", False)
    method = "exact" if linear and fixed else "rk4"
    rk4 = not (method == "exact" or isinstance(scenario.law, SlidingMode))
    dt = RK4_DT if rk4 else DT
    duration = math.ceil(duration / dt - 1e-6) * dt  # a whole number of output steps
    road = None if hard is None else hard.road(duration)
    delay = scenario.delay
    if isinstance(delay, VaryingDelay):
        delay = delay.profile(duration)
    return design.simulate(
        road,
        duration,
        dt,
        delay,
        plant=scenario.plant,
        controller=scenario.law,
        faults=scenario.faults,
        method=method,
        x0=x0,
        force_limit=None,  # the certified loop is unsaturated: its applied force is checked
    )


def _input_matrix(design, plant):
    """B1 of the plant (its normalisation does not change it)."""
    return as_state_space(plant).B1 if isinstance(plant, Car) else plant.B1


def impulse_responses(design, scenario, horizon: float = HORIZON) -> tuple[np.ndarray, dict]:
    """The responses of z1, z2 and the applied forces to a unit impulse on each channel of w:
    the run from x(0) = B1 e_k with no road (the impulse's whole effect), zero force history.

    Parameters
    ----------
    design : Design
    scenario : Scenario
        A time-invariant configuration.
    horizon : float
        s.

    Returns
    -------
    t : numpy.ndarray
        The times, s.
    responses : dict
        'z1', 'z2', 'u', 'u_applied' -> array (len(t), outputs, disturbances); 'names' -> the
        runs' channel names.
    """
    b1 = _input_matrix(design, scenario.plant)
    runs = [run_scenario(design, scenario, None, horizon, b1[:, k]) for k in range(b1.shape[1])]
    groups = ("z1", "z2", "u", "u_applied")
    out = {g: np.stack([getattr(r, g) for r in runs], axis=-1) for g in groups}
    out["names"] = runs[0].names
    return runs[0].t, out


def peak_sinusoid(
    design, scenario, t_impulse=None, responses=None, duration: float | None = None
) -> HardInput:
    """The sinusoid at the loop's H-infinity peak frequency along the peak's input direction
    (the right singular vector of T(j omega)), energy :func:`disturbance_budget`.

    The peak comes from the exact delayed frequency response
    (:func:`suspension.analysis.frequency_response_peak`, e^{-j omega d}) where the law is
    linear, from the Fourier transform of the simulated impulse responses otherwise.

    Parameters
    ----------
    design : Design
    scenario : Scenario
    t_impulse, responses : optional
        :func:`impulse_responses` of the scenario, for a law without a linear equivalent.
    duration : float, optional
        Its length, s; by default :data:`SINUSOID_PERIODS` periods within
        [:data:`SINUSOID_MIN_DURATION`, :data:`SINUSOID_MAX_DURATION`].

    Returns
    -------
    HardInput
    """
    if scenario.linear_law is not None:
        law, d = scenario.linear_law, scenario.constant_delay
        plant = scenario.plant
        _, omega = analysis.frequency_response_peak(plant, law, delay=d)
        gain_matrix = analysis.frequency_response(plant, law, [omega], delay=d)[0]
    else:
        omega, gain_matrix = _fft_peak(t_impulse, responses["z1"])
    direction = np.linalg.svd(gain_matrix)[2][0].conj()
    length = duration or np.clip(
        SINUSOID_PERIODS * 2 * math.pi / omega, SINUSOID_MIN_DURATION, SINUSOID_MAX_DURATION
    )
    t = np.arange(0.0, length + DT / 2, DT)
    w = np.real(direction[None, :] * np.exp(1j * omega * t)[:, None])
    name = f"sinusoid at {omega:.4g} rad/s"
    return HardInput(name, t, w).scaled_to(disturbance_budget(design))


def _fft_peak(t, z1_responses) -> tuple[float, np.ndarray]:
    """(omega, T(j omega)) at the largest singular value of the impulse responses' transform."""
    dt = t[1] - t[0]
    n = 8 * len(t)
    spectrum = np.fft.rfft(z1_responses, n=n, axis=0) * dt  # (freqs, outputs, disturbances)
    omega = 2 * math.pi * np.fft.rfftfreq(n, dt)
    band = (omega > 0.1) & (omega < 1e3)
    gains = np.linalg.norm(spectrum[band], 2, axis=(1, 2))
    k = int(np.argmax(gains))
    return float(omega[band][k]), spectrum[band][k]


def worst_peak_inputs(design, t, responses) -> list[HardInput]:
    """For each constrained output and (where the design limits the force) each applied force:
    the time-reversed impulse response from w to it, energy :func:`disturbance_budget`, which
    drives it to its largest value at t = T (the horizon), for either sign.

    Parameters
    ----------
    design : Design
    t, responses
        :func:`impulse_responses`.

    Returns
    -------
    list of HardInput
    """
    groups = ["z2"] + ([force_group(design)] if design.settings.get("u_max") is not None else [])
    inputs = []
    for group in groups:
        for q, name in enumerate(responses["names"][group]):
            h = responses[group][:, q, :]
            if not np.any(h):
                continue
            inputs.append(
                HardInput(f"worst {name} at T = {t[-1]:g} s", t, h[::-1].copy()).scaled_to(
                    disturbance_budget(design)
                )
            )
    return inputs


def road_inputs(design, plant, seed: int = 0) -> list[HardInput]:
    """A bump (3.41) and an ISO 8608 random road (3.80) as the plant takes them, each scaled to
    energy :func:`disturbance_budget`.

    Parameters
    ----------
    design : Design
    plant : car or StateSpace
    seed : int
        The random road's seed.

    Returns
    -------
    list of HardInput
    """
    t = np.arange(0.0, ROAD_DURATION + DT / 2, DT)
    roads = [
        (ROAD_NAMES[0], BUMP),
        (
            f"ISO {RANDOM_GRADE} road seed {seed}",
            RandomRoad.iso(RANDOM_GRADE, RANDOM_SPEED_KMH, seed),
        ),
    ]
    budget = disturbance_budget(design)
    return [HardInput(name, t, road.signal(t, plant)).scaled_to(budget) for name, road in roads]


def hard_inputs(
    design,
    scenario,
    horizon: float = HORIZON,
    seed: int = 0,
    roads: bool = True,
    sinusoid_duration: float | None = None,
) -> list[HardInput]:
    """Every hard input of a time-invariant configuration: :func:`peak_sinusoid`,
    :func:`worst_peak_inputs` and :func:`road_inputs`.

    Parameters
    ----------
    design : Design
    scenario : Scenario
    horizon : float
        T, s.
    seed : int
        The random road's seed.
    roads : bool
        Include :func:`road_inputs`.
    sinusoid_duration : float, optional
        As ``duration`` in :func:`peak_sinusoid`.

    Returns
    -------
    list of HardInput
    """
    t, responses = impulse_responses(design, scenario, horizon)
    return [
        peak_sinusoid(design, scenario, t, responses, sinusoid_duration),
        *worst_peak_inputs(design, t, responses),
        *(road_inputs(design, scenario.plant, seed) if roads else []),
    ]


# --- the checker --------------------------------------------------------------------------


def force_group(design) -> str:
    """The forces the design's u_max bounds: the applied ones m_a u for Theorems 4.1/4.2
    ((4.28)), the commanded ones for the others (|u| <= u_max, and m_a <= 1 only makes the
    applied force smaller)."""
    return "u_applied" if design.theorem in MODE_THEOREMS else "u"


def measured_bounds(design, result, hard_input: HardInput) -> list[tuple[str, float, float]]:
    """(bound, limit, measured) of every bound of the certificate on one run.

    Parameters
    ----------
    design : Design
    result : SimulationResult
        A run under ``hard_input`` (traces on a uniform grid).
    hard_input : HardInput

    Returns
    -------
    list of (str, float, float)
    """
    z1_energy = piecewise_linear_energy(result.t, result.z1)
    gain = (GAIN_BOUND, design.gamma * math.sqrt(hard_input.energy), math.sqrt(z1_energy))
    out = [gain]
    for q, name in enumerate(result.names["z2"]):
        out.append((f"|{name}| <= 1", 1.0, float(np.max(np.abs(result.z2[:, q])))))
    u_max = design.settings.get("u_max")
    if u_max is not None:
        group = force_group(design)
        forces = getattr(result, group)
        for j, name in enumerate(result.names[group]):
            peak = float(np.max(np.abs(forces[:, j])))
            out.append((f"|{name}| <= u_max", float(u_max), peak))
    return out


@interrupts.watched
def falsify(
    design,
    *,
    horizon: float = HORIZON,
    tolerance: float = TOLERANCE,
    seed: int = 0,
    vertices: bool = True,
    roads: bool = True,
    tail: float = TAIL,
    sinusoid_duration: float | None = None,
):
    """Runs every hard input on every configuration of the certified loop with the unclipped
    certified law, and reports the bounds broken.

    Parameters
    ----------
    design : Design
        The design to stress-test.
    horizon : float
        T of the worst-peak inputs, s.
    tolerance : float
        Relative slack on every bound (:data:`TOLERANCE`, the simulator's error).
    seed : int
        The random road's seed.
    vertices : bool
        As in :func:`scenarios`.
    roads : bool
        Run the bump and the random road too.
    tail : float
        The simulated time after each input ends, s (:data:`TAIL`).
    sinusoid_duration : float, optional
        As ``duration`` in :func:`peak_sinusoid`. A stiff loop (a sliding-mode law's
        gains of 1e6-1e7 need thousands of RK4 steps per millisecond) is checked in less
        time with a shorter horizon, tail and sinusoid and no roads.

    Returns
    -------
    FalsificationReport
    """
    if not 0 <= tolerance < 1:
        raise SettingsError(f"tolerance: expected a relative slack in [0, 1), got {tolerance!r}")
    for name, value in (("horizon", horizon), ("tail", tail)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise SettingsError(f"{name}: expected a positive time in s, got {value!r}")
    report = FalsificationReport(describe(design))
    inputs_of = {}
    for scenario in scenarios(design, vertices):
        base = scenario.reference or scenario
        if id(base) not in inputs_of:
            made = hard_inputs(design, base, horizon, seed, roads, sinusoid_duration)
            inputs_of[id(base)] = (base, made)
            report.runs += len(_input_matrix(design, base.plant)[0])
        hard_ones = inputs_of[id(base)][1]
        if scenario.reference is not None:  # a varying configuration: the worst inputs only
            hard_ones = [h for h in hard_ones if not h.name.startswith(ROAD_NAMES)]
        for hard in hard_ones:
            duration = hard.t[-1] + tail
            result = run_scenario(design, scenario, hard, duration)
            report.runs += 1
            for bound, limit, measured in measured_bounds(design, result, hard):
                if bound == GAIN_BOUND and not _gain_certified(design, scenario):
                    continue
                _record(
                    report, Violation(bound, limit, measured, hard.name, scenario.name), tolerance
                )
    return report


def _gain_certified(design, scenario) -> bool:
    """Whether the certificate bounds ||z1||_2 on this configuration's every path. Theorems
    4.1/4.2 bound it in expectation over the Markov chain's paths (J of (4.15) is an
    expectation and Theta_i holds sum_j pi_ij P_j): not with one mode held throughout (mode 1
    of the thesis's case held at m_a = 0.1 has a norm of 31.8 against gamma = 23.8), so the
    held modes are checked for their limits only, and the sampled paths for the gain too."""
    return not (design.theorem in MODE_THEOREMS and HELD in scenario.name)


def _record(report: FalsificationReport, record: Violation, tolerance: float) -> None:
    """Keeps the record as the bound's closest approach and, beyond the slack, a violation."""
    ratio = record.measured / record.limit
    closest = report.worst.get(record.bound)
    if closest is None or ratio > closest.measured / closest.limit:
        report.worst[record.bound] = record
    if not ratio <= 1 + tolerance:  # a NaN counts as broken
        report.violations.append(record)


__all__ = [
    "DT",
    "RK4_DT",
    "GAIN_BOUND",
    "HORIZON",
    "TOLERANCE",
    "FalsificationReport",
    "HardInput",
    "Scenario",
    "VaryingDelay",
    "Violation",
    "describe",
    "disturbance_budget",
    "falsify",
    "hard_inputs",
    "impulse_responses",
    "measured_bounds",
    "peak_sinusoid",
    "piecewise_linear_energy",
    "road_inputs",
    "run_scenario",
    "scenarios",
    "varying_delays",
    "worst_peak_inputs",
]

# StateSpace, FuzzyStateFeedback and SlidingMode are the plant and laws a Scenario may hold
_ = (StateSpace, FuzzyStateFeedback, SlidingMode)
