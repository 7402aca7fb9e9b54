"""The viewer's Meshcat server: loopback only, one per viewer, never left behind."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from arc_pin.errors import ViewerError
from arc_pin.viz import Viewer
from arc_pin.viz.server import HOST, Connection


def test_server_listens_on_loopback_only_and_ends_with_close(probe):
    conn = Connection.start()
    pid = conn.pid
    try:
        listening = probe.listening(pid)
        assert len(listening) >= 2, listening  # HTTP/websocket + ZeroMQ
        assert all(addr in (HOST, "::1") for addr, _ in listening), listening
        assert conn.web_url.startswith(f"http://{HOST}:")
        assert int(conn.web_url.split(":")[2].split("/")[0]) in {p for _, p in listening}
        assert conn.zmq_url.startswith(f"tcp://{HOST}:")
    finally:
        conn.close()
    conn.close()  # idempotent
    assert conn.closed and not probe.alive(pid)
    assert probe.servers() == []


def test_port_taken_is_a_viewer_error_and_default_picks_a_free_port(robot, probe):
    blocker = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        blocker.bind((HOST, 0))
        blocker.listen(1)
        taken = blocker.getsockname()[1]
        with pytest.raises(ViewerError, match=str(taken)):
            Viewer(robot, port=taken, ghost=False)
        with Viewer(robot, ghost=False) as v:  # without a port, a free one (never the taken one)
            assert f":{taken}/" not in v.url
    finally:
        blocker.close()
    assert probe.servers() == []


@pytest.mark.parametrize("port", [0, 70000, "7000", True])
def test_bad_port_is_a_viewer_error(port, probe):
    with pytest.raises(ViewerError, match="port must be an integer"):
        Connection.start(port)  # type: ignore[arg-type]
    assert probe.servers() == []


def test_unreachable_zmq_url_is_a_viewer_error(robot):
    s = socket.socket()
    s.bind((HOST, 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    with pytest.raises(ViewerError, match="no Meshcat server"):
        Viewer(robot, zmq_url=f"tcp://{HOST}:{port}")


def test_attach_to_a_running_server_does_not_own_it(robot, probe):
    owner = Connection.start()
    try:
        with Viewer(robot, zmq_url=owner.zmq_url, ghost=False) as v:
            assert v.server_pid is None and v.url == owner.web_url
        assert probe.alive(owner.pid)  # closing the attached viewer leaves the server running
    finally:
        owner.close()
    assert probe.servers() == []


def test_server_exits_when_its_owner_dies_without_close(probe):
    """The meshcat-python trap: a killed kernel leaves its server running. Ours watches its parent."""
    code = (
        "import sys; from arc_pin.viz.server import Connection; c = Connection.start(); "
        "print(c.pid, flush=True); sys.stdin.read()"
    )
    owner = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert owner.stdout is not None
        server = int(owner.stdout.readline())
        assert Path(f"/proc/{server}").exists()
        owner.send_signal(signal.SIGKILL)  # no close(), no atexit
        owner.wait()
        deadline = time.monotonic() + 30.0  # the server polls its parent every 0.5 s
        while probe.alive(server) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not probe.alive(server), f"orphan Meshcat server {server} still running"
    finally:
        if owner.poll() is None:
            owner.kill()
            owner.wait()
