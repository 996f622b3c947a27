"""The thesis's case studies, one module per chapter. Each ``run(quick, seed)`` designs,
simulates and returns a :class:`~suspension.experiments.base.ChapterResult` (data only; the
report module draws and writes)."""

from __future__ import annotations

from importlib import import_module

CHAPTERS = {"3": "chapter3", "4": "chapter4", "5": "chapter5", "6": "chapter6"}
"""The chapters implemented so far, by number."""


def run_chapter(chapter: str, quick: bool = False, seed: int = 2026):
    if chapter not in CHAPTERS:
        from ..errors import SettingsError

        raise SettingsError(f"chapter: expected one of {', '.join(CHAPTERS)}, got {chapter!r}")
    return import_module(f".{CHAPTERS[chapter]}", __name__).run(quick=quick, seed=seed)
