"""Parameter sweeps: analyses over a grid of gear pairs, in process or on a Dask cluster,
written chunk by chunk to a resumable Zarr store.

The grid is split into blocks (hyper-rectangles of about ``chunk_size`` points). Each
block is computed as one batch (the compiled engines use every core inside a batch)
and, when a ``store`` is given, written to the Zarr store as soon as it is finished;
a block's "done" flag is set only after its data are written. Starting the same sweep
again on the same store skips the finished blocks, so an interrupted sweep loses
nothing and recomputes nothing already done. The in-process and Dask backends use the
same blocks and the same batch computation, so they give identical numbers.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .. import analyses as _analyses
from .. import datasets
from .._model.pair import GearPair
from ..errors import ParameterError, check_int, check_memory
from ..status import Status
from .grid import Grid

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["sweep", "open_sweep"]

_DONE_GROUP = "_geardyn"
_DONE_ARRAY = "block_done"
_NOT_COMPUTED = datasets.MISSING
_STATUS_NAMES = datasets.STATUS_NAMES
#: statuses from best to worst (the combined status of a point is its worst)
_STATUS_RANK = {
    s.value: i
    for i, s in enumerate(
        (Status.OK, Status.UNSTABLE, Status.NOT_CONVERGED, Status.DIVERGED, Status.FAILED)
    )
}


def sweep(
    pair: GearPair,
    analyses: Sequence[str | _analyses.Analysis] = ("floquet",),
    *,
    store: str | Path | None = None,
    scheduler: Any = None,
    chunk_size: int = 256,
    progress: bool = True,
    overwrite: bool = False,
    axes: Mapping[str, ArrayLike] | None = None,
    **axis_values: ArrayLike,
) -> xr.Dataset:
    """Evaluate analyses over a grid of pairs.

    Parameters
    ----------
    pair : GearPair
        Base pair: every field not swept keeps its value.
    analyses : sequence of str or Analysis
        Analyses per point, by name (see :mod:`geardyn.analyses`) or as configured
        instances, e.g. ``["floquet", geardyn.analyses.NLTV(cycles=300)]``.
    store : path, optional
        Zarr store to write each finished block to. If it already holds blocks of the
        same sweep (same pair, axes, analyses and settings), only missing blocks are
        computed. Without a store, results are kept in memory only.
    scheduler : None, "local", int, str or distributed.Client
        ``None``: in process. ``"local"`` or an integer n: a ``dask.distributed``
        LocalCluster with 2 (or n) single-threaded worker processes, started and
        closed for this call. ``"tcp://host:port"``: an existing Dask scheduler.
        A ``distributed.Client``: use it.
    chunk_size : int
        Target number of points per block (>= 1).
    progress : bool
        Show a progress bar with ETA (tqdm).
    overwrite : bool
        Discard an existing store of a different sweep instead of refusing.
    axes, **axis_values : 1-D arrays
        Sweep axes by name, e.g. ``contact_ratio=np.linspace(1.1, 1.9, 100)``,
        ``speed_rpm=...``, ``mesh_freq_hz=...``, ``damping_ratio=...``, ``mu0=...``
        (see :mod:`geardyn.grid`). The first axis varies slowest.

    Returns
    -------
    xarray.Dataset
        One dimension per axis (with units), the analyses' variables, a ``status`` per
        point (the worst of the analyses' statuses) and provenance attributes
        (geardyn version, the pair, the analyses' settings).
    """
    all_axes = dict(axes or {})
    for k, v in axis_values.items():
        if k in all_axes:
            raise ParameterError(f"sweep axis {k!r}", v, "given once (axes= or keyword)")
        all_axes[k] = v
    chunk_size = check_int("sweep(chunk_size)", chunk_size, lo=1)
    if isinstance(analyses, str | _analyses.Analysis):
        analyses = [analyses]
    objs = [_analyses.by_name(a) for a in analyses]
    if not objs:
        raise ParameterError("sweep(analyses)", analyses, "at least one analysis")
    names = [a.name for a in objs]
    if len(set(names)) != len(names):
        raise ParameterError("sweep(analyses)", names, "each analysis at most once")
    _check_size(all_axes, objs)  # before the axes' values are validated one by one
    grid = Grid(pair, all_axes)
    layout = _Layout(grid, objs, chunk_size)
    client, close = _client(scheduler)
    try:
        if store is None:
            return _run_memory(layout, client, progress)
        return _run_store(layout, Path(store), client, progress, overwrite)
    finally:
        close()


def _check_size(axes: Mapping[str, ArrayLike], objs: list[_analyses.Analysis]) -> None:
    """Refuse a grid whose dataset (held in memory when returned) cannot fit in memory."""
    per_point = 1 + 8 * len(_analyses.DERIVED)  # the status and derived variables
    for a in objs:
        for v in a.variables().values():
            size = 1 if v.dtype in ("status", "code") else 8
            per_point += size * math.prod(len(x) for _, x in v.extra_dims)
    shape = {k: int(np.size(v)) for k, v in axes.items()}
    check_memory("sweep axes", shape, float(per_point) * math.prod(shape.values()),
                 "the returned dataset is held in memory: sweep fewer points, "
                 "or split the grid into several sweeps")  # fmt: skip


def open_sweep(store: str | Path) -> xr.Dataset:
    """Open a sweep store (finished or partial) with categorical variables decoded.

    Points of blocks not finished yet have NaN values and status ``"pending"``.
    """
    import zarr

    path = Path(store)
    if not path.exists():
        raise ParameterError("open_sweep(store)", str(store), "an existing sweep store")
    import xarray as xr  # deferred: importing xarray costs ~0.4 s

    ds = xr.open_zarr(path, consolidated=False, mask_and_scale=False).load()
    done = np.asarray(zarr.open_group(str(path), mode="r")[_DONE_GROUP][_DONE_ARRAY][...])
    dims = json.loads(ds.attrs["sweep_axes"])
    block = json.loads(ds.attrs["block_shape"])
    mask = done.astype(bool)
    for axis, c in enumerate(block):
        mask = np.repeat(mask, c, axis=axis)
    mask = mask[tuple(slice(0, ds.sizes[d]) for d in dims)]
    ds.attrs["completed_points"] = int(mask.sum())
    ds.attrs.setdefault(_FAILURES, "{}")
    for name, var in ds.data_vars.items():
        m = xr.DataArray(mask, dims=dims)
        fill = _NOT_COMPUTED if datasets.is_categorical(var.attrs) else np.nan
        ds[name] = var.where(m, fill).astype(var.dtype)
    return _decode(ds)


# ---------------------------------------------------------------------------
# layout: variables, blocks, template
# ---------------------------------------------------------------------------


class _Layout:
    def __init__(self, grid: Grid, objs: list[_analyses.Analysis], chunk_size: int) -> None:
        self.grid = grid
        self.analyses = objs
        self.variables: dict[str, _analyses.Variable] = {}
        for a in objs:
            for name, var in a.variables().items():
                if name in self.variables or name in grid.dims or name == "status":
                    raise ParameterError(
                        "sweep(analyses)", a.name, f"unique variable names ({name!r})"
                    )
                self.variables[name] = var
        self.derived = _analyses.derived_for(self.variables)
        for d in self.derived:
            self.variables.update(d.variables())
        self.variables["status"] = _analyses.Variable(
            dtype="status", description="worst status of the analyses at this point"
        )
        self.chunks = _chunk_shape(grid.shape, chunk_size)
        self.nblocks = tuple(math.ceil(n / c) for n, c in zip(grid.shape, self.chunks, strict=True))

    def blocks(self) -> list[tuple[int, ...]]:
        return list(itertools.product(*[range(n) for n in self.nblocks]))

    def region(self, bidx: tuple[int, ...]) -> tuple[slice, ...]:
        return tuple(
            slice(i * c, min((i + 1) * c, n))
            for i, c, n in zip(bidx, self.chunks, self.grid.shape, strict=True)
        )

    def categories(self, var: _analyses.Variable) -> tuple[str, ...]:
        return _STATUS_NAMES if var.dtype == "status" else var.categories

    def spec(self) -> dict[str, Any]:
        from .._version import __version__

        return {
            "geardyn_version": __version__,
            "pair": self.grid.base.to_dict(),
            "axes": {a.name: a.values.tolist() for a in self.grid.axes},
            "analyses": [_jsonable(a.settings()) for a in self.analyses],
            "chunks": list(self.chunks),
        }

    def spec_hash(self) -> str:
        text = json.dumps(self.spec(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def template(self, lazy: bool) -> xr.Dataset:
        """The dataset with every value "not computed" (lazy: dask arrays, for stores)."""
        import dask.array as da
        import xarray as xr

        grid = self.grid
        coords: dict[str, Any] = {
            a.name: (a.name, a.values, {"units": a.units, "long_name": f"{a.target}.{a.field}"})
            for a in grid.axes
        }
        data = {}
        for name, var in self.variables.items():
            dims = grid.dims + tuple(d for d, _ in var.extra_dims)
            shape = grid.shape + tuple(len(v) for _, v in var.extra_dims)
            chunks = self.chunks + tuple(len(v) for _, v in var.extra_dims)
            for d, v in var.extra_dims:
                coords[d] = (d, np.asarray(v), {"units": "1", "long_name": d.replace("_", " ")})
            attrs = {"units": var.units, "long_name": var.description}
            if var.dtype in ("status", "code"):
                attrs.update(datasets.code_attrs(self.categories(var)))
                fill, dtype = _NOT_COMPUTED, np.int8
            else:
                fill, dtype = np.nan, np.float64
            arr = (
                da.full(shape, fill, dtype=dtype, chunks=chunks)
                if lazy
                else np.full(shape, fill, dtype=dtype)
            )
            data[name] = (dims, arr, attrs)
        spec = self.spec()
        attrs = {
            **datasets.global_attrs("geardyn parameter sweep", "geardyn.sweep"),
            "pair": json.dumps(spec["pair"], sort_keys=True),
            "analyses": json.dumps(spec["analyses"], sort_keys=True),
            "sweep_axes": json.dumps(list(grid.dims)),
            "block_shape": json.dumps(list(self.chunks)),
            "spec_hash": self.spec_hash(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)


def _chunk_shape(shape: tuple[int, ...], target: int) -> tuple[int, ...]:
    """Blocks spanning the fastest axes first, about ``target`` points each."""
    chunks = [1] * len(shape)
    left = target
    for i in reversed(range(len(shape))):
        chunks[i] = max(1, min(shape[i], left))
        left = max(1, left // chunks[i])
    return tuple(chunks)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float | int | str | bool) or obj is None:
        return obj
    if isinstance(obj, np.generic):
        return obj.item()
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    return repr(obj)


# ---------------------------------------------------------------------------
# computing one block (runs in process or on a Dask worker)
# ---------------------------------------------------------------------------


def compute_block(
    grid: Grid,
    objs: Sequence[_analyses.Analysis],
    region: tuple[slice, ...],
    threads: int | None = None,
) -> dict[str, Any]:
    """Evaluate every analysis on one block; arrays of the block's shape (+ extra dims), and
    under :data:`geardyn.analyses.MESSAGE` the first failure message of the block ("" if
    no point failed)."""
    if threads is not None:
        _limit_threads(threads)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1, user_api="blas"):  # small matrices: BLAS threads only spin
        return _compute_block(grid, objs, region)


def _compute_block(
    grid: Grid, objs: Sequence[_analyses.Analysis], region: tuple[slice, ...]
) -> dict[str, Any]:
    shape = tuple(len(range(*s.indices(n))) for s, n in zip(region, grid.shape, strict=True))
    n = int(np.prod(shape))
    pairs: list[GearPair | None] = []
    build_error: list[str] = []
    ranges = [range(*s.indices(m)) for s, m in zip(region, grid.shape, strict=True)]
    for idx in itertools.product(*ranges):
        try:
            pairs.append(grid.pair(idx))
        except ParameterError as exc:  # a combination invalid although each axis value is valid
            pairs.append(None)
            build_error.append(str(exc))
    valid = [i for i, p in enumerate(pairs) if p is not None]
    out: dict[str, Any] = {}
    statuses = []
    messages = list(build_error)
    for a in objs:
        res = _guarded(a, [pairs[i] for i in valid]) if valid else {}
        messages += [f"{a.name}: {m}" for m in res.get(_analyses.MESSAGE, ()) if m]
        for name, var in a.variables().items():
            extra = tuple(len(v) for _, v in var.extra_dims)
            if var.dtype in ("status", "code"):
                full = np.full(
                    (n,) + extra, "failed" if var.dtype == "status" else "", dtype=object
                )
            else:
                full = np.full((n,) + extra, np.nan)
            if valid:
                full[valid] = np.asarray(res[name])
            out[name] = full.reshape(shape + extra)
            if var.dtype == "status":
                statuses.append(out[name])
    for d in _analyses.derived_for(out):
        out.update(d.derive(out))
    names = list(_STATUS_RANK)  # ordered from best to worst
    rank = np.zeros(n, dtype=np.int64)
    for st in statuses:
        rank = np.maximum(rank, [_STATUS_RANK.get(v, len(names) - 1) for v in st.ravel()])
    rank[[i for i in range(n) if pairs[i] is None]] = _STATUS_RANK["failed"]
    out["status"] = np.asarray(names, dtype=object)[rank].reshape(shape)
    out[_analyses.MESSAGE] = messages[0] if messages else ""
    return out


def _guarded(a: _analyses.Analysis, pairs: list[GearPair]) -> dict[str, np.ndarray]:
    """Run an analysis on a batch; if it raises, run the points one by one so that only
    the points that raise are marked "failed" (never a crash of the whole sweep)."""
    try:
        return a.compute(pairs)
    except Exception:  # noqa: BLE001 - isolate the failing points below
        pass
    variables = a.variables()
    rows: dict[str, list] = {name: [] for name in variables}
    messages = []
    for p in pairs:
        try:
            one = a.compute([p])
            for name in variables:
                rows[name].append(np.asarray(one[name])[0])
            messages.append(str(np.asarray(one.get(_analyses.MESSAGE, [""]))[0]))
        except Exception as exc:  # noqa: BLE001 - the point's status says it failed
            messages.append(f"{type(exc).__name__}: {exc}")
            for name, var in variables.items():
                extra = tuple(len(v) for _, v in var.extra_dims)
                if var.dtype == "status":
                    rows[name].append("failed")
                elif var.dtype == "code":
                    rows[name].append("failed" if "failed" in var.categories else "")
                else:
                    rows[name].append(np.full(extra, np.nan) if extra else np.nan)
    out = {
        name: np.asarray(v, dtype=object if variables[name].dtype in ("status", "code") else float)
        for name, v in rows.items()
    }
    out[_analyses.MESSAGE] = np.asarray(messages, dtype=object)
    return out


def _limit_threads(threads: int) -> None:
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except ImportError:  # pragma: no cover
        pass


def _encode(layout: _Layout, block: dict[str, Any]) -> dict[str, Any]:
    enc = {_analyses.MESSAGE: str(block.get(_analyses.MESSAGE, ""))}
    for name, arr in block.items():
        if name == _analyses.MESSAGE:
            continue
        var = layout.variables[name]
        if var.dtype in ("status", "code"):
            enc[name], _ = datasets.encode(arr, layout.categories(var))
        else:
            enc[name] = np.asarray(arr, dtype=np.float64)
    return enc


def _decode(ds: xr.Dataset) -> xr.Dataset:
    return datasets.decode_dataset(ds, missing="pending")


# ---------------------------------------------------------------------------
# backends
# ---------------------------------------------------------------------------


def _client(scheduler: Any):
    if scheduler is None:
        return None, lambda: None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover
        raise ParameterError(
            "sweep(scheduler)", scheduler, "None (dask.distributed missing)"
        ) from None
    if isinstance(scheduler, Client):
        return scheduler, lambda: None
    if scheduler == "local" or (isinstance(scheduler, int) and not isinstance(scheduler, bool)):
        n = 2 if scheduler == "local" else check_int("sweep(scheduler)", scheduler, lo=1)
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)

        def close():
            client.close()
            cluster.close()

        return client, close
    if isinstance(scheduler, str) and scheduler.startswith(("tcp://", "tls://", "inproc://")):
        client = Client(scheduler)
        return client, client.close
    raise ParameterError(
        "sweep(scheduler)",
        scheduler,
        "None, 'local', a number of workers, a scheduler address 'tcp://...', or a Client",
    )


def _execute(layout: _Layout, todo: list[tuple[int, ...]], client, progress: bool):
    """Yield (block index, encoded results) as blocks finish."""
    bar = _progress_bar(layout, todo, progress)
    try:
        if client is None:
            yield from _in_process(layout, todo, bar)
        else:
            from dask.distributed import as_completed

            # hash=False: a key of its own for every sweep. With the default content hash,
            # a second sweep of the same grid scatters the key the first one is releasing,
            # and the scheduler then drops it ("lost dependencies"; the same workaround is
            # discussed in stumpy-dev/stumpy#617)
            grid_f = client.scatter(layout.grid, broadcast=True, hash=False)
            futures = {
                client.submit(
                    compute_block, grid_f, layout.analyses, layout.region(b), 1, pure=False
                ): b
                for b in todo
            }
            for fut in as_completed(futures):
                b = futures[fut]
                res = fut.result()
                _advance(bar, layout, b)
                yield b, _encode(layout, res)
    finally:
        if bar is not None:
            bar.close()


def _in_process(layout: _Layout, todo: list[tuple[int, ...]], bar):
    """Blocks in this process. The first runs alone (it compiles or loads the kernels);
    then two blocks are in flight at a time, so that one block's Python work (building
    pairs, packing) overlaps the other's compiled kernel, which releases the GIL. Each
    block is computed exactly as alone, so the numbers do not change."""
    from concurrent.futures import ThreadPoolExecutor

    def one(b):
        return b, compute_block(layout.grid, layout.analyses, layout.region(b))

    queue = list(todo)
    if queue:
        b, res = one(queue.pop(0))
        _advance(bar, layout, b)
        yield b, _encode(layout, res)
    if not queue:
        return
    from .._engine.run import threadsafe_parallel

    if not threadsafe_parallel():
        for b0 in queue:
            b, res = one(b0)
            _advance(bar, layout, b)
            yield b, _encode(layout, res)
        return
    with ThreadPoolExecutor(max_workers=2, thread_name_prefix="geardyn-block") as pool:
        for b, res in pool.map(one, queue):
            _advance(bar, layout, b)
            yield b, _encode(layout, res)


def _progress_bar(layout: _Layout, todo: Iterable, progress: bool):
    if not progress:
        return None
    from tqdm.auto import tqdm

    total = sum(_block_points(layout, b) for b in todo)
    return tqdm(total=total, unit="pt", desc="sweep", smoothing=0.1)


def _block_points(layout: _Layout, b: tuple[int, ...]) -> int:
    return int(np.prod([s.stop - s.start for s in layout.region(b)]))


def _advance(bar, layout: _Layout, b: tuple[int, ...]) -> None:
    if bar is not None:
        bar.update(_block_points(layout, b))


def _run_memory(layout: _Layout, client, progress: bool) -> xr.Dataset:
    ds = layout.template(lazy=False)
    failures = {}
    for b, res in _execute(layout, layout.blocks(), client, progress):
        region = layout.region(b)
        if msg := res.pop(_analyses.MESSAGE):
            failures[_block_key(b)] = msg
        for name, arr in res.items():
            ds[name].values[region] = arr
    ds.attrs["completed_points"] = layout.grid.size
    ds.attrs[_FAILURES] = json.dumps(failures, sort_keys=True)
    return _decode(ds)


#: dataset attribute: the first failure message of each block that had one, as JSON
#: ``{"i,j": message}`` (block indices along the sweep axes)
_FAILURES = "block_failures"


def _block_key(b: tuple[int, ...]) -> str:
    return ",".join(str(i) for i in b)


def _zarr_encoding(ds: xr.Dataset) -> dict[str, dict[str, Any]]:
    """Zarr format 3 keeps the CF ``_FillValue`` apart from the array's own fill value:
    set the latter to MISSING too, so that blocks not written yet read as not computed."""
    import zarr

    if int(zarr.__version__.split(".")[0]) < 3:  # pragma: no cover - format 2: _FillValue is it
        return {}
    return {
        name: {"fill_value": np.int8(_NOT_COMPUTED)}
        for name, var in ds.data_vars.items()
        if datasets.is_categorical(var.attrs)
    }


def _run_store(layout: _Layout, path: Path, client, progress: bool, overwrite: bool):
    import zarr

    spec_hash = layout.spec_hash()
    if path.exists():
        try:
            existing = zarr.open_group(str(path), mode="r")
            old_hash = existing.attrs.get("spec_hash")
        except Exception:  # noqa: BLE001 - anything unreadable is not our store
            old_hash = None
        if old_hash != spec_hash:
            if not overwrite:
                raise ParameterError(
                    "sweep(store)",
                    str(path),
                    "a new path, or a store of this same sweep (to resume)",
                    "it holds a different sweep; pass overwrite=True to replace it",
                )
            import shutil

            shutil.rmtree(path)
    if not path.exists():
        template = layout.template(lazy=True)
        template.to_zarr(path, mode="w", compute=False, consolidated=False,
                         encoding=_zarr_encoding(template))  # fmt: skip
        root = zarr.open_group(str(path), mode="a")
        grp = root.require_group(_DONE_GROUP)
        grp.create_array(
            _DONE_ARRAY,
            shape=layout.nblocks,
            chunks=(1,) * len(layout.nblocks),
            dtype="int8",
            fill_value=0,
        )
    root = zarr.open_group(str(path), mode="a")
    done_arr = root[_DONE_GROUP][_DONE_ARRAY]
    done = np.asarray(done_arr[...]).astype(bool)
    todo = [b for b in layout.blocks() if not done[b]]
    failures = json.loads(root.attrs.get(_FAILURES, "{}"))
    for b, res in _execute(layout, todo, client, progress):
        region = layout.region(b)
        if msg := res.pop(_analyses.MESSAGE):
            failures[_block_key(b)] = msg
            root.attrs[_FAILURES] = json.dumps(failures, sort_keys=True)
        for name, arr in res.items():
            var = layout.variables[name]
            sel = region + (slice(None),) * len(var.extra_dims)
            root[name][sel] = arr
        done_arr[b] = 1  # only after the block's data are written
    return open_sweep(path)
