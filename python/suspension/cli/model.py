"""``suspension model``: a car's state-space matrices, its passive modes and tyre loads."""

from __future__ import annotations

import numpy as np

from ..models import STROKE_LIMIT
from . import inputs
from .arguments import positive_number

MATRICES = ("A", "B", "B1", "C1", "D1", "C2", "D2")
"""The matrices of (2.3), in the order printed."""


def add(sub) -> None:
    """Adds the ``model`` command to the subparsers ``sub``."""
    mod = sub.add_parser("model", help="print a car's state-space matrices and modes")
    inputs.add_vehicle(mod)
    mod.add_argument(
        "--stroke-limit",
        type=positive_number,
        help=f"m (the vehicle file's, or {STROKE_LIMIT:g})",
    )
    mod.set_defaults(func=run)


def run(args) -> int:
    """Runs ``suspension model``."""
    model, file_settings = inputs.vehicle(args)
    why = "it prints the car at its nominal masses"
    inputs.refuse_unused(file_settings, ("stroke_limit", "tyre_rows"), "model", why)
    limits = inputs.given_once("stroke_limit", args.stroke_limit, file_settings)
    if "tyre_rows" in file_settings:
        limits["tyre_rows"] = file_settings["tyre_rows"]
    ss = model.state_space(**limits)
    np.set_printoptions(precision=5, suppress=False, linewidth=160)
    print(repr(model))
    for name in MATRICES:
        print(f"{name} =\n{getattr(ss, name)}")
    eig = np.linalg.eigvals(ss.A)
    freqs = sorted({round(abs(e.imag) / (2 * np.pi), 4) for e in eig if e.imag > 0})
    print("passive damped natural frequencies (Hz):", ", ".join(f"{f:g}" for f in freqs))
    loads = getattr(model, "static_tyre_loads", None) or model.static_tyre_load
    print("static tyre load(s) (N):", loads())
    return 0
