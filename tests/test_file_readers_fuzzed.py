"""The file readers on mutated files (hypothesis): a vehicle file with random TOML or byte
mutations is read or refused with a VehicleFileError, a saved run with random byte mutations,
truncations or a rewritten header is loaded or refused with a ResultFileError; no other
exception escapes."""

import io
import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import suspension as s
from suspension.errors import ResultFileError, VehicleFileError
from suspension.vehicle_file import Vehicle, read_vehicle

pytestmark = pytest.mark.filterwarnings("ignore:Generating overly large repr")  # the archives

FUZZ = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
"""Few examples (the suite runs on two shared cores), no deadline (a first read imports)."""

VEHICLE = """# a quarter car with every key a vehicle file may hold
model = "quarter"
stroke_limit = 0.1
tyre_rows = "physical"

[parameters]
m_s = 600.0
m_u = 60.0
k_s = 35e3
k_t = 300e3
c_s = 2.5e3

[mass_ranges]
m_s = [540.0, 660.0]
"""

KEYS = ["model", "stroke_limit", "tyre_rows", "parameters", "mass_ranges", "m_s", "m_u"]
KEYS += ["k_s", "k_t", "c_s", "a", "b", "I_p", "m", "", '"quoted key"', "a.b", "m_s.x"]

VALUES = st.one_of(
    st.sampled_from(
        ["nan", "inf", "-inf", "+inf", "1e308", "1e309", "-0.0", "0", "0.0", "true", '""']
        + ['"x"', '"half"', '"full"', '"quarter"', '"printed"', "[]", "[1.0]", "[[1.0]]"]
        + ["[1.0, 2.0, 3.0]", "[660.0, 540.0]", '["a", "b"]', "{}", "{a = 1}", "0x10"]
        + ["1979-05-27", "07:32:00", "1979-05-27T07:32:00Z", "9" * 400, "1" + "0" * 30]
        + ["[" * 40 + "]" * 40, '"\\u0000"', "'''\nmulti\n'''"]
    ),
    st.floats().map(repr),
    st.integers(-(2**70), 2**70).map(str),
    st.text(max_size=20).map(json.dumps),
)
"""TOML values of every kind, out of range or not of the key's kind."""


def _line_edit(lines: list[str], data) -> list[str]:
    """One edit of the file's lines: a value replaced, a key renamed, a line deleted,
    duplicated, or a random line inserted."""
    k = data.draw(st.integers(0, len(lines) - 1))
    kind = data.draw(st.sampled_from(["value", "key", "delete", "duplicate", "insert"]))
    line = lines[k]
    if kind in ("value", "key") and "=" in line:
        key, value = (part.strip() for part in line.split("=", 1))
        if kind == "value":
            value = data.draw(VALUES)
        else:
            key = data.draw(st.sampled_from(KEYS))
        return [*lines[:k], f"{key} = {value}", *lines[k + 1 :]]
    if kind == "delete":
        return lines[:k] + lines[k + 1 :]
    if kind == "duplicate":
        return lines[: k + 1] + lines[k:]
    inserted = data.draw(
        st.one_of(
            st.sampled_from(["[parameters]", "[mass_ranges]", "[other]", "[[parameters]]"]),
            st.builds(lambda key, v: f"{key} = {v}", st.sampled_from(KEYS), VALUES),
            st.text(max_size=30),
        )
    )
    return [*lines[:k], inserted, *lines[k:]]


def _reads_or_refuses(path) -> None:
    """``read_vehicle(path)`` returns a Vehicle or raises a VehicleFileError: any other
    exception fails the test."""
    try:
        vehicle = read_vehicle(path)
    except VehicleFileError:
        return
    assert isinstance(vehicle, Vehicle)


def test_the_valid_vehicle_file_is_read(tmp_path):
    """The file every mutation starts from is a valid one (so that mutants differ from it by
    their mutations only)."""
    path = tmp_path / "car.toml"
    path.write_text(VEHICLE)
    vehicle = read_vehicle(path)
    expected = {
        "stroke_limit": 0.1,
        "tyre_rows": "physical",
        "mass_ranges": {"m_s": (540.0, 660.0)},
    }
    assert vehicle.settings() == expected


@FUZZ
@given(data=st.data(), edits=st.integers(1, 4))
def test_vehicle_file_toml_mutations(tmp_path, data, edits):
    """A vehicle file with a few TOML line edits is read, or refused with a
    VehicleFileError."""
    lines = VEHICLE.splitlines()
    for _ in range(edits):
        lines = _line_edit(lines, data) or [""]
    path = tmp_path / "car.toml"
    path.write_text("\n".join(lines) + "\n")
    _reads_or_refuses(path)


def _byte_mutant(original: bytes, data) -> bytes:
    """``original`` truncated, or with a few bytes replaced, inserted or deleted."""
    if data.draw(st.booleans()):
        return original[: data.draw(st.integers(0, len(original) - 1))]
    out = bytearray(original)
    for _ in range(data.draw(st.integers(1, 8))):
        k = data.draw(st.integers(0, len(out) - 1))
        kind = data.draw(st.sampled_from(["replace", "insert", "delete"]))
        byte = data.draw(st.integers(0, 255))
        if kind == "replace":
            out[k] = byte
        elif kind == "insert":
            out.insert(k, byte)
        elif len(out) > 1:
            del out[k]
    return bytes(out)


@FUZZ
@given(data=st.data())
def test_vehicle_file_byte_mutations(tmp_path, data):
    """A vehicle file truncated or with random bytes (invalid UTF-8, NUL, control
    characters) is read, or refused with a VehicleFileError."""
    path = tmp_path / "car.toml"
    path.write_bytes(_byte_mutant(VEHICLE.encode(), data))
    _reads_or_refuses(path)


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    """The bytes of a short quarter-car run saved by SimulationResult.save."""
    run = s.simulate(s.QuarterCar(), s.Passive(), s.roads.Bump(0.06, 5, 30), 0.2)
    path = run.save(tmp_path_factory.mktemp("run") / "run.npz")
    return path.read_bytes()


def test_the_saved_run_loads(saved_run, tmp_path):
    """The run every mutation starts from loads back."""
    path = tmp_path / "run.npz"
    path.write_bytes(saved_run)
    assert isinstance(s.SimulationResult.load(path), s.SimulationResult)


def _loads_or_refuses(path) -> None:
    """``SimulationResult.load(path)`` returns a run or raises a ResultFileError: any other
    exception fails the test."""
    try:
        run = s.SimulationResult.load(path)
    except ResultFileError:
        return
    assert isinstance(run, s.SimulationResult)


@FUZZ
@given(data=st.data())
def test_saved_run_byte_mutations(saved_run, tmp_path, data):
    """A saved run truncated or with random bytes replaced, inserted or deleted is loaded, or
    refused with a ResultFileError."""
    path = tmp_path / "run.npz"
    path.write_bytes(_byte_mutant(saved_run, data))
    _loads_or_refuses(path)


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=8,
)
"""Any strict JSON value."""

HEADERS = st.one_of(
    JSON,
    st.fixed_dictionaries({"duration": JSON, "names": JSON}),
    st.fixed_dictionaries(
        {"duration": st.floats(0.1, 1.0), "names": st.dictionaries(st.text(max_size=4), JSON)}
    ),
)
"""A run's header rewritten: any JSON, or the header's keys holding any JSON."""


@FUZZ
@given(header=HEADERS, drop=st.sets(st.sampled_from(["t", "x", "z1", "z2", "u"])))
def test_saved_run_rewritten_header(saved_run, tmp_path, header, drop):
    """A well-formed archive whose header is any JSON, or which lacks some traces, is loaded,
    or refused with a ResultFileError."""
    with np.load(io.BytesIO(saved_run), allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files if k != "header" and k not in drop}
    path = tmp_path / "run.npz"
    with path.open("wb") as fh:
        np.savez(fh, header=np.array(json.dumps(header)), **arrays)
    _loads_or_refuses(path)
