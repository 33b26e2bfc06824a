"""Typed interface of the extension module ``singid._singid`` (re-exported by ``singid``)."""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "CLASS_NAMES",
    "MAX_LISTED",
    "AccelerationRoots",
    "AmbiguousTipError",
    "Analysis",
    "Classifier",
    "Escape",
    "Family",
    "InvalidParameterError",
    "LimitViolation",
    "MimicJointError",
    "MissingFileError",
    "NoPathError",
    "NonFiniteError",
    "NotATreeError",
    "NotSingularError",
    "ReachableCone",
    "Robot",
    "Servo",
    "ServoStep",
    "ShapeError",
    "SingidError",
    "SingularPartitionError",
    "TrajectoryEvent",
    "TrajectoryReport",
    "UnknownJointError",
    "UnknownLinkError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "UrdfError",
    "UrdfParseError",
    "__version__",
    "catalog_names",
]

__version__: str
"""The version of singid."""

_FrameName: TypeAlias = Literal["base", "tool", "spatial", "local_world_aligned", "local", "world"]
_ConventionName: TypeAlias = Literal["standard", "modified", "distal", "proximal", "craig"]

CLASS_NAMES: tuple[str, ...]
"""Class names by integer code, as :meth:`Robot.classify` returns them."""

MAX_LISTED: int
"""Most names an error lists to choose from (``candidates`` of :class:`UnknownLinkError` and
:class:`AmbiguousTipError`); ``omitted`` counts the others."""

_Task: TypeAlias = str | Sequence[int] | None
_Partition: TypeAlias = Sequence[int | str] | str | None
_RobotState: TypeAlias = dict[str, object]

@final
class Analysis:
    """The analysis of one configuration (:meth:`Robot.analyze`).

    Directions are task-space vectors over the task rows, in the base frame; matrices follow
    THEORY.md's symbols. Attributes that exist only at a singularity are ``None`` elsewhere.
    """

    @property
    def classification(self) -> str:
        """``"regular"``, ``"near_singular"``, ``"fold"``, ``"two_sided"``, ``"degenerate"``,
        ``"higher_corank"`` or ``"self_motion"``."""
    @property
    def class_code(self) -> int:
        """Index of :attr:`classification` in :data:`CLASS_NAMES`."""
    @property
    def is_singular(self) -> bool:
        """Whether the rank is below the task's row count."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The configuration."""
    @property
    def task_rows(self) -> list[int]:
        """Rows of ``[v; w]`` in the task."""
    @property
    def jacobian(self) -> npt.NDArray[np.float64]:
        """Task Jacobian (m, n), base frame, tool point."""
    @property
    def singular_values(self) -> npt.NDArray[np.float64]:
        """``sigma_1 >= ... >= sigma_m``."""
    @property
    def sigma_min(self) -> float:
        """Smallest singular value."""
    @property
    def manipulability(self) -> float:
        """Yoshikawa's manipulability ``sqrt(det(J J^T))`` of the task Jacobian: the product of
        its singular values (0 at a singularity, up to rounding)."""
    @property
    def condition_number(self) -> float:
        """``sigma_1 / sigma_min`` of the task Jacobian; ``inf`` where ``sigma_min`` is 0."""
    @property
    def limit_violations(self) -> list[LimitViolation]:
        """The joints of :attr:`q` outside the robot's limits, in joint order (empty when every
        joint is within; a value on a bound is within)."""
    @property
    def within_limits(self) -> bool:
        """Whether every joint of :attr:`q` is within the robot's limits (joints without limits
        always are)."""
    @property
    def U(self) -> npt.NDArray[np.float64]:
        """Left singular vectors (m, m)."""
    @property
    def V(self) -> npt.NDArray[np.float64]:
        """Right singular vectors (n, n)."""
    @property
    def rank(self) -> int:
        """Rank under :attr:`rank_tolerance`."""
    @property
    def corank(self) -> int:
        """``m - rank``."""
    @property
    def rank_tolerance(self) -> float:
        """Absolute rank tolerance ``rank_rtol * sigma_1``."""
    @property
    def near_singular_threshold(self) -> float:
        """Absolute near-singular threshold ``threshold * sigma_1``."""
    @property
    def singular_directions(self) -> npt.NDArray[np.float64]:
        """Lost directions ``u`` (m, corank), canonical signs; the one being lost when near
        singular."""
    @property
    def direction(self) -> npt.NDArray[np.float64]:
        """The first singular direction ``u`` (m,)."""
    @property
    def null_space(self) -> npt.NDArray[np.float64]:
        """Null-space basis of J: the last ``n - rank`` columns of V."""
    @property
    def feasible_direction(self) -> npt.NDArray[np.float64] | None:
        """``sign(A) u`` for a fold: the only side the tool can leave toward."""
    @property
    def K(self) -> npt.NDArray[np.float64] | None:
        """Regular rows of ``U^T J`` (r, n)."""
    @property
    def L(self) -> npt.NDArray[np.float64] | None:
        """Lost rows ``u^T J`` (corank, n)."""
    @property
    def K_p(self) -> npt.NDArray[np.float64] | None:
        """Primary columns of K (r, r)."""
    @property
    def K_s(self) -> npt.NDArray[np.float64] | None:
        """Secondary columns of K (r, n - r)."""
    @property
    def M(self) -> npt.NDArray[np.float64] | None:
        """``P [K_p^-1; 0]`` (n, r)."""
    @property
    def N(self) -> npt.NDArray[np.float64] | None:
        """``P [-K_p^-1 K_s; I]`` (n, n - r)."""
    @property
    def primary_joints(self) -> list[int] | None:
        """Indices of ``q_p``."""
    @property
    def secondary_joints(self) -> list[int] | None:
        """Indices of ``q_s``."""
    @property
    def partition(self) -> list[str] | None:
        """Names of the secondary joints ``q_s``."""
    @property
    def Theta(self) -> npt.NDArray[np.float64] | None:
        """``Theta[k, j] = u^T dJ_j/dq_k`` per singular direction (corank, n, n)."""
    @property
    def A(self) -> float | npt.NDArray[np.float64] | None:
        """``A = N^T Theta N`` for the chosen partition: a float when corank 1 and n = m, else
        (n - r, n - r), or (corank, n - r, n - r) for corank >= 2."""
    @property
    def A_unit(self) -> float | npt.NDArray[np.float64] | None:
        """``A`` for an orthonormal null basis (``A / |N|^2`` when n = m); shapes as :attr:`A`."""
    @property
    def A_eigenvalues(self) -> npt.NDArray[np.float64] | None:
        """Eigenvalues of each ``A_unit``, ascending (corank, n - r)."""
    @property
    def zero_tolerance(self) -> float | None:
        """Absolute tolerance under which ``A``, ``c`` and ``T0`` count as zero (``kappa``:
        under ``zero_tolerance * (1 + 3 |w0|)``)."""
    @property
    def third_order(self) -> dict[str, npt.NDArray[np.float64] | float] | None:
        """Where ``A`` vanishes, the fibre ``q0 + sN + s^2 w0 / 2`` of the regular rows
        (THEORY.md §6): ``"direction"`` (unit null direction, (n,)), ``"c"`` (``Theta_sym N``,
        (n,)), ``"T0"`` (float), ``"w0"`` (the curvature that holds the regular rows, (n,)) and
        ``"kappa"`` (``T0 + 3 c.w0``, the cubic coefficient of ``d``: ``d ~ kappa s^3 / 6``) and
        ``"kappa_tolerance"`` (under which ``kappa`` counts as zero)."""
    @property
    def two_sided_cause(self) -> str | None:
        """``"indefinite_A"`` (redundant arms) or ``"cusp"`` (``A = 0``, ``kappa != 0``) for a
        two-sided singularity."""
    @property
    def degenerate_terms(self) -> str | None:
        """Which terms vanish, for a degenerate singularity."""
    @property
    def self_motion_tangent(self) -> npt.NDArray[np.float64] | None:
        """For a self-motion, the unit null direction (n,) the curve of singular configurations
        with one tool pose starts along."""
    @property
    def cone(self) -> ReachableCone | None:
        """Corank >= 2: the cone of lost directions reachable at second order (THEORY.md §7)."""
    def coefficients(self, ydot: Sequence[float]) -> list[tuple[npt.NDArray[np.float64], float]]:
        """``(B, C)`` per singular direction for regular task rates ``ydot`` (length r)."""

@final
class LimitViolation:
    """A joint value outside the joint's limits (:attr:`Analysis.limit_violations`)."""

    @property
    def joint(self) -> int:
        """Index of the joint (0-based)."""
    @property
    def name(self) -> str:
        """Name of the joint."""
    @property
    def value(self) -> float:
        """Its value in the configuration (radians, metres)."""
    @property
    def lower(self) -> float:
        """Lower limit."""
    @property
    def upper(self) -> float:
        """Upper limit."""

@final
class Escape:
    """Joint motion out of a singularity (:meth:`Robot.escape`)."""

    @property
    def feasibility(self) -> str:
        """``"feasible"``, ``"infeasible"``, ``"undecided"`` or ``"after_reconfiguration"``
        (a self-motion: not reachable locally with the regular rows held, but from the end of
        :attr:`reconfiguration`, reached with the tool at rest)."""
    @property
    def feasible(self) -> bool:
        """Whether the direction can be taken from ``q`` itself (``feasibility == "feasible"``)."""
    @property
    def order(self) -> int:
        """1 (ordinary motion, also after a reconfiguration), 2 (second order) or 3 (the cusp's
        cubic of THEORY.md §6); 0 when undecided."""
    @property
    def qdot(self) -> npt.NDArray[np.float64]:
        """Joint rate (n,)."""
    @property
    def qddot(self) -> npt.NDArray[np.float64]:
        """Joint acceleration (n,); after a reconfiguration, at its end ``reconfiguration["q"]``."""
    @property
    def qdddot(self) -> npt.NDArray[np.float64]:
        """Joint jerk (n,) of the order-3 cusp path (holds the regular rows at third order);
        zero otherwise."""
    @property
    def predicted(self) -> float:
        """Predicted acceleration (orders 1 and 2) or jerk (order 3) of the tool along
        :attr:`direction`, the requested direction: ``magnitude`` where the motion realises the
        request (orders 1 and 2; after a reconfiguration, from rest at its end),
        ``magnitude * (u @ direction)**2`` at order 3 (the cubic moves the tool along ``u``
        only); 0 when infeasible or undecided. A feasible escape never reads negative."""
    @property
    def direction(self) -> npt.NDArray[np.float64]:
        """The requested direction, normalised (m,): what :attr:`predicted` refers to."""
    @property
    def reason(self) -> str:
        """What was decided, in words."""
    @property
    def reconfiguration(self) -> dict[str, npt.NDArray[np.float64] | float] | None:
        """For ``"after_reconfiguration"``: the walk along the self-motion with the tool at rest,
        ``{"q"`` (end configuration, (n,)), ``"joint_travel"`` (``q - q0``, (n,)),
        ``"arc_length"`` (joint-space length), ``"pose_drift"`` (largest change of the task
        map on the way, rounding only), ``"qdot_after"`` (joint rate at the end that moves the
        tool along the unit direction at unit speed, every row exact, (n,)),
        ``"residual_alignment"`` (``|u.v|`` at the end), ``"tangent"`` (the unit joint direction it
        starts along)``}``; ``None`` otherwise."""

@final
class ReachableCone:
    """The cone of lost directions reachable at second order at a corank >= 2 singularity,
    the regular rows held (THEORY.md §7; :attr:`Analysis.cone`).

    The tool starts along ``U_l Q(x)``, ``Q(x) = (x^T A_1 x, ..., x^T A_k x)`` for unit null
    coordinates ``x``. The basis ``U_l`` of the lost subspace is arbitrary (any rotation of it
    is an equally valid SVD); the cone does not depend on it.
    """

    @property
    def lost_directions(self) -> npt.NDArray[np.float64]:
        """The lost directions ``U_l`` (m, k), canonical signs: the basis of :attr:`forms`."""
    @property
    def null_basis(self) -> npt.NDArray[np.float64]:
        """Orthonormal null basis (n, p) that the null coordinates ``x`` refer to."""
    @property
    def forms(self) -> npt.NDArray[np.float64]:
        """``A_i = Q^T Theta_sym(u_i) Q`` per lost direction (k, p, p)."""
    @property
    def is_degenerate(self) -> bool:
        """Whether every form vanishes (the cone is ``{0}`` at second order, nothing decided)."""
    def half_space(self) -> tuple[float, npt.NDArray[np.float64]]:
        """The half-space that best contains the cone.

        Returns
        -------
        margin : float
            ``max over unit v of lambda_min(sum_i v_i A_i)`` (units of ``A``): positive when
            the cone lies strictly inside the half-space ``axis . y > 0``.
        axis : ndarray, shape (m,)
            The task-space direction ``U_l v`` of the best ``v``.
        """
    def reach(
        self, direction: npt.ArrayLike
    ) -> (
        tuple[Literal["inside"], npt.NDArray[np.float64]]
        | tuple[Literal["outside", "undecided"], None]
    ):
        """Whether the tool can start along a task direction with the regular rows held.

        Parameters
        ----------
        direction : array_like, shape (m,)
            Task-space direction; only its component in the lost subspace counts.

        Returns
        -------
        tuple
            ``("inside", null_rate)`` with the unit joint rate (n,) that starts the tool along
            it, ``("outside", None)``, or ``("undecided", None)`` on the cone's boundary (or
            for a degenerate cone, or a direction with no lost component).

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``direction``.
        """
    def separating_functional(self, direction: npt.ArrayLike) -> npt.NDArray[np.float64] | None:
        """A functional that certifies a task direction outside the cone, where one is found.

        A functional ``lam`` of the lost coordinates with ``sum_i lam_i A_i`` positive
        semidefinite holds every image in the half-space ``lam . z >= 0``; a direction with
        ``lam . y <= -5e-3 |lam| |y|`` then makes a cosine under the outside cosine of
        :meth:`reach` with all of it (:meth:`certifies_outside`). Found by the ellipsoid method on
        ``lam . y = -1``, where ``lambda_min(sum_i lam_i A_i)`` is concave.

        Parameters
        ----------
        direction : array_like, shape (m,)
            Task-space direction; only its component in the lost subspace counts.

        Returns
        -------
        ndarray, shape (m,), or None
            The functional in task space (its lost coordinates are ``U_l^T`` of it); ``None``
            where none is found: inside the cone, on its boundary, within the convex hull of a
            cone that is not convex, for a degenerate cone or a direction with no lost component.

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``direction``.
        """
    def certifies_outside(self, functional: npt.ArrayLike, direction: npt.ArrayLike) -> bool:
        """Whether ``functional`` certifies that ``direction`` lies outside the cone: its lost
        coordinates ``lam`` have ``lam . y <= -5e-3 |lam| |y|`` and ``sum_i lam_i A_i`` factors
        by Cholesky with a slack of ``1e-12 p |lam|`` times the forms' scale. Then :meth:`reach`
        says ``"outside"``; one factorisation of a (p, p) matrix instead of a search.

        Parameters
        ----------
        functional, direction : array_like, shape (m,)
            Task-space vectors; only their components in the lost subspace count.

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``functional`` or ``direction``.
        """
    def coverage(self, samples: int = 400) -> float:
        """Fraction of the lost directions (uniform on the unit sphere of the lost subspace)
        inside the cone, from ``samples`` deterministic draws; 0 for a degenerate cone."""

@final
class Classifier:
    """The batch classification prepared once, for configurations that come one at a time (a
    planner's states, a controller's cycles).

    :meth:`classify` gives for one configuration what :meth:`Robot.classify` gives for its row,
    the same bits, without preparing the classification on each call or building
    :meth:`Robot.analyze`'s matrices. For many configurations at once, :meth:`Robot.classify` is
    faster still.

    Parameters
    ----------
    robot : Robot
    task, threshold, rank_rtol
        As :meth:`Robot.analyze`.

    Raises
    ------
    InvalidParameterError
        For options out of range.

    Examples
    --------
    >>> import singid
    >>> classifier = singid.Classifier(singid.Robot.catalog("ur5"))
    >>> result = classifier.classify([0.3, -1.0, 0.0, 0.4, 1.1, 0.2])
    >>> code, direction = result.get("class"), result.get("feasible_direction")
    >>> singid.CLASS_NAMES[code], direction.shape
    ('fold', (6,))
    """

    def __new__(
        cls,
        robot: Robot,
        *,
        task: _Task = None,
        threshold: float | None = None,
        rank_rtol: float | None = None,
    ) -> Classifier: ...
    @property
    def robot(self) -> Robot:
        """The robot."""
    @property
    def task_rows(self) -> list[int]:
        """The rows of ``[vx, vy, vz, wx, wy, wz]`` it classifies for."""
    def classify(self, q: npt.ArrayLike) -> dict[str, Any]:
        """Classify one configuration, with the GIL released.

        Parameters
        ----------
        q : array_like, shape (n,)
            The configuration.

        Returns
        -------
        dict
            The entries of :meth:`Robot.classify` for one row: ``"class"`` (int, index into
            :data:`CLASS_NAMES`), ``"sigma_min"`` (float), ``"corank"`` (int),
            ``"feasible_direction"`` ((m,) float64, zeros unless fold), ``"a_unit"``,
            ``"manipulability"`` and ``"condition_number"`` (float).

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``q``.
        """

@final
class Servo:
    """A singularity-aware velocity servo: task twist in, joint rate out, every cycle
    (THEORY.md §11).

    Outside the band ``sigma_min <= band * sigma_1`` it is the exact inverse (``J^-1 v``, or the
    minimum-norm rate for redundant arms). Inside it the command's regular part is tracked
    exactly, and its component along a lost direction is realised the way the singularity
    allows: at a fold toward ``f = sign(A) u`` by the second-order null motion (the component
    toward ``-f`` is not amplified: ``"blocked"``), at a self-motion by reconfiguring along it
    with the tool at rest until the command lies in the range of J, near a self-motion but off
    it by turning the lost direction away from the command while the regular rows are tracked
    (``"turning"``), at corank >= 2 through the reachable cone. The rate is continuous across the band's edge; speed and acceleration limits
    scale the whole rate; no joint is commanded past a position limit.

    Parameters
    ----------
    robot : Robot
    task : the task rows (``"full"``, ``"position"``, ``"orientation"`` or row indices); by
        default the robot's.
    max_joint_speed : float or (n,) positive limits (``inf``: none on that joint), or None for
        the robot's velocity limits (a URDF's ``<limit velocity>``), none where it has none.
    max_joint_acceleration : float or (n,) positive limits (``inf``: none on that joint), or
        None.
    band : float in (0, 1), the singular band relative to ``sigma_1`` (default 2e-2).
    ramp_time : seconds in which the second-order motion builds the commanded speed along a
        lost direction (default 0.1).
    reconfiguration_speed : largest joint speed of a self-motion reconfiguration (default 3.0).
    position_limits : whether the robot's joint limits are respected (default True).

    Examples
    --------
    >>> import singid
    >>> robot = singid.Robot.catalog("ur5")
    >>> servo = singid.Servo(robot, max_joint_speed=3.0)
    >>> step = servo.step([0.3, -1.0, 0.0, 0.4, 1.1, 0.2], [0.0, 0.0, 0.05, 0.0, 0.0, 0.0], 0.002)
    >>> step.qdot.shape
    (6,)
    """

    def __new__(
        cls,
        robot: Robot,
        *,
        task: str | Sequence[int] | None = None,
        max_joint_speed: float | npt.ArrayLike | None = None,
        max_joint_acceleration: float | npt.ArrayLike | None = None,
        band: float = 2e-2,
        ramp_time: float = 0.1,
        reconfiguration_speed: float = 3.0,
        position_limits: bool = True,
    ) -> Servo: ...
    @property
    def robot(self) -> Robot:
        """The robot."""
    @property
    def task_rows(self) -> list[int]:
        """The rows of ``[vx, vy, vz, wx, wy, wz]`` the twist is given in."""
    @property
    def max_joint_speed(self) -> npt.NDArray[np.float64] | None:
        """The joint speed limits in force (n,), ``inf`` where a joint has none: the option's,
        else the robot's velocity limits; None where neither gives one."""
    def reset(self) -> None:
        """Forget the previous rate and the null motion's sign (a new motion from rest)."""
    def step(self, q: npt.ArrayLike, twist: npt.ArrayLike, dt: float) -> ServoStep:
        """The joint rate for the task twist ``twist`` (m,), base frame, at ``q`` (n,), for a
        cycle of ``dt`` seconds.

        Raises ``ShapeError`` or ``NonFiniteError`` for a bad ``q`` or ``twist``,
        ``InvalidParameterError`` for a ``dt`` that is not positive, and ``NonFiniteError``
        naming the joint rate where a twist of finite entries is too large for its rate."""

@final
class ServoStep:
    """The result of one :meth:`Servo.step`."""

    @property
    def qdot(self) -> npt.NDArray[np.float64]:
        """Joint rate (n,)."""
    @property
    def status(self) -> str:
        """``"tracking"``, ``"near_singular"``, ``"escaping"``, ``"reconfiguring"``,
        ``"turning"``, ``"blocked"`` or ``"fallback"``."""
    @property
    def details(self) -> dict[str, Any]:
        """The status's values: ``sigma_ratio``, ``direction`` and ``order`` (escaping),
        ``direction`` (blocked: the one that cannot be taken), ``alignment`` (reconfiguring,
        turning: ``|u . v|/|v|``), ``reason`` (fallback)."""
    @property
    def limit_scale(self) -> float:
        """The factor (<= 1) by which the speed and acceleration limits scaled the rate."""
    @property
    def joint_limit(self) -> int | None:
        """The joint whose position limit stopped the rate, if one did."""

@final
class AccelerationRoots:
    """Real roots of the quadratic of THEORY.md §4 (:meth:`Robot.feasible_acceleration`)."""

    @property
    def roots(self) -> npt.NDArray[np.float64]:
        """Real roots ``qs_dot`` (0, 1 or 2), ascending."""
    @property
    def joint_rates(self) -> npt.NDArray[np.float64]:
        """``qdot = M Y_dot + N qs_dot`` per root (k, n)."""
    @property
    def coefficients(self) -> tuple[float, float, float]:
        """``(A, B, C)``."""
    @property
    def feasible(self) -> bool:
        """Whether a real root exists."""

@final
class Family:
    """A family of singular configurations found by :meth:`Robot.find_singularities`.

    One singular set, or several with the same defining joints and class. Its class is the
    class of :attr:`analysis`, the analysis at :attr:`representative`.
    """

    @property
    def joints(self) -> list[int]:
        """The joints (0-based indices, ascending) whose values define the set near the
        configurations found: the support of the set's normal. Empty when ``sigma_min`` has
        no first-order normal there."""
    @property
    def joint_names(self) -> list[str]:
        """Names of :attr:`joints`."""
    @property
    def values(self) -> list[float]:
        """For a one-joint family, the distinct values of that joint on the set, ascending
        (revolute: modulo 2π in ``(-π, π]``, radians; prismatic: metres); empty otherwise."""
    @property
    def condition(self) -> str:
        """The defining condition in words: ``"joint3 = 0 or π"``,
        ``"f(joint2, joint3, joint4) = 0"``; ``" (corank 2)"`` is appended for crossings."""
    @property
    def representative(self) -> npt.NDArray[np.float64]:
        """The first configuration, in sample order, that landed in the family (n,)."""
    @property
    def count(self) -> int:
        """How many samples landed in the family."""
    @property
    def classification(self) -> str:
        """``"fold"``, ``"two_sided"``, ``"degenerate"``, ``"higher_corank"`` or
        ``"self_motion"``."""
    @property
    def corank(self) -> int:
        """Corank of the representative."""
    @property
    def analysis(self) -> Analysis:
        """:meth:`Robot.analyze` at :attr:`representative`, with the search's options."""

@final
class TrajectoryEvent:
    """One event along a trajectory (:meth:`Robot.check_trajectory`)."""

    @property
    def kind(self) -> Literal["crossing", "touch", "near_approach"]:
        """``"crossing"`` (``det J`` changes sign), ``"touch"`` (the singular set reached without a
        located sign change) or ``"near_approach"`` (a local minimum of ``sigma_min/sigma_1``
        under the threshold, not singular)."""
    @property
    def index(self) -> float:
        """Fractional sample index of :attr:`q` (sample ``a`` plus the segment parameter ``s``)."""
    @property
    def samples(self) -> tuple[int, int]:
        """The samples around the event, ``(first, last)``; equal for an event at a sample."""
    @property
    def time(self) -> float:
        """Time of :attr:`q` (linear between samples; the sample index without times)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The located configuration ``q*`` (n,)."""
    @property
    def qdot(self) -> npt.NDArray[np.float64]:
        """The trajectory's joint velocity at :attr:`q` (n,): the difference quotient of its
        segment."""
    @property
    def sigma_ratio(self) -> float:
        """``sigma_min/sigma_1`` at :attr:`q`."""
    @property
    def analysis(self) -> Analysis:
        """:meth:`Robot.analyze` at :attr:`q`, with the check's options."""
    @property
    def verdict(self) -> Literal["feasible", "infeasible", "undecided"] | None:
        """``"feasible"``, ``"infeasible"`` or ``"undecided"``: whether the tool path can pass
        through :attr:`q`; ``None`` for a near approach."""
    @property
    def reason(self) -> str:
        """The verdict in words (empty for a near approach)."""
    @property
    def ydot(self) -> npt.NDArray[np.float64] | None:
        """The trajectory's regular task rates ``Y_dot = K qdot`` (r,) at a fold; ``None``
        otherwise."""
    @property
    def coefficients(
        self,
    ) -> (
        tuple[float, float, float]
        | tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], float]
        | None
    ):
        """``(A, B, C)`` of ``d'' = qs_dot^T A qs_dot + B qs_dot + C`` where the quadratic decided
        (a fold the tool moves through): floats for a non-redundant arm, ``(A (k, k), B (k,),
        C)`` arrays for a redundant one; ``None`` otherwise."""
    @property
    def roots(self) -> list[float] | None:
        """Real roots ``qs_dot`` of ``A qs_dot**2 + B qs_dot + C = 0`` (non-redundant fold,
        ascending); ``None`` otherwise."""
    @property
    def least(self) -> float | None:
        """Redundant fold: ``sign(A) (C - B A^-1 B^T / 4)``, the least value of ``sign(A) d''`` over
        the null rates (<= 0: a root exists); ``None`` otherwise."""
    @property
    def trajectory_dddot(self) -> float | None:
        """``d'' = qdot^T Theta_sym qdot`` of the trajectory itself along ``u`` (corank 1);
        ``None`` otherwise."""

@final
class TrajectoryReport:
    """What :meth:`Robot.check_trajectory` found."""

    @property
    def events(self) -> list[TrajectoryEvent]:
        """The events (crossings, touches, near approaches) in trajectory order."""
    @property
    def task_rows(self) -> list[int]:
        """Task rows of ``[vx, vy, vz, wx, wy, wz]``."""
    @property
    def samples(self) -> int:
        """Number of samples."""
    @property
    def crossings(self) -> int:
        """Number of crossings and touches."""
    @property
    def infeasible(self) -> int:
        """Number of crossings and touches whose verdict is ``"infeasible"``."""
    @property
    def unresolved(self) -> list[dict[str, Any]]:
        """Segments not searched to the resolution (more than ``max_pieces`` pieces): dicts with
        ``"samples"`` (the two samples), ``"length"`` (joint-space length) and ``"finest"``
        (shortest piece reached). Any of them fails the check."""
    @property
    def evaluations(self) -> int:
        """Configurations evaluated by the search between and at the samples."""
    @property
    def longest_segment(self) -> float:
        """The longest segment: the largest joint-space distance between consecutive samples."""
    @property
    def resolution(self) -> float:
        """The resolution the segments were searched to (the ``resolution`` option, or its
        default)."""
    @property
    def max_pieces(self) -> int:
        """The budget of pieces per segment (the ``max_pieces`` option, or its default)."""
    @property
    def passes(self) -> bool:
        """Whether the trajectory passes: no infeasible crossing and no unresolved segment."""

class SingidError(ValueError):
    """Base class of every error singid raises (a ``ValueError``)."""

class ShapeError(SingidError):
    """An array has the wrong number of dimensions or the wrong length."""

class NonFiniteError(SingidError):
    """A configuration, parameter or matrix entry is NaN or infinite."""

class InvalidParameterError(SingidError):
    """An option or parameter is outside the range it accepts."""

class UrdfError(SingidError):
    """A URDF description cannot be turned into a serial chain."""

class UrdfParseError(UrdfError):
    """The URDF text is malformed, or an existing file cannot be read."""

class MissingFileError(FileNotFoundError, SingidError):
    """A file to read does not exist (a FileNotFoundError and a SingidError).

    ``errno``, ``strerror`` and ``filename`` are set as for the ``FileNotFoundError`` of
    ``open``.
    """

class UnsupportedJointError(UrdfError):
    """A joint type that a serial chain cannot hold (floating, planar, spherical, ...)."""

class MimicJointError(UrdfError):
    """A URDF joint on the chain mimics another joint."""

class UnknownLinkError(UrdfError):
    """A link (or Pinocchio frame) that the model does not define.

    Attributes
    ----------
    link : str
        The requested name.
    candidates : list of str
        The model's links (frames) in file (model) order, at most :data:`MAX_LISTED`.
    omitted : int
        How many more the model has.
    """

    link: str
    candidates: list[str]
    omitted: int

class NotATreeError(UrdfError):
    """The URDF's links do not form a tree."""

class NoPathError(UrdfError):
    """No kinematic path leads from the base link down to the tip link."""

class AmbiguousTipError(UrdfError):
    """The tip link was not given and the URDF tree has several leaves.

    Attributes
    ----------
    candidates : list of str
        The leaves below the base link in file order, at most :data:`MAX_LISTED`.
    omitted : int
        How many more leaves there are.
    """

    candidates: list[str]
    omitted: int

class UnknownRobotError(SingidError):
    """A catalog name that singid does not know."""

class UnknownJointError(SingidError):
    """A joint name that the robot does not have."""

class NotSingularError(SingidError):
    """The configuration is not singular where the operation needs a singular one."""

class SingularPartitionError(SingidError):
    """The chosen partition makes K_p singular."""

@final
class Robot:
    """A serial robot arm: base transform, revolute and prismatic joints, tool transform.

    Poses and Jacobians are expressed in the *base frame* (the world frame of a URDF). The
    tool frame is ``base · Π(origin_i · motion_i(q_i)) · flange · tool``; its origin is the
    *tool point* at which Jacobians are taken. Lengths are in metres, angles in radians.

    Robots are immutable: ``with_base`` and ``with_tool`` return new robots. Build one with
    :meth:`from_dh`, :meth:`from_urdf`, :meth:`from_pinocchio`, :meth:`from_joints` or
    :meth:`catalog`.

    Every method taking ``q`` accepts one configuration (1-D, length ``n``) or a batch of
    shape ``(N, n)``; for a batch the result gains a leading axis of length ``N``. Any
    array-like that converts to ``float64`` is accepted, in any memory layout.
    """

    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Callable[[_RobotState], Robot], tuple[_RobotState]]:
        """Pickle support: the robot's description travels, not a pointer.

        Returns
        -------
        tuple
            ``(_robot_from_state, (state,))``; ``state`` is a dict of built-in values (name,
            joints with kind, origin, axis and limits, flange, base, tool, default task).
            Transforms are stored as translation and unit quaternion, exactly as held, so the
            unpickled robot gives bit-identical results.
        """
    @staticmethod
    def from_dh(
        a: npt.ArrayLike,
        alpha: npt.ArrayLike,
        d: npt.ArrayLike,
        theta: npt.ArrayLike,
        joint_types: str | list[str] | None = None,
        convention: _ConventionName = "standard",
        names: list[str] | None = None,
        limits: npt.ArrayLike | None = None,
        name: str = "dh",
    ) -> Robot:
        """Build a robot from a Denavit–Hartenberg table, base to tip.

        Parameters
        ----------
        a, alpha, d, theta : array_like, shape (n,)
            The DH columns. For a revolute joint ``theta`` is the offset added to ``q``; for
            a prismatic joint ``d`` is. In the modified convention row ``i`` holds
            ``a_{i-1}`` and ``alpha_{i-1}``.
        joint_types : str or list of str, optional
            ``"PRRRRR"``-style string, or a list of ``"revolute"``/``"prismatic"``.
            All revolute by default.
        convention : {"standard", "modified"}
            Standard (distal) DH, ``Rz(θ) Tz(d) Tx(a) Rx(α)``, or modified (Craig)
            ``Rx(α) Tx(a) Rz(θ) Tz(d)``.
        names : list of str, optional
            Unique joint names; ``joint1``, ``joint2``, ... by default.
        limits : array_like, shape (n, 2), optional
            Lower and upper bound per joint; a row ``(-inf, inf)`` means unlimited.
        name : str
            The robot's name.

        Returns
        -------
        Robot
            The end link is the last DH frame; base and tool transforms are the identity.

        Raises
        ------
        ShapeError
            If the columns, ``joint_types``, ``names`` or ``limits`` do not have ``n`` rows.
        NonFiniteError
            If a DH entry is NaN or infinite, or a limit NaN.
        InvalidParameterError
            For an empty table, an unknown joint type or convention, duplicate names, or a
            lower limit above the upper one.
        """

    @staticmethod
    def from_urdf(
        path_or_text: str | os.PathLike[str],
        base: str | None = None,
        tip: str | None = None,
        xacro_args: Mapping[str, str] | None = None,
    ) -> Robot:
        """Load the serial chain from ``base`` to ``tip`` of a URDF or xacro description.

        Parameters
        ----------
        path_or_text : str or os.PathLike
            URDF text (a string starting with ``<`` after whitespace) or the path of a file.
            A path ending in ``.xacro`` is expanded first by the ``xacro`` package
            (``pip install xacro``). A ``pinocchio.Model`` is not accepted: use
            :meth:`from_pinocchio`.
        base : str, optional
            Base link; the root of the URDF tree by default.
        tip : str, optional
            Tip link; the tree's only leaf by default.
        xacro_args : mapping of str to str, optional
            Values of a xacro file's ``<xacro:arg>`` arguments (xacro's ``name:=value``).

        Returns
        -------
        Robot
            Revolute, continuous and prismatic joints of the chain become joints; fixed ones
            are folded into the transforms. Base and tool transforms are the identity.

        Raises
        ------
        MissingFileError
            If the file does not exist (also a ``FileNotFoundError``).
        UrdfError
            Or one of its subclasses: ``UrdfParseError`` (malformed text, a file that cannot
            be read, a xacro file that xacro cannot expand), ``UnsupportedJointError``,
            ``MimicJointError``, ``UnknownLinkError`` (its ``candidates`` lists the links),
            ``NotATreeError``, ``NoPathError``, ``AmbiguousTipError`` (its ``candidates``
            lists the leaves).
        InvalidParameterError
            If ``xacro_args`` is given for input that is not a xacro file.
        ModuleNotFoundError
            For a xacro file when the ``xacro`` package is not installed.
        TypeError
            If ``path_or_text`` is neither a str nor a path (the message names
            :meth:`from_pinocchio` for a Pinocchio model).
        """

    @staticmethod
    def from_pinocchio(model: Any, frame: str | int) -> Robot:
        """Build the serial chain from the universe to ``frame`` of a Pinocchio model.

        Pinocchio (``pip install pin``) is imported when this is called; the conversion is
        :func:`singid.pinocchio.robot_from_model`, which lists the joint types it accepts.

        Parameters
        ----------
        model : pinocchio.Model
            The model, for example from ``pinocchio.buildModelFromUrdf``.
        frame : str or int
            Name or index of the frame at the chain's end.

        Returns
        -------
        Robot
            The joints from the universe to the frame's parent joint, with Pinocchio's
            placements, axes, limits and names; the flange is the frame's placement. Poses
            and Jacobians are in Pinocchio's world frame: ``jacobian(q, "base")`` equals
            ``pinocchio.computeFrameJacobian(model, data, q, frame_id, LOCAL_WORLD_ALIGNED)``.
            :func:`singid.pinocchio.chain_configuration` converts Pinocchio's ``q``.

        Raises
        ------
        ModuleNotFoundError
            If Pinocchio is not installed.
        TypeError
            If ``model`` is not a ``pinocchio.Model`` or ``frame`` neither a str nor an int.
        UnknownLinkError
            If the model has no such frame (``candidates`` lists the model's frames).
        UnsupportedJointError
            For a free-flyer, spherical, planar or other joint that is not revolute or
            prismatic on the chain.
        InvalidParameterError
            If the frame is fixed to the universe.
        """

    @staticmethod
    def from_joints(
        origins: Sequence[npt.ArrayLike],
        axes: Sequence[npt.ArrayLike],
        joint_types: str | list[str] | None = None,
        names: list[str] | None = None,
        limits: npt.ArrayLike | None = None,
        flange: npt.ArrayLike | None = None,
        name: str = "chain",
    ) -> Robot:
        """Build a robot from its joints, base to tip.

        Joint ``i``'s frame sits at ``origins[i]`` in the frame of joint ``i - 1`` after
        that joint's motion (in the base frame for the first joint); the joint then turns
        about, or slides along, ``axes[i]`` through its frame's origin. The tool frame is
        ``Π(origin_i · motion_i(q_i)) · flange``.

        Parameters
        ----------
        origins : sequence of array_like, each shape (4, 4)
            Homogeneous rigid transforms (metres).
        axes : sequence of array_like, each shape (3,)
            Joint axes in the joint frames, any non-zero length (they are normalised).
        joint_types : str or list of str, optional
            ``"PRRRRR"``-style string, or a list of ``"revolute"``/``"prismatic"``.
            All revolute by default.
        names : list of str, optional
            Unique joint names; ``joint1``, ``joint2``, ... by default.
        limits : array_like, shape (n, 2), optional
            Lower and upper bound per joint; a row ``(-inf, inf)`` means unlimited.
        flange : array_like, shape (4, 4), optional
            Fixed transform from the last joint frame to the end link; the identity by
            default.
        name : str
            The robot's name.

        Returns
        -------
        Robot
            Base and tool transforms are the identity.

        Raises
        ------
        ShapeError
            If a transform is not 4×4, an axis not of length 3, or ``axes``,
            ``joint_types``, ``names`` or ``limits`` do not have one entry per origin.
        NonFiniteError
            For a non-finite transform or axis entry, or a NaN limit.
        InvalidParameterError
            For no joints, a zero axis, a transform that is not rigid, an unknown joint type,
            duplicate names, or a lower limit above the upper one.
        """

    @staticmethod
    def catalog(name: str, **params: float) -> Robot:
        """Build a robot of the built-in catalog.

        Parameters
        ----------
        name : str
            One of :func:`catalog_names` (case-insensitive).
        **params : float
            Numeric parameters: ``paper`` takes ``a1``, ``a2``, ``d4``; ``planar2r`` takes
            ``l1``, ``l2``; ``planar3r`` takes ``l1``, ``l2``, ``l3``.

        Returns
        -------
        Robot

        Raises
        ------
        UnknownRobotError
            For a name that is not in the catalog.
        InvalidParameterError
            For a parameter the robot does not take or a value it rejects.
        """

    @property
    def dof(self) -> int:
        """Number of joints ``n``."""

    @property
    def name(self) -> str:
        """The robot's name."""

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""

    @property
    def joint_types(self) -> list[str]:
        """Joint types, base to tip: ``"revolute"`` or ``"prismatic"``."""

    @property
    def limits(self) -> npt.NDArray[np.float64]:
        """Joint limits, shape ``(n, 2)`` (lower, upper); ``±inf`` for an unlimited joint."""

    @property
    def base(self) -> npt.NDArray[np.float64]:
        """Base transform, 4×4 homogeneous: placement of the first joint's parent frame."""

    @property
    def tool(self) -> npt.NDArray[np.float64]:
        """Tool transform in the end link, 4×4 homogeneous."""

    @property
    def flange(self) -> npt.NDArray[np.float64]:
        """Fixed transform from the last joint frame to the end link, 4×4 homogeneous."""

    def with_base(self, transform: npt.ArrayLike) -> Robot:
        """Return the same robot with another base transform.

        Parameters
        ----------
        transform : array_like, shape (4, 4)
            Homogeneous rigid transform: last row ``[0, 0, 0, 1]``, rotation block
            orthonormal with determinant +1 (to 1e-6; it is re-normalised).

        Returns
        -------
        Robot

        Raises
        ------
        ShapeError
            Unless the shape is ``(4, 4)``.
        NonFiniteError
            For a NaN or infinite entry.
        InvalidParameterError
            If the matrix is not a rigid transform.
        """

    def with_tool(self, transform: npt.ArrayLike) -> Robot:
        """Return the same robot with another tool transform (tool frame in the end link).

        Parameters
        ----------
        transform : array_like, shape (4, 4)
            Homogeneous rigid transform, checked as in :meth:`with_base`.

        Returns
        -------
        Robot

        Raises
        ------
        ShapeError, NonFiniteError, InvalidParameterError
            As :meth:`with_base`.
        """

    def fk(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Forward kinematics: the tool pose in the base frame.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
            Joint values (radians, metres).

        Returns
        -------
        ndarray, shape (4, 4) or (N, 4, 4)
            Homogeneous transform ``T`` with ``T @ p_tool = p_base``.

        Raises
        ------
        ShapeError
            If ``q`` has another shape.
        NonFiniteError
            If ``q`` has a NaN or infinite entry.
        """

    def joint_frames(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Pose of every joint frame in the base frame, after its motion.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)

        Returns
        -------
        ndarray, shape (n, 4, 4) or (N, n, 4, 4)

        Raises
        ------
        ShapeError, NonFiniteError
            As :meth:`fk`.
        """

    def jacobian(self, q: npt.ArrayLike, frame: _FrameName = "base") -> npt.NDArray[np.float64]:
        """Geometric Jacobian: column ``j`` is the twist ``[v; ω]`` of a unit rate of joint ``j``.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        frame : {"base", "tool", "spatial"}
            ``"base"``: velocity of the tool point, both vectors in the base frame
            (Pinocchio's ``LOCAL_WORLD_ALIGNED``). ``"tool"``: the same in the tool frame
            (``LOCAL``). ``"spatial"``: velocity of the point at the base origin and angular
            velocity, in the base frame (``WORLD``).

        Returns
        -------
        ndarray, shape (6, n) or (N, 6, n)

        Raises
        ------
        ShapeError, NonFiniteError
            As :meth:`fk`.
        InvalidParameterError
            For an unknown ``frame``.
        """

    def hessian(self, q: npt.ArrayLike, frame: _FrameName = "base") -> npt.NDArray[np.float64]:
        """Kinematic Hessian: ``H[k] = ∂J/∂q_k`` of the Jacobian in ``frame``.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        frame : {"base", "tool", "spatial"}
            As :meth:`jacobian`.

        Returns
        -------
        ndarray, shape (n, 6, n) or (N, n, 6, n)
            ``H[k, r, j] = ∂J[r, j] / ∂q_k``.

        Raises
        ------
        ShapeError, NonFiniteError, InvalidParameterError
            As :meth:`jacobian`.
        """

    def analyze(
        self,
        q: npt.ArrayLike,
        task: _Task = None,
        threshold: float | None = None,
        partition: _Partition = None,
        rank_rtol: float | None = None,
    ) -> Analysis:
        """Identify the configuration ``q``: rank, singular directions and, at a singularity,
        the partition, ``A`` and the class with its feasible direction (THEORY.md §2–§7).

        Parameters
        ----------
        q : array_like, shape (n,)
            One configuration (radians, metres).
        task : {"full", "position", "orientation"} or sequence of int, optional
            Rows of the twist ``[vx, vy, vz, wx, wy, wz]`` (base frame, tool point); default the
            robot's task (all six rows; the planar rows for planar arms).
        threshold : float, optional
            Near-singular threshold relative to ``sigma_1`` (default ``1e-2``).
        partition : sequence of int or str, optional
            The secondary joints ``q_s`` (indices or names); default column pivoting.
        rank_rtol : float, optional
            Relative rank tolerance (default ``1e-4``): ``sigma_i <= rank_rtol * sigma_1``
            counts as zero.

        Returns
        -------
        Analysis

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``q``.
        InvalidParameterError
            For tolerances out of range, a bad task or a forced partition of the wrong size.
        SingularPartitionError
            When the forced partition makes ``K_p`` singular.
        """

    def escape(
        self,
        q: npt.ArrayLike,
        direction: npt.ArrayLike,
        magnitude: float = 1.0,
        task: _Task = None,
        threshold: float | None = None,
        partition: _Partition = None,
        rank_rtol: float | None = None,
    ) -> Escape:
        """Joint motion that starts the tool along ``direction`` from the singular ``q``.

        Parameters
        ----------
        q : array_like, shape (n,)
        direction : array_like, shape (m,)
            Task-space direction (base frame), normalised here.
        magnitude : float
            Requested tool acceleration (orders 1 and 2) or jerk (order 3) along it, > 0.
        task, threshold, partition, rank_rtol
            As :meth:`analyze`.

        Returns
        -------
        Escape
            Follow ``q(t) = q + qdot t + qddot t**2 / 2 + qdddot t**3 / 6`` for small ``t``;
            for ``"after_reconfiguration"`` first walk to ``reconfiguration["q"]`` (tool at
            rest), then start from there.

        Raises
        ------
        NotSingularError
            When ``q`` is not singular.
        ShapeError, NonFiniteError, InvalidParameterError
            For a bad ``q``, ``direction`` or ``magnitude``.
        """

    def feasible_acceleration(
        self,
        q: npt.ArrayLike,
        ydot: npt.ArrayLike,
        dddot: float,
        task: _Task = None,
        threshold: float | None = None,
        partition: _Partition = None,
        rank_rtol: float | None = None,
    ) -> AccelerationRoots:
        """Solve ``A qs_dot**2 + B qs_dot + (C - dddot) = 0`` at the singular ``q``
        (THEORY.md §4).

        Parameters
        ----------
        q : array_like, shape (n,)
        ydot : array_like, shape (m - 1,)
            Regular task rates ``Y_dot``.
        dddot : float
            Requested acceleration along the singular direction ``u``.
        task, threshold, partition, rank_rtol
            As :meth:`analyze`.

        Returns
        -------
        AccelerationRoots

        Raises
        ------
        NotSingularError
            When ``q`` is not singular.
        InvalidParameterError
            For a redundant or corank >= 2 configuration.
        ShapeError, NonFiniteError
            For bad input.
        """

    def feasible_acceleration_for_twist(
        self,
        q: npt.ArrayLike,
        twist: npt.ArrayLike,
        dddot: float,
        task: _Task = None,
        threshold: float | None = None,
        partition: _Partition = None,
        rank_rtol: float | None = None,
    ) -> AccelerationRoots:
        """:meth:`feasible_acceleration` for a task twist instead of the rotated rates.

        ``Y_dot = U_r.T @ twist`` is derived from the analysis at ``q``; the joint rates of the
        result then realise the twist (``J @ joint_rates[i] == twist``).

        Parameters
        ----------
        q : array_like, shape (n,)
        twist : array_like, shape (m,)
            Task twist: the task rows of ``[v; omega]`` in the base frame. It must have no
            component along the lost direction ``u`` (up to ``1e-9 * max|twist|``): no joint
            rate gives one at the singularity; ``dddot`` requests the motion along ``u``.
        dddot : float
            Requested acceleration along the singular direction ``u``.
        task, threshold, partition, rank_rtol
            As :meth:`analyze`.

        Returns
        -------
        AccelerationRoots

        Raises
        ------
        NotSingularError
            When ``q`` is not singular.
        InvalidParameterError
            For a redundant or corank >= 2 configuration, or a twist along ``u``.
        ShapeError, NonFiniteError
            For bad input.
        """

    def classify(
        self,
        q: npt.ArrayLike,
        threshold: float | None = None,
        threads: int | None = None,
        task: _Task = None,
        rank_rtol: float | None = None,
        check_limits: bool = False,
    ) -> dict[str, npt.NDArray[np.generic]]:
        """Classify every row of ``q`` in parallel, with the GIL released.

        Parameters
        ----------
        q : array_like, shape (N, n)
            Configurations, C or Fortran order.
        threshold, task, rank_rtol
            As :meth:`analyze`.
        threads : int, optional
            Worker threads (default: all cores).
        check_limits : bool
            Also check every row against the robot's joint limits (``"within_limits"``).

        Returns
        -------
        dict
            ``"class"`` (uint8, index into :data:`CLASS_NAMES`), ``"sigma_min"`` (float64),
            ``"corank"`` (uint8), ``"feasible_direction"`` ((N, m) float64, zeros unless fold),
            ``"a_unit"`` (float64: for corank 1 the eigenvalue of ``A_unit`` of smallest
            magnitude, NaN otherwise), ``"manipulability"`` and ``"condition_number"``
            (float64, as :attr:`Analysis.manipulability` and
            :attr:`Analysis.condition_number`) and, with ``check_limits``, ``"within_limits"``
            (bool: every joint of the row within its limits).

        Raises
        ------
        ShapeError, NonFiniteError, InvalidParameterError
            For bad input; the message names the first bad row.
        """

    def find_singularities(
        self,
        samples: int = 200,
        seed: int = 0,
        max_newton_steps: int = 50,
        task: _Task = None,
        threshold: float | None = None,
        rank_rtol: float | None = None,
        progress: Callable[[int, int], object] | None = None,
    ) -> list[Family]:
        """Find the robot's singular sets: sample the joint space, project every sample onto
        ``sigma_min = 0`` by Newton steps and group the singular configurations found into
        families.

        Samples are uniform within the joint limits (an unlimited side is clamped to ±π);
        each comes from its own stream derived from ``seed`` and its index, so the result
        depends on the seed only, not on the number of threads. The GIL is released during
        the search.

        Parameters
        ----------
        samples : int
            Number of sampled configurations, at least 1.
        seed : int
            Seed of the sampling (0 to 2**64 - 1).
        max_newton_steps : int
            Newton steps allowed per sample, at least 1; a sample that does not converge is
            discarded.
        task, threshold, rank_rtol
            As :meth:`analyze`, for the analysis of each configuration found.
        progress : callable, optional
            Called as ``progress(done, total)`` on the calling thread after every batch of
            samples (at most about 100 calls; the last has ``done == total``). An exception
            it raises stops the search and propagates; so does ``KeyboardInterrupt``.

        Returns
        -------
        list of Family
            Sorted by defining joints, then by class code.

        Raises
        ------
        InvalidParameterError
            For ``samples`` or ``max_newton_steps`` of 0, tolerances out of range, or a task
            with more rows than joints.
        TypeError
            If ``progress`` is not callable.
        """

    def check_trajectory(
        self,
        q: npt.ArrayLike,
        times: npt.ArrayLike | None = None,
        *,
        task: _Task = None,
        threshold: float | None = None,
        rank_rtol: float | None = None,
        resolution: float | None = None,
        max_step: float | None = None,
        max_pieces: int | None = None,
    ) -> TrajectoryReport:
        """Check a sampled joint trajectory against the singular sets: its crossings, touches
        and near approaches, and whether its tool path can pass through each crossing.

        Between samples the joints move on straight segments. Each segment is cut into pieces
        until ``sigma_min`` stays (by an estimate) above the rank tolerance on every piece
        (Weyl's bound from each end with the kinematic Hessian's slope and a curvature
        allowance), the piece lies on the singular set, or it is ``resolution`` long; so
        crossings between coarse samples are found. A crossing is a sign change of ``det J``
        (square tasks) located by bisection; a touch reaches the singular set without one (any
        task); a near approach is a local minimum of ``sigma_min/sigma_1`` under ``threshold``.
        At each crossing and touch ``q*`` the verdict: with the trajectory's ``Y_dot = K qdot``
        the tool path passes through only if ``A qs_dot**2 + B qs_dot + C = 0`` has a real root
        (``"feasible"``, else ``"infeasible"``; THEORY.md §4); two-sided points are feasible;
        self-motions, degenerate and corank >= 2 points and folds where the tool stops are
        ``"undecided"``. The GIL is released.

        Parameters
        ----------
        q : array_like, shape (N, n)
            Joint samples, N >= 2 (radians, metres), any memory layout.
        times : array_like, shape (N,), optional
            Strictly increasing sample times (default: the sample index).
        task, threshold, rank_rtol
            As :meth:`analyze`; ``threshold`` is the near-approach threshold.
        resolution : float, optional
            Shortest piece (joint-space Euclidean length) a segment is cut into (default
            ``1e-3``): two crossings closer than this can be missed.
        max_step : float, optional
            Longest piece checked without cutting it (default ``0.1``).
        max_pieces : int, optional
            Most pieces per segment (default ``100000``); a segment that needs more is listed in
            :attr:`TrajectoryReport.unresolved` and fails the check.

        Returns
        -------
        TrajectoryReport

        Raises
        ------
        ShapeError, NonFiniteError
            For a bad ``q`` or ``times``.
        InvalidParameterError
            For fewer than two samples, times that do not increase strictly, or options out of
            range.
        """

def catalog_names() -> list[str]:
    """Names accepted by :meth:`Robot.catalog`, in catalog order.

    Returns
    -------
    list of str
    """

def _robot_from_state(state: _RobotState) -> Robot:
    """Rebuild a robot from the state written by :meth:`Robot.__reduce__` (used by pickle).

    Raises
    ------
    InvalidParameterError
        For a state of another layout or format version, or with a non-unit axis or rotation.
    """
