"""Classification at scale with Dask: the same Rust batch loop, one call per block, on any cluster.

Needs the ``dask`` extra (``pip install 'singid[dask]'``: ``dask[array]`` and ``distributed``).
Nothing here starts a cluster: the functions build lazy Dask graphs, and computing them runs on
whatever scheduler is active: the threads of this process by default, or a
``distributed.Client`` connected to a local or remote cluster.

Robots pickle by value (their description, not a pointer), so each task carries the robot to its
worker; every block is classified by one call of :meth:`singid.Robot.classify`, whose results
equal those of an in-process call bit for bit.

Examples
--------
>>> import numpy as np
>>> import singid, singid.dask
>>> robot = singid.Robot.catalog("planar3r")
>>> scan = singid.dask.grid_scan(robot, [0.0, np.linspace(-3, 3, 61), np.linspace(-3, 3, 61)])
>>> scan.size
3721
>>> round(sum(scan.class_fractions().values()), 12)
1.0
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

try:
    import dask.array as da
    from dask.base import compute, persist
except ImportError as err:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "singid.dask needs Dask: install the extra with `pip install 'singid[dask]'`"
    ) from err

from ._singid import CLASS_NAMES, InvalidParameterError, Robot, ShapeError

__all__ = [
    "DEFAULT_BLOCK_SIZE",
    "FIELDS",
    "LIMITS_FIELD",
    "SINGULAR_CLASSES",
    "GridScan",
    "classify",
    "grid_scan",
]

FIELDS = (
    "class",
    "sigma_min",
    "corank",
    "feasible_direction",
    "a_unit",
    "manipulability",
    "condition_number",
)
"""The per-configuration results, as :meth:`singid.Robot.classify` names them; with
``check_limits``, ``"within_limits"`` follows."""

LIMITS_FIELD = "within_limits"
"""The field ``check_limits`` adds: whether every joint of the row is within its limits."""

SINGULAR_CLASSES = ("fold", "two_sided", "degenerate", "higher_corank", "self_motion")
"""The classes of singular configurations (rank below the task's row count): the names of
:data:`singid.CLASS_NAMES` from code 2 on."""

DEFAULT_BLOCK_SIZE = 262_144
"""Configurations per block of :func:`grid_scan` (about 17 MB of results for a 6-row task)."""


def _record_dtype(rows: int, check_limits: bool) -> np.dtype[np.void]:
    """The structured dtype of one block of results for a task of ``rows`` rows."""
    fields: list[tuple[Any, ...]] = [
        ("class", np.uint8),
        ("sigma_min", np.float64),
        ("corank", np.uint8),
        ("feasible_direction", np.float64, (rows,)),
        ("a_unit", np.float64),
        ("manipulability", np.float64),
        ("condition_number", np.float64),
    ]
    if check_limits:
        fields.append((LIMITS_FIELD, np.bool_))
    return np.dtype(fields)


def _task_rows(robot: Robot, threshold: float | None, task: str | Sequence[int] | None) -> int:
    """Checks the options on the client (so that a bad one fails here, not on a worker) and
    returns the task's row count ``m``."""
    empty = robot.classify(np.empty((0, robot.dof)), threshold=threshold, task=task)
    return int(empty["feasible_direction"].shape[1])


def _classify_rows(
    q: npt.NDArray[np.float64],
    robot: Robot,
    dtype: np.dtype[np.void],
    threshold: float | None,
    task: str | Sequence[int] | None,
    threads: int,
) -> npt.NDArray[np.void]:
    """One Rust batch call on the rows of ``q``, packed into one structured array."""
    names = dtype.names or ()
    result = robot.classify(
        np.ascontiguousarray(q),
        threshold=threshold,
        threads=threads,
        task=task,
        check_limits=LIMITS_FIELD in names,
    )
    records = np.empty(q.shape[0], dtype=dtype)
    for name in names:
        records[name] = result[name]
    return records


def _fields(records: da.Array) -> dict[str, da.Array]:
    fields: dict[str, da.Array] = {name: records[name] for name in records.dtype.names}
    return fields


def _threads(threads: int | None) -> int:
    if threads is None:
        return 1
    if threads < 1:
        raise InvalidParameterError(f"invalid threads: {threads} is not a positive count")
    return threads


def _classify_records(
    robot: Robot,
    Q: da.Array | npt.ArrayLike,
    threshold: float | None,
    task: str | Sequence[int] | None,
    threads: int | None,
    check_limits: bool,
) -> da.Array:
    array: da.Array = da.asarray(Q)
    if array.ndim != 2 or array.shape[1] != robot.dof:
        raise ShapeError(f"Q has shape {array.shape}, expected (N, {robot.dof})")
    array = array.astype(np.float64).rechunk({1: -1})
    dtype = _record_dtype(_task_rows(robot, threshold, task), check_limits)
    # One task per block computes every field at once, into a structured array: the robot and
    # the options travel once per block, the Rust loop runs once per block, and the fields are
    # cheap views taken from it. (A map_blocks per field would ship the robot and classify five
    # times; dask.delayed per block plus da.from_delayed per field would do the same work as
    # this with more code and needs block sizes known in advance.)
    records: da.Array = da.map_blocks(
        _classify_rows,
        array,
        robot,
        dtype,
        threshold,
        task,
        _threads(threads),
        drop_axis=1,
        chunks=(array.chunks[0],),
        dtype=dtype,
        meta=np.empty(0, dtype=dtype),
    )
    return records


def classify(
    robot: Robot,
    Q: da.Array | npt.ArrayLike,
    threshold: float | None = None,
    task: str | Sequence[int] | None = None,
    threads: int | None = None,
    check_limits: bool = False,
) -> dict[str, da.Array]:
    """Classify every row of a Dask array of configurations, block by block.

    Parameters
    ----------
    robot : Robot
        The robot; it is pickled into the graph (by value) and rebuilt on the workers.
    Q : dask.array.Array or array_like, shape (N, n)
        Configurations, one per row. Column chunks are merged into one; row chunks are kept,
        and each becomes one call of :meth:`singid.Robot.classify`.
    threshold, task
        As :meth:`singid.Robot.classify` (default: the robot's own task).
    threads : int, optional
        Rust threads per block (default 1: Dask's worker threads and processes give the
        parallelism; raise it for workers that own several cores but run one task at a time).
    check_limits : bool
        Also check every row against the robot's joint limits (``"within_limits"``), as
        :meth:`singid.Robot.classify`.

    Returns
    -------
    dict of str to dask.array.Array
        Lazy arrays sharing one graph, chunked along the rows of ``Q``: ``"class"`` (uint8,
        index into :data:`singid.CLASS_NAMES`), ``"sigma_min"``, ``"corank"`` (uint8),
        ``"feasible_direction"`` ((N, m)), ``"a_unit"``, ``"manipulability"``,
        ``"condition_number"`` and, with ``check_limits``, ``"within_limits"`` (bool), as
        :meth:`singid.Robot.classify`.
        Compute them together (``dask.compute(*result.values())``) to classify once.

    Raises
    ------
    ShapeError
        If ``Q`` is not two-dimensional with ``n`` columns.
    InvalidParameterError
        For a bad ``threshold``, ``task`` or ``threads`` (checked here, before any work).
    NonFiniteError
        When computed, for a NaN or infinite entry of ``Q``.
    """
    return _fields(_classify_records(robot, Q, threshold, task, threads, check_limits))


def _grid_axes(robot: Robot, axes: Sequence[npt.ArrayLike | float]) -> tuple[np.ndarray, ...]:
    if len(axes) != robot.dof:
        raise ShapeError(f"axes has {len(axes)} entries, expected one per joint ({robot.dof})")
    out = []
    for j, axis in enumerate(axes):
        values = np.atleast_1d(np.asarray(axis, dtype=np.float64))
        if values.ndim != 1 or values.size == 0:
            raise ShapeError(
                f"axes[{j}] has shape {values.shape}, expected a scalar or (k,), k > 0"
            )
        if not np.all(np.isfinite(values)):
            raise InvalidParameterError(f"invalid axes[{j}]: it has a NaN or infinite entry")
        values.setflags(write=False)
        out.append(values)
    return tuple(out)


def _grid_configurations(
    axes: Sequence[np.ndarray], shape: tuple[int, ...], index: npt.NDArray[np.int64]
) -> npt.NDArray[np.float64]:
    """The configurations at flat grid indices ``index`` (C order), one per row."""
    coordinates = np.unravel_index(index, shape)
    return np.stack([axis[i] for axis, i in zip(axes, coordinates)], axis=1)


def _block_range(block_info: Mapping[Any, Any] | None, key: Any) -> tuple[int, int]:
    assert block_info is not None
    start, stop = block_info[key]["array-location"][0]
    return int(start), int(stop)


def _scan_block(
    robot: Robot,
    axes: tuple[np.ndarray, ...],
    shape: tuple[int, ...],
    dtype: np.dtype[np.void],
    threshold: float | None,
    task: str | Sequence[int] | None,
    threads: int,
    block_info: Mapping[Any, Any] | None = None,
) -> npt.NDArray[np.void]:
    """Builds the block's configurations from its index range, here on the worker, and
    classifies them."""
    start, stop = _block_range(block_info, None)
    q = _grid_configurations(axes, shape, np.arange(start, stop, dtype=np.int64))
    return _classify_rows(q, robot, dtype, threshold, task, threads)


def _singular_block(
    records: npt.NDArray[np.void],
    axes: tuple[np.ndarray, ...],
    shape: tuple[int, ...],
    codes: npt.NDArray[np.uint8],
    block_info: Mapping[Any, Any] | None = None,
) -> npt.NDArray[np.float64]:
    start, _ = _block_range(block_info, 0)
    index = start + np.flatnonzero(np.isin(records["class"], codes)).astype(np.int64)
    return _grid_configurations(axes, shape, index)


def _table_block(
    records: npt.NDArray[np.void],
    axes: tuple[np.ndarray, ...],
    shape: tuple[int, ...],
    dtype: np.dtype[np.void],
    block_info: Mapping[Any, Any] | None = None,
) -> npt.NDArray[np.void]:
    """The flat table rows of one block: configuration, then results, one column each."""
    start, stop = _block_range(block_info, 0)
    q = _grid_configurations(axes, shape, np.arange(start, stop, dtype=np.int64))
    table = np.empty(stop - start, dtype=dtype)
    names = dtype.names or ()
    joints = len(axes)
    for j in range(joints):
        table[names[j]] = q[:, j]
    directions = records["feasible_direction"]
    for name in names[joints:]:
        if name.startswith("feasible_direction_"):
            table[name] = directions[:, int(name.rsplit("_", 1)[1])]
        else:
            table[name] = records[name]
    return table


class GridScan:
    """The lazy classification of a grid of configurations (:func:`grid_scan`).

    Configurations are numbered in C order over :attr:`shape`: flat index ``i`` is the
    configuration ``[axes[j][k_j] for j]`` with ``(k_0, ..., k_{n-1}) = np.unravel_index(i,
    shape)``, the last joint varying fastest. Every per-configuration array is flat, in that
    order; ``np.reshape(a, scan.shape)`` (plus ``(m,)`` for ``feasible_direction``) gives the
    grid layout.

    Reductions (:meth:`class_fractions`, :meth:`sigma_histogram`,
    :meth:`singular_configurations`) run on the workers and bring only their small results
    back. Each one classifies the grid again unless the scan was :meth:`persist`-ed.
    """

    def __init__(
        self,
        robot: Robot,
        axes: tuple[np.ndarray, ...],
        records: da.Array,
    ) -> None:
        self.robot = robot
        """The robot scanned."""
        self.axes = axes
        """One read-only 1-D array per joint (length 1 for a fixed joint)."""
        self.shape: tuple[int, ...] = tuple(len(axis) for axis in axes)
        """Grid shape, one entry per joint."""
        self.records = records
        """All results as one structured dask array (fields :data:`FIELDS`, then
        ``"within_limits"`` if the scan checks limits), one chunk per block."""

    @property
    def size(self) -> int:
        """Number of configurations in the grid."""
        return math.prod(self.shape)

    @property
    def arrays(self) -> dict[str, da.Array]:
        """The per-configuration results, flat in grid order, as :func:`classify` returns
        them."""
        return _fields(self.records)

    def __getitem__(self, name: str) -> da.Array:
        """One per-configuration result by name (one of :data:`FIELDS`, or
        ``"within_limits"`` if the scan checks limits)."""
        names = self.records.dtype.names
        if name not in names:
            raise KeyError(f"{name!r} is not one of {', '.join(names)}")
        field: da.Array = self.records[name]
        return field

    def configurations(self, index: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The configurations at flat grid indices.

        Parameters
        ----------
        index : array_like of int
            Flat indices into the grid (C order).

        Returns
        -------
        ndarray, shape (len(index), n)
        """
        flat = np.asarray(index, dtype=np.int64).reshape(-1)
        return _grid_configurations(self.axes, self.shape, flat)

    def persist(self) -> GridScan:
        """Classify the grid now and keep the results in the workers' memory.

        Returns
        -------
        GridScan
            The same scan backed by the computed blocks: the reductions and writers that
            follow reuse them instead of classifying again. Memory: about ``34 + 8 m`` bytes
            per configuration.
        """
        (records,) = persist(self.records)
        return GridScan(self.robot, self.axes, records)

    def class_fractions(self) -> dict[str, float]:
        """Fraction of the configurations in each class, counted on the workers.

        Returns
        -------
        dict of str to float
            Every name of :data:`singid.CLASS_NAMES`, in order, to its count divided by
            :attr:`size`.
        """
        counts = da.bincount(self.records["class"], minlength=len(CLASS_NAMES)).compute()
        return {name: float(counts[code]) / self.size for code, name in enumerate(CLASS_NAMES)}

    def sigma_histogram(
        self,
        bins: int | npt.ArrayLike = 50,
        range: tuple[float, float] | None = None,
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """Histogram of ``sigma_min`` over the grid, counted on the workers.

        Parameters
        ----------
        bins : int or array_like
            Number of equal bins, or the bin edges (increasing).
        range : (float, float), optional
            Lower and upper edge for an integer ``bins``; by default ``(0, max sigma_min)``,
            which costs one more pass over the grid unless the scan is persisted.

        Returns
        -------
        counts : ndarray of int64, shape (len(edges) - 1,)
        edges : ndarray of float64
            As :func:`numpy.histogram`.
        """
        sigma = self.records["sigma_min"]
        if np.ndim(bins) == 0:
            if range is None:
                range = (0.0, float(sigma.max().compute()))
            edges = np.histogram_bin_edges(np.empty(0), bins=int(np.asarray(bins)), range=range)
        else:
            edges = np.asarray(bins, dtype=np.float64)
        counts, _ = da.histogram(sigma, bins=edges)
        return np.asarray(counts.compute(), dtype=np.int64), edges

    def singular_configurations(
        self, classes: Iterable[str] = SINGULAR_CLASSES
    ) -> npt.NDArray[np.float64]:
        """The grid configurations whose class is singular, selected on the workers.

        Parameters
        ----------
        classes : iterable of str
            Class names to select; by default :data:`SINGULAR_CLASSES` (fold, two_sided,
            degenerate, higher_corank, self_motion).

        Returns
        -------
        ndarray, shape (k, n)
            The selected configurations, in grid order.

        Raises
        ------
        InvalidParameterError
            For a name that is not in :data:`singid.CLASS_NAMES`.
        """
        names = list(classes)
        unknown = [name for name in names if name not in CLASS_NAMES]
        if unknown:
            raise InvalidParameterError(
                f"invalid classes: {', '.join(map(repr, unknown))} not in {CLASS_NAMES}"
            )
        codes = np.array([CLASS_NAMES.index(name) for name in names], dtype=np.uint8)
        selected = da.map_blocks(
            _singular_block,
            self.records,
            self.axes,
            self.shape,
            codes,
            new_axis=1,
            chunks=((math.nan,) * self.records.numblocks[0], (len(self.axes),)),
            dtype=np.float64,
            meta=np.empty((0, len(self.axes)), dtype=np.float64),
        )
        return np.asarray(selected.compute(), dtype=np.float64).reshape(-1, len(self.axes))

    def _table_dtype(self) -> np.dtype[np.void]:
        rows = self.records.dtype["feasible_direction"].shape[0]
        columns: list[tuple[str, Any]] = [(name, np.float64) for name in self.robot.joint_names]
        columns += [("class", np.uint8), ("sigma_min", np.float64), ("corank", np.uint8)]
        columns += [(f"feasible_direction_{r}", np.float64) for r in range(rows)]
        columns += [("a_unit", np.float64)]
        columns += [("manipulability", np.float64), ("condition_number", np.float64)]
        if LIMITS_FIELD in self.records.dtype.names:
            columns += [(LIMITS_FIELD, np.bool_)]
        return np.dtype(columns)

    def to_zarr(self, path: str | os.PathLike[str]) -> None:
        """Write the results to a Zarr group, each block by the worker that computed it.

        Parameters
        ----------
        path : str or os.PathLike
            Directory (or fsspec URL, such as ``s3://bucket/scan.zarr``) of the group,
            replaced if it exists. The workers write to it themselves: on a multi-machine
            cluster it must be storage they all reach.

        Notes
        -----
        The group holds one array per field of :data:`FIELDS`, flat in grid order and chunked
        by block, the axes as ``axes/<joint name>``, and the attributes ``robot``,
        ``joint_names``, ``grid_shape``, ``index_order`` (``"C"``) and ``class_names``.
        Needs the ``zarr`` package. Read back with ``zarr.open_group(path)`` or
        ``dask.array.from_zarr(path, component="class")``.
        """
        import zarr

        url = os.fspath(path)
        root = zarr.open_group(url, mode="w")
        root.attrs.update(
            {
                "robot": self.robot.name,
                "joint_names": self.robot.joint_names,
                "grid_shape": list(self.shape),
                "index_order": "C",
                "class_names": list(CLASS_NAMES),
            }
        )
        writes = [
            da.to_zarr(da.from_array(axis), url, component=f"axes/{joint}", compute=False)
            for joint, axis in zip(self.robot.joint_names, self.axes)
        ]
        writes += [
            da.to_zarr(array, url, component=name, compute=False)
            for name, array in self.arrays.items()
        ]
        compute(*writes)

    def to_parquet(self, path: str | os.PathLike[str]) -> None:
        """Write one table row per configuration to a Parquet dataset (one file per block).

        Parameters
        ----------
        path : str or os.PathLike
            Directory (or fsspec URL) of the dataset; the workers write to it themselves.

        Notes
        -----
        Columns: one per joint (named as the joints, the configuration), ``class`` (uint8,
        index into :data:`singid.CLASS_NAMES`), ``sigma_min``, ``corank``,
        ``feasible_direction_0`` ... ``feasible_direction_{m-1}``, ``a_unit``,
        ``manipulability``, ``condition_number`` (and ``within_limits`` if the scan checks
        limits); rows in grid order. Needs ``dask[dataframe]`` and ``pyarrow``. Read back with
        ``dask.dataframe.read_parquet(path)`` or ``pandas.read_parquet(path)``.
        """
        import dask.dataframe as dd

        dtype = self._table_dtype()
        table = da.map_blocks(
            _table_block,
            self.records,
            self.axes,
            self.shape,
            dtype,
            dtype=dtype,
            meta=np.empty(0, dtype=dtype),
        )
        dd.from_dask_array(table).to_parquet(os.fspath(path), write_index=False)


def grid_scan(
    robot: Robot,
    axes: Sequence[npt.ArrayLike | float],
    chunks: int = DEFAULT_BLOCK_SIZE,
    threshold: float | None = None,
    task: str | Sequence[int] | None = None,
    threads: int | None = None,
    check_limits: bool = False,
) -> GridScan:
    """Classify the Cartesian grid of joint values, block by block on the workers.

    The grid is never built on the client: each block receives the axes and its range of flat
    indices and builds its own configurations.

    Parameters
    ----------
    robot : Robot
        The robot (pickled by value into the graph).
    axes : sequence of array_like or float, one per joint
        The values of each joint; a scalar fixes that joint.
    chunks : int
        Configurations per block (one task, one Rust batch call each).
    threshold, task
        As :meth:`singid.Robot.classify`.
    threads : int, optional
        Rust threads per block, as :func:`classify` (default 1).
    check_limits : bool
        Also flag the grid points outside the robot's joint limits (``"within_limits"``).

    Returns
    -------
    GridScan
        Lazy per-configuration arrays (flat, C order over the grid) and reductions.

    Raises
    ------
    ShapeError
        If ``axes`` does not have one entry per joint, or an entry is empty or not 1-D.
    InvalidParameterError
        For a non-finite axis value, ``chunks < 1``, or a bad ``threshold``, ``task`` or
        ``threads``.
    """
    grid_axes = _grid_axes(robot, axes)
    if chunks < 1:
        raise InvalidParameterError(f"invalid chunks: {chunks} is not a positive block size")
    shape = tuple(len(axis) for axis in grid_axes)
    size = math.prod(shape)
    blocks = tuple(min(chunks, size - start) for start in range(0, size, chunks))
    dtype = _record_dtype(_task_rows(robot, threshold, task), check_limits)
    records = da.map_blocks(
        _scan_block,
        robot,
        grid_axes,
        shape,
        dtype,
        threshold,
        task,
        _threads(threads),
        chunks=(blocks,),
        dtype=dtype,
        meta=np.empty(0, dtype=dtype),
    )
    return GridScan(robot, grid_axes, records)
