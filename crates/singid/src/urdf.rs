//! Robots from URDF descriptions (urdf-rs).

use std::path::Path;

use crate::error::{Error, Result};
use crate::model::Robot;

impl Robot {
    /// Builds the serial chain from `base` to `tip` of a URDF given as text.
    ///
    /// `base` defaults to the tree's root link, `tip` to its only leaf.
    ///
    /// # Errors
    /// [`Error::UrdfParse`] and the other URDF variants of [`Error`].
    pub fn from_urdf_str(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Self> {
        let _ = (text, base, tip);
        Err(Error::UrdfParse("URDF loading is not available yet".into()))
    }

    /// Builds the serial chain from `base` to `tip` of a URDF file.
    ///
    /// # Errors
    /// As [`Robot::from_urdf_str`], and [`Error::UrdfParse`] when the file cannot be read.
    pub fn from_urdf_file(path: impl AsRef<Path>, base: Option<&str>, tip: Option<&str>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::UrdfParse(format!("cannot read '{}': {e}", path.display())))?;
        Self::from_urdf_str(&text, base, tip)
    }
}
