"""The report folder never costs the user a file: `suspension reproduce --out` replaces only a
folder carrying the library's marker, refuses any other before computing, never follows a
symbolic link it did not make, and its swap of old and new report leaves one or the other."""

import os
from pathlib import Path

import pytest

from suspension import cli
from suspension.errors import SettingsError
from suspension.report import folder

ARGS = ["reproduce", "--chapter", "6", "--quick"]


def tree(root: Path) -> dict:
    """Every file under ``root`` and its text."""
    return {str(p.relative_to(root)): p.read_text() for p in root.rglob("*") if p.is_file()}


def documents(tmp_path: Path) -> Path:
    """A user's folder that is not a report."""
    docs = tmp_path / "Documents"
    (docs / "taxes").mkdir(parents=True)
    (docs / "letter.txt").write_text("dear")
    (docs / "taxes" / "2026.txt").write_text("numbers")
    return docs


def published(tmp_path: Path, text: str) -> Path:
    """A report as `reproduce` publishes it, holding ``index.html`` with ``text``."""
    out = tmp_path / "report"
    partial = folder.begin(out)
    (partial / "index.html").write_text(text)
    return folder.finish(partial, out)


def test_a_folder_that_is_not_a_report_is_refused_before_computing(
    tmp_path, capsys, nothing_computed
):
    docs = documents(tmp_path)
    before = tree(docs)
    assert cli.main([*ARGS, "--out", str(docs)]) == 2
    err = capsys.readouterr().err
    assert f"out: {docs} is a folder that is not a report" in err
    assert tree(docs) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["Documents"]  # nothing beside it


def test_a_folder_filled_during_the_run_is_left_and_the_report_kept_beside(tmp_path):
    out = tmp_path / "report"
    out.mkdir()  # empty: may be used
    partial = folder.begin(out)
    (partial / "index.html").write_text("new")
    (out / "thesis.tex").write_text("the user's")  # written meanwhile
    with pytest.raises(SettingsError, match=f"left in {partial}"):
        folder.finish(partial, out)
    assert tree(out) == {"thesis.tex": "the user's"}
    assert (partial / "index.html").read_text() == "new"


def test_an_empty_folder_and_a_previous_report_are_replaced(tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    assert published(tmp_path, "first") == folder.check_out(out)
    assert (out / "index.html").read_text() == "first"
    assert (out / folder.MARKER).read_text().startswith(folder.MARKER_FORMAT)
    published(tmp_path, "second")
    assert (out / "index.html").read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # nothing left aside


def test_a_symlink_at_the_partial_name_is_never_followed(tmp_path):
    docs = documents(tmp_path)
    before = tree(docs)
    out = tmp_path / "report"
    for planted in ("report.partial", "report.partial-planted"):
        (tmp_path / planted).symlink_to(docs)
    (docs / folder.MARKER).write_text(folder.MARKER_FORMAT)  # even a forged marker
    (docs / folder.INCOMPLETE).write_text("")
    before = tree(docs)
    partial = folder.begin(out)
    assert not partial.is_symlink() and partial.name.startswith("report.partial-")
    assert partial.name != "report.partial-planted"
    assert tree(docs) == before


def test_an_interrupted_report_resumes_from_its_own_partial_folder_only(tmp_path):
    out = tmp_path / "report"
    partial = folder.begin(out)
    (partial / folder.DESIGNS).mkdir()
    (partial / folder.DESIGNS / "k.json").write_text("{}")
    (partial / "index.html").write_text("half written")
    (partial / "figures").mkdir()
    assert folder.begin(out) == partial  # the run is interrupted, and run again
    assert sorted(tree(partial)) == sorted([folder.MARKER, folder.INCOMPLETE, "designs/k.json"])
    (partial / folder.MARKER).unlink()  # not the library's any more: not reused, not emptied
    assert folder.begin(out) != partial
    assert (partial / folder.DESIGNS / "k.json").exists()


def test_a_design_folder_link_in_the_partial_folder_is_removed_not_followed(tmp_path):
    docs = documents(tmp_path)
    before = tree(docs)
    out = tmp_path / "report"
    partial = folder.begin(out)
    (partial / folder.DESIGNS).symlink_to(docs)
    (partial / "figures").symlink_to(docs)
    assert folder.begin(out) == partial
    assert not (partial / folder.DESIGNS).exists() and not (partial / "figures").exists()
    assert tree(docs) == before


def test_a_failed_swap_puts_the_previous_report_back(tmp_path, monkeypatch):
    out = published(tmp_path, "first")
    partial = folder.begin(out)
    (partial / "index.html").write_text("second")
    rename = Path.rename

    def failing(self, target):
        if self == partial:
            raise OSError(28, "No space left on device")
        return rename(self, target)

    monkeypatch.setattr(Path, "rename", failing)
    with pytest.raises(OSError):
        folder.finish(partial, out)
    assert (out / "index.html").read_text() == "first"
    assert (partial / "index.html").read_text() == "second"


def test_a_previous_folder_without_the_marker_is_never_removed(tmp_path, monkeypatch):
    out = tmp_path / "report"
    out.mkdir()
    partial = folder.begin(out)
    (partial / "index.html").write_text("new")
    check = folder.check_out

    def filled_after_the_check(path):
        checked = check(path)
        (out / "notes.txt").write_text("the user's")  # written between check and swap
        return checked

    monkeypatch.setattr(folder, "check_out", filled_after_the_check)
    folder.finish(partial, out)
    (aside,) = tmp_path.glob("report.previous-*")
    assert tree(aside) == {"notes.txt": "the user's"}
    assert (out / "index.html").read_text() == "new"


class BytesPath:
    """A path-like object whose path is bytes."""

    def __fspath__(self):
        return b"report"


def refused_outs(tmp_path: Path) -> list:
    """(out, the words the error says) pairs that check_out refuses."""
    afile = tmp_path / "a_file"
    afile.write_text("x")
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "nowhere")
    return [
        ("", "is empty"),
        ("report\0x", "holds a NUL character"),
        (BytesPath(), "got BytesPath"),
        (b"report", "got bytes"),
        ("/", "the root"),
        (".", "the current folder"),
        ("..", "the current folder"),
        (str(tmp_path / "sub" / ".."), "the current folder"),
        (str(Path.cwd()), "the current folder"),
        (str(Path.cwd().parent), "the current folder"),
        (str(afile), "exists and is not a folder"),
        (str(link), "is a symbolic link"),
        (str(tmp_path / "missing" / "report"), "is not a folder"),
        (str(afile / "report"), "is not a folder"),
        (None, "got NoneType"),
        (3, "got int"),
        (["report"], "got list"),
        (Path(""), "the current folder"),
    ]


def test_check_out_refuses_each_hostile_out_with_a_typed_error(tmp_path):
    for out, words in refused_outs(tmp_path):
        with pytest.raises(SettingsError, match="^out: ") as caught:
            folder.check_out(out)
        assert words in str(caught.value), (out, str(caught.value))


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_parent_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    with pytest.raises(SettingsError, match="is not writable"):
        folder.check_out(locked / "report")


@pytest.mark.parametrize("out", ["", "/", ".", "..", "../..", "/proc", "a\0b"])
def test_the_command_refuses_each_hostile_out_before_computing(out, capsys, nothing_computed):
    assert cli.main([*ARGS, "--out", out]) == 2
    assert "suspension: error: out: " in capsys.readouterr().err
