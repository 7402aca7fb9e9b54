"""Every notebook of ``notebooks/`` runs top to bottom on a fresh kernel (short horizon) without error.

The notebooks are committed without outputs; here they are executed with nbclient (kernel
``python3``, ``ARC_PIN_QUICK=1``) and any cell error fails the test. Afterwards no Meshcat server
started by the notebook's kernel may still run (the notebooks close their viewers).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 300


def _viz_servers_of(parent_pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            args = [a.decode(errors="replace") for a in (d / "cmdline").read_bytes().split(b"\0")]
            state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if (
            "arc_pin.viz" in args
            and "--parent-pid" in args
            and state != "Z"
            and args[args.index("--parent-pid") + 1] == str(parent_pid)
        ):
            out.append(int(d.name))
    return out


def test_there_are_notebooks():
    names = {p.name for p in NOTEBOOKS}
    assert {
        "01_first_order_arc.ipynb",
        "02_siso_backstepping.ipynb",
        "04_scara_table_7_1.ipynb",
        "05_your_own_arm.ipynb",
        "06_force_control.ipynb",
    } <= names, names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_top_to_bottom(path, tmp_path, monkeypatch):
    book = nbformat.read(path, as_version=4)
    # committed without outputs
    assert all(
        not c.get("outputs") and c.get("execution_count") is None for c in book.cells if c.cell_type == "code"
    ), f"{path.name} has outputs; strip them"
    monkeypatch.setenv("ARC_PIN_QUICK", "1")
    client = nbclient.NotebookClient(
        book, timeout=CELL_TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    with client.setup_kernel(env=dict(os.environ)):
        kernel_pid = client.km.provisioner.pid
        for i, cell in enumerate(book.cells):
            client.execute_cell(cell, i)  # raises CellExecutionError with the traceback
        assert _viz_servers_of(kernel_pid) == [], f"{path.name} left a Meshcat server running"


def test_committed_notebooks_match_their_generator():
    """notebooks/_build.py is the source of the notebooks: the committed cells equal its output."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_nb_build", NOTEBOOKS[0].parent / "_build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    for name, cells in build.NOTEBOOKS.items():
        path = NOTEBOOKS[0].parent / name
        assert path.is_file(), f"{name} is not committed; run python notebooks/_build.py"
        committed = [(c.cell_type, c.source) for c in nbformat.read(path, as_version=4).cells]
        generated = [(c.cell_type, c.source) for c in build.nb(cells).cells]
        assert committed == generated, f"{name} differs from notebooks/_build.py; rebuild it"
