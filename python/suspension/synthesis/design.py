"""The result of a synthesis or an analysis: the plant and every setting it was solved for, the
gains, gamma, the certificate, the solver's facts and the independent verification; and the
certified loop itself, as a controller and as a simulation."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from .._compare import same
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
from ..errors import SettingsError
from ..faults import MarkovFaults
from ..linear import StateSpace
from ..sim import DT, DURATION, simulate, simulate_batch
from . import design_file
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
            The force limit (N); the design's own (``settings["u_max"]``, None where the
            theorem has no force constraint) unless given; None removes it.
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
        limit = self.settings.get("u_max") if u_max is FROM_DESIGN else u_max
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
        and its constraint normalisation.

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
        plant = None if isinstance(self.plant, list | tuple) else self.plant
        return export_c(
            self.controller(),
            prefix,
            plant=plant,
            sample_time=sample_time,
            delay_samples=delay_samples,
            name=name,
            title=f"the law of {self.theorem} (gamma = {self.gamma:.6g})",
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
            The file written.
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
        """The design in ``text`` (a design file's content), verified again as by :meth:`load`.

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
        SettingsError, SynthesisError
            As in :meth:`load`.
        """
        names = [f.name for f in fields(cls)]
        design = cls(**design_file.from_json(text, names, source))
        design.verification = design.verify()
        check_verified(design.verification, f"{source}: {design.theorem}", design.status)
        return design

    @classmethod
    def load(cls, path) -> Design:
        """The design saved in ``path``, its inequalities rebuilt from the file's numbers and
        checked (:meth:`verify`).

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
        SettingsError
            The file cannot be read or is not a design file of this format version.
        SynthesisError
            The design's inequalities do not hold (status 'unverified').
        """
        return cls.from_json(design_file.read(path), str(path))

    def __repr__(self) -> str:
        norm = self.hinf_norm
        norm_text = f", hinf_norm={norm:.4f}" if isinstance(norm, float) else ""
        return (
            f"Design({self.theorem}: gamma={self.gamma:.4f}{norm_text}, verified={self.verified}, "
            f"status={self.status!r}, solve {self.solve_time:.2f} s)"
        )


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
