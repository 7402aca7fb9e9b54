"""Atomic result files: ``.npz`` arrays plus JSON metadata, never pickle.

Writes go to a temporary file in the destination folder and are moved into place with
:func:`os.replace`, so a reader never sees a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arc_pin.errors import ResultFileError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is moved onto ``path`` atomically.

    The temporary file gets the permissions of a normally created file (0666 & ~umask), and it is
    removed if the body raises. Every file arc_pin writes (results, JSON, figures, HTML) goes
    through here, so a reader never sees a half-written file.

    Args:
        path: the destination.
        suffix: suffix of the temporary file (default: the destination's), for writers that pick
            the format from the name (matplotlib).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=suffix if suffix is not None else path.suffix, dir=path.parent
    )
    os.close(fd)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _atomic_write_bytes(path: Path, write) -> Path:
    with atomic_path(path, ".tmp") as tmp:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)


def _to_jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None if np.isnan(obj) else (1e308 if obj > 0 else -1e308)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | os.PathLike, data: Any) -> Path:
    """Write ``data`` as indented JSON atomically (NumPy values converted, NaN -> null)."""
    text = json.dumps(_to_jsonable(data), indent=2, sort_keys=False) + "\n"
    return _atomic_write_bytes(Path(path), lambda f: f.write(text.encode()))


def write_npz(path: str | os.PathLike, arrays: Mapping[str, np.ndarray]) -> Path:
    """Write arrays to a compressed ``.npz`` atomically; object arrays are refused (no pickle)."""
    clean = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype == object:
            raise ResultFileError(
                f"array {k!r} has dtype object; expected numeric arrays (arc_pin never pickles)"
            )
        clean[k] = a
    return _atomic_write_bytes(Path(path), lambda f: np.savez_compressed(f, **clean))


def read_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a ``.npz`` written by :func:`write_npz` with ``allow_pickle=False``."""
    with np.load(Path(path), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}
