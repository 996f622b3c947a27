"""What the commands read from their options: the car (``--model`` or ``--vehicle``), the
settings a vehicle file gives, a saved design, the road and the delay."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import delays, roads
from ..errors import SettingsError
from ..linear import StateSpace
from ..synthesis import load_design
from ..vehicle_file import MODELS, TABLES, read_vehicle

BUMP = {f.name: f.default for f in dataclasses.fields(roads.Bump)}
"""The bump's height (m), length (m) and speed (km/h) where an option does not give them:
the library's own (``roads.Bump()``)."""

DEFAULT_SPEED_KMH = 25.0
"""The speed of the sine and random roads where none is given."""

GRADES = {"iso": roads.iso8608, "thesis": roads.thesis_grade}
"""Road grade letters to G_q(n0): ISO 8608's classes A-H, or the thesis's grades B-E (one ISO
class rougher: the thesis's C is ISO's B, 64e-6 m^3)."""


def add_vehicle(parser, models=tuple(MODELS), tables: str = "Tables 2.1-2.3") -> None:
    """Adds ``--model`` (one of ``models``, the thesis's ``tables``) and ``--vehicle`` (one or
    the other) to ``parser``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--model", choices=list(models), help=f"a car of the thesis ({tables})")
    group.add_argument("--vehicle", metavar="TOML", help="one's own car: a vehicle file")


def vehicle(args, default: str | None = "quarter"):
    """The car and the settings its file gives: ``(model, settings)``, from ``--vehicle``, or
    ``--model`` (no settings), or the ``default`` kind; None for the car when neither is
    given and there is no default.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    default : str or None
        The model kind when neither option is given.
    """
    if args.vehicle is not None:
        car = read_vehicle(args.vehicle)
        return car.plant, car.settings()
    kind = args.model or default
    return (None if kind is None else MODELS[kind]()), {}


def given_once(name: str, option, file_settings: dict) -> dict:
    """``{name: value}`` from the option or the vehicle file, whichever gives it (neither: {});
    both is an error, so that neither silently replaces the other.

    Parameters
    ----------
    name : str
        The setting's name (``stroke_limit``).
    option : object or None
        The option's value (None when not given).
    file_settings : dict
        What the vehicle file gives.
    """
    if option is not None and name in file_settings:
        raise SettingsError(
            f"--{name.replace('_', '-')}: {name} is given by the vehicle file too "
            f"({file_settings[name]!r}); give it once"
        )
    if option is not None:
        return {name: option}
    return {name: file_settings[name]} if name in file_settings else {}


def design(path):
    """The design saved in ``path`` (verified again on loading), or None.

    Parameters
    ----------
    path : str or None
        The ``--design`` option.
    """
    return None if path is None else load_design(path)


def kind_of(model) -> str:
    """'quarter', 'half' or 'full' for a car; 'quarter' for other plants."""
    return next((k for k, cls in MODELS.items() if isinstance(model, cls)), "quarter")


def road(args, kind: str):
    """The road of the options, for a car of ``kind``: a bump's sizes the library's
    (:data:`BUMP`) where no option gives them.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    kind : str
        'quarter', 'half' or 'full'.
    """
    if args.road == "bump":
        given = {"height": args.height, "length": args.length, "speed_kmh": args.speed_kmh}
        return roads.Bump(**{k: v for k, v in given.items() if v is not None})
    speed = DEFAULT_SPEED_KMH if args.speed_kmh is None else args.speed_kmh
    if args.road == "sine":
        return roads.SineSum(speed_kmh=None if kind == "quarter" else speed)
    g_q = GRADES[args.grades](args.grade) if args.g_q is None else args.g_q
    if args.road == "random":
        return roads.RandomRoad(
            g_q, speed, args.seed, convention=args.convention, independent_tracks=kind == "full"
        )
    return roads.SpatialRandomRoad(g_q, speed, args.seed, independent_tracks=kind == "full")


def refuse_unused(file_settings: dict, usable, command: str, why: str) -> None:
    """A SettingsError naming the first setting of the vehicle file that ``command`` cannot
    use (one not in ``usable``), so that no table of the file is silently ignored.

    Parameters
    ----------
    file_settings : dict
        What the vehicle file gives (``Vehicle.settings()``).
    usable : collection of str
        The settings the command uses.
    command : str
        The command, for the message ('simulate', 'design state-feedback').
    why : str
        What the command does instead, for the message.
    """
    for name in file_settings:
        if name not in usable:
            where = f"[{name}]" if name in TABLES else name
            raise SettingsError(
                f"--vehicle: the file's {where} cannot be used by {command} ({why}); remove it "
                "from the file, or use a command that takes it"
            )


def _car_differences(solved, given) -> list[str]:
    """What differs between the car a design was solved for and the given one."""
    if isinstance(solved, StateSpace):
        ss = given.state_space()
        same = all(np.array_equal(getattr(solved, m), getattr(ss, m)) for m in ("A", "B", "B1"))
        return [] if same else ["the matrices A, B, B1 of the design's plant"]
    if type(solved) is not type(given):
        return [f"a {type(solved).__name__} against a {type(given).__name__}"]
    ours, theirs = solved.params, given.params
    return [f"{k} = {ours[k]!r} against {k} = {theirs[k]!r}" for k in ours if ours[k] != theirs[k]]


def _setting_differences(design, file_settings: dict) -> list[str]:
    """The vehicle file's settings that differ from those the design was solved with."""
    differences = []
    for name, value in file_settings.items():
        solved = design.settings.get(name)
        if name == "mass_ranges" and solved is not None:
            solved = {k: tuple(map(float, v)) for k, v in solved.items()}
            value = {k: tuple(map(float, v)) for k, v in value.items()}
        if solved != value:
            differences.append(f"{name} {solved!r} against {name} {value!r}")
    return differences


def off_certificate(design, path: str, model, file_settings: dict, option: str) -> str | None:
    """Why the design saved in ``path`` would run off its certificate on ``model`` (a car
    it was not solved for, or settings of the vehicle file it was not solved with), or None
    when it runs on its own car.

    Parameters
    ----------
    design : Design
        The loaded design.
    path : str
        Its file, for the message.
    model : QuarterCar, HalfCar or FullCar
        The car of ``--vehicle`` or ``--model``.
    file_settings : dict
        The vehicle file's settings.
    option : str
        ``--vehicle`` or ``--model``, for the message.
    """
    if isinstance(design.plant, list | tuple):
        differences = ["a polytope of vertex plants, which no single car can be checked against"]
    else:
        differences = _car_differences(design.plant, model)
    differences += _setting_differences(design, file_settings)
    if not differences:
        return None
    return (
        f"{option}: the design in {path} was solved for another car or settings than "
        f"{option} gives ({'; '.join(differences)}): its certificate does not hold there"
    )


def delay(args):
    """The actuator delay of the options, or None when none is given."""
    if args.delay is not None:
        return delays.Constant(args.delay)
    if args.thesis_delay:
        return delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True)  # Section 3.2.3: 1 + 4|sin t| ms
    return None
