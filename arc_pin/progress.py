"""The one way arc_pin reports progress: a tqdm bar on stderr, by default only when stderr is a terminal.

Every long run (``simulate``, ``reproduce``, ``bench``) calls :func:`bar` or :func:`track`. Their
``progress`` is ``True`` (always draw), ``False`` (never) or ``None`` (draw when stderr is attached to a
terminal), so logs, pipes, CI and notebooks run by a kernel get no control characters. The
experiments' ``reproduce(progress=True)`` passes ``None`` down: a bar on a terminal, nothing elsewhere.
Results never depend on it. A disabled :func:`bar` is ``None``, so a per-step loop pays one ``is None``
test and nothing else.

Example:
    >>> from arc_pin.progress import track
    >>> sum(k for k in track(range(4), "sum", progress=False))
    6
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import Any, TypeVar

from tqdm.auto import tqdm

T = TypeVar("T")

#: seconds between redraws (a bar must not cost time in the per-millisecond loops)
MIN_INTERVAL = 0.5


def enabled(progress: bool | None) -> bool:
    """Whether to draw: ``progress`` itself, or for ``None`` whether stderr is a terminal."""
    if progress is None:
        return bool(getattr(sys.stderr, "isatty", lambda: False)())
    return bool(progress)


def bar(
    total: int | None, desc: str, *, progress: bool | None = None, unit: str = "it", **options: Any
) -> tqdm | None:
    """A progress bar of ``total`` steps named ``desc`` on stderr, or ``None`` when not :func:`enabled`.

    Call ``update(n)`` on it and ``close()`` at the end. ``options`` go to :class:`tqdm.tqdm` (e.g.
    ``file``).
    """
    if not enabled(progress):
        return None
    options.setdefault("leave", False)
    options.setdefault("mininterval", MIN_INTERVAL)
    return tqdm(total=total, desc=desc, unit=unit, **options)


def track(
    items: Iterable[T],
    desc: str,
    *,
    progress: bool | None = None,
    total: int | None = None,
    unit: str = "it",
    **options: Any,
) -> Iterator[T]:
    """Iterate ``items`` with a :func:`bar` (``total`` defaults to ``len(items)`` when it has one)."""
    if total is None and hasattr(items, "__len__"):
        total = len(items)  # type: ignore[arg-type]
    b = bar(total, desc, progress=progress, unit=unit, **options)
    if b is None:
        yield from items
        return
    try:
        for item in items:
            yield item
            b.update(1)
    finally:
        b.close()
