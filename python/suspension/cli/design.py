"""``suspension design THEOREM``: any synthesis function of :mod:`suspension.synthesis` run on
a car (the thesis's or one's own) and the design saved, re-verifiable, to a file.

Each theorem's options are its function's keyword arguments, named with dashes
(``--u-max``, ``--delay-max``, ``--mass-ranges``) and documented by the function's own
docstring; their values are TOML values (``1500``, ``-1e-3``, ``[[-3, 3], [2, -2]]``,
``{m_s = [900, 1050]}``), so that one declaration, the function's signature, says what each
command takes.
"""

from __future__ import annotations

import inspect

from .. import synthesis
from ..errors import SettingsError
from . import inputs
from .arguments import output_file, value

THEOREMS = {
    "state-feedback": synthesis.state_feedback,
    "delay-partitioned": synthesis.delay_partitioned_state_feedback,
    "output-feedback": synthesis.output_feedback,
    "fault-tolerant": synthesis.fault_tolerant_state_feedback,
    "fuzzy": synthesis.fuzzy_state_feedback,
    "sliding-mode": synthesis.sliding_mode_design,
}
"""The command's theorems and the synthesis function each runs."""

FROM_VEHICLE = ("stroke_limit", "tyre_rows", "mass_ranges")
"""Settings a vehicle file may give in place of an option."""


def _settings_of(function) -> list[inspect.Parameter]:
    """The function's parameters after the car: the command's options."""
    return list(inspect.signature(function).parameters.values())[1:]


def _descriptions(function) -> dict[str, str]:
    """Each parameter's type and description in the function's numpydoc docstring, for
    ``--help``."""
    doc = inspect.getdoc(function) or ""
    if "Parameters\n----------\n" not in doc:
        return {}
    section = doc.split("Parameters\n----------\n", 1)[1].split("\n\n", 1)[0]
    kinds, texts, names = {}, {}, []
    for line in section.splitlines():
        if not line.startswith(" "):
            head, _, kind = line.partition(" : ")
            names = [name.strip() for name in head.split(",")]
            for name in names:
                kinds[name], texts[name] = kind, []
        else:
            for name in names:
                texts[name].append(line.strip())
    return {n: ": ".join(filter(None, [kinds[n], " ".join(texts[n])])) for n in kinds}


def add(sub) -> None:
    """Adds ``design THEOREM`` with one subcommand per theorem to the subparsers ``sub``."""
    parser = sub.add_parser("design", help="design a controller for a car and save it")
    theorems = parser.add_subparsers(dest="theorem", required=True, metavar="THEOREM")
    for name, function in THEOREMS.items():
        summary = (inspect.getdoc(function) or "").split("\n\n")[0].replace("\n", " ")
        command = theorems.add_parser(name, help=summary, description=summary)
        # the full car's tyre rows read the road (D2 != 0): no theorem designs for it
        inputs.add_vehicle(command, ("quarter", "half"), "Tables 2.1-2.2")
        command.add_argument(
            "--out",
            required=True,
            type=output_file,
            metavar="JSON",
            help="the design file (replaced if it exists; its folder must exist)",
        )
        descriptions = _descriptions(function)
        for p in _settings_of(function):
            required = ""
            if p.default is inspect.Parameter.empty:
                in_file = p.name in FROM_VEHICLE
                required = "(required, or in the vehicle file) " if in_file else "(required) "
            command.add_argument(
                f"--{p.name.replace('_', '-')}",
                dest=p.name,
                type=value,
                metavar="VALUE",
                help=required + descriptions.get(p.name, ""),
            )
        command.set_defaults(func=run, function=function)


def run(args) -> int:
    """Runs ``suspension design THEOREM``: solves, verifies, saves and reports the design."""
    model, file_settings = inputs.vehicle(args)
    takes = [p.name for p in _settings_of(args.function)]
    why = f"{args.function.__name__} has no such argument"
    inputs.refuse_unused(file_settings, takes, f"design {args.theorem}", why)
    kwargs = {}
    for p in _settings_of(args.function):
        option = getattr(args, p.name)
        if p.name in FROM_VEHICLE:
            kwargs.update(inputs.given_once(p.name, option, file_settings))
        elif option is not None:
            kwargs[p.name] = option
        missing = p.default is inspect.Parameter.empty and p.name not in kwargs
        if missing:
            raise SettingsError(
                f"--{p.name.replace('_', '-')}: required by {args.theorem} "
                "(in a vehicle file, or as an option)"
                if p.name in FROM_VEHICLE
                else f"--{p.name.replace('_', '-')}: required by {args.theorem}"
            )
    design = args.function(model, **kwargs)
    path = design.save(args.out)
    margin = design.settings.get("margin")
    print(
        f"{design.theorem}: gamma = {design.gamma:.6g}, verified: {design.verified} "
        f"(strictness margin {margin:g}); saved to {path}"
    )
    return 0
