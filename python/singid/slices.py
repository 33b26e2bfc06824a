"""Singular curves in a slice of joint space spanned by two joints, for ``singid map``.

The slice fixes every joint but two, ``i`` and ``j``, at the values of ``base``. Its singular
curves come from three sources, each located by the core or by the determinant's sign:

``family``
    Lines ``q_k = value`` of the one-joint families that :meth:`Robot.find_singularities`
    finds (seeded sampling and Newton projection onto ``sigma_min = 0`` in the core), for
    ``k`` one of the two plotted joints. Where det J has a double root (two singular sets
    meeting, ``sin**2``) it does not change sign and only this source sees the curve.
``sign change``
    The zero set of det J (square tasks), traced between grid points where its sign changes
    and refined onto ``det J = 0`` by Newton steps.
``valley``
    Local minima of ``sigma_min / sigma_1`` along a grid line, under the near-singular
    threshold, with the same sign of det J on both sides: two sign changes within one grid
    cell, or a touch. The cell is sampled more finely; sign changes found there are refined
    like the contour. A valley that shows no sign change and lies on no family line is kept
    as *not located*.
``grid``
    For a task with fewer rows than joints (no det J): the grid points that
    :meth:`Robot.classify` finds singular.

Every point found is classified by :meth:`Robot.classify`; escapes come from
:meth:`Robot.analyze` and :meth:`Robot.escape`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ._singid import CLASS_NAMES, Robot, SingidError

FloatArray = npt.NDArray[np.float64]

#: Class name of a point on det J = 0 that the refinement did not bring under the rank
#: tolerance.
UNRESOLVED = "unresolved"
#: Sub-samples of a grid cell around a sigma_min valley.
VALLEY_SUBSAMPLES = 48
#: A valley's sigma_min is under this fraction of its larger neighbour's.
VALLEY_DEPTH = 0.9
#: |det J| under this fraction of its largest value on the grid is rounding: no sign.
NOISE_RTOL = 1e-10
#: Escapes computed per curve.
ESCAPES_PER_CURVE = 6


@dataclass
class SliceCurve:
    """A singular curve in the slice, or the points found on one.

    Attributes
    ----------
    points : ndarray, shape (P, 2)
        Values of the two plotted joints, in order along the curve when ``connected``.
    classes : list of str
        Class of each point (:data:`CLASS_NAMES`, or ``"unresolved"``).
    source : str
        ``"family"``, ``"sign change"`` or ``"valley"`` (see the module documentation).
    connected : bool
        Whether the points form a polyline (else scattered points on curves).
    joint : int or None
        For a family line, the joint (0-based) that it holds at ``value``.
    value : float or None
        That joint's value on the line.
    """

    points: FloatArray
    classes: list[str]
    source: str
    connected: bool
    joint: int | None = None
    value: float | None = None


@dataclass
class SliceEscape:
    """The escape at a point of a singular curve.

    Attributes
    ----------
    point : ndarray, shape (2,)
        Values of the two plotted joints.
    q : ndarray, shape (n,)
        The configuration.
    classification : str
        ``"fold"`` or ``"two_sided"``.
    direction : ndarray, shape (m,)
        The task direction the escape leaves toward: ``f = sign(A)·u`` at a fold, ``+u`` at a
        two-sided singularity.
    qdot, qddot : ndarray, shape (n,)
        :attr:`Escape.qdot` and :attr:`Escape.qddot`.
    order : int
        2: ``qdot`` and ``-qdot`` both leave toward ``direction``; 3: only ``qdot`` does.
    """

    point: FloatArray
    q: FloatArray
    classification: str
    direction: FloatArray
    qdot: FloatArray
    qddot: FloatArray
    order: int


@dataclass
class SliceSingularities:
    """What :func:`slice_singularities` finds.

    Attributes
    ----------
    curves : list of SliceCurve
    escapes : list of SliceEscape
    not_located : ndarray, shape (K, 2)
        Grid points at sigma_min valleys where no singular point was located.
    whole_slice_singular : bool
        Every grid point is singular (the fixed joints put the slice on a singular set).
    sigma_min, ratio : ndarray, shape (len(ys), len(xs))
        sigma_min of the task Jacobian on the grid, and sigma_min / sigma_1.
    """

    curves: list[SliceCurve] = field(default_factory=list)
    escapes: list[SliceEscape] = field(default_factory=list)
    not_located: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    whole_slice_singular: bool = False
    sigma_min: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    ratio: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))

    def counts(self) -> dict[str, int]:
        """Points per class over all curves."""
        out: dict[str, int] = {}
        for curve in self.curves:
            for name in curve.classes:
                out[name] = out.get(name, 0) + 1
        return out


def configurations(base: FloatArray, i: int, j: int, xs: FloatArray, ys: FloatArray) -> FloatArray:
    """Configurations of the slice: ``base`` with joints ``i`` and ``j`` set to ``xs``, ``ys``."""
    q = np.tile(base, (len(xs), 1))
    q[:, i] = xs
    q[:, j] = ys
    return q


def determinant(robot: Robot, q: FloatArray, rows: Sequence[int]) -> FloatArray:
    """det of the task Jacobian (square tasks) at each row of ``q``."""
    jacobian = robot.jacobian(np.atleast_2d(q))[:, list(rows), :]
    return np.asarray(np.linalg.det(jacobian), dtype=np.float64)


def deflated_determinant(
    robot: Robot,
    base: FloatArray,
    i: int,
    j: int,
    rows: Sequence[int],
    points: FloatArray,
    lines: Sequence[tuple[int, float, int]] = (),
) -> FloatArray:
    """det J at the slice points, divided by ``(p[axis] - value)`` for each known line: the
    roots that remain are the other singular curves, also where one meets a known line within
    a grid cell (det J then has two close roots, or a double one, and keeps its sign)."""
    d = determinant(robot, configurations(base, i, j, points[:, 0], points[:, 1]), rows)
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis, value, _ in lines:
            d = d / (points[:, axis] - value)
    return d


def refine(
    robot: Robot,
    base: FloatArray,
    i: int,
    j: int,
    rows: Sequence[int],
    points: FloatArray,
    spacing: float,
    lines: Sequence[tuple[int, float, int]] = (),
) -> FloatArray:
    """Newton steps on det J (deflated by ``lines``, see :func:`deflated_determinant`) within
    the slice, each at most ``spacing`` long."""
    p = points.copy()
    h = 1e-7 * spacing
    dx_, dy_ = np.array([h, 0.0]), np.array([0.0, h])
    for _ in range(8):
        d0 = deflated_determinant(robot, base, i, j, rows, p, lines)
        dx = (deflated_determinant(robot, base, i, j, rows, p + dx_, lines) - d0) / h
        dy = (deflated_determinant(robot, base, i, j, rows, p + dy_, lines) - d0) / h
        g2 = dx * dx + dy * dy
        safe = np.isfinite(g2) & np.isfinite(d0) & (g2 > 0)
        step = np.zeros_like(p)
        step[safe, 0] = d0[safe] * dx[safe] / g2[safe]
        step[safe, 1] = d0[safe] * dy[safe] / g2[safe]
        length = np.linalg.norm(step, axis=1)
        too_long = length > spacing
        step[too_long] *= (spacing / length[too_long])[:, None]
        p -= step
    return p


def _classes(robot: Robot, q: FloatArray, options: dict[str, Any]) -> list[str]:
    """Class names of the rows of ``q``; a non-singular one is ``"unresolved"``."""
    codes = robot.classify(q, threshold=options.get("threshold"), task=options.get("task"))
    return [CLASS_NAMES[c] if c >= 2 else UNRESOLVED for c in codes["class"].tolist()]


def _family_lines(
    robot: Robot,
    i: int,
    j: int,
    bounds: tuple[tuple[float, float], tuple[float, float]],
    samples: int,
    seed: int,
    options: dict[str, Any],
) -> list[tuple[int, float, int]]:
    """``(axis, value, joint)`` of the lines of one-joint families across the slice: ``axis``
    0 for joint ``i`` (a vertical line), 1 for joint ``j``."""
    families = robot.find_singularities(samples=samples, seed=seed, **options)
    lines: list[tuple[int, float, int]] = []
    for family in families:
        if len(family.joints) != 1 or family.joints[0] not in (i, j):
            continue
        k = family.joints[0]
        axis = 0 if k == i else 1
        lo, hi = bounds[axis]
        period = 2.0 * math.pi if robot.joint_types[k] == "revolute" else math.inf
        for value in family.values:
            shifts = [0] if math.isinf(period) else range(-3, 4)
            for m in shifts:
                v = value + m * period if m else value
                if lo - 1e-9 <= v <= hi + 1e-9:
                    v = min(max(v, lo), hi)
                    if all(a != axis or abs(v - w) > 1e-9 for a, w, _ in lines):
                        lines.append((axis, v, k))
    return lines


def _on_lines(
    points: FloatArray, lines: list[tuple[int, float, int]], tol: float
) -> npt.NDArray[np.bool_]:
    """Which points lie within ``tol`` of one of the family lines."""
    near = np.zeros(len(points), dtype=bool)
    for axis, value, _ in lines:
        near |= np.abs(points[:, axis] - value) <= tol
    return near


def _valleys(
    sigma: FloatArray, near: npt.NDArray[np.bool_], det: FloatArray
) -> list[tuple[int, int, int]]:
    """Grid points ``(row, column, axis)`` where ``sigma`` has a local minimum along ``axis``
    (0: along x, within a row; 1: along y) at a near-singular or singular point (``near``),
    clearly below one neighbour (not the rounding of a floor that runs along the axis), and
    det J has the same sign on both sides."""
    out: list[tuple[int, int, int]] = []
    for axis in (0, 1):
        r, d, m = (sigma, det, near) if axis == 0 else (sigma.T, det.T, near.T)
        mid, left, right = r[:, 1:-1], r[:, :-2], r[:, 2:]
        deep = mid < VALLEY_DEPTH * np.maximum(left, right)
        minimum = (mid < left) & (mid <= right) & deep & m[:, 1:-1]
        same = np.sign(d[:, :-2]) == np.sign(d[:, 2:])
        for a, b in np.argwhere(minimum & same):
            row, col = (a, b + 1) if axis == 0 else (b + 1, a)
            out.append((int(row), int(col), axis))
    return out


def _sign_changes(
    robot: Robot,
    base: FloatArray,
    i: int,
    j: int,
    rows: Sequence[int],
    xs: FloatArray,
    ys: FloatArray,
    det: FloatArray,
    lines: list[tuple[int, float, int]],
    options: dict[str, Any],
) -> list[SliceCurve]:
    """The zero contour of det J on the grid, refined onto det J = 0, without the family
    lines (drawn already)."""
    from contourpy import contour_generator

    lo = np.array([xs[0], ys[0]])
    hi = np.array([xs[-1], ys[-1]])
    spacing = min(float(xs[1] - xs[0]), float(ys[1] - ys[0]))
    tol = 1e-7 * max(1.0, float(np.abs(lo).max()), float(np.abs(hi).max()))
    curves = []
    for line in contour_generator(xs, ys, det).lines(0.0):
        polyline = np.asarray(line, dtype=np.float64)
        if len(polyline) < 2:
            continue
        refined = np.clip(refine(robot, base, i, j, rows, polyline, spacing), lo, hi)
        if bool(np.all(_on_lines(refined, lines, tol))):
            continue
        qs = configurations(base, i, j, refined[:, 0], refined[:, 1])
        curves.append(SliceCurve(refined, _classes(robot, qs, options), "sign change", True))
    return curves


def _valley_starts(
    robot: Robot,
    base: FloatArray,
    i: int,
    j: int,
    rows: Sequence[int],
    valleys: list[tuple[int, int, int]],
    xs: FloatArray,
    ys: FloatArray,
    steps: tuple[float, float],
    lines: list[tuple[int, float, int]],
    noise_scale: float,
) -> tuple[FloatArray, FloatArray]:
    """Sample each valley's two grid cells along its axis finely: the midpoints of the sign
    changes of det J deflated by the family lines there, and the valley points with none that
    lie on no family line."""
    # A valley along a family line parallel to it is the line itself (sigma_min ~ 0 along it).
    valleys = [
        (row, col, axis)
        for row, col, axis in valleys
        if not any(
            a != axis and abs((ys[row] if a == 1 else xs[col]) - v) <= 1e-9 for a, v, _ in lines
        )
    ]
    if not valleys:
        return np.zeros((0, 2)), np.zeros((0, 2))
    sub = np.linspace(-1.0, 1.0, VALLEY_SUBSAMPLES + 1)
    centres = np.array([[xs[col], ys[row]] for row, col, _ in valleys])
    axes = np.array([axis for _, _, axis in valleys])
    points = np.repeat(centres[:, None, :], len(sub), axis=1)
    offsets = sub[None, :] * np.array(steps)[axes][:, None]
    points[np.arange(len(valleys)), :, axes] += offsets
    flat = points.reshape(-1, 2)
    raw = determinant(robot, configurations(base, i, j, flat[:, 0], flat[:, 1]), rows)
    d = deflated_determinant(robot, base, i, j, rows, flat, lines).reshape(points.shape[:2])
    # Signs of det J at rounding level mean nothing: the sample is on a singular set.
    noisy = (np.abs(raw) <= NOISE_RTOL * noise_scale).reshape(points.shape[:2])
    found: list[FloatArray] = []
    none = np.zeros(len(valleys), dtype=bool)
    for k in range(len(valleys)):
        valid = np.flatnonzero(np.isfinite(d[k]) & (d[k] != 0.0) & ~noisy[k])
        signs = np.sign(d[k, valid])
        change = np.flatnonzero(signs[:-1] != signs[1:])
        none[k] = change.size == 0
        for c in change:
            found.append(0.5 * (points[k, valid[c]] + points[k, valid[c + 1]]))
    starts = np.array(found) if found else np.zeros((0, 2))
    lonely = centres[none]
    if len(lonely):
        radius = 1.5 * max(steps)
        lonely = lonely[~_on_lines(lonely, lines, radius)]
    return starts, lonely


def _escape_at(
    robot: Robot, q: FloatArray, point: FloatArray, options: dict[str, Any]
) -> SliceEscape | None:
    analysis = robot.analyze(q, **options)
    if analysis.classification not in ("fold", "two_sided"):
        return None
    f = analysis.feasible_direction
    direction = f if f is not None else analysis.direction
    try:
        escape = robot.escape(q, direction, **options)
    except SingidError:
        return None
    if escape.feasibility != "feasible":
        return None
    return SliceEscape(
        point=point,
        q=q,
        classification=analysis.classification,
        direction=np.asarray(direction, dtype=np.float64),
        qdot=escape.qdot,
        qddot=escape.qddot,
        order=escape.order,
    )


def slice_singularities(
    robot: Robot,
    base: FloatArray,
    i: int,
    j: int,
    xs: FloatArray,
    ys: FloatArray,
    options: dict[str, Any],
    *,
    samples: int = 200,
    seed: int = 0,
) -> SliceSingularities:
    """The singular curves of the slice of ``robot`` through ``base`` spanned by joints ``i``
    (along ``xs``) and ``j`` (along ``ys``), their classes and escapes.

    Parameters
    ----------
    robot : Robot
    base : ndarray, shape (n,)
        Values of the fixed joints (those of ``i`` and ``j`` are ignored).
    i, j : int
        The plotted joints, 0-based.
    xs, ys : ndarray
        Grid values of joints ``i`` and ``j``, increasing.
    options : dict
        ``task`` and ``threshold`` of the analysis calls; a valley is examined where the grid
        point is near-singular (``sigma_min/sigma_1`` under the threshold) or singular.
    samples, seed : int
        Of :meth:`Robot.find_singularities`.

    Returns
    -------
    SliceSingularities
    """
    res_x, res_y = len(xs), len(ys)
    gx, gy = np.meshgrid(xs, ys)
    q = configurations(base, i, j, gx.ravel(), gy.ravel())
    rows = robot.analyze(base, **options).task_rows
    grid = robot.classify(q, threshold=options.get("threshold"), task=options.get("task"))
    codes = np.asarray(grid["class"]).reshape(res_y, res_x)
    sigma = np.asarray(grid["sigma_min"], dtype=np.float64).reshape(res_y, res_x)
    found = SliceSingularities(sigma_min=sigma)
    if bool(np.all(codes >= 2)):
        found.whole_slice_singular = True
        return found
    bounds = ((float(xs[0]), float(xs[-1])), (float(ys[0]), float(ys[-1])))
    steps = (float(xs[1] - xs[0]), float(ys[1] - ys[0]))
    tol = 1e-7 * max(1.0, *(abs(b) for pair in bounds for b in pair))

    lines = _family_lines(robot, i, j, bounds, samples, seed, options)
    for axis, value, k in lines:
        count = max(res_x, res_y)
        points = np.empty((count, 2))
        points[:, axis] = value
        points[:, 1 - axis] = np.linspace(*bounds[1 - axis], count)
        qs = configurations(base, i, j, points[:, 0], points[:, 1])
        classes = _classes(robot, qs, options)
        found.curves.append(SliceCurve(points, classes, "family", True, k, value))

    if len(rows) != robot.dof:
        mask = codes.ravel() >= 2
        if mask.any():
            points = np.column_stack([gx.ravel()[mask], gy.ravel()[mask]])
            classes = [CLASS_NAMES[c] for c in codes.ravel()[mask].tolist()]
            found.curves.append(SliceCurve(points, classes, "grid", False))
        jac = robot.jacobian(q)[:, rows, :]
        sigma1 = np.sqrt(np.linalg.eigvalsh(jac @ jac.transpose(0, 2, 1))[:, -1])
        found.ratio = (sigma.ravel() / np.maximum(sigma1, 1e-300)).reshape(res_y, res_x)
    else:
        det = determinant(robot, q, rows).reshape(res_y, res_x)
        found.curves += _sign_changes(robot, base, i, j, rows, xs, ys, det, lines, options)
        valleys = _valleys(sigma, codes >= 1, det)
        scale = float(np.abs(det).max())
        starts, lonely = _valley_starts(
            robot, base, i, j, rows, valleys, xs, ys, steps, lines, scale
        )
        if len(starts):
            sub_spacing = 2.0 * min(steps) / VALLEY_SUBSAMPLES
            refined = refine(robot, base, i, j, rows, starts, sub_spacing, lines)
            refined = refined[~_on_lines(refined, lines, tol)]
            if len(refined):
                qs = configurations(base, i, j, refined[:, 0], refined[:, 1])
                found.curves.append(
                    SliceCurve(refined, _classes(robot, qs, options), "valley", False)
                )
        drawn = [curve.points for curve in found.curves]
        if len(lonely) and drawn:
            # Valleys next to a located curve are its own (two roots within a cell where it
            # runs along a grid line): keep only those away from every curve.
            near = np.concatenate(drawn)
            radius = 1.5 * max(steps)
            gap = np.array([np.abs(near - point).max(axis=1).min() for point in lonely])
            lonely = lonely[gap > radius]
        found.not_located = lonely

    for curve in found.curves:
        candidates = [k for k, c in enumerate(curve.classes) if c in ("fold", "two_sided")]
        stride = max(1, len(candidates) // ESCAPES_PER_CURVE)
        for k in candidates[stride // 2 :: stride]:
            point = curve.points[k]
            qk = configurations(base, i, j, point[:1], point[1:])[0]
            escape = _escape_at(robot, qk, point, options)
            if escape is not None:
                found.escapes.append(escape)
    return found
