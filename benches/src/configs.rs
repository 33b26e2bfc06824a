//! Configuration sets for the classification benches: uniformly random, on singular sets, and
//! in a near-singular band around them.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use singid::{Frame, Robot};

use crate::random_configurations;

/// UR5 configurations on its three singular sets (THEORY.md §9), in turn: elbow `q₃ = 0`,
/// wrist `q₅ = 0`, shoulder `a₂c₂ + a₃c₂₃ + d₅s₂₃₄ = 0` (solved for `q₄`).
#[must_use]
pub fn ur5_singular(count: usize, seed: u64) -> Vec<Vec<f64>> {
    let (a2, a3, d5) = (-0.425, -0.39225, 0.09465);
    let robot = singid::catalog::ur5();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let mut q = random_configurations(&robot, 1, rng.random()).remove(0);
        match out.len() % 3 {
            0 => q[2] = 0.0,
            1 => q[4] = 0.0,
            _ => {
                let s234 = -(a2 * q[1].cos() + a3 * (q[1] + q[2]).cos()) / d5;
                if s234.abs() > 1.0 {
                    continue;
                }
                q[3] = s234.asin() - q[1] - q[2];
            }
        }
        out.push(q);
    }
    out
}

/// Configurations of `robot` projected onto its singular set by Newton steps on `σ_min` of the
/// full 6-row task: `q ← q − σ_min g/‖g‖²`, `g_k = u_mᵀ ∂J/∂q_k v_m`.
#[must_use]
pub fn projected_singular(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(count);
    let mut next_seed = seed;
    while out.len() < count {
        next_seed += 1;
        let mut q = random_configurations(robot, 1, next_seed).remove(0);
        let mut converged = false;
        for _ in 0..60 {
            let j = robot.jacobian(&q, Frame::Base).expect("valid q");
            let svd = nalgebra::DMatrix::from_fn(6, q.len(), |r, c| j[(r, c)]).svd(true, true);
            let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v"));
            let (imin, &smin) = svd
                .singular_values
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .expect("non-empty");
            if smin < 1e-13 {
                converged = true;
                break;
            }
            let h = robot.hessian(&q, Frame::Base).expect("valid q");
            let (um, vm) = (u.column(imin), vt.row(imin));
            let g: Vec<f64> = h
                .iter()
                .map(|hk| {
                    (0..6)
                        .map(|r| um[r] * (0..q.len()).map(|c| hk[(r, c)] * vm[c]).sum::<f64>())
                        .sum()
                })
                .collect();
            let g2: f64 = g.iter().map(|x| x * x).sum();
            for (qi, gi) in q.iter_mut().zip(&g) {
                *qi -= smin * gi / g2;
            }
        }
        if converged {
            out.push(q);
        }
    }
    out
}

/// The configurations `singular` moved off their singular set by a random joint offset of
/// magnitude in `[1e-4, 1e-2]` rad: the near-singular band.
#[must_use]
pub fn near_band(singular: &[Vec<f64>], seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    singular
        .iter()
        .map(|q| {
            let mut q = q.clone();
            let j = rng.random_range(0..q.len());
            let magnitude = 10f64.powf(rng.random_range(-4.0..-2.0));
            q[j] += if rng.random::<bool>() {
                magnitude
            } else {
                -magnitude
            };
            q
        })
        .collect()
}

/// Rows of `configs` flattened row by row, as the batch functions take them.
#[must_use]
pub fn flatten(configs: &[Vec<f64>]) -> Vec<f64> {
    configs.iter().flatten().copied().collect()
}
