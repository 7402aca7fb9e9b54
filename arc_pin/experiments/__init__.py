"""Named reproductions of the dissertation's examples.

Each experiment is a module with ``NAME``, ``DESCRIPTION`` and
``reproduce(out_dir=None, *, quick=False, progress=True) -> Report``; the CLI, the notebooks and
the tests call the same function. The registry maps names to modules, imported lazily.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from arc_pin.errors import UnknownExperimentError

#: experiment name -> module (relative to this package)
REGISTRY: dict[str, str] = {
    "table-7.1": "table_7_1",
    "fig-3": "fig_3",
    "fig-6": "fig_6",
    "fig-8.1": "fig_8_1",
    "sec-8.2": "sec_8_2",
    "fig-8.3": "fig_8_3",
}


def names() -> list[str]:
    """The registered experiment names."""
    return list(REGISTRY)


def get(name: str) -> ModuleType:
    """The module of experiment ``name``; :class:`UnknownExperimentError` lists the valid names."""
    try:
        mod = REGISTRY[name]
    except KeyError:
        raise UnknownExperimentError(
            f"unknown experiment {name!r}; expected one of: {', '.join(names())}"
        ) from None
    return importlib.import_module(f"{__name__}.{mod}")
