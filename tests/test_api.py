"""The public API as a whole, signature by signature (as python-control's kwargs_test.py walks
its own): SI units in every name, one name per quantity, every argument documented."""

import ast
import inspect
import re
import textwrap

import pytest

import suspension
from suspension import (
    analysis,
    c_export,
    controllers,
    delays,
    distributed,
    errors,
    faults,
    linear,
    models,
    results,
    roads,
    sim,
    synthesis,
    uncertainty,
    vehicle_file,
)
from suspension.synthesis import design, lmi

MODULES = [
    suspension,
    analysis,
    controllers,
    delays,
    errors,
    faults,
    linear,
    models,
    results,
    roads,
    sim,
    synthesis,
    design,
    lmi,
    uncertainty,
    vehicle_file,
    c_export,
    distributed,
]
"""The library users call. Left out: ``experiments``, ``report``, ``cli`` and the benchmarks,
the reproduction's own machinery behind ``suspension reproduce``, and ``thesis`` (data)."""

SYNONYMS = [
    {"delay_max", "delay_bound", "eta_max", "bound_ms", "max_delay", "d_bar", "bound"},
    {"delay_min", "eta_min", "min_delay", "d_min"},
    {"mass_ranges", "intervals", "ranges", "mass_intervals", "mass_bounds"},
    # the law's clip of its command (u_max) and the actuator's limit of the applied force
    # (force_limit) are two quantities, each with its own name
    {"u_max", "umax", "u_limit"},
    {"force_limit", "max_force", "actuator_limit"},
    {"stroke_limit", "z_max", "zmax", "stroke_max", "max_stroke"},
    {"duration", "t_end", "t_final", "horizon"},
    {"threads", "n_threads", "workers", "n_jobs"},
    {"n_runs", "runs", "n_samples"},
    {"speed_kmh", "speed", "velocity"},
    {"dt", "step", "time_step", "h"},
    {"plant", "ss", "system", "sys", "model"},
]
"""Names one quantity has had, or might get: the API may use one name of each group."""


def public_callables():
    """(qualified name, callable) of every public function, class and method, once each."""
    seen, out = set(), []
    for module in MODULES:
        names = getattr(module, "__all__", None) or [n for n in vars(module) if n[0] != "_"]
        for name in names:
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("suspension") or id(obj) in seen:
                continue
            seen.add(id(obj))
            qual = f"{obj.__module__}.{obj.__qualname__}"
            if inspect.isfunction(obj):
                out.append((qual, obj))
                continue
            if issubclass(obj, BaseException):
                continue
            out.append((qual, obj))
            for attr, member in vars(obj).items():
                if attr.startswith("_") or not inspect.isfunction(member):
                    continue
                out.append((f"{qual}.{attr}", member))
            for attr in ("cosine", "fixed", "iso"):  # public static and class methods
                member = vars(obj).get(attr)
                if isinstance(member, staticmethod | classmethod):
                    out.append((f"{qual}.{attr}", member.__func__))
    return out


def parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls") and not p.startswith("_")]


def documented(obj) -> set[str]:
    """The names a numpydoc Parameters section documents (for a class: its own docstring's,
    its Attributes section's, for results the library builds, and its __init__'s)."""
    docs = [inspect.getdoc(obj) or ""]
    sections = ["Parameters"]
    if inspect.isclass(obj):
        docs.append(inspect.getdoc(vars(obj).get("__init__")) or "")
        sections.append("Attributes")
    names = set()
    for doc, title in ((d, t) for d in docs for t in sections):
        section = re.search(title + r"\n-+\n(.*?)(\n\S[^\n]*\n-+\n|\Z)", doc, re.S)
        if not section:
            continue
        for line in section.group(1).splitlines():
            if not line or line[0].isspace():
                continue
            head = line.split(" : ")[0].replace("\\", "")
            names.update(n.strip().lstrip("*") for n in head.split(","))
    return names


CALLABLES = public_callables()


def test_the_walk_covers_the_api():
    names = {q.rsplit(".", 1)[-1] for q, _ in CALLABLES}
    for expected in ("simulate", "StateSpace", "delay_partitioned_state_feedback", "Constant"):
        assert expected in names
    assert len(CALLABLES) > 100


@pytest.mark.parametrize("qual, obj", CALLABLES, ids=[q for q, _ in CALLABLES])
def test_no_argument_is_in_milliseconds(qual, obj):
    assert not [p for p in parameters(obj) if p.endswith("_ms")], qual


@pytest.mark.parametrize("qual, obj", CALLABLES, ids=[q for q, _ in CALLABLES])
def test_every_argument_is_documented(qual, obj):
    missing = [p for p in parameters(obj) if p not in documented(obj)]
    assert not missing, f"{qual}: undocumented {missing}"


def test_one_name_per_quantity():
    used = {}
    for qual, obj in CALLABLES:
        for p in parameters(obj):
            used.setdefault(p, []).append(qual)
    clashes = [sorted(g & used.keys()) for g in SYNONYMS if len(g & used.keys()) > 1]
    assert not clashes, {tuple(c): {n: used[n][:3] for n in c} for c in clashes}


def test_no_two_public_classes_share_a_name():
    classes = {}
    for qual, obj in CALLABLES:
        if inspect.isclass(obj):
            classes.setdefault(obj.__name__, set()).add(qual)
    assert not {n: q for n, q in classes.items() if len(q) > 1}


def returns_a_value(obj) -> bool:
    """Whether the function's own body returns something other than None."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(obj)))
    except (OSError, TypeError):
        return False
    function = tree.body[0]
    nested = {
        id(n)
        for f in ast.walk(function)
        if f is not function and isinstance(f, ast.FunctionDef | ast.Lambda)
        for n in ast.walk(f)
    }
    return any(
        isinstance(n, ast.Return)
        and n.value is not None
        and not (isinstance(n.value, ast.Constant) and n.value.value is None)
        and id(n) not in nested
        for n in ast.walk(function)
    )


@pytest.mark.parametrize("qual, obj", CALLABLES, ids=[q for q, _ in CALLABLES])
def test_every_public_function_says_what_it_returns(qual, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{qual}: no docstring"
    if not inspect.isclass(obj) and returns_a_value(obj):
        assert re.search(r"\n(Returns|Yields)\n-+\n", doc), f"{qual}: no Returns section"
