//! The one error type of singid.

use std::path::PathBuf;

use thiserror::Error;

/// Errors that list names to choose from (candidate links, root links, the joints of a cycle)
/// list at most this many and count the others, so that a huge file cannot make a huge message.
pub const MAX_LISTED: usize = 10;

/// Everything that can go wrong in singid, with the offending values.
///
/// Every public fallible function returns [`Result<T>`]; nothing in the library panics on user
/// input. Python maps each variant to a subclass of `singid.SingidError` (a `ValueError`).
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A configuration, parameter or matrix entry is NaN or infinite.
    #[error("{what} must be finite, but entry {index} is {value}")]
    NonFinite {
        /// What was being read (for example `"q"` or `"DH row 2, d"`).
        what: String,
        /// Index of the first non-finite entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An array or vector has the wrong length or shape.
    #[error("{what} has shape {got}, expected {expected}")]
    Shape {
        /// What was being read.
        what: String,
        /// The expected shape, for example `"(6,)"` or `"(N, 6)"`.
        expected: String,
        /// The shape that was given.
        got: String,
    },
    /// An option or parameter is outside the range it accepts.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The option or parameter.
        name: String,
        /// Why it is rejected, with the accepted range.
        reason: String,
    },
    /// The URDF text could not be parsed.
    #[error("malformed URDF: {0}")]
    UrdfParse(String),
    /// A file to read does not exist.
    #[error("no such file: '{}'", path.display())]
    FileNotFound {
        /// The path as given.
        path: PathBuf,
    },
    /// A URDF joint type that a serial chain of singid cannot hold.
    #[error("joint '{joint}' has type '{kind}', which singid does not support (revolute, continuous, prismatic and fixed are)")]
    UnsupportedJoint {
        /// Name of the joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A URDF joint mimics another one; mimic joints are not independent coordinates.
    #[error("joint '{joint}' mimics '{mimicked}'; mimic joints are not supported")]
    MimicJoint {
        /// Name of the mimic joint.
        joint: String,
        /// Name of the joint it follows.
        mimicked: String,
    },
    /// A link name that the URDF does not define.
    #[error("link '{link}' is not in the URDF; its links are {}", listed(candidates, *omitted))]
    UnknownLink {
        /// The requested name.
        link: String,
        /// The URDF's links in file order, at most [`MAX_LISTED`].
        candidates: Vec<String>,
        /// How many more links the URDF has.
        omitted: usize,
    },
    /// The URDF's links do not form a tree (a cycle, a link with two parents, several roots).
    #[error("the URDF is not a tree: {0}")]
    NotATree(String),
    /// No kinematic path leads from the base link down to the tip link.
    #[error("no kinematic path from base link '{base}' to tip link '{tip}'")]
    NoPath {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// The tip link was not given and the tree has more than one leaf.
    #[error(
        "the tip link is ambiguous: the URDF has several leaves ({}); choose one with `tip`",
        listed(candidates, *omitted)
    )]
    AmbiguousTip {
        /// The leaves below the base link in file order, at most [`MAX_LISTED`].
        candidates: Vec<String>,
        /// How many more leaves there are.
        omitted: usize,
    },
    /// A catalog name that singid does not know.
    #[error("unknown catalog robot '{name}'; known: {known}")]
    UnknownRobot {
        /// The requested name.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A joint name that the robot does not have.
    #[error("robot has no joint named '{0}'")]
    UnknownJoint(String),
    /// The configuration is not singular where the operation needs a singular one.
    #[error(
        "configuration is not singular: sigma_min = {sigma_min:e} is above the rank tolerance {tolerance:e}"
    )]
    NotSingular {
        /// The smallest singular value.
        sigma_min: f64,
        /// The tolerance under which a singular value counts as zero.
        tolerance: f64,
    },
    /// The forced partition makes `K_p` singular: those joints cannot carry the regular task rates.
    #[error(
        "the chosen partition makes K_p singular (reciprocal condition {rcond:e}); choose other q_s joints"
    )]
    SingularPartition {
        /// Reciprocal condition number of the chosen `K_p`.
        rcond: f64,
    },
}

/// `names` joined by commas, then how many were omitted.
fn listed(names: &[String], omitted: usize) -> String {
    if omitted == 0 {
        names.join(", ")
    } else {
        format!("{}, and {omitted} more", names.join(", "))
    }
}

/// The first [`MAX_LISTED`] of `names` and how many more there are: the data of an error that
/// lists names to choose from.
#[must_use]
pub fn candidates(names: impl ExactSizeIterator<Item = String>) -> (Vec<String>, usize) {
    let total = names.len();
    let listed: Vec<String> = names.take(MAX_LISTED).collect();
    let omitted = total - listed.len();
    (listed, omitted)
}

/// `Result` with singid's [`Error`](enum@Error).
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every entry of `values` is finite.
///
/// # Errors
/// [`Error::NonFinite`] naming `what` and the first bad entry.
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            what: what.to_owned(),
            index,
            value: values[index],
        }),
    }
}

/// Checks that `values`, named `what`, is a task-space vector: length `m` (the task rows) and
/// finite.
///
/// # Errors
/// [`Error::Shape`] for another length, [`Error::NonFinite`] for a NaN or infinite entry.
pub(crate) fn check_task_vector(what: &str, values: &[f64], m: usize) -> Result<()> {
    if values.len() != m {
        return Err(Error::Shape {
            what: what.into(),
            expected: format!("({m},) (the task rows)"),
            got: format!("({},)", values.len()),
        });
    }
    check_finite(what, values)
}

/// Checks that the parameter `name` is positive and finite.
///
/// # Errors
/// [`Error::InvalidParameter`] naming `name` and its value.
pub(crate) fn check_positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: name.into(),
            reason: format!("{value} must be positive and finite"),
        })
    }
}
