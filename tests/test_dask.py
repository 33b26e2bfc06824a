"""Robots that pickle by value, and classification on a Dask cluster (``singid.dask``).

The pickling tests need nothing but singid. The Dask tests run on one two-process
``distributed.LocalCluster`` per module and are skipped when Dask or distributed is missing.
Every comparison with the in-process ``Robot.classify`` is exact: same dtype, same shape, same
bytes (NaN positions included).
"""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import singid
from conftest import random_q
from singid import Robot

try:
    import dask.array
    import distributed
except ImportError:
    HAVE_DASK = False
else:
    HAVE_DASK = True
    del dask, distributed
needs_dask = pytest.mark.skipif(
    not HAVE_DASK, reason="dask[array] and distributed are not installed (extra singid[dask])"
)

DATA = Path(__file__).resolve().parent / "data"


def assert_identical(actual: Any, expected: np.ndarray) -> None:
    """Same dtype, shape and bytes: equal bit for bit, NaN where NaN."""
    actual = np.asarray(actual)
    assert actual.dtype == expected.dtype
    assert actual.shape == expected.shape
    np.testing.assert_array_equal(actual, expected)
    assert actual.tobytes() == expected.tobytes()


def assert_same_classification(actual: dict[str, Any], expected: dict[str, np.ndarray]) -> None:
    assert set(actual) == set(expected)
    for name, value in expected.items():
        assert_identical(actual[name], value)


def rotation_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(rotation: np.ndarray, translation: list[float]) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def urdf_robot() -> Robot:
    """The UR5 URDF, placed by a rotated and shifted base, with an offset and tilted tool."""
    robot = Robot.from_urdf(DATA / "ur5.urdf", base="world", tip="tool0")
    base = transform(rotation_z(0.7) @ rotation_x(-0.3), [0.25, -0.1, 0.8])
    tool = transform(rotation_x(0.4), [0.0, 0.02, 0.15])
    return robot.with_base(base).with_tool(tool)


def dh_prismatic_robot() -> Robot:
    """Modified DH, two prismatic joints, named joints, limits on some of them."""
    inf = math.inf
    return Robot.from_dh(
        a=[0.0, 0.1, 0.45, 0.0, 0.0, 0.05],
        alpha=[0.0, -math.pi / 2, 0.0, math.pi / 2, -math.pi / 3, math.pi / 2],
        d=[0.2, 0.0, 0.05, 0.3, 0.1, 0.08],
        theta=[0.0, 0.3, 0.0, -0.2, 0.0, 0.1],
        joint_types="PRRPRR",
        convention="modified",
        names=["lift", "shoulder", "elbow", "slide", "wrist", "flange"],
        limits=[[0.0, 0.8], [-2.0, 2.0], [-inf, inf], [-0.1, 0.4], [-inf, inf], [-3.0, 3.0]],
        name="gantry",
    )


ROBOTS = {
    "urdf_base_tool": urdf_robot,
    "dh_prismatic": dh_prismatic_robot,
    **{name: (lambda name=name: Robot.catalog(name)) for name in singid.catalog_names()},
}


def test_catalog_planar_robots_are_among_the_cases():
    assert {"planar2r", "planar3r"} <= set(ROBOTS)


def probe_configurations(robot: Robot) -> np.ndarray:
    """Random configurations plus the zero configuration and some with joints at 0 or ±π/2
    (singular for several of the robots)."""
    q = random_q(robot, np.random.default_rng(7), 200)
    q[0] = 0.0
    q[1::3, robot.dof // 2] = 0.0
    q[2::5, -1] = math.pi / 2
    q[3::7, 1] = -math.pi / 2
    return q


@pytest.mark.parametrize("case", sorted(ROBOTS))
def test_pickled_robots_compute_the_same_bits(case):
    robot = ROBOTS[case]()
    q = probe_configurations(robot)
    expected = robot.classify(q)
    for protocol in range(pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(robot, protocol=protocol))
        assert back == robot
        assert repr(back) == repr(robot)
        assert back.name == robot.name
        assert back.joint_names == robot.joint_names
        assert back.joint_types == robot.joint_types
        for attribute in ("limits", "base", "tool", "flange"):
            assert_identical(getattr(back, attribute), getattr(robot, attribute))
        assert_identical(back.fk(q), robot.fk(q))
        assert_identical(back.joint_frames(q[:5]), robot.joint_frames(q[:5]))
        for frame in ("base", "tool", "spatial"):
            assert_identical(back.jacobian(q, frame), robot.jacobian(q, frame))
        assert_identical(back.hessian(q[:5]), robot.hessian(q[:5]))
        # The default task travels too: the feasible directions keep its row count.
        assert_same_classification(back.classify(q), expected)
    assert copy.deepcopy(robot) == robot
    assert copy.copy(robot) == robot


def test_planar_robots_keep_their_planar_task():
    for name, rows in (("planar2r", 2), ("planar3r", 3)):
        robot = pickle.loads(pickle.dumps(Robot.catalog(name)))
        result = robot.classify(np.zeros((1, robot.dof)))
        assert result["feasible_direction"].shape == (1, rows)


def test_the_pickle_carries_a_description_of_plain_values():
    robot = urdf_robot()
    constructor, (state,) = robot.__reduce__()
    assert constructor is singid._singid._robot_from_state
    assert state["format"] == 1
    assert state["name"] == robot.name
    assert [joint["name"] for joint in state["joints"]] == robot.joint_names
    assert state["task"] == "full"
    translation, quaternion = state["base"]
    assert_identical(np.array(translation), robot.base[:3, 3])
    assert math.isclose(math.fsum(c * c for c in quaternion), 1.0, rel_tol=1e-15)

    def plain(value: object) -> bool:
        if isinstance(value, dict):
            return all(isinstance(k, str) and plain(v) for k, v in value.items())
        if isinstance(value, (list, tuple)):
            return all(plain(v) for v in value)
        return value is None or isinstance(value, (str, int, float))

    assert plain(state)
    assert constructor(state) == robot


def test_bad_states_are_rejected():
    _, (state,) = dh_prismatic_robot().__reduce__()
    build = singid._singid._robot_from_state

    def changed(**changes: object) -> dict[str, object]:
        return {**copy.deepcopy(state), **changes}

    with pytest.raises(singid.InvalidParameterError, match="format 2"):
        build(changed(format=2))
    with pytest.raises(singid.InvalidParameterError, match="layout"):
        build({"format": 1})
    joints = copy.deepcopy(state["joints"])
    joints[1]["axis"] = [0.0, 0.0, 2.0]
    with pytest.raises(singid.InvalidParameterError, match="axis of joint 'shoulder'"):
        build(changed(joints=joints))
    joints = copy.deepcopy(state["joints"])
    joints[0]["kind"] = "spherical"
    with pytest.raises(singid.InvalidParameterError, match="spherical"):
        build(changed(joints=joints))
    with pytest.raises(singid.InvalidParameterError, match="rotation of the tool"):
        build(changed(tool=([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5])))
    with pytest.raises(singid.InvalidParameterError, match="task"):
        build(changed(task=[0, 9]))


# --- Dask --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    """A client of a two-worker cluster of separate processes, one thread each."""
    if not HAVE_DASK:
        pytest.skip("dask[array] and distributed are not installed (extra singid[dask])")
    import distributed

    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    )
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


@needs_dask
def test_robots_travel_to_worker_processes(client):
    robot = urdf_robot()
    q = probe_configurations(robot)[:10]
    # client.run calls the function once in each worker process, robot and q pickled to it.
    results = client.run(lambda r, q: (r.fk(q), r.jacobian(q)), robot, q)
    assert len(results) == 2
    for fk, jacobian in results.values():
        assert_identical(fk, robot.fk(q))
        assert_identical(jacobian, robot.jacobian(q))


@needs_dask
@pytest.mark.parametrize(
    ("case", "options"),
    [
        ("ur5", {}),
        ("urdf_base_tool", {"threshold": 0.05}),
        ("dh_prismatic", {"task": "position"}),
        ("planar3r", {}),
        ("paper", {"task": [0, 1, 2, 5], "threads": 2}),
        ("panda", {"check_limits": True}),
    ],
)
def test_classify_equals_the_in_process_classification(client, case, options):
    import dask
    import dask.array as da

    import singid.dask

    robot = ROBOTS[case]()
    q = np.concatenate([probe_configurations(robot)] * 5)
    # Column chunks too: classify merges them.
    Q = da.from_array(q, chunks=(170, max(1, robot.dof // 2)))
    lazy = singid.dask.classify(robot, Q, **options)
    assert lazy["class"].numblocks == (6,)
    (computed,) = dask.compute(lazy)
    options.pop("threads", None)
    expected = robot.classify(q, **options)
    assert_same_classification(computed, expected)
    if case == "ur5":
        assert len(np.unique(expected["class"])) >= 3
    if options.get("check_limits"):
        # The probe's joint values at ±π/2 put some Panda rows outside its limits.
        assert 0 < np.count_nonzero(expected["within_limits"]) < len(q)


@needs_dask
def test_classify_checks_its_input_before_any_work(client):
    import dask.array as da

    import singid.dask

    robot = Robot.catalog("ur5")
    with pytest.raises(singid.ShapeError, match=r"\(N, 6\)"):
        singid.dask.classify(robot, da.zeros((10, 5)))
    with pytest.raises(singid.InvalidParameterError, match="task"):
        singid.dask.classify(robot, da.zeros((10, 6)), task=[0, 7])
    with pytest.raises(singid.InvalidParameterError):
        singid.dask.classify(robot, da.zeros((10, 6)), threshold=-1.0)
    with pytest.raises(singid.InvalidParameterError, match="threads"):
        singid.dask.classify(robot, da.zeros((10, 6)), threads=0)
    bad = np.zeros((10, 6))
    bad[7, 2] = np.nan
    lazy = singid.dask.classify(robot, da.from_array(bad, chunks=5))
    with pytest.raises(singid.NonFiniteError):
        lazy["class"].compute()


def ur5_grid() -> list[Any]:
    """Joint 1 fixed, joint 6 fixed, a few values through 0 and ±π/2 for the others."""
    return [
        0.0,
        np.linspace(-math.pi, math.pi, 9),
        np.linspace(-math.pi, math.pi, 13),
        np.array([-1.0, 0.0, 0.5, math.pi / 2]),
        np.linspace(-math.pi / 2, math.pi / 2, 7),
        0.3,
    ]


def in_process_grid(robot: Robot, axes: list[Any]) -> np.ndarray:
    mesh = np.meshgrid(*[np.atleast_1d(np.asarray(a, dtype=float)) for a in axes], indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh], axis=1)


@needs_dask
def test_grid_scan_equals_the_in_process_classification(client):
    import dask

    import singid.dask

    robot = Robot.catalog("ur5")
    axes = ur5_grid()
    scan = singid.dask.grid_scan(robot, axes, chunks=500)
    assert scan.shape == (1, 9, 13, 4, 7, 1)
    assert scan.size == 3276
    assert scan.records.numblocks == (7,)
    q = in_process_grid(robot, axes)
    expected = robot.classify(q)
    (computed,) = dask.compute(scan.arrays)
    assert_same_classification(computed, expected)
    assert_identical(scan.configurations(np.arange(scan.size)), q)

    fractions = scan.class_fractions()
    assert list(fractions) == list(singid.CLASS_NAMES)
    assert math.isclose(math.fsum(fractions.values()), 1.0, rel_tol=0, abs_tol=1e-12)
    counts = np.bincount(expected["class"], minlength=len(singid.CLASS_NAMES))
    assert fractions == {n: counts[c] / q.shape[0] for c, n in enumerate(singid.CLASS_NAMES)}
    assert sum(fractions[name] > 0 for name in singid.dask.SINGULAR_CLASSES) >= 2
    # Every class of rank-deficient configurations counts as singular, the new ones included.
    assert singid.CLASS_NAMES[2:] == singid.dask.SINGULAR_CLASSES
    assert "self_motion" in singid.dask.SINGULAR_CLASSES
    # The grid holds the wrist set θ₅ = 0, a self-motion.
    assert fractions["self_motion"] > 0
    wrist = scan.singular_configurations(["self_motion"])
    assert len(wrist) == round(fractions["self_motion"] * scan.size)
    np.testing.assert_array_equal(wrist[:, 4], 0.0)

    singular_codes = [singid.CLASS_NAMES.index(n) for n in singid.dask.SINGULAR_CLASSES]
    assert_identical(scan.singular_configurations(), q[np.isin(expected["class"], singular_codes)])
    fold = singid.CLASS_NAMES.index("fold")
    assert_identical(scan.singular_configurations(["fold"]), q[expected["class"] == fold])
    with pytest.raises(singid.InvalidParameterError, match="cusp"):
        scan.singular_configurations(["cusp"])

    counts, edges = scan.sigma_histogram(12)
    reference, reference_edges = np.histogram(
        expected["sigma_min"], bins=12, range=(0.0, expected["sigma_min"].max())
    )
    assert_identical(edges, reference_edges)
    assert_identical(counts, reference.astype(np.int64))
    counts, _ = scan.sigma_histogram([0.0, 1e-6, 0.01, 0.1, 10.0])
    reference, _ = np.histogram(expected["sigma_min"], bins=[0.0, 1e-6, 0.01, 0.1, 10.0])
    assert_identical(counts, reference.astype(np.int64))


@needs_dask
def test_grid_scan_with_a_task_and_a_planar_robot(client):
    import singid.dask

    robot = Robot.catalog("planar3r")
    axes = [0.0, np.linspace(-3, 3, 41), np.linspace(-3, 3, 41)]
    scan = singid.dask.grid_scan(robot, axes, chunks=300, threshold=0.05).persist()
    expected = robot.classify(in_process_grid(robot, axes), threshold=0.05)
    assert_identical(scan["feasible_direction"].compute(), expected["feasible_direction"])
    assert_identical(scan["class"].compute(), expected["class"])
    position = singid.dask.grid_scan(robot, axes, chunks=1000, task=[0, 1])
    assert position["feasible_direction"].shape == (scan.size, 2)
    with pytest.raises(KeyError):
        scan["jacobian"]


@needs_dask
def test_grid_scan_checks_its_axes():
    import singid.dask

    robot = Robot.catalog("planar2r")
    with pytest.raises(singid.ShapeError, match="one per joint"):
        singid.dask.grid_scan(robot, [0.0])
    with pytest.raises(singid.ShapeError, match=r"axes\[1\]"):
        singid.dask.grid_scan(robot, [0.0, []])
    with pytest.raises(singid.ShapeError, match=r"axes\[0\]"):
        singid.dask.grid_scan(robot, [np.zeros((2, 2)), 0.0])
    with pytest.raises(singid.InvalidParameterError, match="NaN"):
        singid.dask.grid_scan(robot, [np.nan, 0.0])
    with pytest.raises(singid.InvalidParameterError, match="chunks"):
        singid.dask.grid_scan(robot, [0.0, 0.0], chunks=0)


@needs_dask
def test_grid_scan_writes_zarr(client, tmp_path):
    zarr = pytest.importorskip("zarr", reason="zarr is not installed")
    import singid.dask

    robot = Robot.catalog("ur5")
    axes = ur5_grid()
    scan = singid.dask.grid_scan(robot, axes, chunks=1000)
    scan.to_zarr(tmp_path / "scan.zarr")
    expected = robot.classify(in_process_grid(robot, axes))
    group = zarr.open_group(str(tmp_path / "scan.zarr"), mode="r")
    for name in singid.dask.FIELDS:
        assert_identical(group[name][...], expected[name])
    for joint, axis in zip(robot.joint_names, scan.axes):
        assert_identical(group[f"axes/{joint}"][...], axis)
    assert group.attrs["grid_shape"] == list(scan.shape)
    assert group.attrs["index_order"] == "C"
    assert group.attrs["class_names"] == list(singid.CLASS_NAMES)


@needs_dask
def test_grid_scan_writes_parquet(client, tmp_path):
    pytest.importorskip("pyarrow", reason="pyarrow is not installed")
    pytest.importorskip("dask.dataframe", reason="dask[dataframe] is not installed")
    import dask.dataframe as dd

    import singid.dask

    robot = Robot.catalog("ur5")
    axes = ur5_grid()
    scan = singid.dask.grid_scan(robot, axes, chunks=1000)
    scan.to_parquet(tmp_path / "scan.parquet")
    table = dd.read_parquet(str(tmp_path / "scan.parquet")).compute()
    q = in_process_grid(robot, axes)
    expected = robot.classify(q)
    assert len(table) == scan.size
    assert_identical(table[robot.joint_names].to_numpy(), q)
    for name in ("class", "sigma_min", "corank", "a_unit"):
        assert_identical(table[name].to_numpy(), expected[name])
    directions = table[[f"feasible_direction_{r}" for r in range(6)]].to_numpy()
    assert_identical(directions, expected["feasible_direction"])
