"""The ``suspension`` command line.

suspension simulate --model quarter --road bump
suspension simulate --vehicle car.toml --road random --speed-kmh 72 --runs 200 --format csv
suspension simulate --vehicle car.toml --design design.json --road bump --format json
suspension simulate --model quarter --road bump --gain -26.1,3888.6,-5262,-200.3 --u-max 1500
suspension design state-feedback --vehicle car.toml --u-max 1500 --out design.json
suspension design fuzzy --vehicle car.toml --delay-max 0.01 --mu 0.1 --out fuzzy.json
suspension model --vehicle car.toml
suspension reproduce [--chapter 4|all] [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import SuspensionError
from . import design, model, reproduce, simulate
from .arguments import joined

COMMANDS = (simulate, design, model, reproduce)
"""The commands, each a module with ``add(subparsers)``."""


def parser() -> argparse.ArgumentParser:
    """The command line's parser, every command added."""
    p = argparse.ArgumentParser(
        prog="suspension",
        description=__doc__.split("\n\n")[0],
        epilog="\n".join(__doc__.split("\n\n")[1:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add(sub)
    return p


def main(argv=None) -> int:
    """Runs the command line (``argv``, or the process's arguments); returns the exit code:
    0, or 2 with the error on stderr (argparse's for a malformed option, the library's
    typed error for a value it refuses)."""
    try:
        args = parser().parse_args(joined(sys.argv[1:] if argv is None else list(argv)))
    except SystemExit as stop:  # argparse has printed the help (0) or the error (2)
        return stop.code if isinstance(stop.code, int) else 2
    try:
        return args.func(args)
    except SuspensionError as e:
        print(f"suspension: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of the output left (| head): no traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the exit's flush does not fail again
        return 1


if __name__ == "__main__":
    sys.exit(main())
