"""Atomic result files: ``.npz`` arrays plus JSON metadata, never pickle.

Writes go to a temporary file in the destination folder and are moved into place with
:func:`os.replace`, so a reader never sees a half-written file. :func:`publish_pair` publishes an
``.npz`` and its JSON record as one pair (a versioned archive and the record renamed last, under an
advisory lock); :func:`read_pair` / :func:`read_npz` check every header before decompressing
anything, with a bound on memory, and turn every failure into a :class:`ResultFileError`.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import tempfile
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib import format as npformat

from arc_pin.errors import ResultFileError

#: the array of a published ``.npz`` holding its pair token (see :func:`publish_pair`)
PAIR_KEY = "__pair__"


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
    clean: dict[str, Any] = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype == object:
            raise ResultFileError(
                f"array {k!r} has dtype object; expected numeric arrays (arc_pin never pickles)"
            )
        clean[k] = a
    return _atomic_write_bytes(Path(path), lambda f: np.savez_compressed(f, **clean))


# --- the validated, checked .npz reader -------------------------------------------------------------
#: default bound [bytes] on the decompressed arrays one ``.npz`` may hold (raise it with ``max_bytes``)
MAX_BYTES = 1 << 30


def npz_headers(path: str | os.PathLike) -> dict[str, tuple[np.dtype, tuple[int, ...]]]:
    """Declared dtype and shape of every array of a ``.npz``, read from the ``.npy`` headers only.

    Nothing but the few header bytes of each member is decompressed, so a small archive declaring a
    huge array costs nothing.

    Raises:
        ResultFileError: not a zip archive, a member that is not a ``.npy``, an object dtype (pickle),
            or a declared size that disagrees with the member's stored size.
    """
    path = Path(path)
    out: dict[str, tuple[np.dtype, tuple[int, ...]]] = {}
    try:
        with zipfile.ZipFile(path) as zf:
            for info in zf.infolist():
                name = info.filename
                if not name.endswith(".npy"):
                    raise ResultFileError(f"{path}: member {name!r} is not a .npy array; expected a .npz")
                with zf.open(info) as f:
                    version = npformat.read_magic(f)
                    read = (
                        npformat.read_array_header_1_0
                        if version == (1, 0)
                        else npformat.read_array_header_2_0
                    )
                    shape, _fortran, dtype = read(f)
                    header_len = f.tell() if f.seekable() else None
                if dtype.hasobject:
                    raise ResultFileError(
                        f"{path}: array {name[:-4]!r} has dtype object; expected numeric arrays (no pickle)"
                    )
                nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
                if header_len is not None and header_len + nbytes != info.file_size:
                    raise ResultFileError(
                        f"{path}: array {name[:-4]!r} declares {shape} {dtype} ({nbytes} bytes) but the "
                        f"archive stores {info.file_size - header_len} bytes"
                    )
                out[name[:-4]] = (dtype, tuple(int(s) for s in shape))
    except ResultFileError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, KeyError) as exc:
        raise ResultFileError(
            f"{path}: expected a .npz archive of .npy arrays, could not read it: {exc}"
        ) from None
    return out


def read_npz(
    path: str | os.PathLike,
    *,
    shapes: Mapping[str, Sequence[int]] | None = None,
    max_bytes: int = MAX_BYTES,
) -> dict[str, np.ndarray]:
    """Read a ``.npz`` (``allow_pickle=False``) after checking its headers.

    Args:
        path: the archive.
        shapes: expected ``name -> shape`` (checked against the headers before any data is read).
        max_bytes: bound on the total decompressed size [bytes] (:data:`MAX_BYTES` by default).

    Raises:
        ResultFileError: anything wrong with the file (see :func:`npz_headers`), a shape that differs
            from ``shapes``, a total size above ``max_bytes``, a corrupt deflate stream or CRC.
    """
    path = Path(path)
    heads = npz_headers(path)
    for k, shape in (shapes or {}).items():
        got = list(heads[k][1]) if k in heads else None
        if got != [int(s) for s in shape]:
            raise ResultFileError(f"{path}: array {k!r} has shape {got}, the side-car expects {list(shape)}")
    total = sum(int(np.prod(s, dtype=np.int64)) * d.itemsize for d, s in heads.values())
    if total > max_bytes:
        raise ResultFileError(
            f"{path}: its arrays declare {total / 2**20:.1f} MiB, above the bound of {max_bytes / 2**20:.1f} "
            "MiB (pass max_bytes= to read a larger file)"
        )
    try:
        with zipfile.ZipFile(path) as zf:
            return {k: npformat.read_array(zf.open(k + ".npy"), allow_pickle=False) for k in heads}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zlib.error, KeyError) as exc:
        raise ResultFileError(
            f"{path}: expected a .npz archive of .npy arrays, could not read it: {exc}"
        ) from None


# --- pairs published atomically ---------------------------------------------------------------------
def json_text(data: Any, what: str = "data") -> str:
    """``data`` as indented JSON (NumPy values converted, NaN -> null), or a :class:`ResultFileError`.

    Checking this before a file is touched is what keeps a failed save from destroying the last one.
    """
    try:
        return json.dumps(_to_jsonable(data), indent=2, allow_nan=False) + "\n"
    except (TypeError, ValueError) as exc:
        raise ResultFileError(
            f"{what} is not JSON-serializable ({exc}); expected str/number/list/dict"
        ) from None


@contextlib.contextmanager
def locked(path: str | os.PathLike) -> Iterator[None]:
    """Hold an advisory exclusive lock (``fcntl.flock``) on ``.<name>.lock`` beside ``path``.

    Writers of one name serialise through it; readers need none (publication is atomic).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path.with_name(f".{path.name}.lock"), os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_new(path: Path, data: bytes | Callable[[Any], Any]) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666 & ~_umask())
    with os.fdopen(fd, "wb") as f:
        f.write(data) if isinstance(data, bytes) else data(f)
        f.flush()
        os.fsync(f.fileno())


def pair_paths(base: str | os.PathLike) -> tuple[Path, Path]:
    """``(<base>.json, <base>.npz)`` of a pair; ``base`` may carry either suffix."""
    p = Path(base)
    b = p.with_suffix("") if p.suffix in (".npz", ".json") else p
    return b.with_name(b.name + ".json"), b.with_name(b.name + ".npz")


def publish_pair(base: str | os.PathLike, arrays: Mapping[str, np.ndarray], side: Mapping[str, Any]) -> Path:
    """Publish arrays and a JSON record as one pair, atomically: the old pair or the new one, never a mix.

    Layout: ``<base>.json`` is the commit record; it names the arrays' file ``<base>.<token>.npz`` and
    carries the ``token`` (also stored in the archive as ``__pair__``). Steps, under :func:`locked`:
    everything is validated (JSON-able record, numeric arrays) before the disk is touched; the new
    ``.npz`` and ``.json`` are written to temporaries and fsynced; the new ``.npz`` is renamed to its
    versioned name (the old pair is untouched); the ``.json`` is renamed onto ``<base>.json`` (the one
    atomic switch); then the previous archive and temporaries left by killed saves are removed.

    Args:
        base: the pair's name, with or without ``.npz``/``.json``.
        arrays: numeric arrays (``__pair__`` reserved).
        side: the JSON record (keys ``npz``, ``pair``, ``arrays`` reserved: written here).

    Returns:
        The path of ``<base>.json``.

    Raises:
        ResultFileError: an object array or a record that is not JSON-serializable (nothing written).
    """
    js, _legacy = pair_paths(base)
    name = js.name[: -len(".json")]
    clean: dict[str, Any] = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype.hasobject or a.dtype.kind not in "biufc":
            raise ResultFileError(
                f"array {k!r} has dtype {a.dtype}; expected a numeric array (arc_pin never pickles)"
            )
        clean[str(k)] = a
    token = os.urandom(8).hex()
    npz_name = f"{name}.{token}.npz"
    clean[PAIR_KEY] = np.array(int(token, 16) >> 1, dtype=np.int64)
    record = {
        **side,
        "npz": npz_name,
        "pair": int(clean[PAIR_KEY]),
        "arrays": {k: list(a.shape) for k, a in clean.items() if k != PAIR_KEY},
    }
    text = json_text(record, f"the record of {js}").encode()
    folder = js.parent
    with locked(js):
        tmp_npz, tmp_js = folder / f".{npz_name}.tmp", folder / f".{name}.{token}.json.tmp"
        try:
            _write_new(tmp_npz, lambda f: np.savez_compressed(f, **clean))
            _write_new(tmp_js, text)
            os.replace(tmp_npz, folder / npz_name)
            os.replace(tmp_js, js)  # the switch
        except BaseException:
            for t in (tmp_npz, tmp_js):
                with contextlib.suppress(FileNotFoundError):
                    t.unlink()
            raise
        _fsync_dir(folder)
        _clean_stale(folder, name, keep=npz_name)
    return js


def _clean_stale(folder: Path, name: str, keep: str) -> None:
    """Remove ``name``'s archives other than ``keep`` and its temporaries (caller holds the lock).

    One listing of ``folder``; the pattern is compiled only when a file other than ``keep``, the
    record ``name.json`` and its lock carries the name (rarely: a rewrite or a dead writer), so a
    sweep's store does not fill the ``re`` module's cache with one pattern per run.
    """
    own, prefixes = (keep, f"{name}.json", f".{name}.json.lock"), (name, f".{name}")
    with os.scandir(folder) as entries:
        others = [e.name for e in entries if e.name.startswith(prefixes) and e.name not in own]
    if not others:
        return
    pat = re.compile(
        rf"^(\.{re.escape(name)}\.[0-9a-f]{{16}}\.(npz|json)\.tmp|{re.escape(name)}(\.[0-9a-f]{{16}})?\.npz"
        rf"|\.{re.escape(name)}\.(npz|json)\.[^.]+\.tmp)$"
    )
    for other in others:
        if pat.match(other):
            with contextlib.suppress(FileNotFoundError):
                (folder / other).unlink()


def read_pair(base: str | os.PathLike, *, max_bytes: int = MAX_BYTES) -> tuple[dict[str, np.ndarray], dict]:
    """Read a pair written by :func:`publish_pair` (or an older ``<base>.npz`` + ``<base>.json``).

    Returns:
        ``(arrays, record)``: the arrays (without ``__pair__``) and the JSON record.

    Raises:
        ResultFileError: a missing file, a record that is not a JSON object of the expected types,
            a mismatched pair, or anything :func:`read_npz` refuses.
    """
    js, legacy = pair_paths(base)
    for _attempt in range(3):  # a save may retire the archive between our two reads: read again
        record = _read_record(js)
        npz = js.parent / record["npz"] if "npz" in record else legacy
        if npz.is_file():
            break
    else:
        raise ResultFileError(f"{js} names {npz.name}, which does not exist")
    arrays = read_npz(npz, shapes=record.get("arrays"), max_bytes=max_bytes)
    token = arrays.pop(PAIR_KEY, None)
    if token is None or token.shape != () or token.dtype.kind not in "iu" or int(token) != record.get("pair"):
        got = None if token is None else f"{token.dtype}{list(token.shape)}"
        raise ResultFileError(
            f"{npz} and {js} are not one pair (expected a scalar integer {PAIR_KEY} equal to the record's "
            f"'pair' {record.get('pair')!r}, got {got}; one of them was replaced or edited)"
        )
    return arrays, record


def _read_record(js: Path) -> dict:
    if not js.is_file():
        raise ResultFileError(f"result file {js} does not exist (expected {js.name} and its .npz)")
    try:
        record = json.loads(js.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultFileError(f"{js}: expected a JSON side-car, could not parse it: {exc}") from None
    if not isinstance(record, dict):
        raise ResultFileError(f"{js}: expected a JSON object, got {type(record).__name__}")
    npz = record.get("npz")
    if "npz" in record and (not isinstance(npz, str) or Path(npz).name != npz or not npz.endswith(".npz")):
        raise ResultFileError(f"{js}: 'npz' must name a .npz file in the same folder, got {npz!r}")
    if not isinstance(record.get("pair"), int):
        raise ResultFileError(f"{js}: 'pair' must be an integer token, got {record.get('pair')!r}")
    shapes = record.get("arrays", {})
    if not isinstance(shapes, dict) or not all(
        isinstance(s, list) and all(isinstance(n, int) and n >= 0 for n in s) for s in shapes.values()
    ):
        raise ResultFileError(
            f"{js}: 'arrays' must map names to shapes (lists of integers), got {shapes!r}"[:300]
        )
    return record
