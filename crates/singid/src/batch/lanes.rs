//! The screen's two latency-bound steps for [`LANES`] configurations at once: the Householder
//! tridiagonalisation of `J Jᵀ` and Laguerre's iteration for its smallest eigenvalue.
//!
//! One configuration's steps form long chains of dependent multiplies, divisions and square
//! roots; running four independent chains side by side (structure of arrays, lane index
//! innermost) keeps the floating-point units busy and lets the compiler use vector registers.
//! Every lane performs exactly the operations of the one-configuration code in
//! [`super::small`], in the same order, so its results are bit-identical to it (the tests
//! check this); a lane's early exits become a per-lane flag.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

use super::small::MAX;

/// Configurations per group.
pub const LANES: usize = 4;

/// One value per lane.
pub type Lanes = [f64; LANES];

/// A symmetric matrix per lane, entry-major: `a[i][j][lane]`.
pub type LaneMat = [[Lanes; MAX]; MAX];

/// Diagonals or sub-diagonals of the lanes' tridiagonal forms, lane-major.
pub type LaneDiag = [[f64; MAX]; LANES];

/// Householder reduction of each lane's symmetric matrix (size k ≥ 2) to tridiagonal form, as
/// `small::tridiagonalize` does; `a` is overwritten and keeps the Householder vectors as that
/// does. Writes the diagonals to `d` and the off-diagonals to `e`; `false` where a lane's column is already zero (the one-configuration
/// code skips that reflection; the caller then runs it).
#[inline(always)]
pub fn tridiagonalize(a: &mut LaneMat, k: usize, d: &mut LaneDiag, e: &mut LaneDiag) -> bool {
    for col in 0..k.saturating_sub(2) {
        let mut alpha = [0.0; LANES];
        for i in (col + 1)..k {
            for l in 0..LANES {
                alpha[l] += a[i][col][l] * a[i][col][l];
            }
        }
        let mut beta = [0.0; LANES];
        let mut v = [[0.0; LANES]; MAX];
        let mut skip = false;
        for l in 0..LANES {
            let alpha_norm = alpha[l].sqrt();
            skip |= alpha_norm == 0.0;
            let x0 = a[col + 1][col][l];
            beta[l] = if x0 >= 0.0 { -alpha_norm } else { alpha_norm };
            v[col + 1][l] = x0 - beta[l];
        }
        if skip {
            return false;
        }
        for i in (col + 2)..k {
            v[i] = a[i][col];
        }
        let mut vnorm2 = [0.0; LANES];
        for i in (col + 1)..k {
            for l in 0..LANES {
                vnorm2[l] += v[i][l] * v[i][l];
            }
        }
        let mut tau = [0.0; LANES];
        for l in 0..LANES {
            skip |= vnorm2[l] == 0.0;
            tau[l] = 2.0 / vnorm2[l];
        }
        if skip {
            return false;
        }
        let mut p = [[0.0; LANES]; MAX];
        for i in (col + 1)..k {
            let mut av = [0.0; LANES];
            for j in (col + 1)..k {
                for l in 0..LANES {
                    av[l] += a[i][j][l] * v[j][l];
                }
            }
            for l in 0..LANES {
                p[i][l] = tau[l] * av[l];
            }
        }
        let mut vp = [0.0; LANES];
        for i in (col + 1)..k {
            for l in 0..LANES {
                vp[l] += v[i][l] * p[i][l];
            }
        }
        let mut kappa = [0.0; LANES];
        for l in 0..LANES {
            kappa[l] = 0.5 * tau[l] * vp[l];
        }
        let mut w = [[0.0; LANES]; MAX];
        for i in (col + 1)..k {
            for l in 0..LANES {
                w[i][l] = p[i][l] - kappa[l] * v[i][l];
            }
        }
        for i in (col + 1)..k {
            for j in (col + 1)..=i {
                for l in 0..LANES {
                    let x = a[i][j][l] - (v[i][l] * w[j][l] + w[i][l] * v[j][l]);
                    a[i][j][l] = x;
                    a[j][i][l] = x;
                }
            }
        }
        a[col][col + 1] = beta;
        for i in (col + 1)..k {
            a[i][col] = v[i];
        }
    }
    for l in 0..LANES {
        for i in 0..k {
            d[l][i] = a[i][i][l];
            if i + 1 < k {
                e[l][i] = a[i][i + 1][l];
            }
        }
    }
    true
}

/// `p(x)`, `p'(x)` and `p''(x)` of each lane's tridiagonal matrix, as `small::char_poly`.
#[inline(always)]
fn char_poly(d: &LaneDiag, e: &LaneDiag, k: usize, x: &Lanes) -> (Lanes, Lanes, Lanes) {
    let mut p0 = [1.0; LANES];
    let mut p1 = [0.0; LANES];
    let mut d0 = [0.0; LANES];
    let mut d1 = [-1.0; LANES];
    let mut s0 = [0.0; LANES];
    let mut s1 = [0.0; LANES];
    for l in 0..LANES {
        p1[l] = d[l][0] - x[l];
    }
    for i in 1..k {
        for l in 0..LANES {
            let diag = d[l][i] - x[l];
            let e2 = e[l][i - 1] * e[l][i - 1];
            let p2 = diag * p1[l] - e2 * p0[l];
            let dd2 = -p1[l] + diag * d1[l] - e2 * d0[l];
            let s2 = -2.0 * d1[l] + diag * s1[l] - e2 * s0[l];
            (p0[l], p1[l]) = (p1[l], p2);
            (d0[l], d1[l]) = (d1[l], dd2);
            (s0[l], s1[l]) = (s1[l], s2);
        }
    }
    (p1, d1, s1)
}

/// Laguerre's iteration in every lane from `x0`, as `small::laguerre` (size k ≥ 2).
#[inline(always)]
pub fn laguerre(d: &LaneDiag, e: &LaneDiag, k: usize, x0: Lanes, scale: Lanes) -> Lanes {
    let kf = k as f64;
    let mut x = x0;
    let mut last = [f64::INFINITY; LANES];
    let mut active = [true; LANES];
    for _ in 0..60 {
        if !active.iter().any(|&a| a) {
            break;
        }
        let (p, dp, ddp) = char_poly(d, e, k, &x);
        for l in 0..LANES {
            if !active[l] {
                continue;
            }
            if p[l] == 0.0 {
                active[l] = false;
                continue;
            }
            let g = dp[l] / p[l];
            let h = g * g - ddp[l] / p[l];
            let root = ((kf - 1.0) * (kf * h - g * g)).max(0.0).sqrt();
            let denom = if g >= 0.0 { g + root } else { g - root };
            if denom == 0.0 {
                active[l] = false;
                continue;
            }
            let step = kf / denom;
            if step.abs() >= last[l] {
                active[l] = false;
                continue;
            }
            x[l] -= step;
            if step.abs() <= 4.0 * f64::EPSILON * scale[l] {
                active[l] = false;
                continue;
            }
            last[l] = step.abs();
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::super::small::tests::random_gram;
    use super::super::small::{Extremes, Mat};
    use super::*;

    #[test]
    fn lanes_equal_the_one_matrix_code_bit_for_bit() {
        let mut compared = 0;
        for k in 2..=MAX {
            for group in 0..200_u64 {
                let mats: [Mat; LANES] = std::array::from_fn(|l| {
                    let seed = group * 10 + l as u64 + 1000 * k as u64;
                    random_gram(k, 1 + seed as usize % k, seed)
                });
                let mut soa: LaneMat = [[[0.0; LANES]; MAX]; MAX];
                for l in 0..LANES {
                    for i in 0..k {
                        for j in 0..k {
                            soa[i][j][l] = mats[l][i][j];
                        }
                    }
                }
                let mut d = [[0.0; MAX]; LANES];
                let mut e = [[0.0; MAX]; LANES];
                if !tridiagonalize(&mut soa, k, &mut d, &mut e) {
                    continue;
                }
                let mut reduced = mats;
                let scalar: [Extremes; LANES] = std::array::from_fn(|l| Extremes::new(&mut reduced[l], k));
                let lanes: [Extremes; LANES] =
                    std::array::from_fn(|l| Extremes::from_tridiagonal(d[l], e[l], k));
                let start = std::array::from_fn(|l| lanes[l].gram_start());
                let scale = std::array::from_fn(|l| lanes[l].parts().2);
                let lo = laguerre(&d, &e, k, start, scale);
                for l in 0..LANES {
                    let (sd, se, _) = scalar[l].parts();
                    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&sd[..k]), bits(&d[l][..k]), "k {k} group {group} lane {l}");
                    assert_eq!(bits(&se[..k]), bits(&e[l][..k]), "k {k} group {group} lane {l}");
                    // The Householder vectors, below the diagonal.
                    for i in 0..k {
                        for j in 0..i {
                            assert_eq!(
                                reduced[l][i][j].to_bits(),
                                soa[i][j][l].to_bits(),
                                "k {k} group {group} lane {l} ({i}, {j})"
                            );
                        }
                    }
                    assert_eq!(
                        scalar[l].smallest_of_gram().to_bits(),
                        lo[l].to_bits(),
                        "k {k} group {group} lane {l}"
                    );
                    compared += 1;
                }
            }
        }
        assert!(compared > 4000, "{compared}");
    }
}
