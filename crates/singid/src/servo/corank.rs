//! The law of a band of corank ≥ 2 (THEORY.md §7, §11): the regular rows tracked exactly, the
//! lost directions' first-order terms joining the exact inverse at the band's edge, and the
//! null motion that starts the tool along the command's lost part where the reachable cone
//! holds it; blocked outside the cone, a fallback where the search cannot tell.
//!
//! The cone and the step's vectors are kept between steps ([`ConeWork`]), so that a band that
//! keeps its size refills them in place: a step that a certificate decides, or that the last
//! step's null rate starts (Gauss–Newton), allocates nothing; a search does.

use nalgebra::{DMatrix, DVector};

use super::{
    dot, first_order_relabel, Factors, FallbackReason, Separation, Servo, ServoStatus, TaskVector, ALIGNED,
    SERVO_A_RTOL,
};
use crate::analysis::symmetric_eigen;
use crate::cone::{Certify, ConeReach, ReachableCone, WarmStart};
use crate::error::Result;
use crate::svd::canonical_sign;

/// The corank ≥ 2 step's cone and vectors for a task of m rows, n joints and k lost
/// directions (`p = n − m + k` null coordinates), kept between steps.
#[derive(Debug, Clone)]
pub(super) struct ConeWork {
    /// The k it is sized for (0 before the first band of corank ≥ 2).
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
    warm: WarmStart,
    certify: Certify,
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
            warm: WarmStart::default(),
            certify: Certify::default(),
        }
    }
}

impl ConeWork {
    /// Sizes the matrices and vectors for m rows, n joints and `lost` lost directions; nothing
    /// is allocated where they already have those sizes.
    fn fit(&mut self, m: usize, n: usize, lost: usize) {
        if self.lost == lost && self.command.len() == m && self.regular.len() == n {
            return;
        }
        let p = n - m + lost;
        self.lost = lost;
        self.cone = ReachableCone::new(
            DMatrix::zeros(m, lost),
            DMatrix::zeros(n, p),
            vec![DMatrix::zeros(p, p); lost],
            0.0,
        );
        (self.command, self.unit) = (DVector::zeros(m), DVector::zeros(m));
        (self.regular, self.rate, self.null_rate) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
        (self.lost_part, self.coordinates) = (DVector::zeros(lost), DVector::zeros(lost));
        self.warm = WarmStart::sized(lost, p);
        self.certify = Certify::sized(lost, p);
    }
}

/// How a step's command stood against the cone.
enum Verdict {
    /// Outside, by the last step's certificate (no search).
    Certified,
    /// Inside, reached from the last step's null rate: `|Q(x)|`, with `x` in the warm start.
    Warm(f64),
    /// The search's verdict.
    Searched(ConeReach),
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
        let mut work = std::mem::take(&mut self.cone_work);
        work.fit(self.rows.len(), self.robot.dof(), f.lost);
        let status = self.cone_in(q, f, v, forms, &mut work, out);
        self.cone_work = work;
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
        let verdict = match &self.separation {
            Separation::Certified(functional)
                if cone.certifies_outside_in(functional, &w.unit, &mut w.certify) =>
            {
                Verdict::Certified
            }
            _ => match self
                .cone_start
                .as_ref()
                .and_then(|start| cone.reach_warm(&w.unit, start, &mut w.warm))
            {
                Some(curvature) => Verdict::Warm(curvature),
                None => Verdict::Searched(cone.reach(&w.unit)),
            },
        };
        match &verdict {
            Verdict::Certified => {}
            Verdict::Searched(ConeReach::Outside { .. }) => {
                if self.separation != Separation::NotFound {
                    self.separation = cone
                        .separating_functional(&w.unit)
                        .map_or(Separation::NotFound, Separation::Certified);
                }
            }
            _ => self.separation = Separation::Unknown,
        }
        let curvature = match verdict {
            Verdict::Warm(curvature) => {
                cone.null_basis.mul_to(w.warm.x(), &mut w.null_rate);
                Some(curvature)
            }
            Verdict::Searched(ConeReach::Inside { null_rate, curvature }) => {
                w.null_rate.copy_from(&null_rate);
                Some(curvature)
            }
            Verdict::Certified | Verdict::Searched(ConeReach::Outside { .. }) => None,
            Verdict::Searched(ConeReach::Undecided) => {
                // The null motion that leaves fastest: the top eigenvector of Σ A_k².
                let p = cone.null_basis.ncols();
                let sum = cone.forms.iter().fold(DMatrix::zeros(p, p), |acc, a| acc + a * a);
                let eig = symmetric_eigen(&sum);
                let x = eig.eigenvectors.column(eig.eigenvalues.imax()).into_owned();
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
            match &mut self.cone_start {
                Some(start) if start.len() == cone.null_basis.ncols() => {
                    cone.null_basis.tr_mul_to(&w.null_rate, start);
                }
                start => *start = Some(cone.null_basis.tr_mul(&w.null_rate)),
            }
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
