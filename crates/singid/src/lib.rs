#![doc = include_str!("../README.md")]

pub mod catalog;
pub mod dh;
pub mod error;
pub mod kinematics;
pub mod model;
pub mod urdf;

pub use dh::{DhConvention, DhRow};
pub use error::{Error, Result};
pub use kinematics::{ChainState, Frame, Task};
pub use model::{Joint, JointKind, Limits, Robot};
