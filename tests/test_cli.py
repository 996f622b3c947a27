"""The command line and the benchmark script run end to end (the benchmark is not timed here)."""

import subprocess
import sys

import pytest

from suspension import cli


def test_simulate_prints_the_rms_and_peak_table(capsys):
    assert (
        cli.main(
            [
                "simulate",
                "--model",
                "quarter",
                "--road",
                "bump",
                "--gain=-26.1,3888.6,-5262,-200.3",
                "--u-max",
                "1500",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "body_acceleration" in out and "RMS controlled" in out
    row = next(line for line in out.splitlines() if line.startswith("body_acceleration"))
    rms_passive, peak_passive, rms_active, peak_active = map(float, row.split()[1:])
    assert rms_active < rms_passive and peak_active < peak_passive
    assert "controlled met" in out


def test_simulate_half_car_on_a_random_road(capsys):
    assert (
        cli.main(
            [
                "simulate",
                "--model",
                "half",
                "--road",
                "random",
                "--grade",
                "D",
                "--duration",
                "2",
                "--thesis-delay",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "pitch_acceleration" in out and "actuator delay: Sinusoidal" in out


def test_road_grades_say_their_convention(capsys):
    common = ["simulate", "--road", "random", "--duration", "1", "--grade", "C"]
    assert cli.main(common) == 0
    out = capsys.readouterr().out
    assert "road grade C (iso convention): G_q(n0) = 0.000256 m^3" in out
    assert cli.main([*common, "--grades", "thesis", "--delay", "0.02"]) == 0
    out = capsys.readouterr().out
    assert "road grade C (thesis convention): G_q(n0) = 6.4e-05 m^3" in out
    assert "actuator delay: Constant(delay=0.02" in out


def test_a_gain_may_start_with_a_minus_and_may_not_be_empty(capsys):
    common = ["simulate", "--duration", "1", "--u-max", "1500"]
    assert cli.main([*common, "--gain", "-26.1,3888.6,-5262,-200.3"]) == 0
    assert "RMS controlled" in capsys.readouterr().out
    assert cli.main([*common, "--gain", ""]) == 2
    assert "gain: expected comma-separated numbers" in capsys.readouterr().err
    assert cli.main([*common, "--gain", "1,2;3"]) == 2
    assert "gain: expected rows of equal length" in capsys.readouterr().err


def test_errors_are_reported_not_raised(capsys):
    assert cli.main(["simulate", "--dt", "-1"]) == 2
    assert "dt: expected a positive number" in capsys.readouterr().err


def test_model_prints_matrices(capsys):
    assert cli.main(["model", "--model", "half"]) == 0
    out = capsys.readouterr().out
    assert "C2 =" in out and "4014.5" in out


@pytest.mark.parametrize("rounds", ["0", "-3"])
def test_the_benchmark_refuses_rounds_below_one(rounds, capsys):
    from suspension import bench

    with pytest.raises(SystemExit) as stop:
        bench.main(["--rounds", rounds])
    assert stop.value.code == 2
    assert f"--rounds: expected a positive integer, got {rounds}" in capsys.readouterr().err


def test_the_benchmark_prints_markdown_tables(monkeypatch, capsys):
    from suspension import bench

    monkeypatch.setattr(bench, "_numba", lambda: None)  # its contenders: test_bench_numba.py
    argv = ["--markdown", "--duration", "0.05", "--models", "quarter", "--batch-runs", "2"]
    assert bench.main([*argv, "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    assert header.startswith("Measured by `python -m suspension.bench --markdown --duration 0.05")
    assert f"vector width {bench.vector_width()}," in header and " at commit " in header
    assert "| model | native rk4 | native exact |" in out and "\n|---|---:|---:|" in out
    assert "| random road, delay 1 + 4\\|sin t\\| ms |" in out  # a cell's bar escaped
    assert "**batches of 2 runs of 0.05 s" in out and "| quarter rk4 |" in out
    assert "**per-run overhead: 2000 runs of 0.5 s against 16 runs of 62.5 s" in out
    assert "| quarter exact |" in out and "| us a run above the stepping |" in out


def test_a_markdown_table_is_its_title_header_rule_and_rows():
    from suspension import bench

    table = bench.Table("rates", ("model", "steps/s"), (("a|b", "3.4e6"),))
    assert (
        bench.markdown(table) == "**rates**\n\n| model | steps/s |\n|---|---:|\n| a\\|b | 3.4e6 |"
    )
    assert bench.text(table) == "rates\nmodel  steps/s\na|b      3.4e6"


def test_console_script_and_benchmark_run():
    out = subprocess.run(
        ["suspension", "simulate", "--road", "sine"], capture_output=True, text=True, check=True
    ).stdout
    assert "tyre_load_ratio" in out
    # numba's contenders (compiled for every model, tens of seconds) are tested on their own
    # (test_bench_numba.py): here numba's import is blocked and their columns are nan
    no_numba = "import sys, runpy; sys.modules['numba'] = None; sys.argv[0] = 'bench'; "
    no_numba += "runpy.run_module('suspension.bench', run_name='__main__')"
    bench = subprocess.run(
        [sys.executable, "-c", no_numba, "--duration", "0.2", "--batch-runs", "2", "--rounds", "2"],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    ).stdout
    names = ("quarter", "half", "full", "rk4/numba", "rk4/numpy", "exact/rk4", "runs/s")
    names += ("as samples", "numba is not installed", "recording on", "lanes/zoh", "best of 2")
    for name in names:
        assert name in bench
