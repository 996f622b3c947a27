"""The command line on one's own car: a vehicle file, a design saved by ``suspension design``
and run by ``suspension simulate --design``, machine-readable output equal to the Python
API's for the same seed, and every misspelt or doubly given setting an error."""

import io
import json

import numpy as np
import pandas as pd
import pytest

import suspension as s
from suspension import cli, roads, synthesis
from suspension.vehicle_file import read_vehicle

SUV = """
# the SUV quarter car of docs/tutorial.md
model = "quarter"
stroke_limit = 0.1

[parameters]
m_s = 600.0
m_u = 60.0
k_s = 35e3
k_t = 300e3
c_s = 2.5e3
"""

RANGES = """
[mass_ranges]
m_s = [540.0, 660.0]
"""
"""The SUV's uncertain sprung mass, for the designs that take mass ranges."""


@pytest.fixture
def suv(tmp_path):
    path = tmp_path / "suv.toml"
    path.write_text(SUV)
    return path


@pytest.fixture
def suv_ranges(tmp_path):
    path = tmp_path / "suv_ranges.toml"
    path.write_text(SUV + RANGES)
    return path


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_vehicle_file_gives_the_car_and_its_settings(suv_ranges):
    car = read_vehicle(suv_ranges)
    assert car.plant == s.QuarterCar(m_s=600, m_u=60, k_s=35e3, k_t=300e3, c_s=2.5e3)
    assert car.settings() == {"stroke_limit": 0.1, "mass_ranges": {"m_s": (540.0, 660.0)}}


def test_design_then_a_monte_carlo_in_json_equal_to_the_python_api(suv, tmp_path, capsys):
    design_file = tmp_path / "d.json"
    code, out, err = run(
        capsys, "design", "state-feedback", "--vehicle", suv, "--u-max", 1500, "--out", design_file
    )
    assert code == 0, err
    assert "Corollary 4.2" in out and "verified: True" in out
    design = synthesis.load_design(design_file)
    assert design.plant == read_vehicle(suv).plant
    assert design.settings["stroke_limit"] == 0.1 and design.settings["u_max"] == 1500

    argv = ["simulate", "--design", design_file, "--road", "random", "--speed-kmh", 72]
    code, out, err = run(
        capsys, *argv, "--seed", 5, "--runs", 50, "--duration", 2, "--format", "json"
    )
    assert code == 0, err
    report = json.loads(out)
    assert report["settings"]["runs"] == 50 and report["settings"]["stroke_limit"] == 0.1
    road = roads.RandomRoad(s.roads.iso8608("C"), 72.0, 5)
    expected = {
        "controlled": design.simulate_batch(road, 2.0, n_runs=50, record_every=0),
        "passive": design.simulate_batch(
            road, 2.0, controller=s.Passive(), n_runs=50, record_every=0
        ),
    }
    for label, batch in expected.items():
        runs = report["statistics"][label]["runs"]
        assert [r["seed"] for r in runs] == list(batch.seeds)
        assert [r["rms"] for r in runs] == [r.rms() for r in batch]
        assert [r["peak"] for r in runs] == [r.peak() for r in batch]
        summary = report["statistics"][label]["summary"]
        for (statistic, channel), row in batch.summary().iterrows():
            assert summary[statistic][channel] == pytest.approx(row.to_dict(), rel=1e-12)
    controlled = report["statistics"]["controlled"]["summary"]["rms"]["body_acceleration"]
    passive = report["statistics"]["passive"]["summary"]["rms"]["body_acceleration"]
    assert controlled["mean"] < passive["mean"]


def test_csv_is_the_runs_table(suv, capsys):
    code, out, err = run(
        capsys,
        "simulate",
        "--vehicle",
        suv,
        "--road",
        "random",
        "--runs",
        4,
        "--format",
        "csv",
        "--duration",
        1,
    )
    assert code == 0, err
    frame = pd.read_csv(io.StringIO(out))
    assert list(frame["law"]) == ["passive"] * 4 and list(frame["run"]) == [0, 1, 2, 3]
    car = read_vehicle(suv).plant
    batch = s.simulate_batch(
        car,
        None,
        roads.RandomRoad(s.roads.iso8608("C"), 25.0, 0),
        1.0,
        n_runs=4,
        stroke_limit=0.1,
    )
    assert np.allclose(
        frame["rms_body_acceleration"], [r.rms()["body_acceleration"] for r in batch]
    )


def test_the_table_says_the_design_and_the_medians(suv, tmp_path, capsys):
    design_file = tmp_path / "d.json"
    assert (
        run(
            capsys,
            "design",
            "state-feedback",
            "--vehicle",
            suv,
            "--u-max",
            1500,
            "--out",
            design_file,
        )[0]
        == 0
    )
    code, out, err = run(
        capsys,
        "simulate",
        "--design",
        design_file,
        "--runs",
        3,
        "--road",
        "spatial",
        "--duration",
        1,
    )
    assert code == 0, err
    assert "design: Corollary 4.2" in out and "RMS median controlled" in out
    assert "|u| <= 1500 N met in: passive 3 of 3 runs" in out


def test_every_theorem_takes_its_settings_as_options(suv_ranges, tmp_path, capsys):
    out = tmp_path / "fuzzy.json"
    code, text, err = run(
        capsys,
        "design",
        "fuzzy",
        "--vehicle",
        suv_ranges,
        "--delay-max",
        0.01,
        "--mu",
        0.1,
        "--mass-ranges",
        "{m_s = [540, 660], m_u = [55, 65]}",
        "--out",
        out,
    )
    assert code == 2 and "mass_ranges is given by the vehicle file too" in err
    code, text, err = run(
        capsys,
        "design",
        "delay-partitioned",
        "--model",
        "quarter",
        "--delay-min",
        1e-3,
        "--delay-max",
        5e-3,
        "--out",
        out,
    )
    assert code == 0, err
    assert synthesis.load_design(out).settings["delay_min"] == 1e-3


@pytest.mark.parametrize(
    ("text", "argv", "message"),
    [
        (SUV.replace("m_u = 60.0", "m_uu = 60.0"), [], "parameters.m_uu: not a parameter"),
        (SUV.replace("stroke_limit", "stroke_limt"), [], "stroke_limt: unknown key"),
        (SUV.replace('"quarter"', '"bus"'), [], "model: expected one of"),
        (SUV.replace("0.1\n", "-0.1\n", 1), [], "stroke_limit: expected a positive"),
        (SUV + RANGES.replace("[540.0, 660.0]", "[540.0]"), [], "mass_ranges.m_s: expected"),
        (SUV + "\n[[", [], "is not a TOML file"),
        (SUV, ["--stroke-limit", "0.08"], "given by the vehicle file too"),
    ],
)
def test_a_bad_or_doubly_given_setting_is_an_error_naming_it(tmp_path, capsys, text, argv, message):
    path = tmp_path / "car.toml"
    path.write_text(text)
    code, out, err = run(capsys, "simulate", "--vehicle", path, *argv)
    assert code == 2 and message in err, err


def test_a_missing_setting_and_a_missing_file_are_errors(tmp_path, capsys):
    code, out, err = run(capsys, "design", "state-feedback", "--out", tmp_path / "d.json")
    assert code == 2 and "--u-max: required by state-feedback" in err
    # the measurement is the car's own sensors: no default is taken from the thesis
    out_file = tmp_path / "of.json"
    code, out, err = run(capsys, "design", "output-feedback", "--u-max", "2000", "--out", out_file)
    assert code == 2 and "--C: required by output-feedback" in err and not out_file.exists()
    # no theorem designs for the full car (its tyre rows read the road)
    code, out, err = run(capsys, "design", "state-feedback", "--model", "full", "--out", out_file)
    assert code == 2 and "invalid choice: 'full'" in err and not out_file.exists()
    code, out, err = run(capsys, "model", "--vehicle", tmp_path / "none.toml")
    assert code == 2 and "vehicle: cannot read" in err


def test_model_prints_a_vehicle_files_matrices(suv, capsys):
    code, out, err = run(capsys, "model", "--vehicle", suv)
    assert code == 0 and "QuarterCar(m_s=600" in out and "C2 =" in out
