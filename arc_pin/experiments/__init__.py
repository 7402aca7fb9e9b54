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
    "sec-8.3": "sec_8_3",
}


#: former name -> current name; asking for a former name is an error that names the current one
RENAMED: dict[str, tuple[str, str]] = {
    "fig-8.3": (
        "sec-8.3",
        "it is the §8.3 demonstration; the dissertation's Fig. 8.3 is a §8.1 force error, drawn by fig-8.1",
    ),
}


def names() -> list[str]:
    """The registered experiment names."""
    return list(REGISTRY)


def get(name: str) -> ModuleType:
    """The module of experiment ``name``.

    Raises:
        UnknownExperimentError: ``name`` is not registered (the message lists the valid names) or is a
            former name (the message gives the current one, :data:`RENAMED`).
    """
    if name in RENAMED:
        new, why = RENAMED[name]
        raise UnknownExperimentError(f"experiment {name!r} is now called {new!r} ({why})")
    try:
        mod = REGISTRY[name]
    except KeyError:
        raise UnknownExperimentError(
            f"unknown experiment {name!r}; expected one of: {', '.join(names())}"
        ) from None
    return importlib.import_module(f"{__name__}.{mod}")
