"""Vehicle files: one's own car in TOML, for the command line and for scripts.

A file names the model, its parameters (the keyword arguments of :class:`QuarterCar`,
:class:`HalfCar` or :class:`FullCar`, SI units; those left out keep the thesis's values), and
optionally the stroke limit, the tyre-row convention and the ranges of the uncertain masses
the robust designs cover::

    model = "quarter"
    stroke_limit = 0.1           # m

    [parameters]
    m_s = 1850.0                 # kg
    m_u = 160.0
    k_s = 62000.0                # N/m
    k_t = 250000.0
    c_s = 3200.0                 # N s/m

    [mass_ranges]                # kg: the polytope, fuzzy and sliding-mode designs
    m_s = [1650.0, 2150.0]

Every key is checked: a misspelt one is an error naming it, never a silently kept default.
"""

from __future__ import annotations

import inspect
import sys
from dataclasses import dataclass
from pathlib import Path

from ._validate import choice, optional_number
from .errors import ModelError, SettingsError
from .models import TYRE_ROWS, FullCar, HalfCar, QuarterCar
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


@dataclass(frozen=True)
class Vehicle:
    """A car read from a vehicle file, with the settings the file gives for it.

    Attributes
    ----------
    model : QuarterCar, HalfCar or FullCar
        The car.
    stroke_limit : float or None
        The maximum suspension stroke, m (None: the library's default).
    tyre_rows : str or None
        'physical' or 'printed' (None: the default).
    mass_ranges : dict or None
        The uncertain masses, {name: (min, max)} in kg.
    path : Path
        The file.
    """

    model: object
    stroke_limit: float | None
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
        raise SettingsError(f"{where}: [{key}] must be a table, got {value!r}")
    return value


def _model(data: dict, where: str):
    kind = data.get("model")
    if kind not in MODELS:
        raise SettingsError(f"{where}: model: expected one of {list(MODELS)}, got {kind!r}")
    cls = MODELS[kind]
    parameters = _table(data, "parameters", where)
    known = list(inspect.signature(cls).parameters)
    unknown = [name for name in parameters if name not in known]
    if unknown:
        raise ModelError(
            f"{where}: parameters.{unknown[0]}: not a parameter of {cls.__name__}; "
            f"expected among {known}"
        )
    return cls(**parameters)


def _mass_ranges(data: dict, model, where: str) -> dict | None:
    if "mass_ranges" not in data:
        return None
    table = _table(data, "mass_ranges", where)
    ranges = {}
    for name, bounds in table.items():
        if not (isinstance(bounds, list) and len(bounds) == 2):
            raise ModelError(f"{where}: mass_ranges.{name}: expected [min, max], got {bounds!r}")
        ranges[name] = tuple(bounds)
    polytope_vertices(model, ranges)  # checks the names and the ranges
    return ranges


def read_vehicle(path) -> Vehicle:
    """The car and settings of a vehicle file.

    Parameters
    ----------
    path : str or Path
        A TOML file in the form above.

    Returns
    -------
    Vehicle

    Raises
    ------
    SettingsError
        The file cannot be read, is not TOML, or has an unknown key or model.
    ModelError
        A parameter or a mass range is not the model's, or out of its range.
    """
    path = Path(path)
    where = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise SettingsError(f"vehicle: cannot read {where}: {e.strerror or e}") from e
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise SettingsError(f"vehicle: {where} is not a TOML file: {e}") from e
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise SettingsError(f"{where}: {unknown[0]}: unknown key; expected among {list(KEYS)}")
    model = _model(data, where)
    tyre_rows = data.get("tyre_rows")
    return Vehicle(
        model=model,
        stroke_limit=optional_number(
            data.get("stroke_limit"), f"{where}: stroke_limit", ModelError, positive=True
        ),
        tyre_rows=None
        if tyre_rows is None
        else choice(tyre_rows, f"{where}: tyre_rows", ModelError, TYRE_ROWS),
        mass_ranges=_mass_ranges(data, model, where),
        path=path,
    )


__all__ = ["KEYS", "MODELS", "TABLES", "Vehicle", "read_vehicle"]
