"""The ``bodyexp`` command line. Every command is callable in-process: ``main(argv)``."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from ...experiments.storage.store import StoreError
from ...model.config import SettingsError
from ...model.files import one_line
from .common import EXIT_USAGE, CLIError


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and no usage block)."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    from ...version import __version__
    from . import (
        experiment_commands,
        model_commands,
        result_commands,
        scenario_commands,
        view_commands,
    )

    parser = Parser(
        prog="bodyexp",
        description=(
            "Two robots learn to pass each other in a straightway or a crossroad with "
            "SMDP Q-learning; in case A their actions include requests to the other robot, "
            "answered by an action adjustment function."
        ),
        epilog="Run `bodyexp COMMAND --help` for the options of each command.",
    )
    parser.add_argument("--version", action="version", version=f"bodyexp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True,
                                parser_class=Parser)  # fmt: skip
    model_commands.register(sub)
    experiment_commands.register(sub)
    result_commands.register(sub)
    view_commands.register(sub)
    scenario_commands.register(sub)
    _name_progs(parser)
    return parser


def _name_progs(parser: argparse.ArgumentParser) -> None:
    """Every subcommand's parser records its name, so that an unknown option is refused
    naming the subcommand and its help."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sp in action.choices.values():
                sp.set_defaults(_prog=sp.prog)
                _name_progs(sp)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code: 0, 2 for bad settings or input (one
    line on stderr naming what is wrong), 130 after Ctrl-C."""
    parser = build_parser()
    try:
        args, unknown = parser.parse_known_args(argv)
    except SystemExit as e:  # --help, --version, or a bad option (already printed)
        return int(e.code or 0)
    if unknown:
        prog = getattr(args, "_prog", parser.prog)
        print(f"{prog}: error: unrecognized arguments: {' '.join(unknown)} (see `{prog} "
              "--help`)", file=sys.stderr)  # fmt: skip
        return EXIT_USAGE
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a reader gone away is seen here (buffered output), not at exit
        return code
    except (SettingsError, CLIError, StoreError) as e:
        print(f"bodyexp: error: {one_line(e)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("bodyexp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (`bodyexp ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
