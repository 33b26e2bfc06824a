//! The baselines the classification benches compare against: what a Rust user writes today.

use nalgebra::{DMatrix, DVector};
use singid::{Frame, Robot};

/// `σ_min` from the Jacobian and nalgebra's full SVD (dynamic matrices, as the Jacobian
/// arrives from a kinematics library).
#[must_use]
pub fn sigma_min_nalgebra(robot: &Robot, q: &[f64]) -> f64 {
    let j = robot.jacobian(q, Frame::Base).expect("valid q");
    j.svd(true, true).singular_values.min()
}

/// `σ_min` from the Jacobian and faer's SVD.
#[must_use]
pub fn sigma_min_faer(robot: &Robot, q: &[f64]) -> f64 {
    let j = robot.jacobian(q, Frame::Base).expect("valid q");
    let m = faer::Mat::<f64>::from_fn(6, q.len(), |r, c| j[(r, c)]);
    let s = m.singular_values().expect("svd converges");
    s.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The second-order analysis of a square (6 × 6) Jacobian written the textbook way with
/// nalgebra: full SVD, `K = (UᵀJ)` regular rows, `K_p` from the columns that leave out the joint
/// with the largest null-vector entry, `K_p⁻¹` by LU, `N`, `Θ = uᵀH` from the Hessian, `A`.
/// Returns `(σ_min, A)`.
#[must_use]
pub fn analysis_nalgebra(robot: &Robot, q: &[f64]) -> (f64, f64) {
    let n = q.len();
    let j6 = robot.jacobian(q, Frame::Base).expect("valid q");
    let j = DMatrix::from_fn(6, n, |r, c| j6[(r, c)]);
    let svd = j.clone().svd(true, true);
    let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v"));
    let (imin, &smin) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("non-empty");
    let um = u.column(imin).into_owned();
    let regular: Vec<usize> = (0..6).filter(|&i| i != imin).collect();
    let k = DMatrix::from_fn(5, n, |r, c| u.column(regular[r]).dot(&j.column(c)));
    let null = vt.row(imin).transpose();
    let secondary = null.iamax();
    let primary: Vec<usize> = (0..n).filter(|&c| c != secondary).collect();
    let kp = k.select_columns(&primary);
    let ks = k.column(secondary).into_owned();
    let x = kp.lu().solve(&ks).expect("K_p invertible");
    let mut nvec = DVector::zeros(n);
    for (row, &joint) in primary.iter().enumerate() {
        nvec[joint] = -x[row];
    }
    nvec[secondary] = 1.0;
    let h = robot.hessian(q, Frame::Base).expect("valid q");
    let theta = DMatrix::from_fn(n, n, |kk, jj| (0..6).map(|r| um[r] * h[kk][(r, jj)]).sum::<f64>());
    let a = nvec.dot(&(&theta * &nvec));
    (smin, a)
}
