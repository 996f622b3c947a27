"""The thesis's case studies, one module per chapter. Each ``run(quick, seed)`` designs,
simulates and returns a :class:`~suspension.experiments.base.ChapterResult` (data only; the
report module draws and writes)."""

from __future__ import annotations

from importlib import import_module

from ..errors import SettingsError

CHAPTERS = {"3": "chapter3", "4": "chapter4", "5": "chapter5", "6": "chapter6"}
"""The chapters implemented so far, by number."""


def selected(chapter: str) -> list[str]:
    """The chapters ``chapter`` names: one number, or 'all'.

    Parameters
    ----------
    chapter : str
        A key of :data:`CHAPTERS` or 'all'.
    """
    if chapter == "all":
        return list(CHAPTERS)
    if chapter not in CHAPTERS:
        raise SettingsError(
            f"chapter: expected one of {', '.join(CHAPTERS)} or 'all', got {chapter!r}"
        )
    return [chapter]


def run_chapter(chapter: str, quick: bool = False, seed: int = 2026):
    """Runs one chapter's case studies.

    Parameters
    ----------
    chapter : str
        A key of :data:`CHAPTERS`.
    quick : bool
        Shorter random roads and fewer Monte Carlo runs.
    seed : int
        The seed of every random road and path.
    """
    (name,) = selected(chapter)
    return import_module(f".{CHAPTERS[name]}", __name__).run(quick=quick, seed=seed)
