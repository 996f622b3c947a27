"""Designs as files: a documented, versioned, human-readable JSON format, read back bitwise and
verified again on load.

The file is one JSON object::

    {"format": "suspension-design", "format_version": 1, "library_version": "0.4.0",
     "design": {"theorem": ..., "K": ..., "gamma": ..., "plant": ..., "settings": {...},
                "certificate": {...}, "status": ..., "compile_time": ..., "solve_time": ...,
                "verification": {...}, "hinf_norm": ..., "delayed_hinf_norm": ...}}

Plain numbers, strings, booleans, None, lists and string-keyed objects are themselves. Floats are
written as Python's shortest repr, which reads back to the same bits. Other values are objects
with one marker key:

- ``{"__array__": nested lists, "shape": [...]}``: a float64 array (the shape keeps empty ones);
- ``{"__float__": "inf" | "-inf" | "nan"}``: a float JSON cannot write;
- ``{"__tuple__": [...]}``: a tuple (a (front, rear) stroke limit, a (lo, hi) pair);
- ``{"__dict__": [[key, value], ...]}``: a dict whose keys are not strings (``delayed_hinf_norm``
  is keyed by the delay in s);
- ``{"__car__": "QuarterCar" | "HalfCar" | "FullCar", "params": {...}, "schedules": {...}}``;
- ``{"__schedule__": "SinusoidalMass" | "SampledMass", ...fields}``;
- ``{"__state_space__": {...every field of StateSpace}}``;
- ``{"__law__": "OutputFeedback", "Ac", "Acd", "Bc", "Cc", "C", "u_max"}``.

``Design.load`` rebuilds the theorem's inequalities from the plant, settings, gains and
certificate (``Design.verify``): a file whose numbers were altered so that they no longer hold is
a SynthesisError (status 'unverified'), never a design.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields
from pathlib import Path

import numpy as np

from .._version import __version__
from ..controllers import OutputFeedback
from ..errors import SettingsError
from ..linear import StateSpace
from ..models import FullCar, HalfCar, QuarterCar, SampledMass, SinusoidalMass
from .lmi import Verification

FORMAT = "suspension-design"
"""The ``format`` of every design file."""

FORMAT_VERSION = 1
"""The version of the format this library writes and reads."""

CARS = {cls.__name__: cls for cls in (QuarterCar, HalfCar, FullCar)}
SCHEDULES = {cls.__name__: cls for cls in (SinusoidalMass, SampledMass)}


def encode(value):
    """``value`` as JSON-ready data (see the module's format).

    Parameters
    ----------
    value : object
        A design's field: numbers, arrays, tuples, dicts, plants, laws, nested.
    """
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else {"__float__": repr(v)}
    if isinstance(value, np.ndarray):
        return {"__array__": encode(value.tolist()), "shape": list(value.shape)}
    if isinstance(value, tuple):
        return {"__tuple__": [encode(v) for v in value]}
    if isinstance(value, list):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        if all(isinstance(k, str) for k in value):
            return {k: encode(v) for k, v in value.items()}
        return {"__dict__": [[encode(k), encode(v)] for k, v in value.items()]}
    if isinstance(value, QuarterCar | HalfCar | FullCar):
        return _encode_car(value)
    if isinstance(value, SinusoidalMass | SampledMass):
        return {"__schedule__": type(value).__name__, **_fields(value)}
    if isinstance(value, StateSpace):
        return {"__state_space__": _fields(value)}
    if isinstance(value, OutputFeedback):
        return {"__law__": "OutputFeedback", **{k: encode(v) for k, v in vars(value).items()}}
    if isinstance(value, Verification):
        return encode(value.margins)
    raise SettingsError(f"design: cannot write a {type(value).__name__} to a design file")


def _fields(obj) -> dict:
    return {f.name: encode(getattr(obj, f.name)) for f in fields(obj)}


def _encode_car(car) -> dict:
    schedules = {k: encode(v) for k, v in car.schedules.items()}
    params = {k: v for k, v in car.params.items() if k not in schedules}
    return {"__car__": type(car).__name__, "params": encode(params), "schedules": schedules}


def decode(data):
    """The value ``data`` (read from a design file) stands for: the inverse of :func:`encode`.

    Parameters
    ----------
    data : object
        Parsed JSON.
    """
    if isinstance(data, list):
        return [decode(v) for v in data]
    if not isinstance(data, dict):
        return data
    if "__array__" in data:
        return np.array(decode(data["__array__"]), dtype=np.float64).reshape(data["shape"])
    if "__float__" in data:
        return float(data["__float__"])
    if "__tuple__" in data:
        return tuple(decode(v) for v in data["__tuple__"])
    if "__dict__" in data:
        return {decode(k): decode(v) for k, v in data["__dict__"]}
    if "__car__" in data:
        params = {**decode(data["params"]), **decode(data["schedules"])}
        return CARS[data["__car__"]](**params)
    if "__schedule__" in data:
        kind = SCHEDULES[data["__schedule__"]]
        return kind(**{k: decode(v) for k, v in data.items() if k != "__schedule__"})
    if "__state_space__" in data:
        return StateSpace(**decode(data["__state_space__"]))
    if "__law__" in data:
        return OutputFeedback(**{k: decode(v) for k, v in data.items() if k != "__law__"})
    return {k: decode(v) for k, v in data.items()}


def to_json(values: dict) -> str:
    """The text of a design file holding a design's fields ``values`` (name -> value).

    Parameters
    ----------
    values : dict
        Every field of the design.
    """

    document = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "library_version": __version__,
        "design": {name: encode(v) for name, v in values.items()},
    }
    return json.dumps(document, indent=1, allow_nan=False)


def from_json(text: str, names, source: str = "design") -> dict:
    """The fields (name -> value) a design file's text holds.

    Parameters
    ----------
    text : str
        The file's text.
    names : sequence of str
        The fields a design has: the file must hold exactly these.
    source : str
        Where it came from, for messages.

    Raises
    ------
    SettingsError
        Not a design file of this format version, or a malformed one.
    """
    try:
        document = json.loads(text)
    except json.JSONDecodeError as e:
        raise SettingsError(f"{source}: not a design file (JSON: {e})") from e
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise SettingsError(f'{source}: not a design file (no "format": "{FORMAT}")')
    if document.get("format_version") != FORMAT_VERSION:
        raise SettingsError(
            f"{source}: design file format version {document.get('format_version')!r}, this "
            f"library reads version {FORMAT_VERSION}"
        )
    body = document.get("design")
    if not isinstance(body, dict) or set(body) != set(names):
        raise SettingsError(f"{source}: a design file holds the fields {list(names)}")
    try:
        values = {name: decode(body[name]) for name in names}
    except (KeyError, TypeError, ValueError) as e:
        raise SettingsError(f"{source}: a malformed design ({type(e).__name__}: {e})") from e
    values["verification"] = Verification(values["verification"])
    return values


def write(text: str, path) -> Path:
    """Writes ``text`` to ``path`` through a temporary file beside it, moved into place, so
    that the file is never half written.

    Parameters
    ----------
    text : str
        The file's text.
    path : str or Path
        The file.
    """
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    try:
        partial.write_text(text)
        partial.replace(path)
    except OSError as e:
        raise SettingsError(f"path: cannot write {path}: {e.strerror}") from e
    return path


def read(path) -> str:
    """The text of the file ``path``.

    Parameters
    ----------
    path : str or Path
        The file.

    Raises
    ------
    SettingsError
        It cannot be read.
    """
    try:
        return Path(path).read_text()
    except OSError as e:
        raise SettingsError(f"path: cannot read {path}: {e.strerror}") from e
