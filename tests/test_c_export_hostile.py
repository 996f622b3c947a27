"""The C export refuses what it cannot write truthfully, before it writes anything: a law that
does not fit its plant, names that would inject code, prefixes that would write other files,
inputs whose literals are not finite; and every comment it writes says what the code does."""

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import suspension as s
from suspension import synthesis
from suspension import thesis as T
from suspension.c_export import DELAY_SAMPLES_MAX, export_c

CC = shutil.which("cc") or shutil.which("gcc")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


def files(folder) -> set[str]:
    return {p.name for p in folder.iterdir()}


def plant_named(states=("x1", "x2", "x3", "x4"), inputs=("u1",)):
    ss = s.QuarterCar().state_space()
    return s.StateSpace(
        ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, state_names=states, input_names=inputs
    )


def of_law(**changes):
    matrices = {
        "Ac": -np.eye(2),
        "Acd": None,
        "Bc": np.ones((2, 1)),
        "Cc": np.ones((1, 2)),
        "C": [[1.0, 1.0, 1.0, 0.0]],
    }
    return s.OutputFeedback(**{**matrices, **changes})


# 1. the law against its plant


@pytest.mark.parametrize(
    ("law", "message"),
    [
        (s.StateFeedback([[1.0, 2.0, 3.0]]), r"^law\.K: expected shape \(1, 4\)"),
        (s.StateFeedback(np.ones((2, 4))), r"^law\.K: expected shape \(1, 4\)"),
        (s.ModeFeedback([np.ones((1, 4)), np.ones((1, 3))]), r"^law\.gains\[1\]: expected"),
        (of_law(C=[[1.0, 1.0, 1.0]]), r"^law\.C: expected shape \(1, 4\)"),
        (of_law(Cc=np.ones((2, 2))), r"^law\.Cc: expected shape \(1, 2\)"),
        (of_law(Bc=np.ones((2, 2))), r"^law\.Bc: expected shape \(2, 1\)"),
        (of_law(Acd=np.ones((3, 3))), r"^law\.Acd: expected shape \(2, 2\)"),
    ],
)
def test_a_law_that_does_not_fit_the_plant_writes_nothing(tmp_path, law, message):
    with pytest.raises(s.ControllerError, match=message):
        sample_time = 1e-3 if isinstance(law, s.OutputFeedback) else None
        export_c(law, tmp_path / "law", plant=s.QuarterCar(), sample_time=sample_time)
    assert files(tmp_path) == set()


def test_a_law_that_does_not_fit_itself_is_refused_without_a_plant(tmp_path):
    with pytest.raises(s.ControllerError, match=r"^law\.gains\[1\]: expected shape \(1, 4\)"):
        export_c(s.ModeFeedback([np.ones((1, 4)), np.ones((1, 3))]), tmp_path / "law")
    with pytest.raises(s.ControllerError, match=r"^law\.Bc: expected shape \(2, 1\)"):
        export_c(of_law(Bc=np.ones((3, 1))), tmp_path / "law", sample_time=1e-3)
    assert files(tmp_path) == set()


@pytest.mark.parametrize("u_max", [-1.0, 0.0, np.inf, np.nan])
def test_a_force_limit_that_is_not_finite_and_positive_is_refused(tmp_path, u_max):
    law = s.StateFeedback(T.K_4_33, u_max=1500.0)
    law.u_max = u_max  # a law's attributes can be changed after it was checked
    with pytest.raises(s.ControllerError, match=r"^law\.u_max: expected a positive"):
        export_c(law, tmp_path / "law", plant=s.QuarterCar())
    assert files(tmp_path) == set()


def test_the_plant_must_be_a_plant(tmp_path):
    with pytest.raises(s.SettingsError, match="^plant: expected"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "law", plant="quarter")


# 2. comments that say what the code does


def test_without_a_force_limit_nothing_is_clipped_nor_said_to_be(tmp_path):
    h, c = export_c(s.StateFeedback(T.K_4_33), tmp_path / "free", plant=s.QuarterCar())
    text = h.read_text() + c.read_text()
    assert "clip" not in text.lower() and "limit" not in text.lower()
    assert "HUGE_VAL" not in text
    h, c = export_c(s.StateFeedback(T.K_4_33, u_max=1500.0), tmp_path / "held")
    text = h.read_text() + c.read_text()
    assert "clipped to |u| <= 1500.0 N" in h.read_text() and "HELD_LIMIT 1500.0" in text


def test_an_output_feedback_without_delay_has_no_delay_line(tmp_path):
    h, c = export_c(of_law(), tmp_path / "nodelay", sample_time=1e-3)
    text = h.read_text() + c.read_text()
    assert "past" not in text and "ring" not in text and "DELAY_SAMPLES" not in text
    assert "x_c[n - " not in text and "no delay line" in h.read_text()
    h, c = export_c(
        of_law(Acd=0.1 * np.eye(2)), tmp_path / "delayed", sample_time=1e-3, delay_samples=3
    )
    assert "x_c[n - 3]" in h.read_text() and "DELAYED_DELAY_SAMPLES 3" in h.read_text()


# 3. names that would inject code


HOSTILE_NAMES = [
    "x */ int injected(void) { return 1; } /* ",
    'x */\n#include "/etc/passwd"\n/* ',
    "x ??/\n int injected;",
    "x \\\n int injected;",
    "x /* y",
    "x\u2028*\u2029/ int injected;",
    "\x00\x1b[2J",
]


@needs_cc
@pytest.mark.parametrize("hostile", HOSTILE_NAMES)
def test_a_name_in_a_comment_cannot_inject_code(tmp_path, hostile):
    if not hostile.isprintable():  # a plant refuses it; it can still reach the title
        with pytest.raises(s.ModelError, match="^state_names: .*printable"):
            plant_named(states=("x1", hostile, "x3", "x4"))
        hostile_name = "".join(c if c.isprintable() else "?" for c in hostile)
    else:
        hostile_name = hostile
    plant = plant_named(states=("x1", hostile_name, "x3", "x4"), inputs=(hostile_name + "u",))
    h, c = export_c(s.StateFeedback(T.K_4_33), tmp_path / "law", plant=plant, title=hostile)
    obj = tmp_path / "law.o"
    subprocess.run([CC, *FLAGS, "-c", "-o", str(obj), str(c)], check=True, cwd=tmp_path)
    symbols = subprocess.run(
        ["nm", "-g", "--defined-only", str(obj)], capture_output=True, text=True, check=True
    ).stdout.split()
    assert "injected" not in symbols and "law_command" in symbols
    for text in (h.read_text(), c.read_text()):
        includes = {line for line in text.splitlines() if line.lstrip().startswith("#")}
        assert includes <= {"#include <math.h>", '#include "law.h"', "#ifndef LAW_H"} | {
            "#define LAW_H",
            "#define LAW_INPUTS 1",
            "#define LAW_STATES 4",
            "#endif",
            "#ifdef __cplusplus",
            "#define LAW_LIMIT 1500.0",
        }
        assert text.isascii()
        assert "??" not in text and "\\\n" not in text
        # every comment opened is closed on the comment's own terms: one /* per */
        assert text.count("/*") == text.count("*/")


@pytest.mark.parametrize("name", ["law\n", "law ", "1law", "law-v2", "", "_law", "a__b", "é"])
def test_a_c_name_is_a_whole_identifier(tmp_path, name):
    with pytest.raises(s.SettingsError, match="^name: expected a C identifier"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "law", name=name)
    assert files(tmp_path) == set()


def test_a_c_name_longer_than_c99s_external_names_is_refused(tmp_path):
    with pytest.raises(s.SettingsError, match="^name: expected a C identifier of at most"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "law", name="a" * 30)


# 4. the files written: exactly <prefix>.h and <prefix>.c


def test_a_dotted_prefix_writes_its_own_files_not_another(tmp_path):
    (tmp_path / "law.h").write_text("mine")
    h, c = export_c(s.StateFeedback(T.K_4_33), tmp_path / "law.v2", name="law")
    assert (h.name, c.name) == ("law.v2.h", "law.v2.c")
    assert (tmp_path / "law.h").read_text() == "mine"
    assert files(tmp_path) == {"law.h", "law.v2.h", "law.v2.c"}
    assert '#include "law.v2.h"' in c.read_text()


def test_the_named_outputs_are_replaced_and_nothing_else_is_left(tmp_path):
    (tmp_path / "law.h").write_text("old")
    export_c(s.StateFeedback(T.K_4_33), tmp_path / "law")
    assert files(tmp_path) == {"law.h", "law.c"}
    assert (tmp_path / "law.h").read_text().startswith("/* law: StateFeedback")


@pytest.mark.parametrize(
    "prefix", ["", ".", "..", "law.h", "law.c", "sub/", 'la"w', "law\n", "-law", "law name"]
)
def test_a_prefix_that_is_not_a_file_stem_is_refused(tmp_path, prefix, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    with pytest.raises(s.SettingsError, match="^prefix: "):
        export_c(s.StateFeedback(T.K_4_33), prefix, name="law")
    assert files(tmp_path) == {"sub"} and files(tmp_path / "sub") == set()


def test_a_missing_folder_is_refused_not_created(tmp_path):
    with pytest.raises(s.SettingsError, match="^prefix: the folder .* does not exist"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "none" / "law")
    assert files(tmp_path) == set()


@pytest.mark.parametrize("suffix", [".h", ".c"])
def test_a_symlink_at_a_target_is_refused_and_its_file_untouched(tmp_path, suffix):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    os.symlink(victim, tmp_path / f"law{suffix}")
    with pytest.raises(s.SettingsError, match=f"^prefix: .*law\\{suffix} is a symbolic link"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "law")
    assert victim.read_text() == "precious"
    assert files(tmp_path) == {"victim.txt", f"law{suffix}"}


def test_a_folder_at_a_target_is_refused(tmp_path):
    (tmp_path / "law.c").mkdir()
    with pytest.raises(s.SettingsError, match="^prefix: .*law.c is not a regular file"):
        export_c(s.StateFeedback(T.K_4_33), tmp_path / "law")
    assert files(tmp_path) == {"law.c"}


def test_the_files_have_the_usual_permissions(tmp_path):
    h, c = export_c(s.StateFeedback(T.K_4_33), tmp_path / "law")
    umask = os.umask(0)
    os.umask(umask)
    assert (h.stat().st_mode & 0o777) == (c.stat().st_mode & 0o777) == 0o666 & ~umask


# 5. literals that are finite, delay lines that are bounded


def test_a_sample_time_whose_matrices_overflow_is_refused(tmp_path):
    with pytest.raises(s.SettingsError, match="^sample_time: .*not finite"):
        export_c(of_law(Ac=np.eye(2)), tmp_path / "law", sample_time=1e308)
    assert files(tmp_path) == set()


@pytest.mark.parametrize("k", [DELAY_SAMPLES_MAX + 1, 10**12, -1])
def test_a_delay_line_beyond_its_bound_is_refused(tmp_path, k):
    law = of_law(Acd=0.1 * np.eye(2))
    with pytest.raises(
        s.SettingsError,
        match=f"^delay_samples: expected an integer in \\[0, {DELAY_SAMPLES_MAX}\\]",
    ):
        export_c(law, tmp_path / "law", sample_time=1e-3, delay_samples=k)
    assert files(tmp_path) == set()


@needs_cc
def test_every_literal_is_finite_and_the_longest_delay_line_compiles(tmp_path):
    law = of_law(Acd=0.1 * np.eye(2), u_max=2000.0)
    h, c = export_c(law, tmp_path / "law", sample_time=1e-3, delay_samples=DELAY_SAMPLES_MAX)
    text = h.read_text() + c.read_text()
    assert not re.search(r"\b(nan|inf)\b", text, re.IGNORECASE)
    subprocess.run([CC, *FLAGS, "-c", "-o", str(tmp_path / "law.o"), str(c)], check=True)


def test_a_design_exports_its_certified_law_for_its_plant(tmp_path):
    design = synthesis.state_feedback(s.QuarterCar(), u_max=1500.0)
    h, _ = design.export_c(tmp_path / "sf")
    assert "clipped to |u| <= 1500.0 N" in h.read_text()
