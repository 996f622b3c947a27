"""C99 code of a control law, for an embedded team: a header and a source that allocate
nothing, need no library beyond ``sqrt`` (the sliding-mode law's norms) and compute what the
native simulator's law computes, in the same order of operations.

- :class:`~suspension.StateFeedback`: ``void NAME_command(const double x[], double u[])``,
  u = K x (clipped to the force limit when the law has one).
- :class:`~suspension.ModeFeedback`: ``int NAME_command(int mode, const double x[], double
  u[])``, the gain of the fault mode (-1 for a mode out of range).
- :class:`~suspension.FuzzyStateFeedback`: ``int NAME_command(const double x[], const double
  premises[], double u[])``, the PDC law (5.5) with the sector memberships of the premise
  masses (1 when a premise leaves its range and the law does not clamp).
- :class:`~suspension.SlidingMode`: ``NAME_command`` (6.17) and ``NAME_derivative``, the
  controller states' derivative (sigma of (6.4) and delta_hat), for the embedding's integrator.
- :class:`~suspension.OutputFeedback`: discretised at a sample time T by zero-order hold
  (``scipy.signal.cont2discrete`` of (Ac, [Acd Bc])): a state ``NAME_state`` with
  ``NAME_reset``, ``NAME_command`` (u[n] = Cc x_c[n]) and ``NAME_update`` (x_c[n+1] = Ad x_c[n]
  + Add x_c[n - k] + Bd y[n], k the delay in samples; a delay line only when k > 0).

The C is written from the templates below, one per law, with ``NAME`` the caller's prefix; every
constant is finite and has 17 significant digits, so that it reads back bitwise. The law is
checked against its plant (states, inputs, measurements) and every text that reaches a comment
is escaped (:func:`comment_text`) before a file is written; the files are exactly
``<prefix>.h`` and ``<prefix>.c``, each written to a temporary file beside it and moved into
place.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import numpy as np
import scipy.signal

from ._files import check_target
from ._validate import integer, matrix, number
from ._version import __version__
from .controllers import (
    FuzzyStateFeedback,
    ModeFeedback,
    OutputFeedback,
    SlidingMode,
    StateFeedback,
    rule_base,
)
from .errors import ControllerError, SettingsError
from .linear import StateSpace
from .models import Car

IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*")
"""What a C prefix may be, matched in full: letters and digits in words joined by single
underscores, so that no name it makes is reserved (a leading ``_``, a ``__``)."""

NAME_LENGTH_MAX = 20
"""The longest prefix: with the longest suffix (``_derivative``, ``_state_size``) every
external name fits the 31 significant characters C99 guarantees."""

FILE_STEM = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*")
"""What the last part of a prefix may be, matched in full: portable file-name characters, so
that the header's name is safe in the source's ``#include "..."``."""

DELAY_SAMPLES_MAX = 10_000
"""The longest delay line of an output feedback, in samples (10 s at T = 1 ms): the state
holds that many past controller states."""

MUL_ADD = """
/* out[i] += m[i][j] v[j], summed in the order of j (as the native core does) */
static void NAME_mul_add(int rows, int cols, const double *m, const double *v, double *out)
{
    for (int j = 0; j < cols; ++j) {
        for (int i = 0; i < rows; ++i) {
            out[i] += m[i * cols + j] * v[j];
        }
    }
}
"""
"""The product every law uses."""

CLIP = """
#define NAME_LIMIT LIMIT_VALUE

/* u clipped to [-NAME_LIMIT, NAME_LIMIT], the force limit (N) */
static double NAME_clip(double u)
{
    return u > NAME_LIMIT ? NAME_LIMIT : (u < -NAME_LIMIT ? -NAME_LIMIT : u);
}
"""
"""The force limit, written only for a law that has one."""

APPLY = """
/* u = m vLIMIT_NOTE */
static void NAME_apply(int rows, int cols, const double *m, const double *v, double *u)
{
    for (int i = 0; i < rows; ++i) {
        u[i] = 0.0;
    }
    NAME_mul_add(rows, cols, m, v, u);
LIMIT_LOOP}
"""
"""A product (clipped when the law has a force limit): the command of the laws without a
switching term."""

LIMIT_LOOP = """    for (int i = 0; i < rows; ++i) {
        u[i] = NAME_clip(u[i]);
    }
"""
"""APPLY's clipping, for a law with a force limit."""

RULES = """
/* h_r of the premise masses: the sector memberships of 1/m (Chapter 5), multiplied along
   each rule; returns 1 when a premise leaves its range (beyond a relative 1e-9) */
static int NAME_weights(const double premises[NAME_PREMISES], double h[NAME_RULE_COUNT])
{
    int outside = 0;
    for (int r = 0; r < NAME_RULE_COUNT; ++r) {
        h[r] = 1.0;
    }
    for (int k = 0; k < NAME_PREMISES; ++k) {
        const double m = premises[k], lo = NAME_PREMISE_MIN[k], hi = NAME_PREMISE_MAX[k];
        if (m < lo - 1e-9 * hi || m > hi + 1e-9 * hi) {
            outside = NAME_REPORTS_OUTSIDE;
        }
        const double hat = 1.0 / lo, check = 1.0 / hi;
        double m1 = (1.0 / m - check) / (hat - check);
        m1 = m1 < 0.0 ? 0.0 : (m1 > 1.0 ? 1.0 : m1);
        for (int r = 0; r < NAME_RULE_COUNT; ++r) {
            h[r] *= NAME_RULES[r][k] == 0 ? m1 : 1.0 - m1;
        }
    }
    return outside;
}

/* out = sum_r h_r m_r over matrices of `size` entries, in the order of r */
static void NAME_blend(int size, const double h[NAME_RULE_COUNT], const double *m, double *out)
{
    for (int i = 0; i < size; ++i) {
        out[i] = 0.0;
    }
    for (int r = 0; r < NAME_RULE_COUNT; ++r) {
        for (int i = 0; i < size; ++i) {
            out[i] += h[r] * m[r * size + i];
        }
    }
}
"""
"""The rule weights and blends of the fuzzy and sliding-mode laws."""

STATE_FEEDBACK = (
    """
/* u = K xLIMIT_NOTE */
void NAME_command(const double x[NAME_STATES], double u[NAME_INPUTS]);
""",
    """
void NAME_command(const double x[NAME_STATES], double u[NAME_INPUTS])
{
    NAME_apply(NAME_INPUTS, NAME_STATES, &NAME_K[0][0], x, u);
}
""",
)

MODE_FEEDBACK = (
    """
/* u = K_mode xLIMIT_NOTE; returns 0, or -1 (u untouched) for a mode outside
   0 .. NAME_MODES - 1 */
int NAME_command(int mode, const double x[NAME_STATES], double u[NAME_INPUTS]);
""",
    """
int NAME_command(int mode, const double x[NAME_STATES], double u[NAME_INPUTS])
{
    if (mode < 0 || mode >= NAME_MODES) {
        return -1;
    }
    NAME_apply(NAME_INPUTS, NAME_STATES, &NAME_K[mode][0][0], x, u);
    return 0;
}
""",
)

FUZZY = (
    """
/* u = sum_r h_r(premises) K_r x (5.5)LIMIT_NOTE; premises: the masses
   PREMISE_NAMES (kg). Returns 0, or 1 when a premise left its range and the law does not
   clamp (u is computed all the same, with the memberships clamped) */
int NAME_command(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                 double u[NAME_INPUTS]);
""",
    """
int NAME_command(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                 double u[NAME_INPUTS])
{
    double h[NAME_RULE_COUNT], gain[NAME_INPUTS * NAME_STATES];
    const int outside = NAME_weights(premises, h);
    NAME_blend(NAME_INPUTS * NAME_STATES, h, &NAME_K[0][0][0], gain);
    NAME_apply(NAME_INPUTS, NAME_STATES, gain, x, u);
    return outside;
}
""",
)

SLIDING = (
    """
/* The adaptive sliding-mode law (6.17). xc: the controller states, sigma (NAME_INPUTS values)
   then delta_hat, starting at zero and delta_hat = NAME_DELTA0; premises: the masses
   PREMISE_NAMES (kg). s = G x - sigma; u = K(h) x - rho sw(s) - Gamma x with
   rho = lambda + delta_hat |x|, sw the sign (or sat(s / phi) in a boundary layer)LIMIT_NOTE.
   Returns 0, or 1 when a premise left its range and the law does not clamp */
int NAME_command(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                 const double xc[NAME_CONTROLLER_STATES], double u[NAME_INPUTS]);

/* d xc / dt: sigma' = (G A(h) + G B(h) K(h)) x (6.4), delta_hat' = eta |s| |x| (6.17) */
int NAME_derivative(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                    const double xc[NAME_CONTROLLER_STATES],
                    double dxc[NAME_CONTROLLER_STATES]);
""",
    """
static double NAME_norm(int size, const double *v)
{
    double sum = 0.0;
    for (int i = 0; i < size; ++i) {
        sum += v[i] * v[i];
    }
    return sqrt(sum);
}

static double NAME_switching(double s)
{
    if (NAME_BOUNDARY_LAYER > 0.0) {
        const double r = s / NAME_BOUNDARY_LAYER;
        return r > 1.0 ? 1.0 : (r < -1.0 ? -1.0 : r);
    }
    return (s > 0.0) - (s < 0.0);
}

/* s = G x - sigma */
static void NAME_surface(const double x[NAME_STATES], const double xc[NAME_CONTROLLER_STATES],
                         double s[NAME_INPUTS])
{
    for (int i = 0; i < NAME_INPUTS; ++i) {
        s[i] = -xc[i];
    }
    NAME_mul_add(NAME_INPUTS, NAME_STATES, &NAME_G[0][0], x, s);
}

int NAME_command(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                 const double xc[NAME_CONTROLLER_STATES], double u[NAME_INPUTS])
{
    double h[NAME_RULE_COUNT], gain[NAME_INPUTS * NAME_STATES], s[NAME_INPUTS];
    double g[NAME_INPUTS] = {0.0};
    const int outside = NAME_weights(premises, h);
    NAME_blend(NAME_INPUTS * NAME_STATES, h, &NAME_K[0][0][0], gain);
    for (int i = 0; i < NAME_INPUTS; ++i) {
        u[i] = 0.0;
    }
    NAME_mul_add(NAME_INPUTS, NAME_STATES, gain, x, u);
    NAME_surface(x, xc, s);
    const double rho = NAME_LAMBDA + xc[NAME_INPUTS] * NAME_norm(NAME_STATES, x);
    for (int i = 0; i < NAME_INPUTS; ++i) {
        u[i] -= rho * NAME_switching(s[i]);
    }
    NAME_mul_add(NAME_INPUTS, NAME_STATES, &NAME_GAMMA[0][0], x, g);
    for (int i = 0; i < NAME_INPUTS; ++i) {
        u[i] = CLIP(u[i] - g[i]);
    }
    return outside;
}

int NAME_derivative(const double x[NAME_STATES], const double premises[NAME_PREMISES],
                    const double xc[NAME_CONTROLLER_STATES],
                    double dxc[NAME_CONTROLLER_STATES])
{
    double h[NAME_RULE_COUNT], gain[NAME_INPUTS * NAME_STATES], s[NAME_INPUTS];
    double ga[NAME_INPUTS * NAME_STATES], gb[NAME_INPUTS * NAME_INPUTS];
    double kx[NAME_INPUTS] = {0.0};
    const int outside = NAME_weights(premises, h);
    NAME_blend(NAME_INPUTS * NAME_STATES, h, &NAME_K[0][0][0], gain);
    NAME_blend(NAME_INPUTS * NAME_STATES, h, &NAME_GA[0][0][0], ga);
    NAME_blend(NAME_INPUTS * NAME_INPUTS, h, &NAME_GB[0][0][0], gb);
    for (int i = 0; i < NAME_INPUTS; ++i) {
        dxc[i] = 0.0;
    }
    NAME_mul_add(NAME_INPUTS, NAME_STATES, ga, x, dxc);
    NAME_mul_add(NAME_INPUTS, NAME_STATES, gain, x, kx);
    NAME_mul_add(NAME_INPUTS, NAME_INPUTS, gb, kx, dxc);
    NAME_surface(x, xc, s);
    dxc[NAME_INPUTS] = NAME_ETA * NAME_norm(NAME_INPUTS, s) * NAME_norm(NAME_STATES, x);
    return outside;
}
""",
)

OUTPUT_FEEDBACK = (
    """
/* The controller's state: x_c[n] and, in a ring, the NAME_DELAY_SAMPLES samples before it
   (past[(head + j) % NAME_DELAY_SAMPLES] is x_c[n - 1 - j]) */
typedef struct {
    double xc[NAME_CONTROLLER_STATES];
    double past[NAME_DELAY_SAMPLES][NAME_CONTROLLER_STATES];
    int head;
} NAME_state;

/* zero state and history, as the continuous controller starts */
void NAME_reset(NAME_state *state);
/* u[n] = Cc x_c[n]LIMIT_NOTE */
void NAME_command(const NAME_state *state, double u[NAME_INPUTS]);
/* x_c[n+1] = Ad x_c[n] + Add x_c[n - DELAY_K] + Bd y[n], y = C x */
void NAME_update(NAME_state *state, const double y[NAME_MEASUREMENTS]);
/* sizeof(NAME_state), for callers that hold the state as bytes */
size_t NAME_state_size(void);
""",
    """
void NAME_reset(NAME_state *state)
{
    for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
        state->xc[i] = 0.0;
        for (int j = 0; j < NAME_DELAY_SAMPLES; ++j) {
            state->past[j][i] = 0.0;
        }
    }
    state->head = 0;
}

void NAME_command(const NAME_state *state, double u[NAME_INPUTS])
{
    NAME_apply(NAME_INPUTS, NAME_CONTROLLER_STATES, &NAME_CC[0][0], state->xc, u);
}

void NAME_update(NAME_state *state, const double y[NAME_MEASUREMENTS])
{
    double next[NAME_CONTROLLER_STATES] = {0.0};
    const int oldest = (state->head + NAME_DELAY_SAMPLES - 1) % NAME_DELAY_SAMPLES;
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_AD[0][0], state->xc, next);
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_ADD[0][0],
                 state->past[oldest], next);
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_MEASUREMENTS, &NAME_BD[0][0], y, next);
    state->head = oldest;
    for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
        state->past[state->head][i] = state->xc[i];
        state->xc[i] = next[i];
    }
}

size_t NAME_state_size(void)
{
    return sizeof(NAME_state);
}
""",
)
"""The output feedback with a delay line (k > 0 samples)."""

UNDELAYED_OUTPUT_FEEDBACK = (
    """
/* The controller's state x_c[n] (no delay line: the controller reads its state undelayed) */
typedef struct {
    double xc[NAME_CONTROLLER_STATES];
} NAME_state;

/* zero state, as the continuous controller starts */
void NAME_reset(NAME_state *state);
/* u[n] = Cc x_c[n]LIMIT_NOTE */
void NAME_command(const NAME_state *state, double u[NAME_INPUTS]);
/* x_c[n+1] = Ad x_c[n]UPDATE_NOTE + Bd y[n], y = C x */
void NAME_update(NAME_state *state, const double y[NAME_MEASUREMENTS]);
/* sizeof(NAME_state), for callers that hold the state as bytes */
size_t NAME_state_size(void);
""",
    """
void NAME_reset(NAME_state *state)
{
    for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
        state->xc[i] = 0.0;
    }
}

void NAME_command(const NAME_state *state, double u[NAME_INPUTS])
{
    NAME_apply(NAME_INPUTS, NAME_CONTROLLER_STATES, &NAME_CC[0][0], state->xc, u);
}

void NAME_update(NAME_state *state, const double y[NAME_MEASUREMENTS])
{
    double next[NAME_CONTROLLER_STATES] = {0.0};
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_AD[0][0], state->xc, next);
UPDATE_TERM    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_MEASUREMENTS, &NAME_BD[0][0], y, next);
    for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
        state->xc[i] = next[i];
    }
}

size_t NAME_state_size(void)
{
    return sizeof(NAME_state);
}
""",
)
"""The output feedback without a delay line (k = 0; the Add term only when Acd != 0)."""

UNDELAYED_TERM = (
    "    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_ADD[0][0], "
    "state->xc, next);\n"
)
"""The term Add x_c[n] of a controller with Acd != 0 read with no delay (k = 0)."""


def comment_text(text) -> str:
    """``text`` made safe inside a C ``/* */`` comment, on one line: printable ASCII kept,
    every other character (newlines, control characters, non-ASCII, the backslash that
    could splice lines) written ``<U+XXXX>``, and the pairs ``*/``, ``/*`` and ``??`` (which
    would close or open a comment, or start a trigraph) split by a space.

    Parameters
    ----------
    text : object
        The text (a signal name, a title); ``str(text)`` is written.

    Returns
    -------
    str
        The escaped text.
    """
    safe = "".join(c if " " <= c <= "~" and c != "\\" else f"<U+{ord(c):04X}>" for c in str(text))
    while any(pair in safe for pair in ("*/", "/*", "??")):
        safe = safe.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return safe


def _literal(value: float) -> str:
    """A double literal that reads back bitwise."""
    if not np.isfinite(value):
        raise ControllerError(f"law: a constant of the law is not finite ({value!r})")
    text = f"{float(value):.17g}"
    return text if any(c in text for c in ".e") else text + ".0"


def _array(name: str, values) -> str:
    """``static const double name[..] = {...};`` of an array of any dimension."""
    a = np.asarray(values, dtype=float)

    def body(v, depth=1) -> str:
        if v.ndim == 1:
            return "{" + ", ".join(_literal(x) for x in v) + "}"
        pad = "\n" + "    " * depth
        return "{" + pad + ("," + pad).join(body(row, depth + 1) for row in v) + "}"

    dims = "".join(f"[{n}]" for n in a.shape)
    return f"static const double {name}{dims} = {body(a)};\n"


def _defines(**values) -> str:
    """``#define NAME_KEY value`` lines."""
    return "".join(f"#define NAME_{key.upper()} {value}\n" for key, value in values.items())


def _limited(text: str, u_max: float | None) -> str:
    """A template with its force limit: ``LIMIT_NOTE`` (the comments' words on the limit),
    ``LIMIT_LOOP`` (APPLY's clipping) and ``CLIP(e)`` (the clip of an expression) written
    for the law's ``u_max``, or removed for a law without one."""
    if u_max is None:
        text = text.replace("LIMIT_NOTE", "").replace("LIMIT_LOOP", "")
        return re.sub(r"CLIP\(([^;]*)\);", r"\1;", text)
    note = f", clipped to |u| <= {comment_text(repr(u_max))} N"
    text = text.replace("LIMIT_NOTE", note).replace("LIMIT_LOOP", LIMIT_LOOP)
    return text.replace("CLIP(", "NAME_clip(").replace("LIMIT_VALUE", _literal(u_max))


def _product(law) -> str:
    """The source's shared functions: the product, the clip when the law has a force limit,
    and the (clipped) product of the laws without a switching term."""
    clip = "" if law.u_max is None else CLIP
    return MUL_ADD + clip + ("" if isinstance(law, SlidingMode) else APPLY)


def _state_feedback(law: StateFeedback, plant, options) -> tuple[str, str]:
    m, n = law.K.shape
    header = _defines(inputs=m, states=n) + STATE_FEEDBACK[0]
    source = _array("NAME_K", law.K) + _product(law) + STATE_FEEDBACK[1]
    return header, source


def _mode_feedback(law: ModeFeedback, plant, options) -> tuple[str, str]:
    m, n = law.gains[0].shape
    header = _defines(inputs=m, states=n, modes=len(law.gains)) + MODE_FEEDBACK[0]
    source = _array("NAME_K", np.array(law.gains)) + _product(law) + MODE_FEEDBACK[1]
    return header, source


def _rule_base(law, plant) -> tuple[dict, list, str]:
    """The law's premises and rule table in the car's mass order: the header's defines,
    the premise names, and the source's tables."""
    if not isinstance(plant, Car):
        raise SettingsError(
            "plant: a fuzzy law's premises are masses of a car; give the car (QuarterCar, "
            f"HalfCar or FullCar), got {type(plant).__name__}"
        )
    base = rule_base(law.mass_ranges, law.rules, law.clamp, plant)
    premises, rules = base["premises"], base["rules"]
    table = ", ".join("{" + ", ".join(map(str, row)) + "}" for row in rules)
    source = (
        _array("NAME_PREMISE_MIN", [lo for _, lo, _ in premises])
        + _array("NAME_PREMISE_MAX", [hi for _, _, hi in premises])
        + f"static const unsigned char NAME_RULES[{len(rules)}][{len(premises)}] = {{{table}}};\n"
        + _defines(reports_outside=0 if law.clamp else 1)
    )
    names = [plant.mass_names[index] for index, _, _ in premises]
    return {"premises": len(premises), "rule_count": len(rules)}, names, source


def _fuzzy(law: FuzzyStateFeedback, plant, options) -> tuple[str, str]:
    sizes, names, tables = _rule_base(law, plant)
    m, n = law.gains[0].shape
    header = _defines(inputs=m, states=n, **sizes) + FUZZY[0].replace(
        "PREMISE_NAMES", comment_text(", ".join(names))
    )
    source = _array("NAME_K", np.array(law.gains)) + tables + _product(law) + RULES + FUZZY[1]
    return header, source


def _vertices(law: SlidingMode, plant) -> tuple[np.ndarray, np.ndarray]:
    """G A_r and G B_r at each rule vertex (the car with the premise masses at the vertex's
    ends, the other masses nominal), as the native law prepares them."""
    base = rule_base(law.mass_ranges, law.rules, law.clamp, plant)
    ga, gb = [], []
    for rule in base["rules"]:
        masses = dict(plant.params)
        for (index, lo, hi), which in zip(base["premises"], rule):
            masses[plant.mass_names[index]] = lo if which == 0 else hi
        ss = type(plant)(**masses).state_space()
        ga.append(law.G @ ss.A)
        gb.append(law.G @ ss.B)
    return np.array(ga), np.array(gb)


def _sliding(law: SlidingMode, plant, options) -> tuple[str, str]:
    sizes, names, tables = _rule_base(law, plant)
    m, n = law.gains[0].shape
    ga, gb = _vertices(law, plant)
    gamma = np.zeros((m, n)) if law.compensation is None else law.compensation
    header = _defines(inputs=m, states=n, controller_states=m + 1, **sizes) + SLIDING[0].replace(
        "PREMISE_NAMES", comment_text(", ".join(names))
    ).replace("NAME_DELTA0", _literal(law.delta0))
    constants = _defines(
        **{"lambda": _literal(law.lambda_)},
        eta=_literal(0.0 if law.eta is None else law.eta),
        boundary_layer=_literal(0.0 if law.boundary_layer is None else law.boundary_layer),
    )
    source = (
        _array("NAME_K", np.array(law.gains))
        + _array("NAME_G", law.G)
        + _array("NAME_GA", ga)
        + _array("NAME_GB", gb)
        + _array("NAME_GAMMA", gamma)
        + tables
        + constants
        + _product(law)
        + RULES
        + SLIDING[1]
    )
    return header, source


def _discretised(law: OutputFeedback, sample_time: float):
    """Ad, Add, Bd: (Ac, [Acd Bc]) by zero-order hold at ``sample_time``."""
    nc = law.Ac.shape[0]
    B = np.hstack([law.Acd, law.Bc])
    D = np.zeros((law.Cc.shape[0], B.shape[1]))
    with np.errstate(all="ignore"):  # an overflow is refused below, by name
        Ad, Bd, *_ = scipy.signal.cont2discrete((law.Ac, B, law.Cc, D), sample_time, method="zoh")
    return Ad, Bd[:, :nc], Bd[:, nc:]


def _discretisation(law: OutputFeedback, options) -> tuple[float, int]:
    """The sample time T (s) and the delay k (samples) of an output feedback's export, checked:
    T positive and finite, k in [0, DELAY_SAMPLES_MAX], given when Acd != 0 and refused when
    Acd = 0 (a controller that never reads its delayed state has no delay line)."""
    sample_time, delay_samples = options["sample_time"], options["delay_samples"]
    if sample_time is None:
        raise SettingsError("sample_time: a dynamic output feedback is discretised; give T, s")
    sample_time = number(sample_time, "sample_time", SettingsError, positive=True)
    reads_delayed = bool(np.any(law.Acd))
    if reads_delayed and delay_samples is None:
        raise SettingsError(
            "delay_samples: this controller reads its own state delayed by the actuator delay "
            "(Acd != 0); give the delay as a whole number of sample times"
        )
    if not reads_delayed and delay_samples is not None:
        raise SettingsError(
            "delay_samples: this controller does not read its delayed state (Acd = 0); give none"
        )
    k = 0 if delay_samples is None else delay_samples
    k = integer(k, "delay_samples", SettingsError, high=DELAY_SAMPLES_MAX)
    return sample_time, k


def _output_feedback(law: OutputFeedback, plant, options) -> tuple[str, str]:
    sample_time, k = _discretisation(law, options)
    Ad, Add, Bd = _discretised(law, sample_time)
    if not all(np.all(np.isfinite(a)) for a in (Ad, Add, Bd)):
        raise SettingsError(
            f"sample_time: the zero-order hold at T = {sample_time!r} s gives matrices that are "
            "not finite (exp(Ac T) overflows); give a smaller T"
        )
    nc, ny, m = law.Ac.shape[0], law.Bc.shape[1], law.Cc.shape[0]
    sizes = {"inputs": m, "measurements": ny, "controller_states": nc}
    if k > 0:
        declarations, definitions = OUTPUT_FEEDBACK
        declarations = declarations.replace("DELAY_K", str(k))
        sizes["delay_samples"] = k
    else:
        declarations, definitions = UNDELAYED_OUTPUT_FEEDBACK
        read = bool(np.any(law.Acd))
        declarations = declarations.replace("UPDATE_NOTE", " + Add x_c[n]" if read else "")
        definitions = definitions.replace("UPDATE_TERM", UNDELAYED_TERM if read else "")
    header = (
        "#include <stddef.h>\n\n"
        + _defines(**sizes, sample_time=_literal(sample_time))
        + declarations
    )
    source = (
        _array("NAME_AD", Ad)
        + (_array("NAME_ADD", Add) if np.any(law.Acd) else "")
        + _array("NAME_BD", Bd)
        + _array("NAME_CC", law.Cc)
        + _product(law)
        + definitions
    )
    return header, source


WRITERS = {
    StateFeedback: _state_feedback,
    ModeFeedback: _mode_feedback,
    FuzzyStateFeedback: _fuzzy,
    SlidingMode: _sliding,
    OutputFeedback: _output_feedback,
}
"""Each exportable law's writer."""


def _expected_shapes(law, states: int, inputs: int) -> list[tuple[str, object, tuple]]:
    """Each matrix of the law: (its name, ``law.K``; its value; the shape it must have for a
    plant of ``states`` states and ``inputs`` inputs)."""
    if isinstance(law, OutputFeedback):
        nc, ny = law.Ac.shape[0], law.C.shape[0]
        return [
            ("law.Ac", law.Ac, (nc, nc)),
            ("law.Acd", law.Acd, (nc, nc)),
            ("law.Bc", law.Bc, (nc, ny)),
            ("law.Cc", law.Cc, (inputs, nc)),
            ("law.C", law.C, (ny, states)),
        ]
    if isinstance(law, StateFeedback):
        return [("law.K", law.K, (inputs, states))]
    shapes = [(f"law.gains[{i}]", k, (inputs, states)) for i, k in enumerate(law.gains)]
    if isinstance(law, SlidingMode):
        shapes.append(("law.G", law.G, (inputs, states)))
        if law.compensation is not None:
            shapes.append(("law.compensation", law.compensation, (inputs, states)))
    return shapes


def _law_size(law) -> tuple[int, int]:
    """(states, inputs) as the law itself gives them, for a law exported without a plant."""
    if isinstance(law, OutputFeedback):
        return law.C.shape[1], law.Cc.shape[0]
    first = law.K if isinstance(law, StateFeedback) else law.gains[0]
    inputs, states = first.shape
    return states, inputs


def _check_law(law, plant) -> None:
    """The law's matrices finite, of the shapes its plant (or, without one, its own first
    matrix) needs, and its force limit positive and finite; ControllerError otherwise."""
    if plant is None:
        states, inputs = _law_size(law)
        fit = "as the law's first matrix"
    else:
        states, inputs = len(plant.state_names), len(plant.input_names)
        fit = f"for the plant's {states} states and {inputs} inputs ({type(plant).__name__})"
    for name, value, shape in _expected_shapes(law, states, inputs):
        got = matrix(value, name, ControllerError).shape
        if got != shape:
            raise ControllerError(f"{name}: expected shape {shape} {fit}, got {got}")
    if law.u_max is not None:
        number(law.u_max, "law.u_max", ControllerError, positive=True)


def _check_plant(plant) -> None:
    """None, a car or a StateSpace; SettingsError otherwise."""
    if plant is not None and not isinstance(plant, Car | StateSpace):
        raise SettingsError(
            "plant: expected a QuarterCar, HalfCar, FullCar or StateSpace (or None), got "
            f"{type(plant).__name__}"
        )


def _signals(law, plant, options) -> list[str]:
    """The header's lines on the signals: the plant's state and input names, in order, the
    measurement and discretisation of an output feedback, the force limit."""
    lines = []
    if plant is not None:
        unit = "N" if isinstance(plant, Car) else "SI units"
        lines.append(f"x: {', '.join(plant.state_names)} (SI units)")
        lines.append(f"u: {', '.join(plant.input_names)} ({unit})")
    if isinstance(law, OutputFeedback):
        rows = "; ".join(", ".join(_literal(v) for v in row) for row in law.C)
        lines.append(f"y = C x, C = [{rows}]")
        k = options["delay_samples"] or 0
        delayed = f"the delayed state {k} samples back" if k else "no delay line"
        lines.append(
            f"discretised by zero-order hold at T = {options['sample_time']!r} s, {delayed}"
        )
    if law.u_max is not None:
        lines.append(f"force limit |u| <= {law.u_max!r} N")
    return lines


def _name(c_name) -> str:
    """``c_name`` if it is a C prefix the export can use (:data:`IDENTIFIER`, at most
    :data:`NAME_LENGTH_MAX` characters); SettingsError otherwise."""
    form = (
        f"a C identifier of at most {NAME_LENGTH_MAX} characters (letters and digits, words "
        "joined by single _, a letter first)"
    )
    if not isinstance(c_name, str) or not IDENTIFIER.fullmatch(c_name):
        raise SettingsError(f"name: expected {form}, got {c_name!r}")
    if len(c_name) > NAME_LENGTH_MAX:
        raise SettingsError(f"name: expected {form}, got {c_name!r} ({len(c_name)} characters)")
    return c_name


def _targets(prefix) -> tuple[Path, Path]:
    """The two files of ``prefix``: ``<prefix>.h`` and ``<prefix>.c`` (the suffixes appended,
    never replacing a part of the name), in a folder that exists; SettingsError otherwise."""
    if not isinstance(prefix, str | os.PathLike) or not isinstance(os.fspath(prefix), str):
        raise SettingsError(f"prefix: expected a path (str or Path), got {type(prefix).__name__}")
    text = os.fspath(prefix)
    path = Path(text)
    stem = path.name
    if text.endswith(("/", os.sep)) or not FILE_STEM.fullmatch(stem):
        raise SettingsError(
            "prefix: expected a path whose last part is a file stem of letters, digits and "
            f"_ . + - (not starting with . or -), got {text!r}"
        )
    if stem.endswith((".h", ".c")):
        raise SettingsError(
            f"prefix: expected the path without its suffix (.h and .c are appended), got {text!r}"
        )
    if not path.parent.is_dir():
        raise SettingsError(f"prefix: the folder {path.parent} does not exist (it is not made)")
    return path.parent / f"{stem}.h", path.parent / f"{stem}.c"


def _target_error(message: str) -> SettingsError:
    """A target the writers refuse (:func:`suspension._files.check_target`), as the
    ``prefix``'s error."""
    return SettingsError(f"prefix: {message.removeprefix('path: ')}")


def _file_mode(path: Path) -> int:
    """The permissions of the file written at ``path``: those of the file it replaces, or
    those a new file gets (0o666 less the process's umask)."""
    try:
        return os.lstat(path).st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0o022)
        os.umask(umask)
        return 0o666 & ~umask


def _write_files(texts: dict[Path, str]) -> None:
    """Each text written to its file: every target checked first
    (:func:`suspension._files.check_target`),
    then each text written to a uniquely named temporary file beside its target and, when
    all are written, each moved into place (``os.replace``, which replaces a file and never
    follows a link). Nothing is left behind on an error."""
    for path in texts:
        check_target(path, _target_error)
    partials: dict[Path, str] = {}
    try:
        for path, text in texts.items():
            fd, partials[path] = tempfile.mkstemp(
                dir=path.parent, prefix=f".{path.name}.", suffix=".partial"
            )
            with os.fdopen(fd, "w", encoding="ascii", newline="\n") as f:
                os.fchmod(f.fileno(), _file_mode(path))
                f.write(text)
        for path in texts:
            os.replace(partials.pop(path), path)
    except OSError as e:
        for partial in partials.values():
            Path(partial).unlink(missing_ok=True)
        raise SettingsError(
            f"prefix: cannot write {', '.join(map(str, texts))}: {e.strerror or e}"
        ) from e


def export_c(
    law, prefix, *, plant=None, sample_time=None, delay_samples=None, name=None, title=""
) -> tuple[Path, Path]:
    """Writes the law as C99: exactly the two files ``<prefix>.h`` and ``<prefix>.c``.

    Everything is checked before a file is written: the law against its plant, the names,
    the prefix and the targets. Existing files at the two targets are replaced (they are the
    outputs asked for); a symbolic link or a folder there is refused, and no other file is
    touched. Each file is written to a temporary file beside it and moved into place.

    Parameters
    ----------
    law : StateFeedback, ModeFeedback, FuzzyStateFeedback, SlidingMode or OutputFeedback
        The law. Its matrices must fit the plant (states, inputs, and for an output feedback
        its measurement matrix C) and each other; its force limit, if any, positive and
        finite. The C clips the command only for a law with a force limit.
    prefix : str or Path
        The files' path without the suffix: ``.h`` and ``.c`` are appended (``law.v2`` writes
        ``law.v2.h`` and ``law.v2.c``). Its last part is a file stem of letters, digits and
        ``_ . + -``; its folder must exist.
    plant : QuarterCar, HalfCar, FullCar or StateSpace, optional
        The plant the law controls: the law's shapes are checked against it and its signal
        names go into the header (escaped, :func:`comment_text`); a fuzzy or sliding-mode law
        needs its car (the premises are its masses, the sliding law's vertices its matrices).
    sample_time : float, optional
        T, s: the output feedback's discretisation (required for it, refused for the others).
        The discretised matrices must be finite.
    delay_samples : int, optional
        k in [0, DELAY_SAMPLES_MAX]: the actuator delay in samples, by which an output
        feedback with Acd != 0 reads its own state (required for such a controller, refused
        for one with Acd = 0). The state holds a delay line of k past states when k > 0.
    name : str, optional
        The prefix of every C name (the file stem by default): a C identifier of at most
        NAME_LENGTH_MAX characters, letters and digits in words joined by single ``_``.
    title : str
        A first line for the header's comment (the design's theorem and gamma), escaped.

    Returns
    -------
    (Path, Path)
        The header and the source.

    Raises
    ------
    ControllerError
        The law cannot be exported, or does not fit its plant or itself.
    SettingsError
        A bad plant, sample time, delay, name, title or prefix, or a target that is not a
        regular file; or the files cannot be written.
    """
    header_path, source_path = _targets(prefix)
    c_name = _name(Path(os.fspath(prefix)).name if name is None else name)
    writer = WRITERS.get(type(law))
    if writer is None:
        raise ControllerError(f"law: a {type(law).__name__} has no C export")
    if sample_time is not None and not isinstance(law, OutputFeedback):
        raise SettingsError(f"sample_time: a {type(law).__name__} is exported as it is; give none")
    if not isinstance(title, str):
        raise SettingsError(f"title: expected a str, got {type(title).__name__}")
    _check_plant(plant)
    _check_law(law, plant)
    options = {"sample_time": sample_time, "delay_samples": delay_samples}
    declarations, definitions = writer(law, plant, options)
    doc = _doc(c_name, title or type(law).__name__, _signals(law, plant, options))
    guard = f"{c_name.upper()}_H"
    header = (
        f'#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern "C" {{\n'
        f"#endif\n\n{declarations}\n#ifdef __cplusplus\n}}\n#endif\n\n#endif\n"
    )
    source = f'#include <math.h>\n#include "{header_path.name}"\n\n{definitions}'
    texts = {
        header_path: doc + _named(_limited(header, law.u_max), c_name),
        source_path: doc + _named(_limited(source, law.u_max), c_name),
    }
    _write_files(texts)
    return header_path, source_path


def _doc(c_name: str, title: str, lines: list[str]) -> str:
    """The files' first comment: the prefix, the title, the signal lines, each escaped."""
    body = "".join(f" * {comment_text(line)}\n" for line in lines)
    return (
        f"/* {c_name}: {comment_text(title)}, written by suspension "
        f"{comment_text(__version__)}.\n{body}"
        " * C99; no allocation; every array has the sizes defined below. */\n"
    )


def _named(text: str, c_name: str) -> str:
    """The template's ``NAME`` replaced: ``NAME_X`` macros by the upper-case prefix, other
    names by the prefix as given."""
    text = re.sub(r"\bNAME_([A-Z][A-Z0-9_]*)\b", lambda m: f"{c_name.upper()}_{m.group(1)}", text)
    return re.sub(r"\bNAME_", f"{c_name}_", text)


__all__ = ["DELAY_SAMPLES_MAX", "NAME_LENGTH_MAX", "comment_text", "export_c"]
