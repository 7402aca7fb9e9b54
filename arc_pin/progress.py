"""The one way arc_pin reports progress: a tqdm bar on stderr, shown only when stderr is a terminal.

Every long run (``simulate``, the chapter-8 loops, ``reproduce``, ``bench``) takes ``progress: bool`` and
calls :func:`bar` or :func:`track`. ``progress=False`` never draws; ``progress=True`` draws when stderr is
attached to a terminal (tqdm's ``disable=None``), so logs, pipes, CI and notebooks run by a kernel get no
control characters and no interleaved lines. Results never depend on it.

Example:
    >>> from arc_pin.progress import track
    >>> total = sum(k for k in track(range(4), "sum", progress=False))
    >>> total
    6
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

from tqdm.auto import tqdm

T = TypeVar("T")

#: seconds between redraws (a bar must not cost time in the per-millisecond loops)
MIN_INTERVAL = 0.5


def bar(total: int | None, desc: str, *, progress: bool = True, unit: str = "it", **options: Any) -> tqdm:
    """A progress bar of ``total`` steps named ``desc``, drawn only if ``progress`` and stderr is a terminal.

    Call ``update(n)`` on it and ``close()`` at the end (or use it as a context manager); a disabled bar
    accepts the same calls and does nothing. ``options`` go to :class:`tqdm.tqdm`.
    """
    options.setdefault("leave", False)
    options.setdefault("mininterval", MIN_INTERVAL)
    return tqdm(total=total, desc=desc, unit=unit, disable=None if progress else True, **options)


def track(
    items: Iterable[T], desc: str, *, progress: bool = True, total: int | None = None, unit: str = "it"
) -> Iterator[T]:
    """Iterate ``items`` with a :func:`bar` (``total`` defaults to ``len(items)`` when it has one)."""
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    with bar(total, desc, progress=progress, unit=unit) as b:
        for item in items:
            yield item
            b.update(1)
