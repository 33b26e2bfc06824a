"""Typed interface of the extension module ``singid._singid`` (re-exported by ``singid``)."""

import os
from typing import Literal, final

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__all__ = [
    "AmbiguousTipError",
    "InvalidParameterError",
    "MimicJointError",
    "NoPathError",
    "NonFiniteError",
    "NotATreeError",
    "NotSingularError",
    "Robot",
    "ShapeError",
    "SingidError",
    "SingularPartitionError",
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

_FrameName: TypeAlias = Literal["base", "tool", "spatial", "local_world_aligned", "local", "world"]
_ConventionName: TypeAlias = Literal["standard", "modified", "distal", "proximal", "craig"]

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
    """The URDF text is malformed, or the file cannot be read."""

class UnsupportedJointError(UrdfError):
    """A URDF joint type that a serial chain cannot hold (floating, planar)."""

class MimicJointError(UrdfError):
    """A URDF joint on the chain mimics another joint."""

class UnknownLinkError(UrdfError):
    """A link name that the URDF does not define."""

class NotATreeError(UrdfError):
    """The URDF's links do not form a tree."""

class NoPathError(UrdfError):
    """No kinematic path leads from the base link down to the tip link."""

class AmbiguousTipError(UrdfError):
    """The tip link was not given and the URDF tree has several leaves."""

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
    :meth:`from_dh`, :meth:`from_urdf` or :meth:`catalog`.

    Every method taking ``q`` accepts one configuration (1-D, length ``n``) or a batch of
    shape ``(N, n)``; for a batch the result gains a leading axis of length ``N``. Any
    array-like that converts to ``float64`` is accepted, in any memory layout.
    """

    def __eq__(self, value: object, /) -> bool: ...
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
    ) -> Robot:
        """Load the serial chain from ``base`` to ``tip`` of a URDF description.

        Parameters
        ----------
        path_or_text : str or os.PathLike
            URDF text (a string starting with ``<`` after whitespace) or the path of a file.
        base : str, optional
            Base link; the root of the URDF tree by default.
        tip : str, optional
            Tip link; the tree's only leaf by default.

        Returns
        -------
        Robot
            Revolute, continuous and prismatic joints of the chain become joints; fixed ones
            are folded into the transforms. Base and tool transforms are the identity.

        Raises
        ------
        UrdfError
            Or one of its subclasses: ``UrdfParseError`` (malformed text, unreadable file),
            ``UnsupportedJointError``, ``MimicJointError``, ``UnknownLinkError``,
            ``NotATreeError``, ``NoPathError``, ``AmbiguousTipError``.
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

def catalog_names() -> list[str]:
    """Names accepted by :meth:`Robot.catalog`, in catalog order.

    Returns
    -------
    list of str
    """
