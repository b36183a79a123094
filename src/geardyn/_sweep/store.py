"""Sweep stores on disk: what makes a folder a geardyn store, and how one is created,
locked, written durably and checked (private).

* **Marker.** A store is a Zarr (format 3) folder whose group ``_geardyn`` carries the
  attribute ``geardyn_store``; it is the first thing written. geardyn replaces
  (``overwrite=True``) only a folder that has it.
* **Atomic creation.** A new store is built in a hidden sibling folder
  ``.<name>.geardyn-new-<random>``, flushed to disk, then renamed into place; a store it
  replaces is first renamed to ``.<name>.geardyn-old-<random>`` and deleted afterwards. A
  kill at any instant leaves no store, a complete one, or the one that was there;
  leftover siblings are deleted by the next sweep on that path.
* **Checksums.** Every array is written with the crc32c codec, so a flipped or truncated
  chunk fails to read instead of giving wrong numbers.
* **Durability.** :func:`sync` flushes a block's chunk files and their folders before
  the block's "done" flag is set.
* **Lock.** :func:`locked` holds an exclusive lock (the file ``.<name>.geardyn-lock``
  beside the store) while a sweep writes it.
* **Code fingerprint.** :func:`code_fingerprint`: a hash of the source of the modules
  that compute the results, part of a store's spec hash.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError

#: the group holding geardyn's own data; its attribute :data:`MARKER` marks a store
GROUP = "_geardyn"
MARKER = "geardyn_store"
#: version of the store layout written by this code
FORMAT = 1
_NEW, _OLD, _LOCK = "geardyn-new-", "geardyn-old-", "geardyn-lock"
#: a leftover of an interrupted Zarr write (``<name>.<uuid hex>.partial``)
_PARTIAL = re.compile(r"\.[0-9a-f]{32}\.partial$")

#: test hook: called with the name of each step of creating and writing a store
_hook: Callable[[str], None] | None = None


def step(name: str) -> None:
    """Mark a step of store creation or of writing a block (a test may stop the process
    there)."""
    if _hook is not None:
        _hook(name)


def codecs() -> tuple[Any, ...]:
    """The bytes-to-bytes codecs of every array of a store: Zstandard, then a crc32c
    checksum of the compressed chunk."""
    from zarr.codecs import Crc32cCodec, ZstdCodec

    return (ZstdCodec(), Crc32cCodec())


# ---------------------------------------------------------------------------
# what a folder is
# ---------------------------------------------------------------------------


def marker(path: Path) -> dict[str, Any] | None:
    """The marker of the store at ``path``, or None if ``path`` is not a geardyn store."""
    try:
        meta = json.loads((path / GROUP / "zarr.json").read_text())
        mark = meta["attributes"][MARKER]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return mark if isinstance(mark, dict) else None


def is_legacy(path: Path) -> bool:
    """True for a store of an earlier geardyn (no marker): it can be read, not written."""
    try:
        meta = json.loads((path / "zarr.json").read_text())
        return "spec_hash" in meta["attributes"] and (path / GROUP / "block_done").is_dir()
    except (OSError, ValueError, KeyError, TypeError):
        return False


def write_marker(path: Path) -> None:
    """Create the group ``_geardyn`` with the marker: the first thing of a new store (its
    folder first, so that a folder killed at any point of its creation is recognised)."""
    from .._version import __version__

    (path / GROUP).mkdir()
    meta = {
        "zarr_format": 3,
        "node_type": "group",
        "attributes": {MARKER: {"format": FORMAT, "geardyn_version": __version__}},
    }
    (path / GROUP / "zarr.json").write_text(json.dumps(meta, indent=2))


def _siblings(path: Path, kind: str) -> list[Path]:
    prefix = f".{path.name}.{kind}"
    try:
        return sorted(p for p in path.parent.iterdir() if p.name.startswith(prefix))
    except OSError:
        return []


def _ours(tmp: Path) -> bool:
    """A sibling folder of a killed creation or replacement: empty (killed before the
    marker) or holding the ``_geardyn`` group (possibly half written)."""
    return (
        tmp.is_dir() and not tmp.is_symlink() and ((tmp / GROUP).is_dir() or not any(tmp.iterdir()))
    )


def clean_leftovers(path: Path) -> list[Path]:
    """Delete what killed creations of the store at ``path`` left: its hidden sibling
    folders that are geardyn's (anything else of that name is left alone), and
    interrupted Zarr writes inside the store. Call only while holding the lock."""
    removed = [p for p in _siblings(path, _NEW) + _siblings(path, _OLD) if _ours(p)]
    for p in removed:
        shutil.rmtree(p, ignore_errors=True)
    if marker(path) is not None:
        for p in path.rglob("*.partial"):
            if _PARTIAL.search(p.name) and p.is_file():
                p.unlink(missing_ok=True)
    return removed


# ---------------------------------------------------------------------------
# creation, lock, durability
# ---------------------------------------------------------------------------


def create(path: Path, build: Callable[[Path], None], *, replace: bool) -> None:
    """Build a store with ``build(folder)`` in a hidden sibling folder, flush it, and
    rename it to ``path``.

    ``replace``: ``path`` is a geardyn store (checked by the caller) to be replaced; it is
    renamed away first and deleted once the new store is in place. Otherwise ``path``
    does not exist or is an empty folder (which the rename replaces).
    """
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.{_NEW}", dir=path.parent))
    step("tmp_made")
    write_marker(tmp)
    step("marker_written")
    build(tmp)
    sync_tree(tmp)
    step("tree_synced")
    old = None
    if replace:
        old = tmp.with_name(tmp.name.replace(_NEW, _OLD, 1))
        os.rename(path, old)
        step("old_moved")
    os.rename(tmp, path)
    _fsync(path.parent)
    step("renamed")
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
        step("old_removed")


@contextlib.contextmanager
def locked(path: Path, timeout: float, field: str) -> Iterator[None]:
    """Hold the exclusive lock of the store at ``path``; wait at most ``timeout`` s for
    it, then raise :class:`ParameterError` naming the store."""
    import filelock

    lock_file = path.parent / f".{path.name}.{_LOCK}"
    lock = filelock.FileLock(str(lock_file), timeout=timeout)
    try:
        lock.acquire()
    except filelock.Timeout:
        raise ParameterError(
            field,
            str(path),
            "a store that no other process is writing",
            f"another process holds its lock {lock_file.name} (waited {timeout:g} s): let it "
            "finish, then run the sweep again to resume or read it, or choose another path",
        ) from None
    try:
        yield
    finally:
        lock.release()


def _fsync(path: Path) -> None:
    """Flush a file or a folder (its entries) to disk."""
    if os.name == "nt" and path.is_dir():  # pragma: no cover - folders cannot be opened
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def sync(files: Iterable[Path], root: Path) -> None:
    """Flush files and every folder from each file's up to ``root`` (entries of chunk
    folders created for them)."""
    folders: set[Path] = set()
    for f in files:
        _fsync(f)
        d = f.parent
        while d != root and root in d.parents:
            folders.add(d)
            d = d.parent
    for d in sorted(folders, key=lambda p: -len(p.parts)):
        _fsync(d)
    _fsync(root)


def sync_tree(root: Path) -> None:
    """Flush every file and folder under ``root``."""
    for folder, _, names in os.walk(root, topdown=False):
        for n in names:
            _fsync(Path(folder) / n)
        _fsync(Path(folder))


# ---------------------------------------------------------------------------
# reading back
# ---------------------------------------------------------------------------


def chunk_file(path: Path, name: str, arr: Any, coords: tuple[int, ...]) -> Path:
    """The file of one chunk of the array ``name`` of the store at ``path``."""
    return path / name / arr.metadata.encode_chunk_key(coords)


def read_blocks(
    path: Path, name: str, arr: Any, blocks: Iterable[tuple[int, ...]], check_files: bool
) -> tuple[np.ndarray, dict[tuple[int, ...], str]]:
    """Read an array whose chunks are the sweep's blocks (whole along extra dimensions).

    Returns the data and, for each of ``blocks`` that does not read back, why: its chunk
    file is missing (``check_files``: where every chunk is written) or fails its checksum
    or cannot be decoded. If some chunk cannot be read, the data hold the fill value
    outside the ``blocks`` that can.
    """
    blocks = list(blocks)
    bad: dict[tuple[int, ...], str] = {}
    nextra = arr.ndim - (len(blocks[0]) if blocks else arr.ndim)
    if check_files:
        for b in blocks:
            if not chunk_file(path, name, arr, b + (0,) * nextra).is_file():
                bad[b] = f"{name}: chunk file missing"
    try:
        return np.asarray(arr[...]), bad
    except Exception:  # noqa: BLE001 - find the chunks that do not decode below
        data = np.full(arr.shape, arr.fill_value, dtype=arr.dtype)
    for b in blocks:
        if b in bad:
            continue
        coords = b + (0,) * nextra
        region = tuple(slice(i * c, (i + 1) * c) for i, c in zip(coords, arr.chunks, strict=True))
        try:
            data[region] = arr.get_block_selection(coords)
        except Exception as exc:  # noqa: BLE001 - a damaged chunk, any codec error
            bad[b] = f"{name}: {type(exc).__name__}: {exc}"
    return data, bad


# ---------------------------------------------------------------------------
# code fingerprint
# ---------------------------------------------------------------------------

#: the modules whose source decides the numbers of a sweep (relative to the package)
_CODE = ("_engine", "_ltv", "_hb", "_model", "analyses.py", "models.py", "solvers.py",
         "friction.py", "stiffness.py", "status.py", "datasets.py", "_sweep/grid.py",
         "_sweep/run.py")  # fmt: skip
#: libraries whose version can change the numbers
_LIBRARIES = ("numpy", "scipy", "numba")


@functools.cache
def _package_fingerprint() -> str:
    return _source_hash(Path(__file__).resolve().parents[1])


def _source_hash(root: Path) -> str:
    """Hash of geardyn's version, the versions of :data:`_LIBRARIES` and the source files
    :data:`_CODE` of the package folder ``root``."""
    from importlib.metadata import PackageNotFoundError, version

    from .._version import __version__

    h = hashlib.sha256(f"geardyn {__version__}\n".encode())
    for lib in _LIBRARIES:
        try:
            h.update(f"{lib} {version(lib)}\n".encode())
        except PackageNotFoundError:  # pragma: no cover
            h.update(f"{lib} -\n".encode())
    for entry in _CODE:
        p = root / entry
        for f in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
            h.update(f.relative_to(root).as_posix().encode() + b"\n" + f.read_bytes())
    return h.hexdigest()


def code_fingerprint(analyses: Iterable[Any] = ()) -> str:
    """A hash of what computes a sweep's numbers: geardyn's version and the source of its
    kernels, models, solvers and analyses (read once per process), the versions of
    numpy, scipy and numba, and the source of every class of the given analyses defined
    outside geardyn (a user's own analysis)."""
    h = hashlib.sha256(_package_fingerprint().encode())
    for a in analyses:
        for cls in type(a).__mro__:
            if cls.__module__.split(".")[0] in ("geardyn", "builtins", "abc"):
                continue
            try:
                src = inspect.getsource(cls)
            except (OSError, TypeError):  # defined interactively: its name only
                src = f"{cls.__module__}.{cls.__qualname__}"
            h.update(src.encode())
    return h.hexdigest()[:16]
