"""What the commands read from their options: the car (``--model`` or ``--vehicle``), the
settings a vehicle file gives, a saved design, the road and the delay."""

from __future__ import annotations

from .. import delays, roads
from ..errors import SettingsError
from ..synthesis import load_design
from ..vehicle_file import MODELS, read_vehicle

DEFAULT_BUMPS = {"quarter": (0.06, 5.0, 30.0), "half": (0.1, 2.0, 10.0), "full": (0.1, 2.0, 10.0)}
"""The thesis's bump for each model (Sections 4.4, 3.2.3 and a full-car analogue): height (m),
length (m), speed (km/h)."""

DEFAULT_SPEED_KMH = 25.0
"""The speed of the sine and random roads where none is given."""

GRADES = {"iso": roads.iso8608, "thesis": roads.thesis_grade}
"""Road grade letters to G_q(n0): ISO 8608's classes A-H, or the thesis's grades B-E (one ISO
class rougher: the thesis's C is ISO's B, 64e-6 m^3)."""


def add_vehicle(parser) -> None:
    """Adds ``--model`` and ``--vehicle`` (one or the other) to ``parser``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--model", choices=list(MODELS), help="a car of the thesis (Tables 2.1-2.3)")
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
        return car.model, car.settings()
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
    """'quarter', 'half' or 'full' for a car; 'quarter' for other plants (whose default bump
    is the quarter car's)."""
    return next((k for k, cls in MODELS.items() if isinstance(model, cls)), "quarter")


def road(args, kind: str):
    """The road of the options, for a car of ``kind``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    kind : str
        'quarter', 'half' or 'full'.
    """
    if args.road == "bump":
        height, length, speed = DEFAULT_BUMPS[kind]
        return roads.Bump(
            height if args.height is None else args.height,
            length if args.length is None else args.length,
            speed if args.speed_kmh is None else args.speed_kmh,
        )
    speed = DEFAULT_SPEED_KMH if args.speed_kmh is None else args.speed_kmh
    if args.road == "sine":
        return roads.SineSum(speed_kmh=None if kind == "quarter" else speed)
    g_q = GRADES[args.grades](args.grade) if args.g_q is None else args.g_q
    if args.road == "random":
        return roads.RandomRoad(
            g_q, speed, args.seed, convention=args.convention, independent_tracks=kind == "full"
        )
    return roads.SpatialRandomRoad(g_q, speed, args.seed, independent_tracks=kind == "full")


def delay(args):
    """The actuator delay of the options, or None when none is given."""
    if args.delay is not None:
        return delays.Constant(args.delay)
    if args.thesis_delay:
        return delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True)  # Section 3.2.3: 1 + 4|sin t| ms
    return None
