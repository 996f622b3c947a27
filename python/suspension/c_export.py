"""C99 code of a control law, for an embedded team: a header and a source that allocate
nothing, need no library beyond ``sqrt`` (the sliding-mode law's norms) and compute what the
native simulator's law computes, in the same order of operations.

- :class:`~suspension.StateFeedback`: ``void NAME_command(const double x[], double u[])``,
  u = K x clipped to the force limit.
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
  + Add x_c[n - k] + Bd y[n], k the delay in samples).

The C is written from the templates below, one per law, with ``NAME`` the caller's prefix; every
constant has 17 significant digits, so that it reads back bitwise.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import scipy.signal

from ._validate import integer, number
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

IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
"""What a C name may be."""

CLIP = """
static double NAME_clip(double u)
{
    return u > NAME_LIMIT ? NAME_LIMIT : (u < -NAME_LIMIT ? -NAME_LIMIT : u);
}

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
"""The force limit (NAME_LIMIT, HUGE_VAL without one) and the product every law uses."""

APPLY = """
/* u = clip(m v) */
static void NAME_apply(int rows, int cols, const double *m, const double *v, double *u)
{
    for (int i = 0; i < rows; ++i) {
        u[i] = 0.0;
    }
    NAME_mul_add(rows, cols, m, v, u);
    for (int i = 0; i < rows; ++i) {
        u[i] = NAME_clip(u[i]);
    }
}
"""
"""A clipped product: the command of the laws without a switching term."""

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
/* u = K x, clipped to the force limit */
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
/* u = K_mode x, clipped to the force limit; returns 0, or -1 (u untouched) for a mode
   outside 0 .. NAME_MODES - 1 */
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
/* u = sum_r h_r(premises) K_r x (5.5), clipped to the force limit; premises: the masses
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
   rho = lambda + delta_hat |x|, sw the sign (or sat(s / phi) in a boundary layer), clipped to
   the force limit. Returns 0, or 1 when a premise left its range and the law does not clamp */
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
        u[i] = NAME_clip(u[i] - g[i]);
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
/* The controller's state: x_c[n], and the NAME_DELAY_SAMPLES samples before it (a ring:
   past[(head + j) % NAME_DELAY_SAMPLES] is x_c[n - 1 - j]) */
typedef struct {
    double xc[NAME_CONTROLLER_STATES];
    double past[NAME_HISTORY][NAME_CONTROLLER_STATES];
    int head;
} NAME_state;

/* zero state and history, as the continuous controller starts */
void NAME_reset(NAME_state *state);
/* u[n] = Cc x_c[n], clipped to the force limit */
void NAME_command(const NAME_state *state, double u[NAME_INPUTS]);
/* x_c[n+1] = Ad x_c[n] + Add x_c[n - NAME_DELAY_SAMPLES] + Bd y[n], y = C x */
void NAME_update(NAME_state *state, const double y[NAME_MEASUREMENTS]);
/* sizeof(NAME_state), for callers that hold the state as bytes */
size_t NAME_state_size(void);
""",
    """
void NAME_reset(NAME_state *state)
{
    for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
        state->xc[i] = 0.0;
        for (int j = 0; j < NAME_HISTORY; ++j) {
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
    const double *delayed = state->xc;
    if (NAME_DELAY_SAMPLES > 0) {
        delayed = state->past[(state->head + NAME_DELAY_SAMPLES - 1) % NAME_HISTORY];
    }
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_AD[0][0], state->xc, next);
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_CONTROLLER_STATES, &NAME_ADD[0][0], delayed, next);
    NAME_mul_add(NAME_CONTROLLER_STATES, NAME_MEASUREMENTS, &NAME_BD[0][0], y, next);
    if (NAME_DELAY_SAMPLES > 0) {
        state->head = (state->head + NAME_HISTORY - 1) % NAME_HISTORY;
        for (int i = 0; i < NAME_CONTROLLER_STATES; ++i) {
            state->past[state->head][i] = state->xc[i];
        }
    }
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
"""Each law's (declarations, definitions)."""


def _literal(value: float) -> str:
    """A double literal that reads back bitwise."""
    if np.isinf(value):
        return "HUGE_VAL" if value > 0 else "-HUGE_VAL"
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


def _limit(law) -> dict:
    return {"limit": "HUGE_VAL" if law.u_max is None else _literal(law.u_max)}


def _state_feedback(law: StateFeedback, plant, options) -> tuple[str, str]:
    m, n = law.K.shape
    header = _defines(inputs=m, states=n) + STATE_FEEDBACK[0]
    source = _array("NAME_K", law.K) + _defines(**_limit(law)) + CLIP + APPLY + STATE_FEEDBACK[1]
    return header, source


def _mode_feedback(law: ModeFeedback, plant, options) -> tuple[str, str]:
    m, n = law.gains[0].shape
    header = _defines(inputs=m, states=n, modes=len(law.gains)) + MODE_FEEDBACK[0]
    source = (
        _array("NAME_K", np.array(law.gains))
        + _defines(**_limit(law))
        + CLIP
        + APPLY
        + MODE_FEEDBACK[1]
    )
    return header, source


def _rule_base(law, plant) -> tuple[dict, list, str]:
    """The law's premises and rule table in the car's mass order: the header's defines,
    the premise names, and the source's tables."""
    if plant is None or not getattr(plant, "mass_names", ()):
        raise SettingsError("plant: a fuzzy law's premises are masses of a car; give the car")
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
        "PREMISE_NAMES", ", ".join(names)
    )
    source = (
        _array("NAME_K", np.array(law.gains))
        + tables
        + _defines(**_limit(law))
        + CLIP
        + APPLY
        + RULES
        + FUZZY[1]
    )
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
        "PREMISE_NAMES", ", ".join(names)
    ).replace("NAME_DELTA0", repr(law.delta0))
    constants = _defines(
        **{"lambda": _literal(law.lambda_)},
        eta=_literal(0.0 if law.eta is None else law.eta),
        boundary_layer=_literal(0.0 if law.boundary_layer is None else law.boundary_layer),
        **_limit(law),
    )
    source = (
        _array("NAME_K", np.array(law.gains))
        + _array("NAME_G", law.G)
        + _array("NAME_GA", ga)
        + _array("NAME_GB", gb)
        + _array("NAME_GAMMA", gamma)
        + tables
        + constants
        + CLIP
        + RULES
        + SLIDING[1]
    )
    return header, source


def _discretised(law: OutputFeedback, sample_time: float):
    """Ad, Add, Bd: (Ac, [Acd Bc]) by zero-order hold at ``sample_time``."""
    nc = law.Ac.shape[0]
    B = np.hstack([law.Acd, law.Bc])
    D = np.zeros((law.Cc.shape[0], B.shape[1]))
    Ad, Bd, *_ = scipy.signal.cont2discrete((law.Ac, B, law.Cc, D), sample_time, method="zoh")
    return Ad, Bd[:, :nc], Bd[:, nc:]


def _output_feedback(law: OutputFeedback, plant, options) -> tuple[str, str]:
    sample_time, delay_samples = options["sample_time"], options["delay_samples"]
    if sample_time is None:
        raise SettingsError("sample_time: a dynamic output feedback is discretised; give T, s")
    sample_time = number(sample_time, "sample_time", SettingsError, positive=True)
    if np.any(law.Acd) and delay_samples is None:
        raise SettingsError(
            "delay_samples: this controller reads its own state delayed by the actuator delay "
            "(Acd != 0); give the delay as a whole number of sample times"
        )
    k = 0 if delay_samples is None else integer(delay_samples, "delay_samples", SettingsError)
    Ad, Add, Bd = _discretised(law, sample_time)
    nc, ny, m = law.Ac.shape[0], law.Bc.shape[1], law.Cc.shape[0]
    header = (
        "#include <stddef.h>\n\n"
        + _defines(
            inputs=m,
            measurements=ny,
            controller_states=nc,
            delay_samples=k,
            history=max(k, 1),
            sample_time=_literal(sample_time),
        )
        + OUTPUT_FEEDBACK[0]
    )
    source = (
        _array("NAME_AD", Ad)
        + _array("NAME_ADD", Add)
        + _array("NAME_BD", Bd)
        + _array("NAME_CC", law.Cc)
        + _defines(**_limit(law))
        + CLIP
        + APPLY
        + OUTPUT_FEEDBACK[1]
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


def _signals(law, plant, options) -> str:
    """The header's lines on the signals: the plant's state and input names, in order."""
    lines = []
    if plant is not None and hasattr(plant, "state_names"):
        lines.append(f"x: {', '.join(plant.state_names)} (SI units)")
        lines.append(f"u: {', '.join(plant.input_names)} (N)")
    if isinstance(law, OutputFeedback):
        lines.append(f"y = C x, C = {np.array2string(law.C, separator=', ')}")
        lines.append(
            f"discretised by zero-order hold at T = {options['sample_time']!r} s, the "
            f"delayed state {options['delay_samples'] or 0} samples back"
        )
    if law.u_max is not None:
        lines.append(f"force limit |u| <= {law.u_max!r} N")
    return "".join(f" * {line}\n" for line in lines)


def export_c(
    law, prefix, *, plant=None, sample_time=None, delay_samples=None, name=None, title=""
) -> tuple[Path, Path]:
    """Writes the law as C99: ``<prefix>.h`` and ``<prefix>.c``.

    Parameters
    ----------
    law : StateFeedback, ModeFeedback, FuzzyStateFeedback, SlidingMode or OutputFeedback
        The law.
    prefix : str or Path
        The files' path without the suffix.
    plant : QuarterCar, HalfCar, FullCar or StateSpace, optional
        The plant the law controls: its signal names go into the header; a fuzzy or
        sliding-mode law needs its car (the premises are its masses, the sliding law's
        vertices its matrices).
    sample_time : float, optional
        T, s: the output feedback's discretisation (required for it, refused for the others).
    delay_samples : int, optional
        k: the actuator delay in samples, by which an output feedback with Acd != 0 reads
        its own state (required for such a controller).
    name : str, optional
        The prefix of every C name (the file's name by default).
    title : str
        A first line for the header's comment (the design's theorem and gamma).

    Returns
    -------
    (Path, Path)
        The header and the source.
    """
    prefix = Path(prefix)
    c_name = prefix.name if name is None else name
    if not isinstance(c_name, str) or not IDENTIFIER.match(c_name):
        raise SettingsError(f"name: expected a C identifier (letters, digits, _), got {c_name!r}")
    writer = WRITERS.get(type(law))
    if writer is None:
        raise ControllerError(f"law: a {type(law).__name__} has no C export")
    if sample_time is not None and not isinstance(law, OutputFeedback):
        raise SettingsError(f"sample_time: a {type(law).__name__} is exported as it is; give none")
    options = {"sample_time": sample_time, "delay_samples": delay_samples}
    declarations, definitions = writer(law, plant, options)
    guard = f"{c_name.upper()}_H"
    doc = (
        f"/* {c_name}: {title or type(law).__name__}, written by suspension {__version__}.\n"
        + _signals(law, plant, options)
        + " * C99; no allocation; every array has the sizes defined below. */\n"
    )
    header = (
        f'{doc}#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern "C" {{\n'
        f"#endif\n\n{declarations}\n#ifdef __cplusplus\n}}\n#endif\n\n#endif\n"
    )
    h, c = prefix.with_suffix(".h"), prefix.with_suffix(".c")
    source = f'{doc}#include <math.h>\n#include "{h.name}"\n\n{definitions}'
    try:
        h.write_text(_named(header, c_name))
        c.write_text(_named(source, c_name))
    except OSError as e:
        raise SettingsError(f"prefix: cannot write {h} and {c}: {e.strerror or e}") from e
    return h, c


def _named(text: str, c_name: str) -> str:
    """The template's ``NAME`` replaced: ``NAME_X`` macros by the upper-case prefix, other
    names by the prefix as given."""
    text = re.sub(r"\bNAME_([A-Z][A-Z0-9_]*)\b", lambda m: f"{c_name.upper()}_{m.group(1)}", text)
    return re.sub(r"\bNAME_", f"{c_name}_", text)


__all__ = ["export_c"]
