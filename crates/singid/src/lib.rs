#![doc = include_str!("../README.md")]

/// The workspace README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct WorkspaceReadme;

pub mod analysis;
pub mod batch;
pub mod catalog;
pub mod classification;
pub mod cone;
pub mod dh;
mod directional;
mod eigen;
pub mod error;
pub mod escape;
pub mod fibre;
pub mod kinematics;
pub mod model;
pub mod partition;
pub mod search;
pub mod second_order;
pub mod servo;
pub mod svd;
pub mod trajectory;
pub mod urdf;

pub use analysis::{Analysis, AnalysisOptions, SingularTerms, Tolerances};
pub use batch::{BatchOutput, BatchResults, BatchSummary, ConfigResult};
pub use classification::{ClassCode, Classification, TwoSidedCause};
pub use cone::{ConeReach, HalfSpace, ReachableCone};
pub use dh::{DhConvention, DhRow};
pub use error::{Error, Result};
pub use escape::{AccelerationRoots, Escape, Feasibility};
pub use fibre::{Reconfiguration, TaskMap};
pub use kinematics::{ChainState, Frame, Task};
pub use model::{Joint, JointKind, LimitViolation, Limits, Robot};
pub use partition::{Partition, PartitionChoice};
pub use search::{Family, SearchOptions};
pub use second_order::{Derivatives, ThirdOrder};
pub use servo::{FallbackReason, Servo, ServoOptions, ServoStatus, ServoStep, TaskVector};
pub use svd::Svd;
pub use trajectory::{
    EventKind, PassCause, PassCoefficients, Passage, TrajectoryEvent, TrajectoryOptions, TrajectoryReport,
    UnresolvedSegment, Verdict,
};
