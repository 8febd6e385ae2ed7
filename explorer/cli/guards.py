"""Checks that the command line makes before any work, beyond the values of the options themselves: output paths
that can really be written, the far field a method can work on, the address a server can listen on, a standard
output that exists. Each failure is an InputError (one line ``eigenfoil: error: ...``, exit 2, nothing written).

Like :mod:`.common`, this module imports only the standard library and core.conventions at module level.
"""
from __future__ import annotations

import argparse
import ipaddress
import os
import socket
import stat
import tempfile
import threading
from pathlib import Path
from typing import TextIO

from eigenfoil.core.conventions import EIGEN_FAR_FIELD, FAR_FIELDS

from .common import PROG, InputError, one_line

#: Largest existing file that ``boundary -o`` reads back to resume (a CSV of 10 000 rows is about 3 MB).
MAX_RESUME_BYTES = 100_000_000
#: Seconds a host name may take to resolve before ``explore --host`` gives up.
RESOLVE_SECONDS = 5.0


def check_output_file(value: str, option: str, max_existing: int | None = None) -> Path:
    """The path of an output option (``-o``, ``--plot``, ``--save-model``), checked before any work: its folder exists
    and a file can be created in it (a probe file is created and removed at once, so a read-only folder is refused
    now, not after the computation), the path is not a folder, and an existing file under it is a regular file
    (never a device or a FIFO, which a rename would replace) of at most ``max_existing`` bytes when given.
    InputError naming the user's path otherwise."""
    path = Path(value).expanduser()
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InputError(f"argument {option}: {value} is a directory")
    if not folder.is_dir():
        raise InputError(f"argument {option}: the folder {folder} of {value} does not exist")
    try:
        info = os.stat(path)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise InputError(f"argument {option}: cannot write {value}: {exc.strerror or one_line(exc)}") from None
    if info is not None:
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"argument {option}: {value} exists and is not a regular file")
        if max_existing is not None and info.st_size > max_existing:
            raise InputError(f"argument {option}: {value} exists and is {info.st_size / 1e6:.0f} MB, larger than any "
                             "file this command writes; write to another file")
        if not os.access(path, os.W_OK):
            raise InputError(f"argument {option}: cannot write {value}: the file is read-only")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".probe")
    except OSError as exc:
        raise InputError(f"argument {option}: cannot write {value}: the folder {folder} is not writable "
                         f"({exc.strerror or one_line(exc)})") from None
    os.close(fd)
    os.unlink(probe)
    return path


_NOTES: list[str] = []  # the notes of the command running, printed when it succeeds (flush_notes)


def note(text: str) -> None:
    """Keep one ``eigenfoil: note: TEXT`` line for the end of a successful run (the same text once): a failed run
    prints its one error line only."""
    text = one_line(text)
    if text not in _NOTES:
        _NOTES.append(text)


def flush_notes(stderr: TextIO | None) -> None:
    """Print the kept notes on stderr (nothing if it is None) and forget them."""
    if stderr is not None:
        for text in _NOTES:
            stderr.write(f"{PROG}: note: {text}\n")
        stderr.flush()
    _NOTES.clear()


def far_field_for(args: argparse.Namespace, stderr: TextIO, eigen_search: bool, keep_layer: str = "") -> str:
    """The far field of a command: ``--far-field`` if given, else the one default of every command (FAR_FIELDS[0],
    the layer). ``eigen_search``: the command computes every eigenmode of a region of the complex plane, which
    cannot work on the layer (its auxiliary unknowns put hundreds to thousands of their own modes near the origin,
    and the search drowns in them): without --far-field it takes the local far field (EIGEN_FAR_FIELD) and says so
    in one note line (``keep_layer``: how to keep the layer instead); with --far-field layer it warns in one line
    before the work starts. Sets args.far_field and returns it."""
    given = getattr(args, "far_field", None)
    if not eigen_search:
        args.far_field = given or FAR_FIELDS[0]
    elif given is None:
        args.far_field = EIGEN_FAR_FIELD
        note(f"far field {EIGEN_FAR_FIELD}, not the default {FAR_FIELDS[0]}: the eigenmodes of a region cannot be "
             f"found among the absorbing layer's own modes (--far-field {EIGEN_FAR_FIELD} says so"
             f"{'; ' + keep_layer if keep_layer else ''})")
    else:
        args.far_field = given
        if given == "layer":
            stderr.write(f"{PROG}: warning: the eigenmode search on the absorbing layer finds mostly the layer's own "
                         f"modes and may take many minutes on a fine grid; --far-field {EIGEN_FAR_FIELD} avoids "
                         f"them{' (' + keep_layer + ')' if keep_layer else ''}\n")
    stderr.flush()
    return args.far_field


def check_host(host: str, port: int) -> None:
    """InputError unless a server can listen on ``host``: an IP address of this machine or a name that resolves to
    one within RESOLVE_SECONDS (a malformed address such as 999.1.1.1 is refused without a name lookup)."""
    text = str(host).strip()
    if not text:
        raise InputError("argument --host: an empty address")
    try:
        addresses = [str(ipaddress.ip_address(text))]
    except ValueError:
        if all(c.isdigit() or c == "." for c in text) or ":" in text:
            raise InputError(f"argument --host: {host!r} is not a valid IP address") from None
        addresses = _resolve(text)
    errors = []
    for address in addresses:
        family = socket.AF_INET6 if ":" in address else socket.AF_INET
        try:
            with socket.socket(family, socket.SOCK_STREAM) as s:
                s.bind((address, 0))
            return
        except OSError as exc:
            errors.append(f"{address}: {exc.strerror or one_line(exc)}")
    raise InputError(f"argument --host: cannot listen on {host} ({'; '.join(errors)}); use an address of this "
                     "machine, e.g. 127.0.0.1 or 0.0.0.0")


def _resolve(name: str) -> list[str]:
    """The addresses of a host name, looked up in a thread with a deadline (a lookup without a network can hang)."""
    found: dict = {}

    def lookup():
        try:
            found["infos"] = socket.getaddrinfo(name, None, type=socket.SOCK_STREAM)
        except (OSError, UnicodeError) as exc:
            found["error"] = exc

    t = threading.Thread(target=lookup, daemon=True)
    t.start()
    t.join(RESOLVE_SECONDS)
    if t.is_alive():
        raise InputError(f"argument --host: looking up {name!r} took more than {RESOLVE_SECONDS:g} s")
    if "error" in found:
        raise InputError(f"argument --host: unknown host {name!r} ({one_line(found['error'])})")
    return list(dict.fromkeys(info[4][0] for info in found["infos"]))


class ClosedOutput(InputError):
    """Standard output is closed: no result could be printed."""


def check_stdout(stdout) -> None:
    """ClosedOutput (an InputError: one line, exit 2) when standard output is missing or closed (``>&-``), before any
    work: the results would be lost."""
    if stdout is None or getattr(stdout, "closed", False):
        raise ClosedOutput("standard output is closed: nothing could be printed (give the command a stdout, e.g. "
                           "'> result.txt')")
    try:
        fd = stdout.fileno()
    except (AttributeError, OSError, ValueError):  # an in-memory stream
        return
    try:
        os.fstat(fd)
    except OSError:
        raise ClosedOutput("standard output is closed: nothing could be printed (give the command a stdout, e.g. "
                           "'> result.txt')") from None


#: Wall nodes per convected wavelength 2 pi / omega_bar below which a frequency counts as unresolved by the grid.
NODES_PER_WAVE = 8


def resolved_omega(grid) -> float:
    """The highest reduced frequency omega_bar that the grid resolves: NODES_PER_WAVE nodes per convected wavelength
    2 pi / omega_bar (chords) along the wall's widest spacing."""
    import numpy as np

    h = np.hypot(np.diff(grid.x[:, 0]), np.diff(grid.y[:, 0])).max()
    return float(2 * np.pi / (NODES_PER_WAVE * h))


def warn_unresolved(omega, grid, stderr: TextIO, option: str = "--omega") -> None:
    """One ``eigenfoil: warning: ...`` line when the largest of the frequencies ``omega`` is beyond resolved_omega of
    the grid (the loads there are the grid's, not the flow's); nothing otherwise."""
    top = float(max(omega)) if len(omega) else 0.0
    limit = resolved_omega(grid)
    if top > limit:
        ni, nj = grid.shape
        stderr.write(f"{PROG}: warning: argument {option}: omega_bar up to {top:g} is beyond what the {ni}x{nj} grid "
                     f"resolves (about {limit:.3g}: {NODES_PER_WAVE} wall nodes per convected wavelength 2 pi / "
                     "omega_bar); the loads above it are not those of the flow (use a finer --grid)\n")
        stderr.flush()


def states_for_grid(states: int, ni: int, nj: int) -> int:
    """``states`` if an Arnoldi-Ritz model of that size can exist on an ni x nj grid, else InputError before any work:
    at most twice its nodes (the Krylov vectors of the quadratic pencil have 2N entries, N the linearised unknowns,
    a little above the nodes; a model as large as that is the full system, and takes minutes on a 17x7 grid)."""
    most = 2 * ni * nj
    if states > most:
        raise InputError(f"argument --states: at most {most} on a {ni}x{nj} grid (twice its nodes: its linearised "
                         f"system has about that many Krylov directions), got {states}")
    return states


def count_for_grid(args: argparse.Namespace, ni: int, nj: int) -> None:
    """InputError before any work when ``--count N`` asks for more eigenvalues than an ni x nj grid's system has
    (about twice its nodes, as states_for_grid): the search would run for minutes to find them all."""
    text = getattr(args, "count", None)
    most = 2 * ni * nj
    try:
        n = int(text) if text is not None else 0
    except ValueError:  # (parse_region says what is wrong with it)
        return
    if n > most:
        raise InputError(f"argument --count: at most {most} on a {ni}x{nj} grid (twice its nodes: about the number of "
                         f"eigenvalues its linearised system has), got {n}")
