"""A vehicle file never hangs, crashes or quietly misleads the library: a strange path, file or
value is a VehicleFileError naming the file and the key, before any parsing it could upset."""

import os
import threading

import pytest

import suspension as s
from suspension import vehicle_file
from suspension.errors import VehicleFileError
from suspension.vehicle_file import read_vehicle

QUARTER = 'model = "quarter"\n\n[parameters]\nm_s = 973.0\n'


def written(tmp_path, text, name="car.toml"):
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


def test_the_error_class_is_the_librarys():
    assert issubclass(VehicleFileError, s.SuspensionError)
    assert issubclass(VehicleFileError, ValueError)
    assert s.VehicleFileError is VehicleFileError


@pytest.mark.parametrize(
    ("text", "words"),
    [
        # nesting that made the parser recurse out of its stack
        ("a = " + "[" * 50_000 + "]" * 50_000, "nests brackets 50000 deep"),
        ("a = " + "{b = " * 50_000 + "1" + "}" * 50_000, "nests brackets 50000 deep"),
        # values whose derived quantities were not finite, or bounds beyond plausible
        (QUARTER.replace("973.0", "1e308"), "parameters.m_s: expected sprung mass in"),
        (QUARTER.replace("973.0", "inf"), "parameters.m_s: expected sprung mass in"),
        (QUARTER.replace("973.0", "nan"), "parameters.m_s: expected sprung mass in"),
        (QUARTER.replace("973.0", "1e-300"), "parameters.m_s: expected sprung mass in"),
        (QUARTER.replace("973.0", "-973.0"), "parameters.m_s: expected sprung mass in"),
        (QUARTER.replace("973.0", '"heavy"'), "parameters.m_s: expected a number in kg"),
        (QUARTER.replace("973.0", "true"), "parameters.m_s: expected a number in kg"),
        (QUARTER.replace("973.0", "[973.0]"), "parameters.m_s: expected a number in kg"),
        (QUARTER + "k_t = 1e300\n", "parameters.k_t: expected tyre stiffness in"),
        (QUARTER + "c_s = -1.0\n", "parameters.c_s: expected suspension damping in [0,"),
        (QUARTER + "\n[mass_ranges]\nm_s = [1, 1e308]\n", "mass_ranges.m_s: expected sprung"),
        (QUARTER + "\n[mass_ranges]\nm_s = [0.0, 900]\n", "mass_ranges.m_s: expected sprung"),
        (QUARTER + "\n[mass_ranges]\nm_s = [1000, 900]\n", "mass_ranges.m_s: expected min <="),
        (QUARTER + '\n[mass_ranges]\nm_s = ["a", 9]\n', "mass_ranges.m_s: expected a number"),
        (QUARTER + "\n[mass_ranges]\nk_s = [1, 2]\n", "mass_ranges.k_s: not a mass of"),
        (QUARTER + "\n[mass_ranges]\nm_s = 900\n", "mass_ranges.m_s: expected [min, max]"),
        (QUARTER + "\n[mass_ranges]\n", "mass_ranges: expected at least one mass"),
        # keys and settings of the wrong kind
        ("model = 3\n", "model: expected one of"),
        ("model = [1]\n", "model: expected one of"),
        ('model = "quarter"\nparameters = 3\n', "[parameters] must be a table"),
        ('model = "quarter"\nstroke_limit = "far"\n', "stroke_limit: expected a positive"),
        ('model = "quarter"\nstroke_limit = inf\n', "stroke_limit: expected a positive"),
        ('model = "quarter"\nstroke_limit = 1e300\n', "stroke_limit: expected a stroke in"),
        ('model = "quarter"\nstroke_limit = 1e-300\n', "stroke_limit: expected a stroke in"),
        ('model = "quarter"\ntyre_rows = 7\n', "tyre_rows: expected one of"),
        ('model = "full"\n[mass_ranges]\nm_uf = [1, 1e308]\n', "mass_ranges.m_uf: expected"),
        ('model = "half"\n[parameters]\ng = 1e-4\n', "parameters.g: expected gravitational"),
        ('model = "quarter"\n"<script>" = 1\n', "<script>: unknown key"),
        ("not toml [\n", "is not a TOML file"),
    ],
)
def test_a_hostile_file_is_an_error_naming_the_file_and_the_key(tmp_path, text, words):
    path = written(tmp_path, text)
    with pytest.raises(VehicleFileError) as caught:
        read_vehicle(path)
    message = str(caught.value)
    assert str(path) in message and words in message, message


def test_a_file_that_is_not_utf8_is_a_typed_error(tmp_path):
    path = written(tmp_path, QUARTER.encode() + b"# \xff\xfe\n")
    with pytest.raises(VehicleFileError, match="is not UTF-8 text"):
        read_vehicle(path)


def test_a_file_beyond_the_size_limit_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.toml"
    with path.open("wb") as fh:
        fh.truncate(vehicle_file.MAX_BYTES + 1)  # sparse: no byte of it is ever read
    with pytest.raises(VehicleFileError, match="more than the limit 1048576"):
        read_vehicle(path)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "car.toml"
    os.mkfifo(fifo)
    outcome = []

    def read():
        try:
            read_vehicle(fifo)
        except VehicleFileError as e:
            outcome.append(str(e))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout=10)
    if reader.is_alive():  # unblock the reader so that the test run ends
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("read_vehicle blocked on a FIFO")
    assert outcome and "is not a regular file" in outcome[0]


@pytest.mark.parametrize(
    ("path", "words"),
    [
        (None, "got None"),
        (3, "got 3"),
        ("", "got ''"),
        (["car.toml"], "got ['car.toml']"),
        ("/dev/null", "is not a regular file"),
        ("/", "is not a regular file"),
        ("/no/such/car.toml", "cannot read"),
    ],
)
def test_a_hostile_path_is_an_error_naming_it(path, words):
    with pytest.raises(VehicleFileError, match="^vehicle: ") as caught:
        read_vehicle(path)
    assert words in str(caught.value)


def test_a_plausible_file_is_read_and_its_bounds_are_the_parameters(tmp_path):
    low = 973.0 / vehicle_file.PLAUSIBLE_FACTOR
    path = written(tmp_path, QUARTER + f"\n[mass_ranges]\nm_s = [{low}, 2000.0]\n")
    vehicle = read_vehicle(path)
    assert vehicle.mass_ranges == {"m_s": (low, 2000.0)}
    assert vehicle.plant.static_tyre_load() > 0


@pytest.mark.parametrize(
    ("text", "depth"),
    [
        ('a = "[[[[["\n', 0),
        ("a = 'x[[[['\n", 0),
        ('a = "\\"[[["\n', 0),
        ("# [[[[ a comment\nb = [1]\n", 1),
        ("[t]\nb = [[1], {c = [2]}]\n", 3),
    ],
)
def test_the_nesting_depth_skips_strings_and_comments(text, depth):
    assert vehicle_file.nesting_depth(text) == depth


@pytest.mark.parametrize("kind", [s.QuarterCar, s.FullCar])
def test_a_car_whose_derived_quantities_overflow_is_refused(kind):
    # beyond the plausible bounds a file cannot reach this: the core refuses such a car
    # wherever it is built, naming the parameter
    with pytest.raises(s.ModelError, match="^m_s: the static tyre load"):
        kind(m_s=1e308)
    vehicle_file._check_derived(s.QuarterCar(), "car.toml")  # the thesis's car passes


def test_a_car_of_two_axles_may_give_a_stroke_limit_for_each(tmp_path):
    path = tmp_path / "half.toml"
    path.write_text('model = "half"\nstroke_limit = [0.08, 0.1]\n')
    vehicle = read_vehicle(path)
    assert vehicle.stroke_limit == (0.08, 0.1)
    C2 = vehicle.plant.state_space(vehicle.stroke_limit).C2
    assert C2[0, 0] == pytest.approx(1 / 0.08) and C2[1, 1] == pytest.approx(1 / 0.1)
    quarter = tmp_path / "quarter.toml"
    quarter.write_text('model = "quarter"\nstroke_limit = [0.08, 0.1]\n')
    with pytest.raises(s.VehicleFileError, match="stroke_limit: expected"):
        read_vehicle(quarter)
