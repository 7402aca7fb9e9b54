"""Helpers of the viewer tests: the robot drawn, process and socket inspection from /proc, pixels.

``needs_chromium`` skips a browser test on a developer machine without chromium; under CI
(``CI=true``, where .ci/run installs it) a missing browser fails instead of passing silently.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import numpy as np
import pytest

from arc_pin.robots import load_robot
from arc_pin.viz import find_chromium

CHROMIUM = find_chromium()


def pytest_collection_modifyitems(config, items):
    skip = pytest.mark.skip(reason="no chromium executable (apt-get install chromium)")
    for item in items:
        if "chromium" in item.fixturenames and CHROMIUM is None and not os.environ.get("CI"):
            item.add_marker(skip)


@pytest.fixture(scope="session")
def chromium() -> str:
    """The browser executable; under CI a missing one is a failure, never a skip."""
    if CHROMIUM is None:
        pytest.fail("CI=true but no chromium executable found (apt-get install chromium)")
    return CHROMIUM


@pytest.fixture(scope="session")
def robot():
    """The bundled SCARA with a 2 kg payload (primitive shapes: fast to draw)."""
    return load_robot("ucb_nsk_scara", payload_mass=2.0)


def state(pid: int) -> str | None:
    """The process state letter of ``pid`` (None if it does not exist)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return None


def alive(pid: int) -> bool:
    """True if ``pid`` runs (a zombie waiting for its reaper does not count)."""
    return state(pid) not in (None, "Z")


def meshcat_servers_of(parent: int) -> list[int]:
    """PIDs of live ``python -m arc_pin.viz --serve --parent-pid <parent>`` processes (from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            args = [a.decode(errors="replace") for a in (d / "cmdline").read_bytes().split(b"\0")]
        except OSError:
            continue
        if "arc_pin.viz" in args and "--serve" in args and "--parent-pid" in args and alive(int(d.name)):
            if args[args.index("--parent-pid") + 1] == str(parent):
                out.append(int(d.name))
    return out


def meshcat_servers_of_this_process() -> list[int]:
    return meshcat_servers_of(os.getpid())


def listening_addresses(pid: int) -> list[tuple[str, int]]:
    """(address, port) of the TCP sockets process ``pid`` listens on (from /proc/net/tcp{,6})."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = []
    for table, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            if f[3] != "0A" or f[9] not in inodes:  # 0A = LISTEN
                continue
            addr_hex, port_hex = f[1].split(":")
            if v6:
                addr = socket.inet_ntop(socket.AF_INET6, bytes.fromhex(addr_hex))
            else:
                addr = socket.inet_ntoa(bytes.fromhex(addr_hex)[::-1])
            found.append((addr, int(port_hex, 16)))
    return found


def changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> np.ndarray:
    """Mask of pixels whose RGB differs by more than ``tol`` (of 255) in some channel."""
    assert a.shape == b.shape, (a.shape, b.shape)
    return np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=-1) > tol


def fake_result(nq: int, n: int = 50, dt: float = 0.02, meta=None):
    """A smooth motion (t, q, q_d) of ``n`` samples for a robot of ``nq`` coordinates."""
    from types import SimpleNamespace

    t = np.arange(n) * dt
    q = 0.3 * np.sin(np.outer(t, np.arange(1, nq + 1)))
    return SimpleNamespace(t=t, q=q, qd=q + 0.05, meta=meta or {})


@pytest.fixture(scope="session")
def probe():
    """The helpers above, for the test modules (conftest is not importable under importlib mode)."""
    from types import SimpleNamespace

    return SimpleNamespace(
        alive=alive,
        servers=meshcat_servers_of_this_process,
        servers_of=meshcat_servers_of,
        listening=listening_addresses,
        changed=changed,
        fake_result=fake_result,
    )
