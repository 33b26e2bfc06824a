//! What kind of configuration a pose is, and which way the tool can leave it.

use nalgebra::DVector;

use crate::cone::ReachableCone;

/// The class of one configuration (THEORY.md §4–§7).
///
/// Directions are task-space vectors over the task's rows (length m), in the base frame.
/// "Feasible toward a side" always means with the regular task rows held (THEORY.md §6).
#[derive(Debug, Clone, PartialEq)]
pub enum Classification {
    /// Full rank, `σ_min` above the near-singular threshold.
    Regular,
    /// Full rank but `σ_min` under the near-singular threshold: the task is about to lose
    /// `direction` (`u_m`, in its canonical sign; the loss is of the line ±`direction`).
    NearSingular {
        /// The direction being lost, `u_m`.
        direction: DVector<f64>,
    },
    /// Corank 1 and `A` definite (non-zero scalar when `n = m`): the tool can leave only toward
    /// `feasible_direction = sign(A)·u`, never toward its opposite.
    Fold {
        /// `sign(A)·u`, independent of the SVD's sign of `u`.
        feasible_direction: DVector<f64>,
    },
    /// Corank 1 and both sides of `u` reachable with the regular rows held: `A` indefinite
    /// (redundant arms), or `A = 0` along a null direction with a cubic coefficient `κ ≠ 0`
    /// (a cusp, §6).
    TwoSided {
        /// Why both sides are reachable.
        cause: TwoSidedCause,
    },
    /// Corank 1, `A = 0` and `κ = 0`, undecided by the terms alone.
    Degenerate {
        /// Which terms vanish, in words.
        vanishing: String,
    },
    /// Corank ≥ 2: the cone of lost directions reachable at second order (§7), which does not
    /// depend on the (arbitrary) basis of the lost subspace.
    HigherCorank {
        /// The reachable cone.
        cone: ReachableCone,
    },
    /// Corank 1, `A = 0`, `κ = 0`, and the fibre of the regular rows keeps `d` and `σ_min` at
    /// zero: a curve of singular configurations with one tool pose (every wrist singularity of
    /// the common 6R arms). No side of `u` is reachable locally with the regular rows held; both
    /// are after a finite reconfiguration along the self-motion ([`crate::Robot::escape`]).
    SelfMotion {
        /// The unit null direction (length n) the self-motion starts along.
        tangent: DVector<f64>,
    },
}

/// Why a corank-1 singularity can be left toward both sides.
#[derive(Debug, Clone, PartialEq)]
pub enum TwoSidedCause {
    /// `A` has eigenvalues of both signs (redundant arms).
    IndefiniteA,
    /// `A` vanishes along a null direction and the fibre's cubic coefficient does not:
    /// `d(s) ≈ κ s³/6` changes sign with s (a cusp of the singular surface).
    Cusp {
        /// `κ = T₀ + 3cᵀw₀` for the unit null direction, the regular rows held.
        kappa: f64,
    },
}

/// Integer codes of the classes, as stored by the batch outputs; the index in
/// [`Classification::NAMES`]. Codes never change meaning: new classes get new numbers.
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClassCode {
    /// [`Classification::Regular`].
    Regular = 0,
    /// [`Classification::NearSingular`].
    NearSingular = 1,
    /// [`Classification::Fold`].
    Fold = 2,
    /// [`Classification::TwoSided`].
    TwoSided = 3,
    /// [`Classification::Degenerate`].
    Degenerate = 4,
    /// [`Classification::HigherCorank`].
    HigherCorank = 5,
    /// [`Classification::SelfMotion`].
    SelfMotion = 6,
}

impl Classification {
    /// Names in the order of [`Classification::code`].
    pub const NAMES: [&'static str; 7] = [
        "regular",
        "near_singular",
        "fold",
        "two_sided",
        "degenerate",
        "higher_corank",
        "self_motion",
    ];

    /// The class code.
    #[must_use]
    pub fn class_code(&self) -> ClassCode {
        match self {
            Self::Regular => ClassCode::Regular,
            Self::NearSingular { .. } => ClassCode::NearSingular,
            Self::Fold { .. } => ClassCode::Fold,
            Self::TwoSided { .. } => ClassCode::TwoSided,
            Self::Degenerate { .. } => ClassCode::Degenerate,
            Self::HigherCorank { .. } => ClassCode::HigherCorank,
            Self::SelfMotion { .. } => ClassCode::SelfMotion,
        }
    }

    /// Integer code, the index in [`Classification::NAMES`] (used by batch outputs).
    #[must_use]
    pub fn code(&self) -> u8 {
        self.class_code() as u8
    }

    /// `"regular"`, `"near_singular"`, `"fold"`, `"two_sided"`, `"degenerate"`,
    /// `"higher_corank"` or `"self_motion"`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        Self::NAMES[usize::from(self.code())]
    }

    /// Whether the configuration is singular (rank lost under the rank tolerance).
    #[must_use]
    pub fn is_singular(&self) -> bool {
        self.code() >= ClassCode::Fold as u8
    }
}

impl std::fmt::Display for Classification {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The sign pattern of `A`'s eigenvalues (THEORY.md §5), which decides between a fold, a
/// two-sided point and the third-order test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Definiteness {
    /// Every eigenvalue above the zero tolerance: a fold, feasible along `+u`.
    Positive,
    /// Every eigenvalue under minus the zero tolerance: a fold, feasible along `−u`.
    Negative,
    /// Eigenvalues of both signs beyond the tolerance: two-sided.
    Indefinite,
    /// Some eigenvalue within the tolerance, none of the other sign: the third order decides.
    Semidefinite,
}

/// Whether the magnitude `magnitude` lies beyond `tolerance`, judged with the uncertainty band
/// `band ≥ 0`: `None` where it lies within `band` of the tolerance. `analyze` passes `band = 0`,
/// which always decides; the batch loop passes its rounding bound and hands the undecided to
/// `analyze`. A NaN magnitude is not beyond.
pub(crate) fn beyond(magnitude: f64, tolerance: f64, band: f64) -> Option<bool> {
    if band > 0.0 && (magnitude - tolerance).abs() <= band {
        None
    } else {
        Some(magnitude > tolerance)
    }
}

/// The definiteness of `A` from its eigenvalues (at least one), each counted as zero within
/// `±zero_tolerance`, judged with the uncertainty band `band` of [`beyond`]: `None` where an
/// eigenvalue lies within `band` of `±zero_tolerance`.
pub(crate) fn definiteness(eigenvalues: &[f64], zero_tolerance: f64, band: f64) -> Option<Definiteness> {
    let (mut positive, mut negative) = (0, 0);
    for &e in eigenvalues {
        if beyond(e.abs(), zero_tolerance, band)? {
            if e > 0.0 {
                positive += 1;
            } else {
                negative += 1;
            }
        }
    }
    let all = eigenvalues.len();
    Some(match (positive, negative) {
        (p, 0) if p == all => Definiteness::Positive,
        (0, q) if q == all => Definiteness::Negative,
        (p, q) if p > 0 && q > 0 => Definiteness::Indefinite,
        _ => Definiteness::Semidefinite,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four patterns, the band's undecided margin on either side of the tolerance, and a
    /// zero band that decides even at the tolerance itself.
    #[test]
    fn definiteness_counts_signs_beyond_the_tolerance() {
        let tol = 1e-9;
        assert_eq!(definiteness(&[2e-9, 1.0], tol, 0.0), Some(Definiteness::Positive));
        assert_eq!(
            definiteness(&[-1.0, -2e-9], tol, 0.0),
            Some(Definiteness::Negative)
        );
        assert_eq!(
            definiteness(&[-1.0, 1.0], tol, 0.0),
            Some(Definiteness::Indefinite)
        );
        assert_eq!(
            definiteness(&[-1.0, 1.0, 0.0], tol, 0.0),
            Some(Definiteness::Indefinite)
        );
        assert_eq!(
            definiteness(&[5e-10, 1.0], tol, 0.0),
            Some(Definiteness::Semidefinite)
        );
        assert_eq!(
            definiteness(&[-1e-9, 1.0], tol, 0.0),
            Some(Definiteness::Semidefinite)
        );
        assert_eq!(
            definiteness(&[f64::NAN], tol, 0.0),
            Some(Definiteness::Semidefinite)
        );
        // Within the band of ±tol: undecided, whichever side.
        assert_eq!(definiteness(&[1.05e-9, 1.0], tol, 1e-10), None);
        assert_eq!(definiteness(&[-0.95e-9, 1.0], tol, 1e-10), None);
        assert_eq!(
            definiteness(&[1.2e-9, 1.0], tol, 1e-10),
            Some(Definiteness::Positive)
        );
        assert_eq!(beyond(tol, tol, 0.0), Some(false));
        assert_eq!(beyond(tol, tol, 1e-12), None);
        assert_eq!(beyond(f64::NAN, tol, 1e-12), Some(false));
    }
}
