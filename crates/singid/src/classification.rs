//! What kind of configuration a pose is, and which way the tool can leave it.

use nalgebra::DVector;

/// The class of one configuration (THEORY.md §4–§7).
///
/// Directions are task-space vectors over the task's rows (length m), in the base frame.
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
    /// Corank 1 and both sides of `u` reachable: `A` indefinite (redundant arms), or `A`
    /// vanishing along a null direction whose third-order term does not (§6).
    TwoSided {
        /// Why both sides are reachable.
        cause: TwoSidedCause,
    },
    /// Corank 1, undecided at third order: `A`, `c` and `T₀` all vanish along some null
    /// direction.
    Degenerate {
        /// Which terms vanish, in words.
        vanishing: String,
    },
    /// Corank ≥ 2: one verdict per singular direction `u_k` (§7). Combinations of the
    /// directions are not decided.
    HigherCorank {
        /// Per singular direction, in the order of `Analysis::singular_directions`.
        verdicts: Vec<DirectionVerdict>,
    },
}

/// Why a corank-1 singularity can be left toward both sides.
#[derive(Debug, Clone, PartialEq)]
pub enum TwoSidedCause {
    /// `A` has eigenvalues of both signs (redundant arms).
    IndefiniteA,
    /// `A` vanishes along a null direction, but the mixed term `c` or the cubic term `T₀` does
    /// not: `d(s) ≈ (1/6)(T₀ + 3cᵀw)s³` changes sign with s.
    ThirdOrder {
        /// `‖c‖` for the unit null direction.
        c_norm: f64,
        /// `T₀` for the unit null direction.
        t0: f64,
    },
}

/// The second-order verdict for one singular direction of a corank ≥ 2 configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum DirectionVerdict {
    /// `A_k` definite: the tool can leave only toward `feasible_direction = sign(A_k)·u_k`.
    OneSided {
        /// `sign(A_k)·u_k`.
        feasible_direction: DVector<f64>,
    },
    /// `A_k` indefinite: both sides of `u_k` reachable.
    BothSides,
    /// `A_k` semidefinite or zero: not decided at second order.
    Undecided,
}

impl Classification {
    /// Names in the order of [`Classification::code`].
    pub const NAMES: [&'static str; 6] = [
        "regular",
        "near_singular",
        "fold",
        "two_sided",
        "degenerate",
        "higher_corank",
    ];

    /// Integer code, the index in [`Classification::NAMES`] (used by batch outputs).
    #[must_use]
    pub fn code(&self) -> u8 {
        match self {
            Self::Regular => 0,
            Self::NearSingular { .. } => 1,
            Self::Fold { .. } => 2,
            Self::TwoSided { .. } => 3,
            Self::Degenerate { .. } => 4,
            Self::HigherCorank { .. } => 5,
        }
    }

    /// `"regular"`, `"near_singular"`, `"fold"`, `"two_sided"`, `"degenerate"` or
    /// `"higher_corank"`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        Self::NAMES[usize::from(self.code())]
    }

    /// Whether the configuration is singular (rank lost under the rank tolerance).
    #[must_use]
    pub fn is_singular(&self) -> bool {
        self.code() >= 2
    }
}

impl std::fmt::Display for Classification {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
