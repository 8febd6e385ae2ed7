"""The ``eigenfoil`` command line: one module per command, one module of what they share (:mod:`.common`) and one of
the checks of outputs, far fields, addresses and stdout made before any work (:mod:`.guards`).

    eigenfoil steady | response | eigen | flutter | boundary | record [boundary] | view | explore  [--help]

Each command module has NAME, HELP, DESCRIPTION, EPILOG, ``add_parser(sub)`` and its ``cmd_*`` function(args, stdout,
stderr) -> exit code. At module level it imports only the standard library, core.conventions and :mod:`.common`
(which does the same): numpy, the core and the explorer's own modules are imported inside the functions that check
input or run a command, so ``eigenfoil --version`` and ``eigenfoil COMMAND --help`` start in about 0.1 s
(benchmarks/cli_start.py; tests/test_architecture.py checks it). Exit codes: 0 success; 2 bad input or usage (one line
``eigenfoil: error: ...`` on stderr, nothing on stdout, nothing written); 3 Newton's method did not converge;
130 interrupted. ``python -m eigenfoil.explorer`` runs the same command line.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from contextlib import contextmanager
from typing import Sequence, TextIO

from eigenfoil.core.conventions import Note

from . import boundary, eigen, explore, flutter, record, response, steady, view
from .common import (
    EXIT_INTERRUPTED,
    EXIT_NO_CONVERGENCE,
    EXIT_OK,
    EXIT_USAGE,
    PROG,
    InputError,
    NoConvergence,
    Parser,
    VersionAction,
    one_line,
    parse_omega,
)
from .guards import check_stdout, flush_notes, note

__all__ = ["main", "build_parser", "parse_omega"]

COMMANDS = (steady, response, eigen, flutter, boundary, record, view, explore)


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command (its errors are one-line InputErrors)."""
    parser = Parser(
        prog=PROG,
        description="Transonic full-potential aerodynamics of airfoils "
        "(Florea, Hall & Dowell, J. Aircraft 37(3), 2000).",
        epilog="Exit codes: 0 ok, 2 bad input, 3 no convergence.",
    )
    parser.add_argument("--version", action=VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


@contextmanager
def notes_kept():
    """core.conventions.Note warnings raised while a command runs are kept (guards.note), to be printed as one
    ``eigenfoil: note: ...`` line each when the command succeeds (main); other warnings as Python shows them."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, Note):
            note(str(message))
        else:
            shown(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", Note)
        warnings.showwarning = show
        yield


def main(argv: Sequence[str] | None = None, stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    if stderr is None:  # started with stderr closed (2>&-): the messages go nowhere, the exit code still says it
        stderr = open(os.devnull, "w")
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help / --version
            return exc.code if isinstance(exc.code, int) else EXIT_OK
        check_stdout(stdout)
        code = None
        try:
            with notes_kept():
                code = args.func(args, stdout, stderr)
            return code
        finally:  # the notes of a successful run at its end; a failed run prints its one error line only
            flush_notes(stderr if code == EXIT_OK else None)
    except InputError as exc:
        if stderr is not None:
            stderr.write(f"{PROG}: error: {one_line(exc)}\n")
        return EXIT_USAGE
    except NoConvergence as exc:
        if stderr is not None:
            stderr.write(f"{PROG}: error: {one_line(exc)}\n")
        return EXIT_NO_CONVERGENCE
    except KeyboardInterrupt:
        if stderr is not None:
            stderr.write(f"\n{PROG}: interrupted\n")
        return EXIT_INTERRUPTED
    finally:
        # An interrupt that lands inside exec() of a string (dataclasses does that for every class an import
        # defines) leaves CPython's "unhandled KeyboardInterrupt" flag set even though it was caught here, and under
        # ``python -m`` the interpreter then kills itself with SIGINT at exit (status -2) instead of returning 130.
        # Running any code through exec() resets the flag (tests/test_cli.py).
        exec("None")
