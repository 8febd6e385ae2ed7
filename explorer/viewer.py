"""The Rerun web viewer, served locally: the rerun CLI shipped with rerun-sdk (offline), bound to 127.0.0.1 only,
with its gRPC proxy for live streams; free ports, addresses and the check of an .rrd file to serve."""
from __future__ import annotations

import ipaddress
import socket
import subprocess
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

__all__ = ["ViewerError", "WebViewer", "rerun_executable", "port_free", "free_port", "listening", "viewer_url",
           "check_rrd_file", "listening_addresses"]


class ViewerError(Exception):
    """The viewer cannot be started or a file cannot be served; str(e) is one line."""


def rerun_executable() -> str:
    """The rerun CLI binary shipped in the rerun-sdk wheel (package rerun_cli)."""
    import rerun_cli  # optional dependency: only the viewer needs it

    exe = Path(rerun_cli.__file__).with_name("rerun")
    if not exe.is_file():
        raise ViewerError(f"the rerun CLI is missing from rerun-sdk ({exe})")
    return str(exe)


def port_free(port: int, host: str = "127.0.0.1") -> bool:
    """Whether a TCP port can be bound on ``host``."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def listening(port: int, host: str = "127.0.0.1") -> bool:
    """Whether something accepts TCP connections on ``host:port``."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex((host, port)) == 0


def viewer_url(web_port: int, grpc_port: int) -> str:
    """The address of the web viewer connected to the gRPC proxy."""
    return f"http://127.0.0.1:{web_port}/?url={quote(f'rerun+http://127.0.0.1:{grpc_port}/proxy', safe='')}"


class WebViewer:
    """The rerun CLI's web viewer and gRPC proxy, bound to 127.0.0.1 only (``--bind 127.0.0.1``), optionally
    serving a file. start() waits until both ports accept connections; stop() terminates the process."""

    def __init__(self, web_port: int, grpc_port: int, file: str | None = None, log=None):
        for name, port in (("web viewer", web_port), ("gRPC", grpc_port)):
            if not (1 <= int(port) <= 65535):
                raise ViewerError(f"{name} port must be 1..65535, got {port}")
        if web_port == grpc_port:
            raise ViewerError("the web viewer and gRPC ports must differ")
        for name, port in (("web viewer", web_port), ("gRPC", grpc_port)):
            if not port_free(port):
                raise ViewerError(f"{name} port {port} on 127.0.0.1 is in use; choose another")
        self.web_port, self.grpc_port, self.file = int(web_port), int(grpc_port), file
        self.proc: subprocess.Popen | None = None
        self._log = log

    @property
    def url(self) -> str:
        """The web viewer's address (connected to the proxy)."""
        return viewer_url(self.web_port, self.grpc_port)

    @property
    def grpc_url(self) -> str:
        """The gRPC proxy's address, for a recording's GrpcSink."""
        return f"rerun+http://127.0.0.1:{self.grpc_port}/proxy"

    def start(self, timeout: float = 30.0) -> "WebViewer":
        """Start the viewer and wait until both ports listen (ViewerError if it exits or does not)."""
        cmd = [rerun_executable(), "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(self.web_port),
               "--port", str(self.grpc_port)]
        if self.file is not None:
            cmd.append(str(self.file))
        self._err = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=self._err, stderr=self._err)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if self.proc.poll() is not None:
                raise ViewerError(f"the rerun viewer exited (code {self.proc.returncode}): {self.last_line()}")
            if listening(self.web_port) and listening(self.grpc_port):
                return self
            time.sleep(0.1)
        self.stop()
        raise ViewerError(f"the rerun viewer did not start listening within {timeout:g} s")

    def last_line(self) -> str:
        """The viewer's last line of output (for an error message)."""
        try:
            self._err.seek(0)
            lines = [ln for ln in self._err.read().decode(errors="replace").splitlines() if ln.strip()]
            return " ".join(lines[-1].split()) if lines else "no output"
        except (OSError, ValueError):
            return "no output"

    def wait(self) -> int:
        """Wait for the viewer to exit; its exit code (0 if never started)."""
        return self.proc.wait() if self.proc is not None else 0

    def stop(self) -> None:
        """Terminate the viewer (killed after 10 s)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "_err", None) is not None:
            self._err.close()
            self._err = None


def check_rrd_file(path) -> Path:
    """An existing, readable .rrd file (suffix and the RRF2 header), or a one-line ViewerError."""
    p = Path(path).expanduser()
    if not p.exists():
        raise ViewerError(f"no such file: {str(path)!r}")
    if p.is_dir():
        raise ViewerError(f"{str(path)!r} is a folder, not an .rrd file")
    if p.suffix != ".rrd":
        raise ViewerError(f"{str(path)!r} is not an .rrd file (expected the suffix .rrd)")
    if not p.is_file():  # a FIFO would block the open below (and the viewer) for ever, a device never end
        raise ViewerError(f"{str(path)!r} is not a regular file")
    try:
        with open(p, "rb") as fh:
            head = fh.read(4)
    except OSError as exc:
        raise ViewerError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from None
    if head != b"RRF2":
        raise ViewerError(f"{str(path)!r} is not a Rerun recording (no RRF2 header)")
    return p


def listening_addresses(port: int) -> list[str]:
    """Local addresses listening on TCP ``port`` (from /proc/net/tcp and tcp6; Linux)."""
    out = []
    for fname, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        try:
            lines = Path(fname).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            parts = line.split()
            local, state = parts[1], parts[3]
            addr, p = local.split(":")
            if state != "0A" or int(p, 16) != port:
                continue
            if v6:
                raw = bytes.fromhex(addr)
                raw = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
                out.append(str(ipaddress.IPv6Address(raw)))
            else:
                out.append(".".join(str(b) for b in bytes.fromhex(addr)[::-1]))
    return out

