//! Robots from Denavit–Hartenberg tables, standard and modified (Craig).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::error::{check_finite, Error, Result};
use crate::model::{check_joint_count, Joint, JointKind, Limits, Robot};

/// Which DH convention a table follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DhConvention {
    /// Standard (distal) DH: link `i` is `Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`; joint `i` moves about
    /// `z_{i-1}`.
    Standard,
    /// Modified (proximal, Craig) DH: link `i` is `Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)`; the
    /// row holds `a_{i-1}` and `α_{i-1}`, and joint `i` moves about `z_i`.
    Modified,
}

impl DhConvention {
    /// Parses `"standard"` (also `"distal"`) or `"modified"` (also `"proximal"`, `"craig"`), in
    /// any case.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the accepted values.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "standard" | "distal" => Ok(Self::Standard),
            "modified" | "proximal" | "craig" => Ok(Self::Modified),
            _ => Err(Error::InvalidParameter {
                name: "convention".into(),
                reason: format!("'{name}' is not one of 'standard', 'modified'"),
            }),
        }
    }
}

/// One row of a DH table. Lengths in metres, angles in radians.
///
/// For a revolute joint the joint value is added to `theta` (the offset); for a prismatic one it
/// is added to `d`.
#[derive(Debug, Clone, PartialEq)]
pub struct DhRow {
    /// Joint name; `None` gives `joint{i}` with `i` counted from 1.
    pub name: Option<String>,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Link length `a` (`a_{i-1}` in the modified convention).
    pub a: f64,
    /// Link twist `α` (`α_{i-1}` in the modified convention).
    pub alpha: f64,
    /// Link offset `d` (the offset of `q` for a prismatic joint).
    pub d: f64,
    /// Joint angle `θ` (the offset of `q` for a revolute joint).
    pub theta: f64,
    /// Joint limits, `None` when unlimited.
    pub limits: Option<Limits>,
}

impl DhRow {
    /// A revolute row `(a, α, d, θ-offset)` with no name and no limits.
    #[must_use]
    pub fn revolute(a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        Self {
            name: None,
            kind: JointKind::Revolute,
            a,
            alpha,
            d,
            theta,
            limits: None,
        }
    }

    /// A prismatic row `(a, α, d-offset, θ)` with no name and no limits.
    #[must_use]
    pub fn prismatic(a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        Self {
            kind: JointKind::Prismatic,
            ..Self::revolute(a, alpha, d, theta)
        }
    }

    /// The same row with a name.
    #[must_use]
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// The same row with joint limits.
    #[must_use]
    pub fn limited(mut self, lower: f64, upper: f64) -> Self {
        self.limits = Some(Limits { lower, upper });
        self
    }
}

fn rot_z(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
    )
}

fn rot_x(angle: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), angle),
    )
}

fn trans(x: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, 0.0, z)
}

impl Robot {
    /// Builds a robot from a DH table, base to tip. The end link is the last DH frame; base and
    /// tool transforms are the identity (set them with [`Robot::with_base`] and
    /// [`Robot::with_tool`]).
    ///
    /// ```
    /// use singid::{DhConvention, DhRow, Robot};
    /// // A planar 2R arm with unit links.
    /// let robot = Robot::from_dh(
    ///     "planar2r",
    ///     DhConvention::Standard,
    ///     &[DhRow::revolute(1.0, 0.0, 0.0, 0.0), DhRow::revolute(1.0, 0.0, 0.0, 0.0)],
    /// )?;
    /// let pose = robot.fk(&[0.0, std::f64::consts::FRAC_PI_2])?;
    /// assert!((pose.translation.vector - nalgebra::Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15);
    /// # Ok::<(), singid::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an empty table, more than
    /// [`MAX_JOINTS`](crate::model::MAX_JOINTS) rows or inconsistent limits,
    /// [`Error::NonFinite`] for a non-finite entry.
    pub fn from_dh(name: impl Into<String>, convention: DhConvention, rows: &[DhRow]) -> Result<Self> {
        if rows.is_empty() {
            return Err(Error::InvalidParameter {
                name: "DH table".into(),
                reason: "it has no rows".into(),
            });
        }
        check_joint_count(rows.len())?;
        let mut joints = Vec::with_capacity(rows.len());
        // Fixed transform left over from the previous row, to be placed before the next joint.
        let mut carry = Isometry3::identity();
        for (i, row) in rows.iter().enumerate() {
            check_finite(
                &format!("DH row {i} (a, alpha, d, theta)"),
                &[row.a, row.alpha, row.d, row.theta],
            )?;
            let limits = match row.limits {
                Some(l) => Some(Limits::new(l.lower, l.upper)?),
                None => None,
            };
            // Rz(θ) and Tz(d) commute, so the joint motion can stand first (standard) or right
            // after Rx Tx (modified), with the constant part of the row moved behind it.
            // `trans(a, d)` is Tz(d) Tx(a), which commute.
            let (before, after) = match convention {
                DhConvention::Standard => (
                    Isometry3::identity(),
                    rot_z(row.theta) * trans(row.a, row.d) * rot_x(row.alpha),
                ),
                DhConvention::Modified => (
                    rot_x(row.alpha) * trans(row.a, 0.0),
                    rot_z(row.theta) * trans(0.0, row.d),
                ),
            };
            joints.push(Joint {
                name: row.name.clone().unwrap_or_else(|| format!("joint{}", i + 1)),
                kind: row.kind,
                origin: carry * before,
                axis: Vector3::z_axis(),
                limits,
            });
            carry = after;
        }
        Robot::new(name, joints, carry)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn conventions_parse_by_name_and_alias() {
        for (text, convention) in [
            ("standard", DhConvention::Standard),
            ("Distal", DhConvention::Standard),
            ("MODIFIED", DhConvention::Modified),
            ("proximal", DhConvention::Modified),
            ("craig", DhConvention::Modified),
        ] {
            assert_eq!(DhConvention::parse(text).unwrap(), convention, "{text}");
        }
        let err = DhConvention::parse("craig2").unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
        assert!(
            err.to_string()
                .contains("'craig2' is not one of 'standard', 'modified'"),
            "{err}"
        );
    }
    use nalgebra::Matrix4;

    /// The textbook standard DH link matrix.
    fn dh_standard(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = alpha.sin_cos();
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            a * ct, //
            st,
            ct * ca,
            -ct * sa,
            a * st, //
            0.0,
            sa,
            ca,
            d, //
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }

    /// The textbook modified (Craig) DH link matrix.
    fn dh_modified(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = alpha.sin_cos();
        Matrix4::new(
            ct,
            -st,
            0.0,
            a, //
            st * ca,
            ct * ca,
            -sa,
            -sa * d, //
            st * sa,
            ct * sa,
            ca,
            ca * d, //
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }

    fn table() -> Vec<DhRow> {
        vec![
            DhRow::revolute(0.1, 0.7, 0.3, 0.2),
            DhRow::prismatic(-0.2, -1.1, 0.05, 0.4),
            DhRow::revolute(0.4, 1.3, -0.1, -0.6),
        ]
    }

    #[test]
    fn standard_matches_textbook_matrices() {
        let rows = table();
        let robot = Robot::from_dh("t", DhConvention::Standard, &rows).unwrap();
        let q = [0.3, 0.25, -1.2];
        let mut expected = Matrix4::identity();
        for (row, &qi) in rows.iter().zip(&q) {
            let (d, theta) = match row.kind {
                JointKind::Revolute => (row.d, row.theta + qi),
                JointKind::Prismatic => (row.d + qi, row.theta),
            };
            expected *= dh_standard(row.a, row.alpha, d, theta);
        }
        assert_relative_eq!(robot.fk(&q).unwrap().to_homogeneous(), expected, epsilon = 1e-14);
    }

    #[test]
    fn modified_matches_textbook_matrices() {
        let rows = table();
        let robot = Robot::from_dh("t", DhConvention::Modified, &rows).unwrap();
        let q = [-0.8, 0.1, 2.0];
        let mut expected = Matrix4::identity();
        for (row, &qi) in rows.iter().zip(&q) {
            let (d, theta) = match row.kind {
                JointKind::Revolute => (row.d, row.theta + qi),
                JointKind::Prismatic => (row.d + qi, row.theta),
            };
            expected *= dh_modified(row.a, row.alpha, d, theta);
        }
        assert_relative_eq!(robot.fk(&q).unwrap().to_homogeneous(), expected, epsilon = 1e-14);
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert!(matches!(
            Robot::from_dh("t", DhConvention::Standard, &[]),
            Err(Error::InvalidParameter { .. })
        ));
        let err = Robot::from_dh(
            "t",
            DhConvention::Standard,
            &[DhRow::revolute(f64::NAN, 0.0, 0.0, 0.0)],
        )
        .unwrap_err();
        assert!(matches!(err, Error::NonFinite { .. }), "{err}");
        assert!(err.to_string().contains("DH row 0"));
        let err = Robot::from_dh(
            "t",
            DhConvention::Standard,
            &[DhRow::revolute(1.0, 0.0, 0.0, 0.0).limited(1.0, -1.0)],
        )
        .unwrap_err();
        assert!(matches!(err, Error::InvalidParameter { .. }), "{err}");
    }
}
