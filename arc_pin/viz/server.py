"""The viewer's Meshcat server: a child process bound to 127.0.0.1 only, and its lifetime.

meshcat-python's own server listens on every interface for HTTP and outlives a killed Jupyter
kernel. The server here (``python -m arc_pin.viz --serve``) binds :data:`HOST` only, watches its
parent and exits with it, and :meth:`Connection.close` ends it (SIGTERM, then SIGKILL after 5 s).
A :class:`Connection` is the ZeroMQ request socket to a server, plus the server process when this
side started it; it is closed by :meth:`Connection.close`, at interpreter exit or when garbage
collected.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import selectors
import signal
import subprocess
import sys
import warnings
import weakref
from collections.abc import Iterator
from typing import Any

from arc_pin.errors import ViewerError

__all__ = ["HOST", "Connection", "import_meshcat", "serve_main"]

#: The only interface the viewer's servers bind (HTTP/websocket and ZeroMQ).
HOST = "127.0.0.1"
#: Seconds to wait for an answer of the Meshcat server before raising ViewerError.
ZMQ_TIMEOUT_S = 30.0
#: Seconds to wait for the server process to report its URLs.
SERVER_START_TIMEOUT_S = 60.0


def import_meshcat() -> Any:
    """The ``meshcat`` package (with ``meshcat.visualizer`` loaded), or a ViewerError saying how to get it."""
    with warnings.catch_warnings():  # meshcat 0.3 imports the deprecated zmq.eventloop.ioloop
        warnings.simplefilter("ignore", DeprecationWarning)
        try:
            import meshcat
            import meshcat.visualizer
        except ModuleNotFoundError as e:
            raise ViewerError(
                "the browser viewer needs the 'meshcat' package; expected it installed "
                "with: pip install 'arc_pin[viz]'"
            ) from e
    return meshcat


# ------------------------------------------------------------------------------------------------
# The server process (runs as ``python -m arc_pin.viz --serve ...``)
# ------------------------------------------------------------------------------------------------
def _loopback_bridge(zmq_url: str | None, port: int | None) -> Any:
    """A meshcat ZMQ/websocket bridge whose HTTP server listens on :data:`HOST` only."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class _LoopbackBridge(ZMQWebSocketBridge):
        # meshcat-python's bridge calls ``app.listen(port)``, which binds every interface
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=HOST, **kw)
            return app

    return _LoopbackBridge(zmq_url=zmq_url, host=HOST, port=port)


def serve_main(argv: list[str] | None = None) -> int:
    """Run a Meshcat bridge bound to :data:`HOST`; print its URLs as one JSON line; exit with the parent."""
    ap = argparse.ArgumentParser(prog="arc_pin.viz --serve")
    ap.add_argument("--serve", action="store_true")
    ap.add_argument("--port", type=int, default=None, help="HTTP port (default: first free from 7000)")
    ap.add_argument("--zmq-port", type=int, default=None, help="ZeroMQ port (default: first free from 6000)")
    ap.add_argument("--parent-pid", type=int, default=None)
    a = ap.parse_args(argv)

    import tornado.ioloop

    zmq_url = None if a.zmq_port is None else f"tcp://{HOST}:{a.zmq_port}"
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(err):
            bridge = _loopback_bridge(zmq_url, a.port)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which raises ViewerError
        print(json.dumps({"error": f"{type(exc).__name__}: {exc}"}), flush=True)
        return 3
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    # The parent reads one line only; from now on nothing may block on a full pipe.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)

    loop = tornado.ioloop.IOLoop.current()
    if a.parent_pid is not None:

        def _watch_parent() -> None:
            if os.getppid() != a.parent_pid:  # re-parented: the owner died without close()
                loop.stop()

        tornado.ioloop.PeriodicCallback(_watch_parent, 500).start()
    signal.signal(signal.SIGTERM, lambda *_: loop.add_callback_from_signal(loop.stop))
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0


# ------------------------------------------------------------------------------------------------
# The parent side
# ------------------------------------------------------------------------------------------------
def _start_server(port: int | None) -> tuple[subprocess.Popen, str, str]:
    """Start the loopback Meshcat server; returns (process, zmq_url, web_url)."""
    cmd = [sys.executable, "-u", "-m", "arc_pin.viz", "--serve", "--parent-pid", str(os.getpid())]
    if port is not None:
        if isinstance(port, bool) or not (isinstance(port, int) and 0 < port < 65536):
            raise ViewerError(f"port must be an integer in [1, 65535], got {port!r}")
        cmd += ["--port", str(port)]
    proc = subprocess.Popen(
        cmd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    assert proc.stdout is not None
    with selectors.DefaultSelector() as sel:  # never block forever on a silent server
        sel.register(proc.stdout, selectors.EVENT_READ)
        ready = sel.select(timeout=SERVER_START_TIMEOUT_S)
    line = proc.stdout.readline().decode("utf-8", "replace").strip() if ready else ""
    proc.stdout.close()
    if not ready:
        stop_process(proc)
        raise ViewerError(f"the Meshcat server did not start within {SERVER_START_TIMEOUT_S} s")
    try:
        info = json.loads(line)
    except json.JSONDecodeError:
        info = {"error": f"no answer from the Meshcat server (exit code {proc.poll()}, output {line!r})"}
    if "error" in info:
        stop_process(proc)
        hint = f" (is port {port} already taken? pass port=None to pick a free one)" if port else ""
        raise ViewerError(f"could not start the Meshcat server on {HOST}: {info['error']}{hint}")
    return proc, info["zmq_url"], info["web_url"]


def _probe(zmq_url: str) -> str:
    """Ask a running server for its web URL, with a timeout (meshcat-python would block forever)."""
    import zmq

    s: Any = zmq.Context.instance().socket(zmq.REQ)
    s.setsockopt(zmq.RCVTIMEO, 3000)
    s.setsockopt(zmq.LINGER, 0)
    try:
        s.connect(zmq_url)
        s.send(b"url")
        return s.recv().decode("utf-8")
    except zmq.ZMQError as exc:
        raise ViewerError(
            f"no Meshcat server answers at zmq_url={zmq_url!r} ({exc}); start one with "
            f"`meshcat-server` or pass zmq_url=None"
        ) from None
    finally:
        s.close()


def stop_process(proc: subprocess.Popen | None) -> None:
    """Terminate a process started here and reap it (SIGTERM, then SIGKILL after 5 s)."""
    if proc is None:
        return
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                proc.kill()
    proc.wait()


def _shutdown(proc: subprocess.Popen | None, window: Any) -> None:
    """Finalizer of a Connection: close its ZeroMQ socket, end its server process."""
    if window is not None:
        with contextlib.suppress(Exception):
            window.zmq_socket.close(linger=0)
    stop_process(proc)


class Connection:
    """A ZeroMQ connection to a Meshcat server, and that server's process if it was started here.

    Use :meth:`start` (a new loopback server owned by this connection) or :meth:`attach` (a running
    ``meshcat-server``). :attr:`window` is the ``meshcat.visualizer.ViewerWindow`` that
    ``meshcat.Visualizer(window=...)`` talks through.
    """

    def __init__(self, zmq_url: str, web_url: str, proc: subprocess.Popen | None = None):
        import zmq

        try:  # never leave the server behind a failed connection
            meshcat = import_meshcat()
            window = meshcat.visualizer.ViewerWindow.__new__(meshcat.visualizer.ViewerWindow)
            window.server_proc, window.zmq_url, window.web_url = None, zmq_url, web_url
            window.connect_zmq()
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))
        except BaseException:
            stop_process(proc)
            raise
        self.window, self.proc, self.zmq_url, self.web_url = window, proc, zmq_url, web_url
        self._finalizer = weakref.finalize(self, _shutdown, proc, window)

    @classmethod
    def start(cls, port: int | None = None) -> Connection:
        """Start a server on :data:`HOST` (HTTP ``port``, None: the first free from 7000) and connect."""
        proc, zmq_url, web_url = _start_server(port)
        return cls(zmq_url, web_url, proc)

    @classmethod
    def attach(cls, zmq_url: str) -> Connection:
        """Connect to the running Meshcat server at ``zmq_url`` (ViewerError if none answers)."""
        return cls(zmq_url, _probe(zmq_url))

    @property
    def pid(self) -> int | None:
        """Process id of the server started here (None for an attached one)."""
        return None if self.proc is None else self.proc.pid

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return not self._finalizer.alive

    def close(self) -> None:
        """Close the socket and end the server started here (idempotent)."""
        self._finalizer()

    @contextlib.contextmanager
    def talk(self) -> Iterator[None]:
        """Run Meshcat commands: meshcat's prints are swallowed, a silent server raises ViewerError."""
        import zmq

        try:
            with contextlib.redirect_stdout(io.StringIO()):
                yield
        except zmq.ZMQError as exc:
            self._reconnect()  # a REQ socket that missed a reply is unusable
            alive = "running" if self.proc is None or self.proc.poll() is None else "exited"
            raise ViewerError(
                f"the Meshcat server at {self.zmq_url} did not answer ({exc}; server process {alive})"
            ) from None

    @contextlib.contextmanager
    def timeout(self, seconds: float) -> Iterator[None]:
        """Wait up to ``seconds`` for the answers of the commands run in the block."""
        import zmq

        self.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(seconds * 1000))
        try:
            yield
        finally:
            with contextlib.suppress(Exception):
                self.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))

    def _reconnect(self) -> None:
        import zmq

        with contextlib.suppress(Exception):
            self.window.zmq_socket.close(linger=0)
            self.window.connect_zmq()
            self.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(ZMQ_TIMEOUT_S * 1000))
