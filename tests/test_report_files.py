"""`suspension reproduce` writes its report atomically and resumes: a bad --out is refused before
any computing, an interrupted write leaves the previous report whole (the new one marked
incomplete beside it), and a rerun reuses the designs the interrupted run solved."""

import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

from suspension import cli

ARGS = ["reproduce", "--chapter", "6", "--quick"]


def command(out: Path) -> list[str]:
    argv = [*ARGS, "--out", str(out)]
    return [
        sys.executable,
        "-c",
        f"import sys; from suspension import cli; sys.exit(cli.main({argv!r}))",
    ]


def digest(folder: Path) -> dict:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_a_bad_out_is_refused_before_any_computing(tmp_path, capsys, nothing_computed):
    existing = tmp_path / "a_file"
    existing.write_text("not a folder")
    assert cli.main([*ARGS, "--out", str(existing)]) == 2
    err = capsys.readouterr().err
    assert f"out: {existing} exists and is not a folder" in err
    assert cli.main([*ARGS, "--out", "/proc/no/such/report"]) == 2
    assert "out: cannot write beside" in capsys.readouterr().err


def test_an_interrupted_report_leaves_the_previous_one_and_the_rerun_reuses_its_designs(
    tmp_path,
):
    out = tmp_path / "report"

    def partials() -> list:
        return list(tmp_path.glob("report.partial-*"))

    first = subprocess.run(command(out), capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    assert "designs: 3 solved, 0 reused" in first.stdout
    before = digest(out)
    gammas = (out / "gammas.csv").read_text()
    assert "index.html" in before and not partials()
    # a second run, killed while it writes its figures
    run = subprocess.Popen(command(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not any(any(p.glob("figures/*.png")) for p in partials()) and time.time() < deadline:
        assert run.poll() is None, "the run ended before its write phase was seen"
        time.sleep(0.005)
    run.send_signal(signal.SIGKILL)
    run.wait()
    assert digest(out) == before  # the previous report, whole
    (partial,) = partials()
    assert (partial / "INCOMPLETE").exists()  # the new one, marked as not finished
    assert len(list((partial / "designs").glob("*.json"))) == 3
    # the rerun solves nothing again and publishes a complete report
    third = subprocess.run(command(out), capture_output=True, text=True, timeout=300)
    assert third.returncode == 0, third.stderr
    assert "designs: 0 solved, 3 reused from an interrupted run" in third.stdout
    after = digest(out)
    assert not partials() and "INCOMPLETE" not in after
    assert set(after) == set(before)
    assert (out / "gammas.csv").read_text() == gammas  # the reused designs, the same numbers
