"""Property tests of the C export (hypothesis): for any accepted prefix, signal names, title
and finite values, the C compiles with ``-std=c99 -Wall -Wextra -Werror -pedantic`` and its
object defines exactly the documented functions and needs nothing beyond ``sqrt``.

The examples are few (each is compiled); the profile's other settings hold (tests/conftest.py).
"""

import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import suspension as s
from suspension.c_export import export_c

CC = shutil.which("cc") or shutil.which("gcc")
NM = shutil.which("nm")
pytestmark = pytest.mark.skipif(CC is None or NM is None, reason="no C compiler or nm")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c"]
EXAMPLES = settings(max_examples=12, deadline=None)

C_NAMES = st.from_regex(r"[A-Za-z][A-Za-z0-9]{0,7}(_[A-Za-z0-9]{1,4}){0,2}", fullmatch=True)
"""Accepted C prefixes (at most 18 characters)."""

PIECES = ["*/", "/*", "??/", "??=", "\\", "\n", "\r", '#include "x.h"', "int f(void);", "\u00e9"]
TEXT = st.text(min_size=1, max_size=12) | st.lists(
    st.sampled_from(PIECES) | st.text(max_size=3), min_size=1, max_size=6
).map("".join).filter(bool)
"""Any title: unicode, control characters, comment delimiters, trigraphs, line splices,
preprocessor lines, declarations."""

NAMES = TEXT.map(lambda t: "".join(c if c.isprintable() else "?" for c in t))
"""Any signal name a plant accepts: TEXT with its unprintable characters (newlines, controls)
replaced, since a StateSpace refuses those; comment delimiters, trigraphs, backslashes and
preprocessor words stay."""

FINITE = st.floats(allow_nan=False, allow_infinity=False)
LIMITS = st.none() | st.floats(min_value=5e-324, max_value=1.7976931348623157e308)


def symbols(obj, *options) -> set[str]:
    out = subprocess.run([NM, *options, str(obj)], capture_output=True, text=True, check=True)
    return {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}


def compiled(source):
    """The object of ``source``: (the symbols it defines, those it needs)."""
    obj = source.with_suffix(".o")
    subprocess.run([CC, *FLAGS, "-o", str(obj), str(source)], check=True, cwd=source.parent)
    return symbols(obj, "-g", "--defined-only"), symbols(obj, "-u")


def plant_with(states, inputs):
    ss = s.QuarterCar().state_space()
    try:
        return s.StateSpace(
            ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, state_names=states, input_names=inputs
        )
    except s.ModelError:  # repeated names: not a plant
        assume(False)


@EXAMPLES
@given(
    name=C_NAMES,
    states=st.lists(NAMES, min_size=4, max_size=4, unique=True),
    inputs=st.lists(NAMES, min_size=1, max_size=1),
    title=TEXT,
    K=hnp.arrays(np.float64, (1, 4), elements=FINITE),
    u_max=LIMITS,
)
def test_a_state_feedback_compiles_and_defines_only_its_command(
    tmp_path_factory, name, states, inputs, title, K, u_max
):
    folder = tmp_path_factory.mktemp("sf")
    plant = plant_with(states, inputs)
    law = s.StateFeedback(K, u_max=u_max)
    _, source = export_c(law, folder / "law", plant=plant, name=name, title=title)
    defined, needed = compiled(source)
    assert defined == {f"{name}_command"}
    assert needed == set()


@EXAMPLES
@given(
    name=C_NAMES,
    title=TEXT,
    poles=hnp.arrays(np.float64, 2, elements=st.floats(1.0, 1e3)),
    coupling=hnp.arrays(np.float64, (2, 2), elements=st.floats(-1.0, 1.0)),
    sample_time=st.floats(1e-6, 1e-2),
    delay_samples=st.integers(0, 40),
    u_max=LIMITS,
)
def test_an_output_feedback_compiles_and_defines_only_its_functions(
    tmp_path_factory, name, title, poles, coupling, sample_time, delay_samples, u_max
):
    folder = tmp_path_factory.mktemp("of")
    law = s.OutputFeedback(
        -np.diag(poles) + coupling,
        0.1 * coupling,
        np.ones((2, 1)),
        np.ones((1, 2)),
        C=[[1.0, 1.0, 1.0, 0.0]],
        u_max=u_max,
    )
    delayed = bool(np.any(law.Acd))
    _, source = export_c(
        law,
        folder / "law",
        plant=s.QuarterCar(),
        sample_time=sample_time,
        delay_samples=delay_samples if delayed else None,
        name=name,
        title=title,
    )
    defined, needed = compiled(source)
    assert defined == {f"{name}_{f}" for f in ("reset", "command", "update", "state_size")}
    assert needed == set()
