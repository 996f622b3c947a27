"""Vehicle files: one's own car in TOML, for the command line and for scripts.

A file names the model, its parameters (the keyword arguments of :class:`QuarterCar`,
:class:`HalfCar` or :class:`FullCar`, SI units; those left out keep the thesis's values), and
optionally the stroke limit, the tyre-row convention and the ranges of the uncertain masses
the robust designs cover::

    model = "quarter"
    stroke_limit = 0.1           # m (a half or full car may give [front, rear])

    [parameters]
    m_s = 1850.0                 # kg
    m_u = 160.0
    k_s = 62000.0                # N/m
    k_t = 250000.0
    c_s = 3200.0                 # N s/m

    [mass_ranges]                # kg: the polytope, fuzzy and sliding-mode designs
    m_s = [1650.0, 2150.0]

Every key is checked: a misspelt one is an error naming it, never a silently kept default.
Every value too: each parameter, and each end of a mass range, must lie within a factor
:data:`PLAUSIBLE_FACTOR` of the thesis's value (Tables 2.1-2.3; a damping may be zero; the
stroke limit within that factor of the library's 0.08 m), inside
the core's own range (positive or non-negative, finite), and the car built from them must have
finite matrices and static tyre loads and no constraint row that vanishes. The file itself must
be a regular file (a FIFO or a device is refused without being opened for long) of at most
:data:`MAX_BYTES`, UTF-8, with brackets nested at most :data:`MAX_DEPTH` deep. Every error is
a :class:`~suspension.errors.VehicleFileError` naming the file and the key.
"""

from __future__ import annotations

import inspect
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._files import read_text
from ._validate import choice, optional_number
from .errors import SuspensionError, VehicleFileError
from .models import STROKE_LIMIT, TYRE_ROWS, FullCar, HalfCar, QuarterCar
from .uncertainty import polytope_vertices

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

MODELS = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}
"""The model kinds a vehicle file may name."""

KEYS = ("model", "parameters", "stroke_limit", "tyre_rows", "mass_ranges")
"""The keys of a vehicle file."""

TABLES = ("parameters", "mass_ranges")
"""The keys of a vehicle file that are tables."""

MAX_BYTES = 1 << 20
"""The largest vehicle file read, bytes (1 MiB: a car takes a few hundred)."""

MAX_DEPTH = 16
"""The deepest nesting of brackets (arrays, inline tables, table headers) a vehicle file may
have (a car needs 2): checked before parsing, which would recurse that deep."""

PLAUSIBLE_FACTOR = 1e3
"""How far from the thesis's value (Tables 2.1-2.3) a parameter or a mass-range end may lie:
within [value / factor, value * factor] (a laboratory rig of a few kilograms to a truck), so
that every derived quantity (static tyre loads, normalised constraint rows) is finite and
non-zero."""


@dataclass(frozen=True)
class Vehicle:
    """A car read from a vehicle file, with the settings the file gives for it.

    Attributes
    ----------
    plant : QuarterCar, HalfCar or FullCar
        The car.
    stroke_limit : float, (float, float) or None
        The maximum suspension stroke, m, or (front, rear) for a car of two axles (None: the
        library's default).
    tyre_rows : str or None
        'physical' or 'printed' (None: the default).
    mass_ranges : dict or None
        The uncertain masses, {name: (min, max)} in kg.
    path : Path
        The file.
    """

    plant: object
    stroke_limit: float | tuple[float, float] | None
    tyre_rows: str | None
    mass_ranges: dict | None
    path: Path

    def settings(self) -> dict:
        """The settings the file gives (``stroke_limit``, ``tyre_rows``, ``mass_ranges``),
        those it leaves out omitted, as keyword arguments.

        Returns
        -------
        dict
            The keyword arguments.
        """
        given = {
            "stroke_limit": self.stroke_limit,
            "tyre_rows": self.tyre_rows,
            "mass_ranges": self.mass_ranges,
        }
        return {k: v for k, v in given.items() if v is not None}


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise VehicleFileError(f"{where}: [{key}] must be a table, got {_shown(value)}")
    return value


def _shown(value) -> str:
    """``value``'s repr, cut to a line."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _plausible(cls, name: str, value, where: str) -> float:
    """``value`` of the parameter ``name`` of ``cls``, checked against the core's range and
    :data:`PLAUSIBLE_FACTOR`; VehicleFileError naming ``where`` otherwise."""
    (parameter,) = (p for p in cls.PARAMETERS if p.name == name)
    low = 0.0 if parameter.range == "non-negative" else parameter.default / PLAUSIBLE_FACTOR
    high = parameter.default * PLAUSIBLE_FACTOR
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise VehicleFileError(
            f"{where}: expected a number in {parameter.unit}, got {_shown(value)}"
        )
    if not low <= value <= high:
        raise VehicleFileError(
            f"{where}: expected {parameter.description.lower()} in [{low:g}, {high:g}] "
            f"{parameter.unit} (within a factor {PLAUSIBLE_FACTOR:g} of the thesis's "
            f"{parameter.default:g}), got {value!r}"
        )
    return float(value)


def _model(data: dict, where: str):
    kind = data.get("model")
    if not isinstance(kind, str) or kind not in MODELS:
        raise VehicleFileError(
            f"{where}: model: expected one of {list(MODELS)}, got {_shown(kind)}"
        )
    cls = MODELS[kind]
    parameters = _table(data, "parameters", where)
    known = list(inspect.signature(cls).parameters)
    unknown = [name for name in parameters if name not in known]
    if unknown:
        raise VehicleFileError(
            f"{where}: parameters.{_shown(unknown[0])[1:-1]}: not a parameter of "
            f"{cls.__name__}; expected among {known}"
        )
    checked = {
        name: _plausible(cls, name, value, f"{where}: parameters.{name}")
        for name, value in parameters.items()
    }
    try:
        model = cls(**checked)
    except SuspensionError as e:
        raise VehicleFileError(f"{where}: parameters: {e}") from e
    _check_derived(model, f"{where}: parameters")
    return model


def _check_derived(model, where: str) -> None:
    """VehicleFileError unless the car's matrices and static tyre loads are finite and each
    of its constraint rows (stroke, tyre load) is non-zero."""
    plant = model.state_space()
    matrices = (plant.A, plant.B, plant.B1, plant.C1, plant.D1, plant.C2, plant.D2)
    loads = np.atleast_1d(
        model.static_tyre_load() if isinstance(model, QuarterCar) else model.static_tyre_loads()
    )
    finite = all(np.isfinite(m).all() for m in matrices) and np.isfinite(loads).all()
    if not finite or not (loads > 0).all() or not np.abs(plant.C2).sum(axis=1).all():
        raise VehicleFileError(
            f"{where}: the car's matrices or static tyre loads are not finite and non-zero "
            "(the masses, stiffnesses and g too far apart)"
        )


def _mass_ranges(data: dict, model, where: str) -> dict | None:
    if "mass_ranges" not in data:
        return None
    table = _table(data, "mass_ranges", where)
    if not table:
        raise VehicleFileError(
            f"{where}: mass_ranges: expected at least one mass and its [min, max], got none"
        )
    ranges = {}
    for name, bounds in table.items():
        key = f"{where}: mass_ranges.{_shown(name)[1:-1]}"
        if name not in model.mass_names:
            raise VehicleFileError(
                f"{key}: not a mass of {type(model).__name__}; expected among "
                f"{list(model.mass_names)}"
            )
        if not (isinstance(bounds, list) and len(bounds) == 2):
            raise VehicleFileError(f"{key}: expected [min, max], got {_shown(bounds)}")
        ranges[name] = tuple(_plausible(type(model), name, b, key) for b in bounds)
        if ranges[name][0] > ranges[name][1]:
            raise VehicleFileError(f"{key}: expected min <= max, got {bounds!r}")
    try:
        vertices = polytope_vertices(model, ranges)
    except SuspensionError as e:
        raise VehicleFileError(f"{where}: mass_ranges: {e}") from e
    for vertex in vertices:
        _check_derived(vertex, f"{where}: mass_ranges")
    return ranges


def read_vehicle(path) -> Vehicle:
    """The car and settings of a vehicle file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file in the form above.

    Returns
    -------
    Vehicle

    Raises
    ------
    VehicleFileError
        ``path`` is not a path; the file cannot be read, is not a regular file, is larger than
        :data:`MAX_BYTES`, is not UTF-8, nests deeper than :data:`MAX_DEPTH` or is not TOML;
        it has an unknown key or model, or a parameter, setting or mass range that is not
        the model's or out of its plausible range.
    """
    if not isinstance(path, str | os.PathLike) or os.fspath(path) in ("", b""):
        raise VehicleFileError(
            f"vehicle: expected the path of a TOML file (a str or a Path), got {_shown(path)}"
        )
    path = Path(os.fsdecode(path))
    where = str(path)
    data = _parsed(_text(path), where)
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise VehicleFileError(
            f"{where}: {_shown(unknown[0])[1:-1]}: unknown key; expected among {list(KEYS)}"
        )
    model = _model(data, where)
    return Vehicle(
        plant=model,
        stroke_limit=_stroke_limit(data, model, where),
        tyre_rows=_setting(choice, data, "tyre_rows", where, TYRE_ROWS),
        mass_ranges=_mass_ranges(data, model, where),
        path=path,
    )


def _setting(check, data: dict, key: str, where: str, *args, **kwargs):
    """``data[key]`` passed through the validator ``check`` (None when left out), its error a
    VehicleFileError naming the file and the key."""
    if data.get(key) is None:
        return None
    try:
        return check(data[key], f"{where}: {key}", VehicleFileError, *args, **kwargs)
    except (TypeError, ValueError) as e:
        if isinstance(e, VehicleFileError):
            raise
        raise VehicleFileError(f"{where}: {key}: {e}") from e


def _stroke_limit(data: dict, model, where: str):
    """The file's stroke limit, m: one number, or a [front, rear] pair for a car of two axles,
    each within :data:`PLAUSIBLE_FACTOR` of the library's ``STROKE_LIMIT`` (None when left
    out)."""
    given = data.get("stroke_limit")
    if isinstance(given, list) and len(given) == 2 and not isinstance(model, QuarterCar):
        return tuple(_one_stroke_limit({"stroke_limit": v}, where) for v in given)
    return _one_stroke_limit(data, where)


def _one_stroke_limit(data: dict, where: str) -> float | None:
    """``data["stroke_limit"]`` as one plausible stroke limit, m (None when left out)."""
    limit = _setting(optional_number, data, "stroke_limit", where, positive=True)
    low, high = STROKE_LIMIT / PLAUSIBLE_FACTOR, STROKE_LIMIT * PLAUSIBLE_FACTOR
    if limit is not None and not low <= limit <= high:
        raise VehicleFileError(
            f"{where}: stroke_limit: expected a stroke in [{low:g}, {high:g}] m (within a "
            f"factor {PLAUSIBLE_FACTOR:g} of the library's {STROKE_LIMIT:g}), got {limit!r}"
        )
    return limit


def _text(path: Path) -> str:
    """The text of the regular file ``path``, read without blocking and at most
    :data:`MAX_BYTES` long (:func:`suspension._files.read_text`); VehicleFileError
    otherwise."""
    return read_text(path, _file_error, MAX_BYTES)


def _file_error(message: str) -> VehicleFileError:
    """The reader's message about the file, as a vehicle file's error."""
    return VehicleFileError(f"vehicle: {message.removeprefix('path: ')}")


def _parsed(text: str, where: str) -> dict:
    """The TOML ``text`` parsed, after its nesting was checked against :data:`MAX_DEPTH`."""
    depth = nesting_depth(text)
    if depth > MAX_DEPTH:
        raise VehicleFileError(
            f"vehicle: {where} nests brackets {depth} deep, more than the {MAX_DEPTH} a "
            "vehicle file may"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise VehicleFileError(f"vehicle: {where} is not a TOML file: {e}") from e


def nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in the TOML ``text``, outside its comments and
    quoted strings (an upper bound of the parser's recursion).

    Parameters
    ----------
    text : str
        TOML text.

    Returns
    -------
    int
        The depth (0 for a file of plain keys, 1 for a table header or a flat array).
    """
    depth = deepest = 0
    quote = None
    escaped = False
    for char in text:
        if quote == "#":
            quote = None if char == "\n" else quote
        elif quote is not None:
            if escaped:
                escaped = False
            elif char == "\\" and quote == '"':
                escaped = True
            elif char == quote:
                quote = None
        elif char in "\"'#":
            quote = char
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth = max(depth - 1, 0)
    return deepest


__all__ = [
    "KEYS",
    "MAX_BYTES",
    "MAX_DEPTH",
    "MODELS",
    "PLAUSIBLE_FACTOR",
    "TABLES",
    "Vehicle",
    "nesting_depth",
    "read_vehicle",
]
