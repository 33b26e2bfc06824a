//! Random quadratic forms and unit vectors for the reachable-cone tests.

use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::Rng;

/// A symmetric p × p matrix with entries uniform in `(−1, 1)` before symmetrising.
pub fn symmetric(rng: &mut StdRng, p: usize) -> DMatrix<f64> {
    let m = DMatrix::from_fn(p, p, |_, _| rng.random_range(-1.0..1.0));
    (&m + m.transpose()) * 0.5
}

/// A unit vector of length `len`, uniform on the sphere (normalised Gaussian draws by the
/// Box–Muller transform).
pub fn unit(rng: &mut StdRng, len: usize) -> DVector<f64> {
    let v = DVector::from_fn(len, |_, _| {
        let (a, b): (f64, f64) = (rng.random_range(f64::EPSILON..1.0), rng.random());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    });
    v.normalize()
}
