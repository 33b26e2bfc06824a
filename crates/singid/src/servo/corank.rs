//! The law of a band of corank ≥ 2 (THEORY.md §7, §11): the regular rows tracked exactly, the
//! lost directions' first-order terms joining the exact inverse at the band's edge, and the
//! null motion that starts the tool along the command's lost part where the reachable cone
//! holds it; blocked outside the cone, a fallback where the search cannot tell.
//!
//! The cone, the search's and the step's vectors are allocated with the servo (for chains of up
//! to 7 joints), one set for each number of lost directions ([`ConeWork`]), and refilled in
//! place: a corank ≥ 2 step allocates nothing, whether a certificate decides it, the last
//! step's null rate starts it (Gauss–Newton) or it searches the cone, except where the search
//! looks beside the zeros of `Q` (fewer lost directions than null coordinates, none of the
//! searched points reaching the command).

use nalgebra::{DMatrix, DVector, DVectorView};

use super::{
    dot, first_order_relabel, Factors, FallbackReason, Separation, Servo, ServoStatus, TaskVector, ALIGNED,
    SERVO_A_RTOL,
};
use crate::cone::{Certify, Reach, ReachableCone, Search, Separate};
use crate::error::Result;
use crate::svd::canonical_sign;

/// The corank ≥ 2 step's cone and vectors for a task of m rows, n joints and k lost
/// directions (`p = n − m + k` null coordinates), kept between steps. `Default` is an empty
/// placeholder (no allocation).
#[derive(Debug, Clone)]
pub(super) struct ConeWork {
    /// The number k of lost directions it is sized for (0: none, the placeholder).
    lost: usize,
    /// The cone of the step: lost directions (m × k), null basis (n × p), forms (k of p × p).
    cone: ReachableCone,
    /// The command `v` (length m).
    command: DVector<f64>,
    /// The regular rows' exact rate (length n).
    regular: DVector<f64>,
    /// The rate (length n).
    rate: DVector<f64>,
    /// `δ = U_lᵀ v` in the SVD's lost directions (length k).
    lost_part: DVector<f64>,
    /// The lost part's coordinates in the cone's basis (length k).
    coordinates: DVector<f64>,
    /// The unit requested direction, the command's lost part (length m).
    unit: DVector<f64>,
    /// The null rate (length n).
    null_rate: DVector<f64>,
    /// The last inside verdict's null coordinates (length p), where `start_known`: the next
    /// step's Gauss–Newton starts there.
    start: DVector<f64>,
    start_known: bool,
    search: Search,
    certify: Certify,
    separate: Separate,
    /// The functional that certified the last outside verdict (length m), while
    /// `Servo::separation` is `Certified`.
    functional: DVector<f64>,
    /// `Σ A_k²` (p × p), and it diagonalised with its eigenvectors (p × p, column-major).
    squares: DMatrix<f64>,
    eigen: Vec<f64>,
    eigenvectors: Vec<f64>,
}

impl Default for ConeWork {
    fn default() -> Self {
        let empty = || DVector::zeros(0);
        Self {
            lost: 0,
            cone: ReachableCone::new(DMatrix::zeros(0, 0), DMatrix::zeros(0, 0), Vec::new(), 0.0),
            command: empty(),
            regular: empty(),
            rate: empty(),
            lost_part: empty(),
            coordinates: empty(),
            unit: empty(),
            null_rate: empty(),
            start: empty(),
            start_known: false,
            search: Search::default(),
            certify: Certify::default(),
            separate: Separate::default(),
            functional: empty(),
            squares: DMatrix::zeros(0, 0),
            eigen: Vec::new(),
            eigenvectors: Vec::new(),
        }
    }
}

impl ConeWork {
    /// The matrices and vectors for m rows, n joints and `lost` lost directions (2 ≤ lost ≤ m).
    pub(super) fn sized(m: usize, n: usize, lost: usize) -> Self {
        let p = n - m + lost;
        Self {
            lost,
            cone: ReachableCone::new(
                DMatrix::zeros(m, lost),
                DMatrix::zeros(n, p),
                vec![DMatrix::zeros(p, p); lost],
                0.0,
            ),
            command: DVector::zeros(m),
            regular: DVector::zeros(n),
            rate: DVector::zeros(n),
            lost_part: DVector::zeros(lost),
            coordinates: DVector::zeros(lost),
            unit: DVector::zeros(m),
            null_rate: DVector::zeros(n),
            start: DVector::zeros(p),
            start_known: false,
            search: Search::sized(lost, p),
            certify: Certify::sized(lost, p),
            separate: Separate::sized(lost, p),
            functional: DVector::zeros(m),
            squares: DMatrix::zeros(p, p),
            eigen: vec![0.0; p * p],
            eigenvectors: vec![0.0; p * p],
        }
    }

    /// One for each number of lost directions a task of m rows on n joints can have (2 … m):
    /// sized now for chains of up to 7 joints, whose steps allocate nothing; placeholders,
    /// sized at their first use, for longer chains, whose general path allocates anyway (and
    /// whose null spaces would make them large).
    pub(super) fn for_task(m: usize, n: usize) -> Vec<Self> {
        (2..=m)
            .map(|lost| {
                if n <= 7 {
                    Self::sized(m, n, lost)
                } else {
                    Self::default()
                }
            })
            .collect()
    }

    /// Forgets the last step's null rate, so that the next step searches.
    pub(super) fn forget_start(&mut self) {
        self.start_known = false;
    }
}

/// How a step's command stood against the cone.
#[derive(Debug, Clone, Copy)]
enum Verdict {
    /// Outside, by the last step's certificate (no search).
    Certified,
    /// Inside, reached from the last step's null rate: `|Q(x)|`, with `x` in the search's
    /// vectors.
    Warm(f64),
    /// The search's verdict.
    Searched(Reach),
}

impl Servo {
    /// The law of a band of corank ≥ 2 (`f.lost` singular values under the band's width
    /// `f.band`), shared by the stack step and the general path: writes the unlimited rate for
    /// the command `v` (length m) into `out` (length n) and returns the status. `forms` writes
    /// the forms `A_k = Qᵀ Θ_sym(u_k) Q` for the factors' lost directions `u_k` (their signs) on
    /// `Q = [v_{m−lost+1} … v_n]` into its k matrices (p × p each) and returns the Hessian's
    /// scale; it is called where the command has a lost component.
    pub(super) fn cone(
        &mut self,
        q: &[f64],
        f: &Factors<'_>,
        v: &[f64],
        forms: impl FnOnce(&Self, &mut [DMatrix<f64>]) -> Result<f64>,
        out: &mut [f64],
    ) -> Result<ServoStatus> {
        // One for each number of lost directions (2 … m). A null rate of another number of
        // lost directions starts nothing: it is forgotten.
        let slot = f.lost - 2;
        for (i, other) in self.cone_work.iter_mut().enumerate() {
            if i != slot {
                other.forget_start();
            }
        }
        let mut work = std::mem::take(&mut self.cone_work[slot]);
        if work.lost != f.lost {
            work = ConeWork::sized(self.rows.len(), self.robot.dof(), f.lost);
        }
        let status = self.cone_in(q, f, v, forms, &mut work, out);
        self.cone_work[slot] = work;
        status
    }

    /// [`Servo::cone`] in the matrices and vectors of `w`.
    fn cone_in(
        &mut self,
        q: &[f64],
        f: &Factors<'_>,
        v: &[f64],
        forms: impl FnOnce(&Self, &mut [DMatrix<f64>]) -> Result<f64>,
        w: &mut ConeWork,
        out: &mut [f64],
    ) -> Result<ServoStatus> {
        let (m, n) = (self.rows.len(), self.robot.dof());
        let (band, lost) = (f.band, f.lost);
        w.command.copy_from_slice(v);
        let sigma_min = f.sigma[m - 1];
        let sigma_ratio = sigma_min / f.sigma[0].max(f64::MIN_POSITIVE);
        // The regular part, exact.
        w.regular.fill(0.0);
        for i in 0..m - lost {
            w.regular
                .axpy(f.u.column(i).dot(&w.command) / f.sigma[i], &f.v.column(i), 1.0);
        }
        // First-order terms of the lost directions, joining the exact inverse at the edge.
        w.rate.fill(0.0);
        for i in m - lost..m {
            let delta = f.u.column(i).dot(&w.command);
            w.rate
                .axpy(delta * f.sigma[i] / (band * band), &f.v.column(i), 1.0);
        }
        // Weight of the null motions: 1 at the singularity, 0 at the band's edge.
        let weight = 1.0 - (sigma_min / band).powi(2);
        f.u.columns(m - lost, lost)
            .tr_mul_to(&w.command, &mut w.lost_part);
        let command_size = w.command.norm();
        if w.lost_part.norm() <= ALIGNED * command_size || command_size == 0.0 {
            w.rate += &w.regular;
            out.copy_from_slice(w.rate.as_slice());
            return Ok(ServoStatus::NearSingular { sigma_ratio });
        }
        let hscale = forms(self, &mut w.cone.forms)?;
        let cone = &mut w.cone;
        // The null space of the regular rows: v_{m−lost+1} … v_n.
        cone.null_basis.copy_from(&f.v.columns(m - lost, n - m + lost));
        // The lost directions in the canonical basis.
        cone.lost_directions.copy_from(&f.u.columns(m - lost, lost));
        for ((c, i), form) in cone
            .lost_directions
            .as_mut_slice()
            .chunks_exact_mut(m)
            .zip(m - lost..m)
            .zip(&mut cone.forms)
        {
            canonical_sign(c);
            *form *= dot(c, f.u.column(i).as_slice()).signum();
        }
        cone.zero_tolerance = SERVO_A_RTOL * hscale;
        // The requested direction: the command's lost part, unit.
        cone.lost_directions.tr_mul_to(&w.command, &mut w.coordinates);
        cone.lost_directions.mul_to(&w.coordinates, &mut w.unit);
        let size = w.unit.norm();
        w.unit /= size;
        let status_direction = TaskVector::from_slice(w.unit.as_slice());
        w.rate += &w.regular;
        // A certificate from the last cycle that still holds decides without a search; the last
        // cycle's null rate, where Gauss–Newton lands from it, without one either.
        let cone = &w.cone;
        let verdict = match self.separation {
            Separation::Certified if cone.certifies_outside_in(&w.functional, &w.unit, &mut w.certify) => {
                Verdict::Certified
            }
            _ => match w
                .start_known
                .then(|| cone.reach_warm(&w.unit, &w.start, &mut w.search))
                .flatten()
            {
                Some(curvature) => Verdict::Warm(curvature),
                None => Verdict::Searched(cone.reach_in(&w.unit, &mut w.search)),
            },
        };
        match verdict {
            Verdict::Certified => {}
            Verdict::Searched(Reach::Outside { .. }) => {
                if self.separation != Separation::NotFound {
                    self.separation =
                        if cone.separating_functional_in(&w.unit, &mut w.separate, &mut w.functional) {
                            Separation::Certified
                        } else {
                            Separation::NotFound
                        };
                }
            }
            _ => self.separation = Separation::Unknown,
        }
        let curvature = match verdict {
            Verdict::Warm(curvature) | Verdict::Searched(Reach::Inside { curvature }) => {
                cone.null_basis.mul_to(&w.search.x(), &mut w.null_rate);
                Some(curvature)
            }
            Verdict::Certified | Verdict::Searched(Reach::Outside { .. }) => None,
            Verdict::Searched(Reach::Undecided) => {
                // The null motion that leaves fastest: the top eigenvector of Σ A_k².
                let p = cone.null_basis.ncols();
                w.squares.fill(0.0);
                for a in &cone.forms {
                    w.squares.gemm(1.0, a, a, 1.0);
                }
                w.eigen.copy_from_slice(w.squares.as_slice());
                crate::eigen::symmetric_eigen_in_place(&mut w.eigen, &mut w.eigenvectors, p);
                let top = (0..p)
                    .fold((0, f64::NEG_INFINITY), |(t, m), i| {
                        let value = w.eigen[i * p + i];
                        if value > m {
                            (i, value)
                        } else {
                            (t, m)
                        }
                    })
                    .0;
                let x = DVectorView::from_slice(&w.eigenvectors[top * p..(top + 1) * p], p);
                let speed = self.options.reconfiguration_speed * size / command_size;
                cone.null_basis.mul_to(&x, &mut w.null_rate);
                self.continue_sign(q, w.null_rate.as_mut_slice());
                add_scaled(&mut w.rate, &w.null_rate, speed, weight);
                out.copy_from_slice(w.rate.as_slice());
                return Ok(ServoStatus::Fallback {
                    reason: FallbackReason::ConeUndecided { corank: lost },
                });
            }
        };
        let status = if let Some(curvature) = curvature {
            // The next step starts from this null rate's coordinates.
            cone.null_basis.tr_mul_to(&w.null_rate, &mut w.start);
            w.start_known = true;
            let rho = (size / (curvature * self.options.ramp_time)).sqrt();
            self.continue_sign(q, w.null_rate.as_mut_slice());
            add_scaled(&mut w.rate, &w.null_rate, rho, weight);
            ServoStatus::Escaping {
                direction: status_direction,
                order: 2,
                sigma_ratio,
            }
        } else {
            // Of the lost part, the first-order terms realise Σ δ_i² (σ_i/b)² / Σ δ_i².
            let realised = (m - lost..m)
                .zip(w.lost_part.iter())
                .map(|(i, d)| d * d * (f.sigma[i] / band).powi(2))
                .sum::<f64>()
                / w.lost_part.norm_squared();
            let blocked = ServoStatus::Blocked {
                direction: status_direction,
                sigma_ratio,
            };
            first_order_relabel(blocked, realised, sigma_ratio)
        };
        out.copy_from_slice(w.rate.as_slice());
        Ok(status)
    }
}

/// `rate += null_rate · speed · weight`, entry by entry in that order.
fn add_scaled(rate: &mut DVector<f64>, null_rate: &DVector<f64>, speed: f64, weight: f64) {
    for (r, x) in rate.iter_mut().zip(null_rate.iter()) {
        *r += x * speed * weight;
    }
}
