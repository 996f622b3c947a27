"""Design files that cannot lie and cannot crash the reader: every edited or malformed file is
a DesignFileError naming its field and the file, every claim of a file (gamma, the norms,
the status, the sizes) is checked against what the synthesis computes, the reader refuses
what is not a small regular UTF-8 file of strict JSON, and saves of one path from many
threads each leave a complete design."""

import copy
import json
import math
import os
import re
import subprocess
import sys
import threading

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspension as s
from suspension import _files
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.errors import DesignFileError
from suspension.experiments import store
from suspension.synthesis import design_file

QUARTER = s.QuarterCar()
BUILD = {
    "state": lambda: syn.state_feedback(QUARTER, u_max=1000.0, stroke_limit=0.1),
    "output": lambda: syn.output_feedback(
        QUARTER, C=T.MEASUREMENT_3_77, u_max=1000.0, stroke_limit=0.1
    ),
    "delay": lambda: syn.delay_partitioned_state_feedback(
        QUARTER, delay_min=2e-3, delay_max=6e-3, stroke_limit=0.1
    ),
    "modes": lambda: syn.fault_tolerant_state_feedback(
        QUARTER,
        u_max=1000.0,
        stroke_limit=0.1,
        generator=T.GENERATOR_4_4,
        modes=T.MODES_4_35,
    ),
    "fuzzy": lambda: syn.fuzzy_state_feedback(
        QUARTER, T.RANGES_5_5, delay_max=0.01, mu=0.1, stroke_limit=0.1
    ),
    "space": lambda: syn.state_feedback(QUARTER.state_space(stroke_limit=0.1), u_max=1000.0),
    "vertices": lambda: syn.delay_partitioned_state_feedback(
        tuple(s.uncertainty.polytope(s.HalfCar(), {"m_uf": (36, 44)})),
        delay_min=1e-3,
        delay_max=3e-3,
    ),
}


class _Designs(dict):
    """The designs of :data:`BUILD` by name, each solved on first use (0.1-2 s each), so
    that a test of one kind does not wait for the others."""

    def __missing__(self, name):
        self[name] = BUILD[name]()
        return self[name]

    def values(self):
        return [self[name] for name in BUILD]


@pytest.fixture(scope="module")
def designs():
    """Each design solved once for the module, when a test first asks for it."""
    return _Designs()


def document(design) -> dict:
    return json.loads(design.to_json())


def edit(change):
    """The text of the design file whose "design" object ``change`` edited in place."""

    def text(design):
        doc = document(design)
        change(doc["design"])
        return json.dumps(doc)

    return text


def raw(change):
    """The text ``change`` makes of the design file's text."""
    return lambda design: change(design.to_json())


def put(key, value):
    return edit(lambda d: d.__setitem__(key, value))


def put_in(outer, key, value):
    return edit(lambda d: d[outer].__setitem__(key, value))


def drop(outer, key):
    return edit(lambda d: d[outer].pop(key))


def scaled(key, factor):
    return edit(lambda d: d.__setitem__(key, d[key] * factor))


def gain(change):
    def apply(d):
        d["K"]["__array__"] = change(d["K"]["__array__"])

    return edit(apply)


def first_gamma_line(text: str, replacement: str) -> str:
    return text.replace(f'"gamma": {json.loads(text)["design"]["gamma"]!r}', replacement, 1)


def deep(depth: int):
    return raw(
        lambda t: t.replace('"status":', '"status": ' + "[" * depth + "]" * depth + ', "x":')
    )


def delayed_edit(d):
    pairs = d["delayed_hinf_norm"]["__dict__"]
    pairs[0][1][0] *= 0.5


def relabel(d, name):
    d["plant"]["__state_space__"]["state_names"]["__tuple__"][0] = name


HOSTILE = [
    # strict JSON: the text itself
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": 1.0, "gamma": 1.0')), "text"),
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": NaN')), "text"),
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": Infinity')), "text"),
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": -Infinity')), "text"),
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": 1e400')), "text"),
    ("state", raw(lambda t: first_gamma_line(t, '"gamma": ' + "9" * 5000)), "text"),
    ("state", deep(1000), "text"),
    ("state", raw(lambda t: t[: len(t) // 2]), "text"),
    ("state", raw(lambda t: ""), "text"),
    ("state", lambda d: None, "text"),
    ("state", lambda d: d.to_json().encode(), "text"),
    ("state", lambda d: "[1, 2]", "format"),
    ("state", raw(lambda t: t.replace('"suspension-design"', '"x-design"')), "format"),
    (
        "state",
        raw(lambda t: t.replace('"format_version": 2', '"format_version": 1')),
        "format_version",
    ),
    ("state", edit(lambda d: d.pop("status")), "design"),
    ("state", put("extra", 1), "design"),
    # gamma: the one the certificate proves, to the bit
    ("state", put("gamma", 1.0), "gamma"),
    ("state", put("gamma", -8.16), "gamma"),
    ("state", edit(lambda d: d.__setitem__("gamma", math.nextafter(d["gamma"], 99))), "gamma"),
    ("state", put("gamma", "8.16"), "gamma"),
    ("state", put("gamma", {"__float__": "nan"}), "gamma"),
    ("state", put("gamma", {"__float__": "inf"}), "gamma"),
    ("state", put("gamma", {"__float__": "big"}), "gamma"),
    ("output", scaled("gamma", 0.5), "gamma"),
    # the norms: recomputed from the stored loop
    ("state", put("hinf_norm", 0.001), "hinf_norm"),
    ("state", put("hinf_norm", "0.001"), "hinf_norm"),
    ("state", put("hinf_norm", [1.0]), "hinf_norm"),
    ("state", put("hinf_norm", {"__array__": [], "shape": [10**4, 10**4]}), "hinf_norm"),
    ("output", scaled("hinf_norm", 1 + 1e-4), "hinf_norm"),
    ("delay", edit(lambda d: d["hinf_norm"].__setitem__(0, 1e-3)), "hinf_norm"),
    ("delay", edit(delayed_edit), "delayed_hinf_norm"),
    ("delay", put("delayed_hinf_norm", None), "delayed_hinf_norm"),
    ("state", put("delayed_hinf_norm", {"__dict__": [[0.01, [1.0]]]}), "delayed_hinf_norm"),
    ("modes", edit(lambda d: d["hinf_norm"].pop()), "hinf_norm"),
    ("fuzzy", edit(lambda d: d["hinf_norm"].__setitem__(1, "x")), "hinf_norm"),
    # status and times
    ("state", put("status", "infeasible"), "status"),
    ("state", put("status", 3), "status"),
    ("state", put("solve_time", "fast"), "solve_time"),
    ("state", put("solve_time", -1.0), "solve_time"),
    ("state", put("solve_time", {"__float__": "inf"}), "solve_time"),
    ("state", put("compile_time", True), "compile_time"),
    # names
    ("state", put("theorem", "Theorem 9.9"), "theorem"),
    ("state", put("theorem", "Corollary 4.2\n"), "theorem"),
    ("state", put("theorem", "Corollary 4.\ud8002"), "theorem"),
    ("state", put_in("settings", "solver", "c" * 1000), "settings.solver"),
    ("space", edit(lambda d: relabel(d, "x\n#include </etc/passwd>")), "plant.state_names[0]"),
    ("space", edit(lambda d: relabel(d, "\x1b[2J")), "plant.state_names[0]"),
    # the gains: the certificate must prove them, their sizes the plant's
    ("state", gain(lambda k: [[v * (1 + 1e-4) for v in row] for row in k]), "certificate"),
    ("state", edit(lambda d: d["K"].__setitem__("shape", [1, 3])), "K"),
    ("state", gain(lambda k: [row[:3] for row in k]), "K"),
    ("state", gain(lambda k: [["1", *row[1:]] for row in k]), "K"),
    ("state", edit(lambda d: d["K"].__setitem__("shape", [-1, 4])), "K"),
    ("state", put("K", [[1.0, 2.0, 3.0, 4.0]]), "K"),
    ("state", put("K", {"__array__": [], "shape": [10**5, 10**5]}), "K"),
    ("modes", edit(lambda d: d["K"].pop()), "K"),
    ("fuzzy", edit(lambda d: d["K"].append(d["K"][0])), "K"),
    ("modes", put("K", {"__array__": [[0.0] * 4], "shape": [1, 4]}), "K"),
    ("output", edit(lambda d: d["K"].__setitem__("Cc", d["K"]["Ac"])), "K"),
    ("output", edit(lambda d: d["K"].__setitem__("__law__", "Os")), "K"),
    # the certificate and the settings the verifier reads
    ("state", drop("certificate", "Pbar"), "certificate.Pbar"),
    ("state", drop("certificate", "g"), "certificate.g"),
    (
        "state",
        put_in("certificate", "Pbar", {"__array__": [[1.0]], "shape": [1, 1]}),
        "certificate",
    ),
    ("state", put_in("certificate", "g", "64"), "certificate"),
    ("state", put_in("certificate", "g", -1.0), "certificate"),
    ("fuzzy", put_in("settings", "fault", {"__tuple__": [0.4, 0.9]}), "certificate"),
    ("state", drop("settings", "rho"), "settings.rho"),
    ("state", put_in("settings", "rho", "1"), "settings.rho"),
    ("state", put_in("settings", "u_max", {"__float__": "nan"}), "settings.u_max"),
    ("state", put_in("settings", "tyre_rows", "none"), "plant"),
    ("state", put("settings", [1]), "settings"),
    ("state", put("verification", "ok"), "verification"),
    # the plant
    ("state", edit(lambda d: d["plant"]["params"].__setitem__("m_s", "heavy")), "plant"),
    ("state", edit(lambda d: d["plant"]["params"].__setitem__("m_s", -1.0)), "plant"),
    ("state", edit(lambda d: d["plant"].__setitem__("__car__", "Bus")), "plant"),
    ("state", edit(lambda d: d["plant"]["params"].__setitem__("wings", 2.0)), "plant"),
    ("state", put("plant", None), "plant"),
    ("space", edit(lambda d: d["plant"].__setitem__("__state_space__", 1)), "plant"),
]


@pytest.mark.parametrize(
    "kind, make, field",
    HOSTILE,
    ids=[f"{i}-{kind}-{field}" for i, (kind, _, field) in enumerate(HOSTILE)],
)
def test_a_hostile_design_file_is_a_design_file_error_naming_its_field(designs, kind, make, field):
    text = make(designs[kind])
    with pytest.raises(DesignFileError) as e:
        syn.Design.from_json(text, "planted.json")
    assert e.value.field == field, str(e.value)
    assert field in str(e.value) and "planted.json" in str(e.value)


def test_the_table_covers_forty_files():
    assert len(HOSTILE) >= 40


def test_every_design_of_the_module_loads_and_its_claims_hold(designs):
    for design in designs.values():
        loaded = syn.Design.from_json(design.to_json())
        assert loaded == design and loaded.verified


def test_a_refused_certificate_speaks_of_the_file_not_of_a_solver(designs):
    text = HOSTILE_BY_FIELD("certificate")(designs["state"])
    with pytest.raises(DesignFileError) as e:
        syn.Design.from_json(text, "planted.json")
    message = str(e.value)
    assert message.startswith("design file planted.json: certificate: the certificate does not")
    assert "solver" not in message and "margin" not in message


def scaled_gains(gains, factor):
    if isinstance(gains, list):
        return [k * factor for k in gains]
    if isinstance(gains, s.OutputFeedback):
        return s.OutputFeedback(gains.Ac, gains.Acd, gains.Bc, gains.Cc * factor, C=gains.C)
    return gains * factor


@pytest.mark.parametrize("kind", ["delay", "output", "fuzzy", "state", "modes"])
def test_edited_gains_are_refused_even_with_their_own_norms(designs, kind):
    """The gains edited by 0.01 % and the norms recomputed to match: only the certificate
    can refuse them (it must prove the law that runs, not its own variables)."""
    edited = copy.copy(designs[kind])
    edited.K = scaled_gains(edited.K, 1 + 1e-4)
    norms = design_file.loop_norms(edited, design_file.vertex_plants(edited))
    edited.hinf_norm, edited.delayed_hinf_norm = norms
    with pytest.raises(DesignFileError, match="the certificate does not prove") as e:
        syn.Design.from_json(edited.to_json(), "planted.json")
    assert e.value.field == "certificate"


def HOSTILE_BY_FIELD(field):
    return next(make for kind, make, f in HOSTILE if f == field and kind == "state")


# ------------------------------------------------------------------ reading files


def test_the_reader_takes_only_small_regular_utf8_files(tmp_path, designs):
    big = tmp_path / "big.json"
    with open(big, "wb") as f:
        f.truncate(design_file.MAX_BYTES + 1)
    latin = tmp_path / "latin.json"
    latin.write_bytes(designs["state"].to_json().replace("tyre", "t\xe9").encode("latin-1"))
    for path, problem in (
        ("/dev/zero", "not a regular file"),
        (tmp_path, "not a regular file"),
        (big, "more than the limit"),
        (latin, "not UTF-8"),
        (tmp_path / "missing.json", "cannot read"),
        (3, "expected a str or os.PathLike"),
        (None, "expected a str or os.PathLike"),
    ):
        with pytest.raises(DesignFileError, match=f"^path: .*{problem}") as e:
            syn.load_design(path)
        assert e.value.field == "path"


def test_a_fifo_is_refused_at_once_not_waited_on(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    errors = []

    def load():
        try:
            syn.load_design(fifo)
        except DesignFileError as e:
            errors.append(e)

    reader = threading.Thread(target=load, daemon=True)
    reader.start()
    reader.join(timeout=10)
    blocked = reader.is_alive()
    if blocked:  # a writer releases the reader, so that the test ends
        with open(fifo, "wb"):
            pass
    assert not blocked, "load_design waited on a FIFO"
    assert [e.field for e in errors] == ["path"] and "not a regular file" in str(errors[0])


@pytest.mark.parametrize(
    "text, problem",
    [
        ('{"gamma": 1.0, "gamma": 1.0}', "the key 'gamma' is given more than once"),
        ('{"gamma": NaN}', "NaN is not a JSON number"),
        ('{"gamma": Infinity}', "Infinity is not a JSON number"),
        ('{"gamma": -Infinity}', "-Infinity is not a JSON number"),
        ('{"gamma": 1e400}', "the number 1e400 overflows a float64"),
    ],
    ids=["twice", "NaN", "Infinity", "-Infinity", "1e400"],
)
def test_strict_json_refuses_what_a_design_file_cannot_mean(text, problem):
    """What Python's json module reads but a design file cannot mean: a field given twice
    (which one holds?), and numbers that are not finite floats."""
    with pytest.raises(s.errors.FileFormatError, match=f"^not strict JSON: {re.escape(problem)}$"):
        _files.loads_json(text)


def test_the_depth_of_json_is_counted_outside_strings():
    assert _files.json_depth('{"a": "[[[[", "b": [[1]]}') == 3
    assert _files.json_depth('"\\"[[["') == 0
    with pytest.raises(s.errors.FileFormatError, match="nested 65 deep"):
        _files.loads_json("[" * 65 + "]" * 65)
    assert _files.loads_json("[" * 64 + "]" * 64) == json.loads("[" * 64 + "]" * 64)


def test_counting_the_depth_takes_linear_time_on_unterminated_strings():
    """A million '"\\' pairs: each quote opens a string that never ends (a search that
    restarts at each quote takes hours; the regular expression holds the interpreter, so
    the count runs in a child process with a time limit)."""
    code = "from suspension import _files; print(_files.json_depth((chr(34) + chr(92)) * 10**6))"
    child = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert child.stdout.split() == ["0"]
    assert _files.json_depth('["a\\"[", ["\\\\", [1]]]') == 3


def test_an_array_is_bounded_before_it_is_built():
    entries = design_file.MAX_ELEMENTS + 1
    with pytest.raises(DesignFileError, match=f"more than {entries - 1} entries") as e:
        design_file.decode({"K": {"__array__": [0.0] * entries, "shape": [entries]}})
    assert e.value.field == "design.K"


def test_repr_of_a_design_built_by_hand_never_raises():
    d = syn.Design("Corollary 4.2", None, gamma="big", solve_time="fast")
    assert "gamma='big'" in repr(d) and "'fast'" in repr(d)


# ------------------------------------------------------------------ writing files


def test_saving_into_a_missing_folder_writes_nothing(tmp_path, designs):
    with pytest.raises(DesignFileError, match="^path: .*does not exist") as e:
        designs["state"].save(tmp_path / "no" / "d.json")
    assert e.value.field == "path" and list(tmp_path.iterdir()) == []


def test_saving_refuses_a_symlink_or_a_folder_at_the_target(tmp_path, designs):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    link = tmp_path / "d.json"
    link.symlink_to(victim)
    with pytest.raises(DesignFileError, match="^path: .*symbolic link"):
        designs["state"].save(link)
    assert link.is_symlink() and victim.read_text() == "precious"
    (tmp_path / "folder.json").mkdir()
    with pytest.raises(DesignFileError, match="^path: .*not a regular file"):
        designs["state"].save(tmp_path / "folder.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "folder.json", "victim.txt"]


def test_a_saved_file_has_the_modes_of_a_plain_open(tmp_path, designs):
    mask = os.umask(0o022)
    try:
        path = designs["state"].save(tmp_path / "d.json")
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_saves_of_one_path_from_eight_threads_each_leave_a_complete_design(tmp_path, designs):
    design, path = designs["state"], tmp_path / "d.json"
    design.save(path)
    failures, seen = [], []

    def save_and_read():
        for _ in range(30):
            try:
                design.save(path)
                seen.append(syn.Design.from_json(path.read_text()) == design)
            except Exception as e:  # every failure counts, whatever its class
                failures.append(e)

    threads = [threading.Thread(target=save_and_read) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert failures == [] and len(seen) == 240 and all(seen)
    assert [p.name for p in tmp_path.iterdir()] == ["d.json"]  # no temporary file left


def test_a_design_file_is_strict_json_its_non_finite_numbers_marked(designs):
    design = copy.copy(designs["state"])
    design.settings = {**design.settings, "note": math.inf}
    text = design.to_json()
    assert _files.loads_json(text)["design"]["settings"]["note"] == {"__float__": "inf"}
    assert design_file.decode(_files.loads_json(text))["design"]["settings"]["note"] == math.inf


# ------------------------------------------------------------------ fuzzing the reader

JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=6,
)


def _paths(value, path=()):
    yield path
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _paths(v, (*path, i))


def _mutated(doc, path, replacement, how):
    doc = copy.deepcopy(doc)
    if not path:
        return replacement
    parent = doc
    for step in path[:-1]:
        parent = parent[step]
    last = path[-1]
    if how == "delete" and isinstance(parent, dict):
        del parent[last]
    elif how == "nudge" and isinstance(parent[last], float):
        parent[last] = parent[last] * (1 + 1e-9)
    else:
        parent[last] = replacement
    return doc


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_a_mutated_design_file_loads_verified_or_is_a_design_file_error(designs, data):
    original = document(designs[data.draw(st.sampled_from(sorted(BUILD)))])
    paths = list(_paths(original))
    path = data.draw(st.sampled_from(paths))
    how = data.draw(st.sampled_from(["replace", "delete", "nudge"]))
    doc = _mutated(original, path, data.draw(JSON_VALUES), how)
    try:
        loaded = syn.Design.from_json(json.dumps(doc), "fuzzed.json")
    except DesignFileError as e:
        assert e.field and "fuzzed.json" in str(e)
    else:
        assert loaded.verified and loaded.gamma == math.sqrt(loaded.certificate["g"])


# ------------------------------------------------------------------ the reproduction's store


def test_the_store_solves_again_a_planted_file_whose_gamma_was_edited(tmp_path, monkeypatch):
    monkeypatch.setattr(store, "FOLDER", tmp_path)
    monkeypatch.setattr(store, "COUNTS", {"solved": 0, "reused": 0, "repeated": 0})
    args, kwargs = (QUARTER,), dict(u_max=1000.0, stroke_limit=0.1)
    honest = syn.state_feedback(*args, **kwargs)
    path = tmp_path / store.key(syn.state_feedback, args, kwargs)
    planted = document(honest)
    planted["design"]["gamma"] = 1.0  # the certificate proves 10.4
    path.write_text(json.dumps(planted))
    design = store.designed(syn.state_feedback, *args, **kwargs)
    assert store.COUNTS["solved"] == 1 and store.COUNTS["reused"] == 0
    assert design.gamma == honest.gamma and np.array_equal(design.K, honest.K)
    assert syn.load_design(path).gamma == honest.gamma  # the planted file replaced


def test_a_design_files_solver_is_one_the_library_has():
    design = syn.state_feedback(QUARTER, u_max=1500.0)
    text = design.to_json()
    assert text.count('"clarabel"') == 1
    with pytest.raises(DesignFileError, match="settings.solver: expected one of") as e:
        syn.Design.from_json(text.replace('"clarabel"', '"rm -rf /"'))
    assert e.value.field == "settings.solver"


def test_a_design_file_that_is_not_text_is_named_once():
    with pytest.raises(DesignFileError, match=r"^design file <text>: text: expected the doc"):
        syn.Design.from_json(None)
