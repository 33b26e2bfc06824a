"""singid: kinematic singularity identification for serial robot arms.

The computational core is written in Rust (crate ``singid``) and exposed through the extension
module ``singid._singid``; this package re-exports it.

Examples
--------
>>> import singid
>>> robot = singid.Robot.catalog("paper")
>>> robot.jacobian([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]).shape
(6, 6)
"""

from ._singid import (
    CLASS_NAMES,
    MAX_LISTED,
    AccelerationRoots,
    AmbiguousTipError,
    Analysis,
    Classifier,
    Escape,
    Family,
    InvalidParameterError,
    LimitViolation,
    MimicJointError,
    MissingFileError,
    NonFiniteError,
    NoPathError,
    NotATreeError,
    NotSingularError,
    ReachableCone,
    Robot,
    Servo,
    ServoStep,
    ShapeError,
    SingidError,
    SingularPartitionError,
    TrajectoryEvent,
    TrajectoryReport,
    UnknownJointError,
    UnknownLinkError,
    UnknownRobotError,
    UnsupportedJointError,
    UrdfError,
    UrdfParseError,
    __version__,
    catalog_names,
)
from .simulation import simulate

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
    "simulate",
]
