"""``eigenfoil view FILE.rrd [--port 9090] [--grpc-port 9876]``: serve the Rerun web viewer for a recording on
127.0.0.1, print its address and serve until Ctrl-C (exit 0; 2 for a bad file or port).
"""
from __future__ import annotations

import argparse
from typing import TextIO

from .common import EXIT_OK, InputError, add_port_arguments, say, sigterm_as_interrupt

NAME = "view"
HELP = "serve the Rerun web viewer for an .rrd file on 127.0.0.1"
DESCRIPTION = """Serve the Rerun web viewer (the rerun CLI shipped with rerun-sdk, offline) for a recording,
listening on 127.0.0.1 only, print its address and serve until Ctrl-C."""
EPILOG = "Exit codes: 0 ok (stopped with Ctrl-C), 2 bad input."


def add_parser(sub) -> None:
    """Register ``view`` on the subparsers ``sub``."""
    vw = sub.add_parser(NAME, help=HELP, description=DESCRIPTION, epilog=EPILOG)
    vw.add_argument("file", metavar="FILE.rrd", help="a Rerun recording")
    add_port_arguments(vw)
    vw.set_defaults(func=cmd_view)


def cmd_view(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    """Run ``eigenfoil view``: serve the Rerun web viewer for the recording until Ctrl-C; returns the exit code."""
    from ..viewer import ViewerError, WebViewer, check_rrd_file

    try:
        path = check_rrd_file(args.file)
        viewer = WebViewer(args.port, args.grpc_port, file=str(path))
    except ViewerError as exc:
        raise InputError(str(exc)) from None
    with sigterm_as_interrupt():
        return _view(viewer, path, stdout, stderr)


def _view(viewer, path, stdout, stderr) -> int:
    from ..viewer import ViewerError

    try:
        try:
            viewer.start()
        except ViewerError as exc:
            raise InputError(str(exc)) from None
        say(stdout, f"viewer: {viewer.url}")
        say(stdout, f"serving {path} on 127.0.0.1 until Ctrl-C")
        try:
            code = viewer.wait()
        except KeyboardInterrupt:
            return EXIT_OK
        if code != 0:
            stderr.write(f"eigenfoil: error: the rerun viewer exited with code {code}: {viewer.last_line()}\n")
            return 1
        return EXIT_OK
    finally:
        viewer.stop()

