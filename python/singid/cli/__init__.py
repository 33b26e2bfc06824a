"""The ``singid`` command.

``singid`` alone runs ``report`` on the paper's robot: where it is singular, which kind of
singularity each family is, which way the tool can leave it and with which joint motion.
The other commands: ``map`` (a picture of sigma_min over two joints), ``check-trajectory`` (a
CI gate for joint trajectories), ``summary`` (joints, tool pose and Jacobian) and ``servo``
(one servo scenario: singid's servo against the baselines). One module per command; the
numerics are the core's. Errors in
the input are reported on stderr as ``singid: error: <message>`` with exit status 2, never
as a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import TextIO

from .._singid import SingidError, __version__
from . import mapping, report, servo, summary, trajectory
from .common import CliError, attach_vector_values, load_dh, paragraph, sample_configuration
from .mapping import CLASS_COLOURS

__all__ = ["CLASS_COLOURS", "CliError", "build_parser", "load_dh", "main", "sample_configuration"]

#: The commands, in the order of ``singid --help``.
COMMANDS = ("report", "map", "check-trajectory", "summary", "servo")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``singid``."""
    parser = argparse.ArgumentParser(
        prog="singid",
        description=paragraph(
            "Kinematic singularity identification for serial robot arms: where a "
            "manipulator is singular, which kind of singularity, and which way the tool can "
            "move out."
        ),
        epilog="Without a command, 'report' runs (on the paper's robot unless told "
        "otherwise). 'singid COMMAND --help' describes each command.",
    )
    parser.add_argument("--version", action="version", version=f"singid {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in (report, mapping, trajectory, summary, servo):
        command.add_parser(commands)
    return parser


# --------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------

Runner = Callable[[argparse.Namespace, TextIO], int]


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``singid`` with ``argv`` (default: the process arguments); return the exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    if not args_list or (
        args_list[0] not in COMMANDS and args_list[0] not in ("-h", "--help", "--version")
    ):
        args_list.insert(0, "report")
    args = build_parser().parse_args(attach_vector_values(args_list))
    run: Runner = args.run
    try:
        status = run(args, sys.stdout)
    except (SingidError, CliError) as err:
        print(f"singid: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader (``singid report | head``) has gone: nothing more to say, and nothing
        # left for the interpreter to flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    return status


if __name__ == "__main__":
    sys.exit(main())
