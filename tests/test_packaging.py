"""The wheel holds every subpackage and data file the code imports or reads (a non-editable install works)."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_subpackage_is_listed_for_the_wheel():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "arc_pin").rglob("__init__.py")}
    assert found <= listed, (
        f"packages missing from pyproject's [tool.setuptools] packages: {sorted(found - listed)}"
    )
    data = config["package-data"]
    assert "*.json" in data["arc_pin.experiments"]  # the documented verdicts of reproduce --strict
