"""The result of a synthesis or an analysis: the plant and every setting it was solved for, the
gains, gamma, the certificate, the solver's facts and the independent verification; and the
certified loop itself, as a controller and as a simulation."""

from __future__ import annotations

import inspect
import math
import numbers
from dataclasses import dataclass, field, fields, replace

import numpy as np

from .._compare import same
from .._validate import integer, number
from ..analysis import stable_substeps
from ..c_export import export_c
from ..controllers import (
    FuzzyStateFeedback,
    ModeFeedback,
    OutputFeedback,
    SlidingMode,
    StateFeedback,
)
from ..delays import Constant
from ..errors import DesignFileError, SettingsError
from ..faults import MarkovFaults
from ..linear import StateSpace
from ..sim import DT, DURATION, simulate, simulate_batch
from . import design_file
from ._common import designable
from .lmi import Verification, check_verified


class _FromDesign:
    """The default of an argument that the design itself supplies."""

    def __repr__(self) -> str:
        return "FROM_DESIGN"


FROM_DESIGN = _FromDesign()
"""Marks an argument whose value comes from the design (``design.controller(u_max=...)``,
``design.simulate(delay=..., faults=...)``); give a value, None included, to override it."""

FUZZY_THEOREMS = ("Corollary 5.1", "Corollary 5.2", "Theorem 5.1", "Theorem 5.2")
MODE_THEOREMS = ("Theorem 4.1", "Theorem 4.2")
SLIDING_THEOREMS = ("Theorem 6.1",)


def load_design(path) -> Design:
    """The design saved in ``path``, verified again: :meth:`Design.load`.

    Parameters
    ----------
    path : str or Path
        A file written by :meth:`Design.save`.

    Returns
    -------
    Design
        The design, verified.
    """
    return Design.load(path)


@dataclass(eq=False)
class Design:
    """A solved design (or analysis) and what it was solved for.

    Attributes
    ----------
    theorem : str
        The thesis's theorem or corollary, e.g. 'Corollary 4.2'.
    K : array or list of arrays or OutputFeedback
        The gain; one per fault mode (Chapter 4) or per fuzzy rule (Chapters 5, 6); the
        dynamic output-feedback controller (Section 3.3).
    gamma : float
        The certified H-infinity bound from w to z1.
    plant : QuarterCar, HalfCar, FullCar, StateSpace or list of StateSpace
        The plant as given to the synthesis function (a car with its mass ranges in
        ``settings``, a StateSpace, or a list of vertex StateSpaces).
    settings : dict
        Every setting the problem was solved with, by the synthesis function's argument names
        (``u_max``, ``stroke_limit``, ``tyre_rows``, ``delay_min``, ``delay_max``, ``mu``,
        ``mass_ranges``, ``rho``, ``margin``, ``solver``, ...), defaults resolved.
    certificate : dict
        The solved matrices in original units (for example the Lyapunov matrix ``P``).
    status : str
        The solver's status.
    compile_time, solve_time : float
        s.
    verification : Verification
        The largest normalised eigenvalue of each inequality rebuilt in numpy from the
        solution (all negative when ``verified``).
    hinf_norm : float or list of float
        The true delay-free closed-loop H-infinity norm from w to z1 (per vertex, mode or rule
        where there are several).
    delayed_hinf_norm : dict, optional
        For the delay designs, {constant delay (s): [norm per vertex]} from the exact delayed
        frequency response (a true norm: the LMI certifies stability at those delays).
    """

    theorem: str
    K: object
    gamma: float
    plant: object = None
    settings: dict = field(default_factory=dict)
    certificate: dict = field(default_factory=dict)
    status: str = ""
    compile_time: float = 0.0
    solve_time: float = 0.0
    verification: Verification = field(default_factory=Verification)
    hinf_norm: object = None
    delayed_hinf_norm: dict | None = None

    def __post_init__(self):
        """Refuses a plant no theorem certifies (constrained outputs reading the disturbance,
        D2 != 0: :func:`~suspension.synthesis._common.constrained_states`), however the design
        is built."""
        designable(self.plant)

    @property
    def verified(self) -> bool:
        """Whether every rebuilt inequality holds with its margin."""
        return self.verification.ok

    def verify(self) -> Verification:
        """Rebuilds every inequality of the theorem in numpy from the plant, settings, gains
        and certificate this design carries, in original units, independently of the solver:
        each matrix's largest eigenvalue after diagonal normalisation (all negative when the
        design holds).

        Returns
        -------
        Verification
        """
        try:
            rebuild = VERIFIERS[self.theorem]
        except KeyError:
            raise SettingsError(
                f"theorem: expected one of {sorted(VERIFIERS)}, got {self.theorem!r}"
            ) from None
        return rebuild(self)

    def controller(self, u_max=FROM_DESIGN, **law_options):
        """The law this design certified.

        Parameters
        ----------
        u_max : float or None
            The command's clip (N); the design's own unless given (``settings["u_max"]``;
            None where the theorem has no force constraint, and for Theorems 4.1/4.2, whose
            certificate bounds the applied force instead: :meth:`actuator_limit`); None
            removes it.
        **law_options
            For a sliding-mode design (Theorem 6.1), the options of
            :class:`~suspension.SlidingMode` (``lambda_``, ``eta``, ...).

        Returns
        -------
        StateFeedback, ModeFeedback, FuzzyStateFeedback, SlidingMode or OutputFeedback
            State feedback (Corollaries 4.1/4.2, Theorems 3.1/3.2), one gain per fault mode
            (Theorems 4.1/4.2), the PDC law over the design's rules (Chapter 5), the
            sliding-mode law over its rules and surface (Theorem 6.1) or the dynamic output
            feedback (Section 3.3).
        """
        limit = self._command_limit() if u_max is FROM_DESIGN else u_max
        if law_options and self.theorem not in SLIDING_THEOREMS:
            raise SettingsError(
                f"law_options: only a sliding-mode design takes them, got {sorted(law_options)}"
            )
        rules = self.settings.get("rules")
        if self.theorem in SLIDING_THEOREMS:
            return SlidingMode(
                self.K,
                self.settings["mass_ranges"],
                self.certificate["G"],
                rules=rules,
                u_max=limit,
                **law_options,
            )
        if self.theorem in FUZZY_THEOREMS:
            return FuzzyStateFeedback(self.K, self.settings["mass_ranges"], rules, u_max=limit)
        if isinstance(self.K, OutputFeedback):
            k = self.K
            return OutputFeedback(k.Ac, k.Acd, k.Bc, k.Cc, C=k.C, u_max=limit)
        if self.theorem in MODE_THEOREMS:
            return ModeFeedback(self.K, u_max=limit)
        return StateFeedback(self.K, u_max=limit)

    @property
    def certified_energy(self) -> float:
        """w_max = (rho - V(0)) / gamma^2 from the zero initial state (V(0) = 0): the largest
        disturbance energy ||w||_2^2 (in the units of w squared times s) under which the
        design certifies its limits (``|z2_q| <= 1``, the force limit); the H-infinity bound
        ||z1||_2 <= gamma ||w||_2 holds for any energy.

        Returns
        -------
        float
            rho / gamma^2.
        """
        return self.settings["rho"] / self.gamma**2

    def road_energy(self, road, duration: float = DURATION, dt: float = DT, *, plant=None):
        """The energy ``||w||_2^2 = int_0^duration |w(t)|^2 dt`` of the disturbance ``road``
        applies to the design's plant over a run, by the trapezoidal rule on the grid of step
        ``dt`` (a random road's white-noise velocity is constant over each of its samples:
        take ``dt`` no larger than its sample time).

        Parameters
        ----------
        road : road of :mod:`suspension.roads`
            The road.
        duration, dt : float
            s, as in :meth:`simulate`.
        plant : optional
            The plant whose w it is; the design's own (its first vertex for a list).

        Returns
        -------
        float
            The energy.
        """
        if plant is None:
            plant = self.plant[0] if isinstance(self.plant, list | tuple) else self.plant
        steps = _grid_steps(duration, dt)
        t = np.linspace(0.0, steps * dt, steps + 1)
        w = road.signal(t, plant)
        return float(np.trapezoid(np.sum(w * w, axis=1), t))

    def covers(self, road, duration: float = DURATION, dt: float = DT, *, plant=None) -> bool:
        """Whether ``road``'s disturbance energy over the run lies inside
        :attr:`certified_energy`, so that the certified limits hold on it from rest.

        Parameters
        ----------
        road, duration, dt, plant
            As in :meth:`road_energy`.

        Returns
        -------
        bool
        """
        return self.road_energy(road, duration, dt, plant=plant) <= self.certified_energy

    def rounded(self, digits: int) -> Design:
        """The design with every entry of its law rounded to ``digits`` significant digits and
        certified again: by this design's own certificate when the theorem's inequalities,
        rebuilt for the rounded law, still hold with it (the same theorem and gamma), else by
        the theorem's analysis counterpart (Corollary 4.1 for Corollary 4.2, Theorem 3.1 for
        3.2, ...) under the same settings, the rounded law's own certificate and gamma; so that
        printed gains can be published honestly.

        Parameters
        ----------
        digits : int
            Significant digits, 1 to 17.

        Returns
        -------
        Design
            The analysis of the rounded law.

        Raises
        ------
        SettingsError
            ``digits`` out of range, or a theorem without an analysis counterpart.
        SynthesisError
            The rounded law cannot be certified.

        Notes
        -----
        Theorem 3.4's delayed output feedback is stiff (controller poles to -5e4 rad/s,
        entries spanning five decades): rounded to fewer than about 7 digits its own
        certificate no longer holds, and Theorem 3.3's analysis of the rounded law sits at the
        solver's accuracy limit (docs/reproduction.md, "Output feedback"): it raises
        SynthesisError, or certifies a much larger gamma. Publish such a law with its full
        digits (its design file). Corollary 3.2's delay-free laws round to 3 digits at about
        the same gamma.
        """
        digits = integer(digits, "digits", SettingsError, low=1, high=17)
        try:
            analyse = ANALYSES[self.theorem]
        except KeyError:
            raise SettingsError(
                f"theorem: {self.theorem!r} has no analysis to certify a rounded law"
            ) from None
        law = _rounded(self.K, digits)
        kept = self._with_law(law)
        if kept is not None:
            return kept
        accepted = inspect.signature(analyse).parameters
        given = {**self.settings, "G": self.certificate.get("G")}
        options = {k: v for k, v in given.items() if k in accepted and k not in ("plant",)}
        return analyse(self.plant, law, **options)

    def _command_limit(self):
        """The law's own clip: ``u_max``, except where the certificate bounds the applied
        force (Theorems 4.1/4.2: |m_a u| <= u_max), whose command is not clipped (the actuator
        saturates its force instead, :meth:`actuator_limit`)."""
        return None if self.theorem in MODE_THEOREMS else self.settings.get("u_max")

    def actuator_limit(self):
        """The force limit of the actuator in the certified loop: ``u_max`` on the applied force
        m_a u for the fault-tolerant designs (Theorems 4.1/4.2, whose (4.28) bounds it), None
        for the others (their law clips its command at ``u_max``, :meth:`controller`).

        Returns
        -------
        float or None
            N, the ``force_limit`` :meth:`simulate` runs with.
        """
        return self.settings.get("u_max") if self.theorem in MODE_THEOREMS else None

    def _with_law(self, law):
        """This design with ``law`` in place of its own, when the theorem's inequalities
        rebuilt for ``law`` still hold with this certificate as the witness (the same gamma,
        the norms computed for ``law``); None otherwise."""
        candidate = replace(
            self, K=law, certificate=dict(self.certificate), compile_time=0.0, solve_time=0.0
        )
        candidate.verification = candidate.verify()
        if not candidate.verification.ok:
            return None
        norms = design_file.loop_norms(candidate, design_file.vertex_plants(candidate))
        candidate.hinf_norm, candidate.delayed_hinf_norm = norms
        return candidate

    def certified_delay(self):
        """A constant delay inside the certified range: ``delay_max`` for the delay designs
        (Theorems 3.1-3.4, Chapter 5), None for the delay-free ones.

        Returns
        -------
        Constant or None
            The delay to simulate the certified loop with.
        """
        delay_max = self.settings.get("delay_max")
        return None if delay_max is None else Constant(delay_max)

    def certified_faults(self):
        """The fault process the design was solved for: the Markov chain of its generator and
        mode bounds (Theorems 4.1/4.2, ``MarkovFaults``' own effectiveness), the permanent
        fault of a reliable fuzzy design at the low end of its interval (Theorems 5.1/5.2,
        ``MarkovFaults.fixed``), or None.

        Returns
        -------
        MarkovFaults or None
            The faults to simulate the certified loop with.
        """
        if self.theorem in MODE_THEOREMS:
            return MarkovFaults(self.settings["generator"], tuple(self.settings["modes"]))
        fault = self.settings.get("fault")
        return None if fault is None else MarkovFaults.fixed(*fault)

    def _run(self, plant, controller, delay, faults, options) -> dict:
        """The arguments of a simulation of the certified loop, the caller's ``options``
        overriding the design's."""
        if plant is None:
            plant = self.plant
            if isinstance(plant, list | tuple):
                raise SettingsError(
                    "plant: this design was solved over a list of vertex plants; name the one "
                    "to simulate (plant=...)"
                )
        run = {
            "plant": plant,
            "controller": self.controller() if controller is None else controller,
            "delay": self.certified_delay() if delay is FROM_DESIGN else delay,
            "faults": self.certified_faults() if faults is FROM_DESIGN else faults,
            "force_limit": self.actuator_limit(),
        }
        if isinstance(plant, StateSpace):
            return {**run, **options}  # its z2 is normalised already
        normalisation = {
            k: self.settings[k]
            for k in ("stroke_limit", "tyre_rows")
            if self.settings.get(k) is not None
        }
        return {**run, **normalisation, **options}

    def _substeps(self, run: dict, dt: float, options: dict) -> dict:
        """The run with as many RK4 steps per output step as its loop needs, unless given."""
        if "substeps" in options or options.get("method", "rk4") != "rk4":
            return run
        models, laws = (
            v if isinstance(v, list | tuple) else [v] for v in (run["plant"], run["controller"])
        )
        return {**run, "substeps": max(stable_substeps(m, c, dt) for m in models for c in laws)}

    def simulate(
        self,
        road=None,
        duration: float = DURATION,
        dt: float = DT,
        delay=FROM_DESIGN,
        *,
        plant=None,
        controller=None,
        faults=FROM_DESIGN,
        **options,
    ):
        """Simulates the certified loop: the design's plant under its law, its force limit
        (the law's clip, or for Theorems 4.1/4.2 the actuator's limit on the applied force,
        :meth:`actuator_limit`, as ``force_limit``) and its constraint normalisation.

        Parameters
        ----------
        road : road of :mod:`suspension.roads`, optional
            Flat when None.
        duration, dt : float
            s, as in :func:`suspension.simulate`.
        delay : float or delay profile or None
            The actuator delay; :meth:`certified_delay` unless given.
        plant : QuarterCar, HalfCar, FullCar or StateSpace, optional
            Another plant to run the law on (a car with mass schedules, a vertex); the
            design's own by default. The design's stroke normalisation applies to any car.
        controller : optional
            Another law (for example ``design.controller(u_max=None)``); the design's own by
            default.
        faults : MarkovFaults or None
            :meth:`certified_faults` unless given.
        **options
            Any other argument of :func:`suspension.simulate` (``record_every``, ``method``,
            ``stroke_limit``, ...); each overrides the design's. ``substeps`` defaults to
            as many RK4 steps per output step as the loop's fastest pole needs
            (:func:`suspension.analysis.stable_substeps`): a design's gains can be far stiffer
            than the car.

        Returns
        -------
        SimulationResult
        """
        run = self._run(plant, controller, delay, faults, options)
        run = self._substeps(run, dt, options)
        return simulate(road=road, duration=duration, dt=dt, **run)

    def simulate_batch(
        self,
        road=None,
        duration: float = DURATION,
        dt: float = DT,
        delay=FROM_DESIGN,
        *,
        plant=None,
        controller=None,
        faults=FROM_DESIGN,
        **options,
    ):
        """Runs the certified loop on many roads (or fault paths) in parallel: the arguments
        of :meth:`simulate`, with ``**options`` those of :func:`suspension.simulate_batch`
        (``n_runs``, ``threads``, ...).

        Parameters
        ----------
        road, duration, dt, delay, plant, controller, faults, **options
            As in :meth:`simulate`.

        Returns
        -------
        BatchResult
        """
        run = self._run(plant, controller, delay, faults, options)
        run = self._substeps(run, dt, options)
        return simulate_batch(road=road, duration=duration, dt=dt, **run)

    def __eq__(self, other) -> bool:
        if not isinstance(other, Design):
            return NotImplemented
        return all(same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    __hash__ = None

    def export_c(self, prefix, *, sample_time=None, delay_samples=None, name=None):
        """Writes the certified law (:meth:`controller`, its force limit included) as C99,
        ``<prefix>.h`` and ``<prefix>.c``, for an embedded team
        (:func:`suspension.c_export.export_c`).

        Parameters
        ----------
        prefix : str or Path
            The files' path without the suffix.
        sample_time : float, optional
            T, s: the sample time an output feedback is discretised at (required for it).
        delay_samples : int, optional
            The actuator delay in samples, for an output feedback that reads its own delayed
            state (Theorem 3.4).
        name : str, optional
            The prefix of every C name (the file's name by default).

        Returns
        -------
        (Path, Path)
            The header and the source.
        """
        # vertex plants share their sizes and names: the first stands for them all
        plant = self.plant[0] if isinstance(self.plant, list | tuple) else self.plant
        self._check_exported_delay(sample_time, delay_samples)
        return export_c(
            self.controller(),
            prefix,
            plant=plant,
            sample_time=sample_time,
            delay_samples=delay_samples,
            name=name,
            title=self._export_title(),
        )

    def _check_exported_delay(self, sample_time, delay_samples) -> None:
        """A SettingsError when the exported delay line's delay, ``delay_samples`` samples of
        ``sample_time``, lies outside the interval [0, delay_max] the certificate covers."""
        bound = self.settings.get("delay_max")
        if bound is None or delay_samples is None or sample_time is None:
            return  # no certified delay, or export_c itself refuses what is missing
        try:
            delay = float(delay_samples) * float(sample_time)
        except (TypeError, ValueError):
            return  # export_c names the bad argument
        if not 0 <= delay <= bound * (1 + 1e-12):
            raise SettingsError(
                f"delay_samples: {delay_samples} samples of {sample_time:g} s are a delay of "
                f"{delay:g} s, outside [0, {bound:g}] s, the delays {self.theorem} certifies"
            )

    def _export_title(self) -> str:
        """What the exported C says of the law: its theorem, gamma and, where the certificate
        bounds the applied force rather than the command, that bound."""
        title = f"the law of {self.theorem} (gamma = {self.gamma:.6g})"
        limit = self.actuator_limit()
        if limit is None:
            return title
        return (
            f"{title}; its command is not clipped: the certificate bounds the applied force "
            f"|m_a u| <= {limit:.6g} N, the actuator's own limit"
        )

    def save(self, path):
        """Writes the design to ``path`` as JSON (the format of
        :mod:`suspension.synthesis.design_file`: every field, floats that read back bitwise).

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        Path
            The file written, through a uniquely named temporary file beside it moved into
            place (never half written; concurrent saves of one path each leave a whole file).

        Raises
        ------
        DesignFileError
            The folder does not exist, or the path is a symlink or not a regular file
            (field 'path'): refused before anything is written.
        """
        return design_file.write(self.to_json(), path)

    def to_json(self) -> str:
        """The design as the text of a design file (:meth:`save` writes it).

        Returns
        -------
        str
            The JSON document.
        """
        return design_file.to_json({f.name: getattr(self, f.name) for f in fields(self)})

    @classmethod
    def from_json(cls, text: str, source: str = "<text>") -> Design:
        """The design in ``text`` (a design file's content), every claim of it checked as by
        :meth:`load`.

        Parameters
        ----------
        text : str
            The JSON document.
        source : str
            Where it came from, for messages.

        Returns
        -------
        Design
            The design, its verification rebuilt.

        Raises
        ------
        DesignFileError
            As in :meth:`load`.
        """
        names = [f.name for f in fields(cls)]
        decoded = design_file.from_json(text, names, str(source), VERIFIERS)
        try:
            design = cls(**decoded)
        except SettingsError as e:
            raise DesignFileError(
                f"design file {source}: plant: cannot be used (SettingsError: {e})",
                field="plant",
                source=str(source),
            ) from e
        design_file.check_design(design, str(source))
        return design

    @classmethod
    def load(cls, path) -> Design:
        """The design saved in ``path``, every claim of the file checked
        (:func:`suspension.synthesis.design_file.check_design`): its inequalities rebuilt from
        the file's numbers (:meth:`verify`), gamma, the norms, the sizes, the status.

        Parameters
        ----------
        path : str or Path
            A file written by :meth:`save`.

        Returns
        -------
        Design
            The design, its verification rebuilt.

        Raises
        ------
        DesignFileError
            The file cannot be read, is not a design file of this format version, or holds
            a claim its numbers do not support (attribute ``field``: the field at fault;
            'certificate' when the rebuilt inequalities fail).
        """
        return cls.from_json(design_file.read(path), str(path))

    def __repr__(self) -> str:
        norm = self.hinf_norm
        norm_text = f", hinf_norm={norm:.4f}" if isinstance(norm, float) else ""
        return (
            f"Design({self.theorem}: gamma={_number(self.gamma)}{norm_text}, "
            f"verified={self.verified}, status={self.status!r}, "
            f"solve {_number(self.solve_time, '.2f')} s)"
        )


def _number(value, spec: str = ".4f") -> str:
    """``value`` formatted by ``spec`` when it is a real number, else its repr."""
    return format(value, spec) if isinstance(value, numbers.Real) else repr(value)


ENERGY_GRID_MAX = 10**7
"""The most steps :meth:`Design.road_energy` samples a road at (80 MB of times)."""


def _grid_steps(duration: float, dt: float) -> int:
    """The number of steps of ``dt`` in ``duration``, both checked, at most
    :data:`ENERGY_GRID_MAX`."""
    duration = number(duration, "duration", SettingsError, positive=True)
    dt = number(dt, "dt", SettingsError, positive=True)
    steps = math.ceil(duration / dt - 1e-9)
    if not 1 <= steps <= ENERGY_GRID_MAX:
        raise SettingsError(
            f"dt: expected at most {ENERGY_GRID_MAX} steps of dt in duration = {duration} s, "
            f"got dt = {dt} s"
        )
    return steps


def _rounded(law, digits: int):
    """``law`` (a gain, a list of gains or an OutputFeedback) with every entry rounded to
    ``digits`` significant digits."""

    def r(a):
        a = np.asarray(a, dtype=float)
        return np.vectorize(lambda x: float(f"{x:.{digits - 1}e}"))(a) if a.size else a

    if isinstance(law, OutputFeedback):
        return OutputFeedback(r(law.Ac), r(law.Acd), r(law.Bc), r(law.Cc), C=law.C)
    if isinstance(law, list | tuple):
        return [r(k) for k in law]
    return r(law)


ANALYSES: dict = {}
"""theorem -> the analysis function that certifies a given law under the theorem's settings
(``analysis(plant, law, **settings)``): registered by each theorem module with
:func:`analysis_of`, used by :meth:`Design.rounded`."""


def analysis_of(function, *theorems: str):
    """Registers ``function`` as the analysis counterpart of ``theorems``.

    Parameters
    ----------
    function : callable
        ``function(plant, law, **settings) -> Design``.
    *theorems : str
        The theorems (a synthesis and its own analysis).

    Returns
    -------
    callable
        ``function``, unchanged.
    """
    for theorem in theorems:
        ANALYSES[theorem] = function
    return function


VERIFIERS: dict = {}
"""theorem -> the function rebuilding its inequalities from a Design (the plant, settings,
gains and certificate it carries) in numpy: one per theorem module, registered with
:func:`verifier`. The same function checks a fresh solution and a design read from a file."""


def verifier(*theorems: str):
    """Registers the decorated ``verify(design) -> Verification`` for ``theorems``.

    Parameters
    ----------
    *theorems : str
        The theorems the function rebuilds ('Corollary 4.1', 'Corollary 4.2').

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.
    """

    def register(function):
        for theorem in theorems:
            VERIFIERS[theorem] = function
        return function

    return register


def verified_design(theorem: str, solved, what: str, **fields) -> Design:
    """The Design of a solve, its inequalities rebuilt from what it carries and checked.

    Parameters
    ----------
    theorem : str
        The theorem or corollary.
    solved : Solved
        The solve (:func:`suspension.synthesis.lmi.solve`).
    what : str
        What was solved, for the message of a failed check.
    **fields
        The Design's other fields (its certificate holds every solved matrix, gamma^2 as
        ``g``).

    Returns
    -------
    Design
        The design, its verification attached.

    Raises
    ------
    SynthesisError
        The rebuilt inequalities fail (status 'unverified').
    """
    design = solved_design(theorem, solved, **fields)
    design.verification = design.verify()
    check_verified(design.verification, what, solved.status)
    return design


def solved_design(theorem: str, solved, **fields) -> Design:
    """A Design with the solve's status and times.

    Parameters
    ----------
    theorem : str
        The theorem or corollary.
    solved : Solved
        The solve (:func:`suspension.synthesis.lmi.solve`).
    **fields
        The Design's other fields.

    Returns
    -------
    Design
        The design.
    """
    return Design(
        theorem=theorem,
        status=solved.status,
        compile_time=solved.compile_time,
        solve_time=solved.solve_time,
        **fields,
    )
