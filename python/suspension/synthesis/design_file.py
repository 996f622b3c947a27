"""Designs as files: a documented, versioned, human-readable JSON format, read back bitwise and
verified again on load.

The file is one JSON object::

    {"format": "suspension-design", "format_version": 2, "library_version": "0.4.0",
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

Reading is strict and bounded (:mod:`suspension._files`): a regular file of at most
:data:`MAX_BYTES`, UTF-8, strict JSON nested at most :data:`MAX_DEPTH` deep; every marker
object holds exactly its keys; every string is printable and at most :data:`MAX_NAME`
characters; every array's declared shape is checked against its entries (at most
:data:`MAX_ELEMENTS`) before the array is built.

``Design.load`` then checks every claim of the file against what the synthesis would have
computed (:func:`check_design`): the theorem is a registered one; the gains have the plant's
sizes and count; the theorem's inequalities, rebuilt from the plant, settings, gains and
certificate (``Design.verify``, which rebuilds them from the law that runs), all hold (a NaN
margin is no proof); ``gamma`` is the one the certificate proves
(:func:`certified_gamma`); ``hinf_norm`` and ``delayed_hinf_norm`` are the norms of the
stored loop, recomputed as the synthesis computes them, to a relative :data:`NORM_RTOL`; the
status is one the synthesis accepts; the times are finite and non-negative. Anything else is
a :class:`~suspension.errors.DesignFileError` naming the field and the file, never a design.
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import fields
from pathlib import Path

import numpy as np

from .. import _files
from .._version import __version__
from ..analysis import delayed_hinf_norms, output_feedback_hinf_norm, state_feedback_hinf_norm
from ..controllers import OutputFeedback, StateFeedback
from ..errors import DesignFileError, SettingsError, SuspensionError
from ..linear import NAME_LENGTH_MAX, StateSpace
from ..models import FullCar, HalfCar, QuarterCar, SampledMass, SinusoidalMass
from ..uncertainty import polytope
from ._common import effectiveness_midpoint, plant_of, rule_plants
from .lmi import ACCEPTED, SOLVERS, Verification

FORMAT = "suspension-design"
"""The ``format`` of every design file."""

FORMAT_VERSION = 2
"""The version of the format this library writes and reads."""

MAX_BYTES = 16 * 2**20
"""The largest design file read, bytes (16 MiB; the thesis's designs take 2-25 kB)."""

MAX_DEPTH = 32
"""The deepest nesting of JSON arrays and objects in a design file (the library's own
designs nest at most 7 deep)."""

MAX_NAME = NAME_LENGTH_MAX
"""The longest string in a design file (names, settings), characters: a channel's longest name."""

MAX_ELEMENTS = 2**20
"""The most entries of one array in a design file."""

NORM_RTOL = 1e-6
"""The relative tolerance of a stored ``hinf_norm`` or ``delayed_hinf_norm`` against the one
recomputed on load: the frequency search finds the peak to about 1e-10 relative, and another
machine's linear algebra may move the last digits of its eigenvalues."""

CARS = {cls.__name__: cls for cls in (QuarterCar, HalfCar, FullCar)}
SCHEDULES = {cls.__name__: cls for cls in (SinusoidalMass, SampledMass)}
FLOATS = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
"""The values of the ``__float__`` marker."""

STATE_FEEDBACK_THEOREMS = ("Corollary 4.1", "Corollary 4.2", "Theorem 3.1", "Theorem 3.2")
OUTPUT_FEEDBACK_THEOREMS = ("Corollary 3.1", "Corollary 3.2", "Theorem 3.3", "Theorem 3.4")

NUMERIC_SETTINGS = (
    "rho",
    "u_max",
    "margin",
    "delay_min",
    "delay_max",
    "mu",
    "force_scale",
    "theta_r",
    "s_bound",
    "fault_ratio",
)
"""The settings that are a finite number (or None) wherever a theorem records them."""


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


class _Reader:
    """The inverse of :func:`encode` for the data of the file ``source``, every value checked
    before it is built; a malformed one is a DesignFileError naming its field."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, problem: str) -> DesignFileError:
        """The error of ``field``."""
        return DesignFileError(
            f"design file {self.source}: {field}: {problem}", field=field, source=self.source
        )

    def decode(self, data, field: str):
        """The value ``data`` at ``field`` stands for."""
        if isinstance(data, str):
            return self.string(data, field)
        if isinstance(data, list):
            return [self.decode(v, f"{field}[{i}]") for i, v in enumerate(data)]
        if not isinstance(data, dict):
            return data
        for marker, build in self.MARKERS.items():
            if marker in data:
                try:
                    return build(self, data, field)
                except DesignFileError:
                    raise
                except (SuspensionError, TypeError, ValueError, ArithmeticError) as e:
                    raise self.fail(field, f"not a valid {marker} ({e})") from e
        return {self.string(k, field): self.decode(v, f"{field}.{k}") for k, v in data.items()}

    def string(self, text: str, field: str) -> str:
        """``text``, printable and at most MAX_NAME characters."""
        if len(text) > MAX_NAME or not text.isprintable():
            raise self.fail(
                field,
                f"expected a printable string of at most {MAX_NAME} characters, got "
                f"{text[:40]!r}{'...' if len(text) > 40 else ''}",
            )
        return text

    def keys(self, data: dict, field: str, expected: set) -> None:
        """Refuses a marker object whose keys are not ``expected``."""
        if set(data) != expected:
            raise self.fail(field, f"expected the keys {sorted(expected)}, got {sorted(data)}")

    def array(self, data: dict, field: str) -> np.ndarray:
        self.keys(data, field, {"__array__", "shape"})
        shape = data["shape"]
        if (
            not isinstance(shape, list)
            or len(shape) > 4
            or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in shape)
        ):
            raise self.fail(field, f"expected a shape of at most 4 sizes, got {shape!r}")
        if math.prod(shape) > MAX_ELEMENTS:
            raise self.fail(field, f"shape {shape}: more than {MAX_ELEMENTS} entries")
        self.entries(data["__array__"], shape, field)
        return np.array(data["__array__"], dtype=np.float64).reshape(shape)

    def entries(self, entries, shape: list, field: str) -> None:
        """Refuses nested lists that are not of ``shape`` or hold anything but numbers."""
        if not shape:
            if isinstance(entries, bool) or not isinstance(entries, int | float):
                raise self.fail(field, f"expected a number, got {type(entries).__name__}")
            return
        if not isinstance(entries, list) or len(entries) != shape[0]:
            raise self.fail(field, f"the entries do not have the declared shape {shape}")
        for row in entries:
            self.entries(row, shape[1:], field)

    def number(self, data: dict, field: str) -> float:
        self.keys(data, field, {"__float__"})
        if not isinstance(data["__float__"], str) or data["__float__"] not in FLOATS:
            raise self.fail(field, f"expected one of {list(FLOATS)}, got {data['__float__']!r}")
        return FLOATS[data["__float__"]]

    def tuple(self, data: dict, field: str) -> tuple:
        self.keys(data, field, {"__tuple__"})
        if not isinstance(data["__tuple__"], list):
            raise self.fail(field, "expected a list")
        return tuple(self.decode(data["__tuple__"], field))

    def mapping(self, data: dict, field: str) -> dict:
        self.keys(data, field, {"__dict__"})
        pairs = data["__dict__"]
        if not isinstance(pairs, list) or not all(
            isinstance(p, list) and len(p) == 2 for p in pairs
        ):
            raise self.fail(field, "expected a list of [key, value] pairs")
        keys = [self.decode(k, field) for k, _ in pairs]
        if not all(isinstance(k, str) or _real(k) for k in keys) or len(set(keys)) != len(keys):
            raise self.fail(field, "expected distinct keys, each a number or a string")
        return {k: self.decode(v, f"{field}[{k!r}]") for k, (_, v) in zip(keys, pairs)}

    def car(self, data: dict, field: str):
        self.keys(data, field, {"__car__", "params", "schedules"})
        kind = CARS.get(data["__car__"]) if isinstance(data["__car__"], str) else None
        if kind is None or not all(isinstance(data[k], dict) for k in ("params", "schedules")):
            raise self.fail(field, f"expected a car of {list(CARS)} with params and schedules")
        params = self.decode(data["params"], f"{field}.params")
        return kind(**params, **self.decode(data["schedules"], f"{field}.schedules"))

    def schedule(self, data: dict, field: str):
        name = data["__schedule__"]
        kind = SCHEDULES.get(name) if isinstance(name, str) else None
        if kind is None:
            raise self.fail(field, f"expected a schedule of {list(SCHEDULES)}")
        return kind(**{k: self.decode(v, f"{field}.{k}") for k, v in data.items() if k[:2] != "__"})

    def state_space(self, data: dict, field: str) -> StateSpace:
        self.keys(data, field, {"__state_space__"})
        if not isinstance(data["__state_space__"], dict):
            raise self.fail(field, "expected the fields of a StateSpace")
        return StateSpace(**self.decode(data["__state_space__"], field))

    def law(self, data: dict, field: str) -> OutputFeedback:
        if data["__law__"] != "OutputFeedback":
            raise self.fail(field, f"expected an OutputFeedback, got {data['__law__']!r}")
        return OutputFeedback(
            **{k: self.decode(v, f"{field}.{k}") for k, v in data.items() if k != "__law__"}
        )

    MARKERS = {
        "__array__": array,
        "__float__": number,
        "__tuple__": tuple,
        "__dict__": mapping,
        "__car__": car,
        "__schedule__": schedule,
        "__state_space__": state_space,
        "__law__": law,
    }


def decode(data, source: str = "<data>"):
    """The value ``data`` (read from a design file) stands for: the inverse of :func:`encode`.

    Parameters
    ----------
    data : object
        Parsed JSON.
    source : str
        Where it came from, for messages.

    Raises
    ------
    DesignFileError
        A malformed value (the field named).
    """
    return _Reader(source).decode(data, "design")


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


def from_json(text: str, names, source: str = "design", theorems=()) -> dict:
    """The fields (name -> value) a design file's text holds, each of its expected type.

    Parameters
    ----------
    text : str
        The file's text.
    names : sequence of str
        The fields a design has: the file must hold exactly these.
    source : str
        Where it came from, for messages.
    theorems : collection of str
        The registered theorems.

    Raises
    ------
    DesignFileError
        Not strict JSON, not a design file of this format version, or a malformed one (the
        field named).
    """
    reader = _Reader(source)
    if isinstance(text, str) and len(text) > MAX_BYTES:
        raise reader.fail("text", f"more than {MAX_BYTES} characters")
    document = _files.loads_json(text, lambda m: reader.fail("text", m), MAX_DEPTH)
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise reader.fail("format", f'not a design file (no "format": "{FORMAT}")')
    if document.get("format_version") != FORMAT_VERSION:
        raise reader.fail(
            "format_version",
            f"design file format version {document.get('format_version')!r}, this library "
            f"reads version {FORMAT_VERSION}",
        )
    body = document.get("design")
    if not isinstance(body, dict) or set(body) != set(names):
        raise reader.fail("design", f"a design file holds the fields {list(names)}")
    values = {name: reader.decode(body[name], name) for name in names}
    _check_fields(values, reader, theorems)
    values["verification"] = Verification(dict(values["verification"]))
    return values


def _check_fields(values: dict, reader: _Reader, theorems) -> None:
    """Refuses a field of the wrong type (the checks needing no computation)."""
    if not isinstance(values["theorem"], str) or values["theorem"] not in theorems:
        raise reader.fail(
            "theorem", f"expected one of {sorted(theorems)}, got {values['theorem']!r}"
        )
    if values["status"] not in ACCEPTED:
        raise reader.fail(
            "status",
            f"expected a status the synthesis accepts {ACCEPTED}, got {values['status']!r}",
        )
    for name in ("compile_time", "solve_time"):
        if not _real(values[name]) or not 0 <= values[name] < math.inf:
            raise reader.fail(name, f"expected a finite time >= 0 (s), got {values[name]!r}")
    if not _real(values["gamma"]):
        raise reader.fail("gamma", f"expected a number, got {values['gamma']!r}")
    for name in ("settings", "certificate", "verification"):
        if not isinstance(values[name], dict):
            raise reader.fail(name, f"expected an object, got {type(values[name]).__name__}")
    for name in NUMERIC_SETTINGS:
        value = values["settings"].get(name)
        if value is not None and not (_real(value) and math.isfinite(value)):
            raise reader.fail(f"settings.{name}", f"expected a finite number, got {value!r}")
    if not all(_real(v) for v in values["verification"].values()):
        raise reader.fail("verification", "expected {inequality: largest eigenvalue}")


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def certified_gamma(certificate: dict) -> float:
    """The bound gamma the certificate proves: every theorem of the library minimises
    g = gamma^2 over its inequalities and records the optimum as ``certificate["g"]``, with
    gamma = sqrt(g) ((4.30), (3.26), (3.50), (4.27), (5.26), (6.8), ...).

    Parameters
    ----------
    certificate : dict
        The design's certificate.

    Returns
    -------
    float
        sqrt(g), as the synthesis computes it.
    """
    return math.sqrt(certificate["g"])


class _Refused(Exception):
    """A field the checks refuse, raised through a verifier or a norm computation (which
    could not tell it from their own KeyErrors and ValueErrors)."""

    def __init__(self, field: str, problem: str):
        super().__init__(field, problem)
        self.field, self.problem = field, problem


class _Fields(dict):
    """A design's settings or certificate that names a missing key as a field."""

    def __init__(self, name: str, values: dict):
        super().__init__(values)
        self.name = name

    def __missing__(self, key):
        raise _Refused(f"{self.name}.{key}", "missing")


def check_design(design, source: str) -> None:
    """Checks every claim of a design read from a file (see the module's notes) and attaches
    its rebuilt verification.

    Parameters
    ----------
    design : Design
        The design built from the file's fields.
    source : str
        The file, for messages.

    Raises
    ------
    DesignFileError
        A claim the file's numbers do not support (the field named).
    """
    reader = _Reader(source)
    settings, certificate = design.settings, design.certificate
    design.settings = _Fields("settings", settings)
    design.certificate = _Fields("certificate", certificate)
    try:
        _check_claims(design, reader)
    except _Refused as e:
        raise reader.fail(e.field, e.problem) from None
    finally:
        design.settings, design.certificate = settings, certificate


def _check_claims(design, reader: _Reader) -> None:
    """The checks of :func:`check_design`, in order: settings named, sizes, proof, gains,
    gamma, norms."""
    solver = design.settings.get("solver")
    if solver is not None and solver not in SOLVERS:
        raise reader.fail("settings.solver", f"expected one of {SOLVERS}, got {solver!r:.60}")
    vertices = _computed(reader, "plant", lambda: vertex_plants(design))
    _check_gains(design, vertices, reader)
    verification = _computed(reader, "certificate", design.verify)
    _check_proof(verification, reader)
    design.verification = verification
    gamma = _computed(reader, "certificate.g", lambda: certified_gamma(design.certificate))
    if not design.gamma == gamma:
        raise reader.fail(
            "gamma", f"{design.gamma!r}, but the certificate proves sqrt(g) = {gamma!r}"
        )
    norms = _computed(reader, "K", lambda: loop_norms(design, vertices))
    for name, value in zip(("hinf_norm", "delayed_hinf_norm"), norms):
        if not _same_norms(getattr(design, name), value):
            raise reader.fail(
                name, f"{getattr(design, name)!r}, but the stored loop's norm is {value!r}"
            )


def _computed(reader: _Reader, field: str, compute):
    """``compute()``, its failure on malformed data a DesignFileError naming ``field``."""
    try:
        return compute()
    except (DesignFileError, _Refused):
        raise
    except (
        SuspensionError,
        ArithmeticError,
        AttributeError,
        LookupError,
        TypeError,
        ValueError,
        np.linalg.LinAlgError,
    ) as e:
        raise reader.fail(field, f"cannot be used ({type(e).__name__}: {e})") from e


def _check_proof(verification: Verification, reader: _Reader) -> None:
    """Refuses a certificate whose rebuilt inequalities do not all hold."""
    margins = verification.margins
    # NaN first, then the largest: a NaN margin is no proof
    bad = sorted(
        ((v, k) for k, v in margins.items() if not v < 0),
        key=lambda vk: (not math.isnan(vk[0]), -vk[0]),
    )
    if bad or not margins:
        worst = "; ".join(f"{k}: largest eigenvalue {v:.3g}" for v, k in bad[:3])
        raise reader.fail(
            "certificate",
            f"the certificate does not prove the stored gains: {len(bad)} of {len(margins)} "
            f"rebuilt inequalities fail ({worst}{'; ...' if len(bad) > 3 else ''})",
        )


def vertex_plants(design) -> list:
    """The StateSpaces the theorem was posed on, in original units, as the synthesis builds
    them: the T-S rule vertices (Chapters 5, 6), the mass polytope or the given vertices
    (Theorems 3.1, 3.2), or the plant."""
    s, plant = design.settings, design.plant
    if design.theorem.startswith(("Corollary 5", "Theorem 5", "Theorem 6")):
        args = (s["mass_ranges"], s["rules"], s["stroke_limit"], s["tyre_rows"], 1.0)
        return rule_plants(plant, *args)[0]
    if design.theorem in ("Theorem 3.1", "Theorem 3.2"):
        if s["mass_ranges"] is not None:
            return polytope(plant, s["mass_ranges"], s["stroke_limit"], s["tyre_rows"])
        if isinstance(plant, list | tuple) and plant:
            if not all(isinstance(p, StateSpace) for p in plant):
                raise TypeError("expected a list of vertex StateSpaces")
            return list(plant)
    if not isinstance(plant, QuarterCar | HalfCar | FullCar | StateSpace):
        raise TypeError(f"expected a car or a StateSpace, got {type(plant).__name__}")
    return [plant_of(plant, s["stroke_limit"], s["tyre_rows"])]


def _check_gains(design, vertices: list, reader: _Reader) -> None:
    """Refuses gains whose sizes or count are not those the plant and the theorem take."""
    n, m = vertices[0].B.shape
    if design.theorem in OUTPUT_FEEDBACK_THEOREMS:
        k = design.K
        if not isinstance(k, OutputFeedback):
            raise reader.fail("K", "expected an OutputFeedback")
        if k.C.shape[1] != n or k.Cc.shape[0] != m or k.Bc.shape[1] != k.C.shape[0]:
            raise reader.fail("K", f"expected a controller of a plant of {n} states, {m} inputs")
        return
    gains = [design.K] if design.theorem in STATE_FEEDBACK_THEOREMS else design.K
    if design.theorem in STATE_FEEDBACK_THEOREMS:
        count = 1
    elif design.theorem.startswith("Theorem 4"):
        count = len(design.settings["modes"])  # one gain per fault mode
    else:
        count = len(vertices)  # one gain per rule
    if not isinstance(gains, list) or len(gains) != count:
        raise reader.fail("K", f"expected a list of {count} gains")
    for i, gain in enumerate(gains):
        if not isinstance(gain, np.ndarray) or gain.shape != (m, n):
            field = "K" if design.theorem in STATE_FEEDBACK_THEOREMS else f"K[{i}]"
            raise reader.fail(field, f"expected an array of shape {(m, n)} (inputs, states)")


def _effectiveness(design) -> list:
    """The factor on each gain of the nominal applied force: each mode's mean effectiveness
    (Theorems 4.1, 4.2), the fault interval's midpoint M_a0 (Chapter 5), else 1."""
    s = design.settings
    if design.theorem in ("Theorem 4.1", "Theorem 4.2"):
        return [effectiveness_midpoint(m) for m in s["modes"]]
    count = len(design.K) if isinstance(design.K, list) else 1
    if design.theorem.startswith(("Corollary 5", "Theorem 5")) and s["fault"] is not None:
        return [effectiveness_midpoint([float(v) for v in s["fault"]])] * count
    return [1.0] * count


def loop_norms(design, vertices: list) -> tuple:
    """(hinf_norm, delayed_hinf_norm) of the stored loop, as the theorem's synthesis computes
    them (one value, or one per vertex, mode or rule; the delayed norms at the certified
    delays of the delay designs)."""
    s, theorem = design.settings, design.theorem
    if theorem in OUTPUT_FEEDBACK_THEOREMS:
        norm = output_feedback_hinf_norm(vertices[0], design.K)
        if theorem == "Theorem 3.4":
            return norm, delayed_hinf_norms(vertices, [design.K], (s["delay_max"],))
        return norm, None
    if theorem in ("Corollary 4.1", "Corollary 4.2"):
        return state_feedback_hinf_norm(vertices[0], design.K), None
    if theorem in ("Theorem 3.1", "Theorem 3.2"):
        norms = [state_feedback_hinf_norm(q, design.K) for q in vertices]
        if theorem == "Theorem 3.1":
            return norms, None
        laws = [StateFeedback(design.K)] * len(vertices)
        return norms, delayed_hinf_norms(vertices, laws, (s["delay_min"], s["delay_max"]))
    applied = [f * k for f, k in zip(_effectiveness(design), design.K)]
    if theorem.startswith("Theorem 4"):
        return [state_feedback_hinf_norm(vertices[0], k) for k in applied], None
    norms = [state_feedback_hinf_norm(q, k) for q, k in zip(vertices, applied, strict=True)]
    if theorem in ("Corollary 5.2", "Theorem 5.2"):
        laws = [StateFeedback(k) for k in applied]
        return norms, delayed_hinf_norms(vertices, laws, (s["delay_max"],))
    return norms, None


def _same_norms(stored, computed) -> bool:
    """Whether ``stored`` has the structure of ``computed`` and its values to NORM_RTOL."""
    if isinstance(computed, dict):
        return (
            isinstance(stored, dict)
            and list(stored) == list(computed)
            and all(_same_norms(stored[k], v) for k, v in computed.items())
        )
    if isinstance(computed, list):
        return (
            isinstance(stored, list)
            and len(stored) == len(computed)
            and all(_same_norms(a, b) for a, b in zip(stored, computed))
        )
    if computed is None or not _real(stored):
        return stored is None and computed is None
    return stored == computed or math.isclose(stored, computed, rel_tol=NORM_RTOL)


def write(text: str, path) -> Path:
    """Writes ``text`` to ``path`` through a uniquely named temporary file beside it, moved
    into place (:func:`suspension._files.write_text`): the file is never half written, and
    concurrent saves of one path each leave a complete file.

    Parameters
    ----------
    text : str
        The file's text.
    path : str or Path
        The file; a symlink, a missing folder or anything but a regular file is refused
        before anything is written.

    Raises
    ------
    DesignFileError
        It cannot be written (field 'path').
    """
    return _files.write_text(text, path, lambda m: _path_error(m, path))


def read(path) -> str:
    """The text of the design file ``path``: a regular file of at most MAX_BYTES, UTF-8.

    Parameters
    ----------
    path : str or Path
        The file.

    Raises
    ------
    DesignFileError
        It cannot be read (field 'path').
    """
    return _files.read_text(path, lambda m: _path_error(m, path), MAX_BYTES)


def _path_error(message: str, path) -> DesignFileError:
    source = path if isinstance(path, str) else repr(path)
    return DesignFileError(message, field="path", source=source)
