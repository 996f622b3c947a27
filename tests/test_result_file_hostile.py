"""Result files written by someone else: SimulationResult.load refuses every file that does
not hold a run SimulationResult.save would have written with a ResultFileError naming the
field at fault, before inflating anything larger than its budget, and never blocks on a FIFO;
SimulationResult.save writes through a unique temporary file, refuses a missing folder or a
symlink, and round-trips real runs bitwise."""

import io
import json
import os
import threading
import warnings
import zipfile

import numpy as np
import pytest
from numpy.lib import format as npy_format

import suspension as s
from suspension import results
from suspension import thesis as T

BUMP = s.roads.Bump(0.06, 5, 30)


@pytest.fixture(scope="module")
def run():
    """A short quarter-car run (its traces and statistics)."""
    return s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.2)


@pytest.fixture(scope="module")
def members(run, tmp_path_factory):
    """The arrays of the run's file as save writes them, by member name (header included)."""
    path = run.save(tmp_path_factory.mktemp("run") / "run.npz")
    with np.load(path, allow_pickle=False) as archive:
        return {k: archive[k] for k in archive.files}


def _npz(arrays: dict) -> bytes:
    """An .npz archive of ``arrays`` as numpy.savez writes it (objects pickled)."""
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _zip(entries: dict, compression=zipfile.ZIP_STORED) -> bytes:
    """A zip archive of raw member bytes by member file name."""
    buffer = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # duplicate names
        with zipfile.ZipFile(buffer, "w", compression) as archive:
            for name, data in entries:
                archive.writestr(name, data)
    return buffer.getvalue()


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def _with(members: dict, **changes) -> bytes:
    """The run's archive with members replaced (a value None removes the member)."""
    arrays = {**members, **changes}
    return _npz({k: v for k, v in arrays.items() if v is not None})


def _with_header(members: dict, **changes) -> bytes:
    header = json.loads(str(members["header"]))
    header.update(changes)
    return _with(members, header=np.array(json.dumps(header)))


def _with_names(members: dict, **changes) -> bytes:
    names = json.loads(str(members["header"]))["names"]
    names.update(changes)
    return _with_header(members, names={k: v for k, v in names.items() if v is not None})


def _lying_header(members: dict, shape) -> bytes:
    """The run's archive whose 't' member's .npy header claims ``shape`` over the data of
    201 times."""
    buffer = io.BytesIO()
    npy_format.write_array_header_1_0(
        buffer, {"descr": "<f8", "fortran_order": False, "shape": shape}
    )
    t = buffer.getvalue() + members["t"].tobytes()
    rest = [(f"{k}.npy", _npy(v)) for k, v in members.items() if k != "t"]
    return _zip([("t.npy", t), *rest])


def _bomb(members: dict, size: int) -> bytes:
    """The run's archive with an extra 'x' member of ``size`` zero bytes, deflated (a few
    kB)."""
    rest = [(f"{k}.npy", _npy(v)) for k, v in members.items() if k != "x"]
    zeros = _npy(np.zeros(size // 8))
    return _zip([("x.npy", zeros), *rest], zipfile.ZIP_DEFLATED)


def _claimed_size(data: bytes, member: str, size: int) -> bytes:
    """``data`` with the central directory claiming ``size`` inflated bytes for ``member``."""
    out = bytearray(data)
    name = member.encode()
    entry = out.find(b"PK\x01\x02")
    while entry >= 0:
        length = int.from_bytes(out[entry + 28 : entry + 30], "little")
        if out[entry + 46 : entry + 46 + length] == name:
            out[entry + 24 : entry + 28] = size.to_bytes(4, "little")
            return bytes(out)
        entry = out.find(b"PK\x01\x02", entry + 4)
    raise AssertionError(f"{member} is not in the archive")


def _corrupt_crc(members: dict) -> bytes:
    """The run's archive with one byte of the 'x' member's data flipped (its CRC fails)."""
    data = bytearray(_npz(members))
    start = data.find(b"x.npy") + len("x.npy") + 200
    data[start] ^= 0xFF
    return bytes(data)


HOSTILE = {
    # (builder of the file's bytes from the run's members, the field named)
    "empty file": (lambda m: b"", "archive"),
    "text, not a zip": (lambda m: b"t,x\n0,1\n", "archive"),
    "truncated to 100 bytes": (lambda m: _npz(m)[:100], "archive"),
    "truncated to half": (lambda m: _npz(m)[: len(_npz(m)) // 2], "archive"),
    "truncated by one byte": (lambda m: _npz(m)[:-1], "archive"),
    "a member claiming 4 GB": (
        lambda m: _claimed_size(_npz(m), "x.npy", 2**32 - 1),
        "archive",
    ),
    "a .npy header claiming 1e9 times": (lambda m: _lying_header(m, (10**9,)), "t"),
    "a .npy header claiming 3 times": (lambda m: _lying_header(m, (3,)), "t"),
    "a corrupted member (CRC)": (_corrupt_crc, "x"),
    "t as float32": (lambda m: _with(m, t=m["t"].astype(np.float32)), "t"),
    "t as int64": (lambda m: _with(m, t=np.arange(201)), "t"),
    "t as complex": (lambda m: _with(m, t=m["t"].astype(complex)), "t"),
    "mode as float64": (lambda m: _with(m, mode=m["mode"].astype(float)), "mode"),
    "x as objects": (lambda m: _with(m, x=m["x"].astype(object)), "x"),
    "x structured": (
        lambda m: _with(m, x=np.zeros(201, dtype=[("a", "f8"), ("b", "f8")])),
        "x",
    ),
    "the header as bytes": (lambda m: _with(m, header=np.array(b"{}")), "header"),
    "the header as objects": (lambda m: _with(m, header=np.array({"a": 1})), "header"),
    "t as a column": (lambda m: _with(m, t=m["t"][:, None]), "t"),
    "mode as a matrix": (lambda m: _with(m, mode=m["mode"][:, None]), "mode"),
    "x with 2 columns": (lambda m: _with(m, x=m["x"][:, :2]), "x"),
    "z1 with a row less": (lambda m: _with(m, z1=m["z1"][:-1]), "z1"),
    "effectiveness with a row more": (
        lambda m: _with(m, effectiveness=np.ones(202)),
        "effectiveness",
    ),
    "no t": (lambda m: _with(m, t=None), "t"),
    "no u_applied": (lambda m: _with(m, u_applied=None), "u_applied"),
    "no header": (lambda m: _with(m, header=None), "header"),
    "no stats_peak": (lambda m: _with(m, stats_peak=None), "stats_peak"),
    "no stats_force_limit, the other limits there": (
        lambda m: _with(m, stats_force_limit=None),
        "stats_force_limit",
    ),
    "s without delta_hat": (lambda m: _with(m, s=np.zeros((201, 1))), "delta_hat"),
    "an extra member": (lambda m: _with(m, payload=np.zeros(3)), "payload.npy"),
    "an extra statistic": (lambda m: _with(m, stats_mystery=np.zeros(10)), "stats_mystery.npy"),
    "a member stored twice": (
        lambda m: _zip([(f"{k}.npy", _npy(v)) for k, v in m.items()] + [("t.npy", _npy(m["t"]))]),
        "t",
    ),
    "a negative duration": (lambda m: _with_header(m, duration=-0.2), "header.duration"),
    "a zero duration": (lambda m: _with_header(m, duration=0.0), "header.duration"),
    "a duration as text": (lambda m: _with_header(m, duration="0.2"), "header.duration"),
    "a duration true": (lambda m: _with_header(m, duration=True), "header.duration"),
    "a NaN duration": (
        lambda m: _with(m, header=np.array(str(m["header"]).replace("0.2", "NaN"))),
        "header",
    ),
    "the header not JSON": (lambda m: _with(m, header=np.array("{duration")), "header"),
    "the header a list": (lambda m: _with(m, header=np.array("[0.2]")), "header"),
    "an extra header key": (lambda m: _with_header(m, code="import os"), "header"),
    "no z2 names": (lambda m: _with_names(m, z2=None), "header.names"),
    "names not text": (lambda m: _with_names(m, x=[1, 2, 3, 4]), "header.names.x"),
    "two weighted outputs": (lambda m: _with_names(m, wk=["a", "b"]), "header.names.wk"),
    "NaN times": (lambda m: _with(m, t=np.where(m["t"] > 0.1, np.nan, m["t"])), "t"),
    "times reversed": (lambda m: _with(m, t=m["t"][::-1].copy()), "t"),
    "a time repeated": (lambda m: _with(m, t=np.repeat(m["t"][:101], 2)[:201]), "t"),
    "an infinite state": (
        lambda m: _with(m, x=np.where(m["x"] == m["x"].max(), np.inf, m["x"])),
        "x",
    ),
    "a negative mode": (lambda m: _with(m, mode=m["mode"] - 1), "mode"),
    "statistics of 9 channels": (lambda m: _with(m, stats_peak=m["stats_peak"][:9]), "stats_peak"),
    "NaN statistics": (
        lambda m: _with(m, stats_integral=np.full(10, np.nan)),
        "stats_integral",
    ),
    "a negative integral of y^2": (
        lambda m: _with(m, stats_integral_sq=-m["stats_integral_sq"] - 1.0),
        "stats_integral_sq",
    ),
    "more limited samples than samples": (
        lambda m: _with(m, stats_limited_samples=m["stats_samples"] + 1),
        "stats_limited_samples",
    ),
    "a fractional count": (
        lambda m: _with(m, stats_samples=m["stats_samples"] + 0.5),
        "stats_samples",
    ),
    "a NaN force limit": (
        lambda m: _with(m, stats_force_limit=np.array([np.nan])),
        "stats_force_limit",
    ),
}
"""Hostile result files by what is wrong with them: how to build each from the run's
members and the field its error names."""


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_result_file_is_refused_naming_its_field(members, tmp_path, case):
    build, field = HOSTILE[case]
    path = tmp_path / "run.npz"
    path.write_bytes(build(members))
    with pytest.raises(s.ResultFileError) as caught:
        s.SimulationResult.load(path)
    assert caught.value.field == field, str(caught.value)
    assert caught.value.source == str(path) and str(path) in str(caught.value)


def test_the_unaltered_members_load(members, tmp_path):
    """The members every hostile case alters, written back unaltered, load (so each case
    is refused for its alteration only)."""
    path = tmp_path / "run.npz"
    path.write_bytes(_with(members))
    assert np.array_equal(s.SimulationResult.load(path).x, members["x"])
    path.write_bytes(_zip([(f"{k}.npy", _npy(v)) for k, v in members.items()]))
    assert np.array_equal(s.SimulationResult.load(path).t, members["t"])


def test_a_zip_bomb_is_refused_before_it_is_inflated(members, tmp_path, monkeypatch):
    """A member within the file limit inflating past the memory budget is refused from its
    declared size: with the budget lowered to 1 MiB a 2 MiB member (a few kB deflated) is
    refused, a 0.5 MiB one is read (and refused only for its shape)."""
    monkeypatch.setattr(results, "RESULT_MEMORY_BUDGET", 2**20)
    path = tmp_path / "run.npz"
    path.write_bytes(_bomb(members, 2**21))
    assert path.stat().st_size < 2**16
    with pytest.raises(s.ResultFileError, match="budget") as caught:
        s.SimulationResult.load(path)
    assert caught.value.field == "archive"
    path.write_bytes(_bomb(members, 2**19))
    with pytest.raises(s.ResultFileError, match="shape") as caught:
        s.SimulationResult.load(path)
    assert caught.value.field == "x"


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(members, tmp_path, monkeypatch):
    path = tmp_path / "run.npz"
    path.write_bytes(_with(members))
    monkeypatch.setattr(results, "RESULT_FILE_MAX_BYTES", path.stat().st_size - 1)
    with pytest.raises(s.ResultFileError, match="limit") as caught:
        s.SimulationResult.load(path)
    assert caught.value.field == "path"


@pytest.mark.parametrize("bad", [None, 3, b"\xff.npz", "a\x00.npz"])
def test_a_path_that_is_not_a_path_is_refused(bad):
    with pytest.raises(s.ResultFileError) as caught:
        s.SimulationResult.load(bad)
    assert caught.value.field == "path"


def test_a_folder_or_a_missing_file_is_refused(tmp_path):
    for path in (tmp_path, tmp_path / "missing.npz"):
        with pytest.raises(s.ResultFileError) as caught:
            s.SimulationResult.load(path)
        assert caught.value.field == "path"


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    """Loading a FIFO no one writes to returns at once with a ResultFileError (a reader that
    opened it blocking would wait for a writer for ever)."""
    fifo = tmp_path / "run.npz"
    os.mkfifo(fifo)
    outcome = []

    def load():
        try:
            s.SimulationResult.load(fifo)
        except Exception as e:  # noqa: BLE001 - the test reports whatever was raised
            outcome.append(e)

    worker = threading.Thread(target=load, daemon=True)
    worker.start()
    worker.join(timeout=10)
    if worker.is_alive():
        with open(fifo, "wb"):  # releases a blocked reader, so that the thread ends
            pass
        pytest.fail("SimulationResult.load blocked on a FIFO")
    assert len(outcome) == 1 and isinstance(outcome[0], s.ResultFileError), outcome
    assert outcome[0].field == "path" and "regular file" in str(outcome[0])


# Saving


def test_saving_into_a_missing_folder_is_refused_and_leaves_nothing(run, tmp_path):
    with pytest.raises(s.ResultFileError, match="does not exist") as caught:
        run.save(tmp_path / "missing" / "run.npz")
    assert caught.value.field == "path"
    assert list(tmp_path.iterdir()) == []


def test_saving_through_a_symlink_is_refused(run, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("kept")
    link = tmp_path / "run.npz"
    link.symlink_to(victim)
    with pytest.raises(s.ResultFileError, match="symbolic link"):
        run.save(link)
    assert victim.read_text() == "kept" and link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz", "victim.txt"]


def test_saving_onto_a_folder_is_refused(run, tmp_path):
    (tmp_path / "run.npz").mkdir()
    with pytest.raises(s.ResultFileError, match="not a regular file"):
        run.save(tmp_path / "run.npz")


@pytest.mark.parametrize("bad", ["", ".", "/", "..", "a\x00.npz", 3, None])
def test_saving_to_what_is_not_a_file_name_is_refused(run, bad):
    with pytest.raises(s.ResultFileError) as caught:
        run.save(bad)
    assert caught.value.field == "path"


def test_concurrent_saves_of_one_path_do_not_collide(run, tmp_path):
    """8 threads saving 20 times each to one path all succeed, the file is a whole run and
    no temporary file is left."""
    path = tmp_path / "run.npz"
    failures = []

    def save_many():
        for _ in range(20):
            try:
                run.save(path)
            except Exception as e:  # noqa: BLE001 - the test counts whatever was raised
                failures.append(e)

    threads = [threading.Thread(target=save_many) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]
    assert np.array_equal(s.SimulationResult.load(path).x, run.x)


# Round trips


def _sliding_run():
    law = s.SlidingMode(T.K_6_4, T.RANGES_6_4, T.SURFACE_6_18, 0.5, 0.1, boundary_layer=0.05)
    return s.simulate(s.HalfCar(m_s=700, m_uf=40.4, m_ur=45), law, BUMP, 0.3, stroke_limit=0.1)


def _faulty_run():
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=3)
    law = s.ModeFeedback(T.K_4_35, u_max=1500.0)
    return s.simulate(s.QuarterCar(), law, BUMP, 1.0, faults=faults, force_limit=1200.0)


RUNS = {
    "every step": lambda: s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.5),
    "every third step": lambda: s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.5, record_every=3),
    "statistics only": lambda: s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.5, record_every=0),
    "weighted": lambda: s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.5, wk_output=0),
    "sliding mode": _sliding_run,
    "faults and a force limit": _faulty_run,
    "a batch's run": lambda: s.simulate_batch(s.QuarterCar(), s.Passive(), BUMP, 0.5, n_runs=2)[1],
}


@pytest.mark.parametrize("kind", RUNS)
def test_a_saved_run_loads_bitwise_unchanged(kind, tmp_path):
    original = RUNS[kind]()
    loaded = s.SimulationResult.load(original.save(tmp_path / "run"))
    for field in (*results.TRACE_FIELDS, *results.SLIDING_FIELDS):
        a, b = getattr(original, field), getattr(loaded, field)
        assert (a is None) == (b is None), field
        if a is not None:
            assert a.dtype == b.dtype and a.shape == b.shape, field
            assert a.tobytes() == b.tobytes(), field
    assert loaded.duration == original.duration and loaded.names == original.names
    assert loaded._stats.keys() == original._stats.keys()
    for key, value in original._stats.items():
        assert value.tobytes() == loaded._stats[key].tobytes(), key
    assert loaded.rms() == original.rms() and loaded.peak_time() == original.peak_time()
    assert bool(loaded.constraints_ok()) == bool(original.constraints_ok())


def test_a_deflated_archive_of_the_same_members_loads(run, tmp_path):
    """np.savez_compressed of a saved run's members loads too (the members, not the
    compression, are checked)."""
    path = run.save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    np.savez_compressed(tmp_path / "small.npz", **arrays)
    assert s.SimulationResult.load(tmp_path / "small.npz").rms() == run.rms()


def test_a_run_saved_before_0_4_0_loads(members, tmp_path):
    """A file of the layout written before 0.4.0 (no 'wk' group, no limit statistics) loads:
    its statistics are read, and whether it was clipped is unknown."""
    old = {k: v for k, v in members.items() if k.removeprefix("stats_") not in results.LIMIT_FIELDS}
    path = tmp_path / "old.npz"
    path.write_bytes(_with_names(old, wk=None))
    loaded = s.SimulationResult.load(path)
    assert "wk" not in loaded.names and loaded.rms("z1")["body_acceleration"] > 0
    assert loaded.constraints_ok().clipped is None
