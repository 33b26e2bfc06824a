//! The screen's eigenvalue steps, written once for `L` configurations side by side: the
//! Householder tridiagonalisation of `J Jᵀ`, its Gershgorin bounds and determinant, and
//! Laguerre's iteration for its extreme eigenvalues (the chain and the Gram matrix before them
//! run side by side too: [`super::chain::FixedChain::lanes`]). `L = 1` is the one-configuration
//! code ([`super::small::Extremes`]); the batch loop runs [`LANES`] at every instruction-set
//! level ([`Level`]).
//!
//! One configuration's steps form long chains of dependent multiplies, divisions and square
//! roots; running independent chains side by side (structure of arrays, lane index innermost)
//! keeps the floating-point units busy and lets the compiler use vector registers as wide as
//! the instruction set dispatched at run time allows. Every lane performs the same IEEE
//! operations in the same order whatever `L` and the instruction set (no FMA is written, and
//! Rust contracts none), so a configuration's results do not depend on either; a lane's early
//! exits become per-lane masks.
// Index loops mirror the matrix formulas they implement.
#![allow(clippy::needless_range_loop)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

use super::small::MAX;

/// A symmetric matrix per lane, entry-major: `a[i][j][lane]`.
pub type LaneMat<const L: usize> = [[[f64; L]; MAX]; MAX];

/// Diagonals or sub-diagonals of the lanes' tridiagonal forms, entry-major: `d[i][lane]`.
pub type LaneDiag<const L: usize> = [[f64; L]; MAX];

/// Configurations per group of the batch loop, at every level: one AVX-512 register of f64,
/// two AVX2 registers or four SSE2 registers per value. At AVX2, eight lanes ran faster than
/// four (two independent register chains per step overlap their latencies); at the baseline,
/// as fast.
pub const LANES: usize = 8;

/// The instruction sets the batch loop dispatches to at run time (pulp's detection, safe code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// The build's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2 and FMA (x86-64-v3).
    V3,
    /// AVX-512 (x86-64-v4).
    V4,
}

impl Level {
    /// The widest level this machine runs.
    #[must_use]
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if pulp::x86::V4::try_new().is_some() {
                return Self::V4;
            }
            if pulp::x86::V3::try_new().is_some() {
                return Self::V3;
            }
        }
        Self::Baseline
    }

    /// Every level this machine runs, narrowest first.
    #[must_use]
    pub fn available() -> Vec<Self> {
        let widest = Self::detect();
        [Self::Baseline, Self::V3, Self::V4]
            .into_iter()
            .filter(|l| *l as u8 <= widest as u8)
            .collect()
    }

    /// Configurations per group at this level ([`LANES`] at every level).
    #[must_use]
    pub const fn lanes(self) -> usize {
        LANES
    }

    /// Runs `op` compiled for AVX-512 (x86-64-v4); `None` where the machine lacks it. Each
    /// level has its own entry point so that an operation is compiled for the one level it is
    /// meant for (`op` must be inlined all the way down for its loops to use the instruction
    /// set: the kernel's steps are `#[inline(always)]`).
    pub fn run_v4<Op: pulp::WithSimd>(op: Op) -> Option<Op::Output> {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V4::try_new() {
            return Some(pulp::Simd::vectorize(simd, op));
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = op;
        None
    }

    /// Runs `op` compiled for AVX2 and FMA (x86-64-v3); `None` where the machine lacks them.
    pub fn run_v3<Op: pulp::WithSimd>(op: Op) -> Option<Op::Output> {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            return Some(pulp::Simd::vectorize(simd, op));
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = op;
        None
    }

    /// Runs `op` compiled for the build's baseline.
    pub fn run_baseline<Op: pulp::WithSimd>(op: Op) -> Op::Output {
        op.with_simd(pulp::Scalar::new())
    }
}

/// Householder reduction of each lane's symmetric matrix (size k ≥ 2) to tridiagonal form
/// `T = Qᵀ a Q`: writes the diagonals to `d` and the off-diagonals to `e` (`e[i][l]` couples `i`
/// and `i + 1`). `a` is overwritten: the Householder vector of step `col` lies below the
/// diagonal in column `col`, for [`super::small::back_transform`]. Where a lane's column is
/// already zero (or its squares underflow) that lane skips the step: its column below the
/// diagonal is cleared, as T ignores those entries, and the rest of its matrix is unchanged.
#[inline(always)]
pub fn tridiagonalize<const L: usize>(
    a: &mut LaneMat<L>,
    k: usize,
    d: &mut LaneDiag<L>,
    e: &mut LaneDiag<L>,
) {
    for col in 0..k.saturating_sub(2) {
        let mut alpha = [0.0; L];
        for i in (col + 1)..k {
            for l in 0..L {
                alpha[l] += a[i][col][l] * a[i][col][l];
            }
        }
        let mut beta = [0.0; L];
        let mut v = [[0.0; L]; MAX];
        // 1 where the lane skips this step, 0 where it reflects (a float mask, which vector
        // compares read directly).
        let mut skip = [0.0; L];
        for l in 0..L {
            let alpha_norm = alpha[l].sqrt();
            skip[l] = if alpha_norm == 0.0 { 1.0 } else { 0.0 };
            let x0 = a[col + 1][col][l];
            beta[l] = if x0 >= 0.0 { -alpha_norm } else { alpha_norm };
            v[col + 1][l] = x0 - beta[l];
        }
        for i in (col + 2)..k {
            v[i] = a[i][col];
        }
        let mut vnorm2 = [0.0; L];
        for i in (col + 1)..k {
            for l in 0..L {
                vnorm2[l] += v[i][l] * v[i][l];
            }
        }
        // A ← H A H with H = I − 2 v vᵀ / (vᵀv) on the trailing block; τ = 0 leaves a skipped
        // lane's block exactly as it was (x − 0 = x).
        let mut tau = [0.0; L];
        for l in 0..L {
            if vnorm2[l] == 0.0 {
                skip[l] = 1.0;
            }
            tau[l] = if skip[l] == 0.0 { 2.0 / vnorm2[l] } else { 0.0 };
        }
        let mut p = [[0.0; L]; MAX];
        for i in (col + 1)..k {
            let mut av = [0.0; L];
            for j in (col + 1)..k {
                for l in 0..L {
                    av[l] += a[i][j][l] * v[j][l];
                }
            }
            for l in 0..L {
                p[i][l] = tau[l] * av[l];
            }
        }
        let mut vp = [0.0; L];
        for i in (col + 1)..k {
            for l in 0..L {
                vp[l] += v[i][l] * p[i][l];
            }
        }
        let mut kappa = [0.0; L];
        for l in 0..L {
            kappa[l] = 0.5 * tau[l] * vp[l];
        }
        let mut w = [[0.0; L]; MAX];
        for i in (col + 1)..k {
            for l in 0..L {
                w[i][l] = p[i][l] - kappa[l] * v[i][l];
            }
        }
        for i in (col + 1)..k {
            for j in (col + 1)..=i {
                // All lanes first, then both stores: the lanes' loads and stores then do not
                // interleave, so they go as one vector.
                let mut x = a[i][j];
                for l in 0..L {
                    let reflected = x[l] - (v[i][l] * w[j][l] + w[i][l] * v[j][l]);
                    x[l] = if skip[l] == 0.0 { reflected } else { x[l] };
                }
                a[i][j] = x;
                a[j][i] = x;
            }
        }
        // Row and column `col` of T are now (…, d, beta, 0, …): beta goes above the diagonal,
        // the Householder vector below it.
        let mut above = a[col][col + 1];
        for l in 0..L {
            above[l] = if skip[l] == 0.0 { beta[l] } else { above[l] };
        }
        a[col][col + 1] = above;
        for i in (col + 1)..k {
            let mut below = [0.0; L];
            for l in 0..L {
                below[l] = if skip[l] == 0.0 { v[i][l] } else { 0.0 };
            }
            a[i][col] = below;
        }
    }
    for i in 0..k {
        d[i] = a[i][i];
        if i + 1 < k {
            e[i] = a[i][i + 1];
        }
    }
}

/// Lane `l` of entry-major lane arrays.
#[inline(always)]
pub fn lane<const L: usize>(x: &LaneDiag<L>, l: usize) -> [f64; MAX] {
    std::array::from_fn(|i| x[i][l])
}

/// Gershgorin's bounds `(lower, upper)` of each lane's tridiagonal `(d, e)` of size k ≥ 1
/// (every eigenvalue lies between them), and `scale`, a bound on the eigenvalues' magnitude
/// (at least the smallest normal number).
#[inline(always)]
pub fn gershgorin<const L: usize>(d: &LaneDiag<L>, e: &LaneDiag<L>, k: usize) -> [[f64; L]; 3] {
    let mut lower = [f64::INFINITY; L];
    let mut upper = [f64::NEG_INFINITY; L];
    for i in 0..k {
        for l in 0..L {
            let radius =
                if i > 0 { e[i - 1][l].abs() } else { 0.0 } + if i + 1 < k { e[i][l].abs() } else { 0.0 };
            lower[l] = lower[l].min(d[i][l] - radius);
            upper[l] = upper[l].max(d[i][l] + radius);
        }
    }
    let scale = std::array::from_fn(|l| lower[l].abs().max(upper[l].abs()).max(f64::MIN_POSITIVE));
    [lower, upper, scale]
}

/// The determinant of each lane's tridiagonal `(d, e)` of size k ≥ 1 (its continuant,
/// `p_i = d_i p_{i−1} − e_{i−1}² p_{i−2}`), the product of its eigenvalues: with the
/// eigenvalues' absolute error `ε·scale`, relative to the determinant `ε·scale/λ_min`
/// (accurate where the smallest eigenvalue is well apart from zero).
#[inline(always)]
pub fn determinant<const L: usize>(d: &LaneDiag<L>, e: &LaneDiag<L>, k: usize) -> [f64; L] {
    let (mut previous, mut p) = ([1.0; L], d[0]);
    for i in 1..k {
        for l in 0..L {
            let next = d[i][l] * p[l] - e[i - 1][l] * e[i - 1][l] * previous[l];
            previous[l] = p[l];
            p[l] = next;
        }
    }
    p
}

/// `p(x) = det(T − xI)` of each lane's tridiagonal `(d, e)` of size k, with `p'` and `p''`, at
/// `S` points `x[s]` per lane.
#[inline(always)]
fn char_poly<const L: usize, const S: usize>(
    d: &LaneDiag<L>,
    e: &LaneDiag<L>,
    k: usize,
    x: &[[f64; L]; S],
) -> [[[f64; L]; S]; 3] {
    let mut p0 = [[1.0; L]; S];
    let mut p1 = [[0.0; L]; S];
    let mut d0 = [[0.0; L]; S];
    let mut d1 = [[-1.0; L]; S];
    let mut s0 = [[0.0; L]; S];
    let mut s1 = [[0.0; L]; S];
    for s in 0..S {
        for l in 0..L {
            p1[s][l] = d[0][l] - x[s][l];
        }
    }
    for i in 1..k {
        // The S recurrences are independent: interleaved, their latencies overlap.
        for s in 0..S {
            for l in 0..L {
                let diag = d[i][l] - x[s][l];
                let e2 = e[i - 1][l] * e[i - 1][l];
                let p2 = diag * p1[s][l] - e2 * p0[s][l];
                let dd2 = -p1[s][l] + diag * d1[s][l] - e2 * d0[s][l];
                let s2 = -2.0 * d1[s][l] + diag * s1[s][l] - e2 * s0[s][l];
                (p0[s][l], p1[s][l]) = (p1[s][l], p2);
                (d0[s][l], d1[s][l]) = (d1[s][l], dd2);
                (s0[s][l], s1[s][l]) = (s1[s][l], s2);
            }
        }
    }
    [p1, d1, s1]
}

/// Laguerre's iteration in every lane from each of the `S` starts `x0[s]`, each of which lies
/// left (right) of every eigenvalue of the lane's tridiagonal matrix (size k ≥ 2): it converges
/// to the smallest (largest) one, cubically once close. The denominator takes the sign of
/// `p'/p`, which is the direction toward the nearest root and stays stable when rounding flips
/// the sign of `p` at convergence. An iteration stops once a step is under `4ε·scale` (`scale`
/// bounds the eigenvalues' magnitude: below that, rounding in `p` decides the step) or stops
/// shrinking. Each `(s, lane)` runs on its own: its result does not depend on `S` or `L`.
#[inline(always)]
// `&` keeps the update free of branches; `!(a >= b)` holds for NaN, which `a < b` does not.
#[allow(clippy::needless_bitwise_bool, clippy::neg_cmp_op_on_partial_ord)]
pub fn laguerre<const L: usize, const S: usize>(
    d: &LaneDiag<L>,
    e: &LaneDiag<L>,
    k: usize,
    x0: [[f64; L]; S],
    scale: [f64; L],
) -> [[f64; L]; S] {
    let kf = k as f64;
    let mut x = x0;
    let mut last = [[f64::INFINITY; L]; S];
    // 1 while the iteration runs, 0 once it stopped (a float mask, as in `tridiagonalize`).
    let mut active = [[1.0; L]; S];
    for _ in 0..60 {
        if active.as_flattened().iter().all(|&a| a == 0.0) {
            break;
        }
        let [p, dp, ddp] = char_poly(d, e, k, &x);
        // Every lane computes its step; a lane that stops keeps its x (masks, not branches, so
        // that the lanes share one instruction stream).
        for s in 0..S {
            for l in 0..L {
                let (p, dp, ddp) = (p[s][l], dp[s][l], ddp[s][l]);
                let g = dp / p;
                let h = g * g - ddp / p;
                let root = ((kf - 1.0) * (kf * h - g * g)).max(0.0).sqrt();
                let denom = if g >= 0.0 { g + root } else { g - root };
                let step = kf / denom;
                let size = step.abs();
                let go = (active[s][l] != 0.0) & (p != 0.0) & (denom != 0.0) & !(size >= last[s][l]);
                x[s][l] = if go { x[s][l] - step } else { x[s][l] };
                let more = go & !(size <= 4.0 * f64::EPSILON * scale[l]);
                active[s][l] = if more { 1.0 } else { 0.0 };
                last[s][l] = if go { size } else { last[s][l] };
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::super::small::tests::random_gram;
    use super::super::small::{Extremes, Mat};
    use super::*;

    /// `L` lanes against the one-configuration code (`Extremes`, the `L = 1` instance), bit for
    /// bit, on Gram matrices of every rank and on matrices whose columns are already reduced
    /// (the skipped steps).
    fn lanes_equal_one_lane<const L: usize>() -> usize {
        let mut compared = 0;
        for k in 2..=MAX {
            for group in 0..200_u64 {
                let mats: [Mat; L] = std::array::from_fn(|l| {
                    let seed = group * 10 + l as u64 + 1000 * k as u64;
                    let mut m = random_gram(k, 1 + seed as usize % k, seed);
                    if seed % 5 == 0 {
                        // Column 0 already reduced: the first step is skipped.
                        for i in 1..k {
                            m[i][0] = 0.0;
                            m[0][i] = 0.0;
                        }
                    }
                    m
                });
                let mut soa: LaneMat<L> = [[[0.0; L]; MAX]; MAX];
                for l in 0..L {
                    for i in 0..k {
                        for j in 0..k {
                            soa[i][j][l] = mats[l][i][j];
                        }
                    }
                }
                let mut d = [[0.0; L]; MAX];
                let mut e = [[0.0; L]; MAX];
                tridiagonalize(&mut soa, k, &mut d, &mut e);
                let mut reduced = mats;
                let scalar: [Extremes; L] = std::array::from_fn(|l| Extremes::new(&mut reduced[l], k));
                let lanes: [Extremes; L] =
                    std::array::from_fn(|l| Extremes::from_tridiagonal(lane(&d, l), lane(&e, l), k));
                let start = std::array::from_fn(|l| lanes[l].gram_start());
                let top = std::array::from_fn(|l| lanes[l].top_start());
                let scale = std::array::from_fn(|l| lanes[l].parts().2);
                // Both extremes interleaved in one iteration, as the batch loop runs them.
                let [lo, hi] = laguerre(&d, &e, k, [start, top], scale);
                for l in 0..L {
                    let (sd, se, _) = scalar[l].parts();
                    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(
                        bits(&sd[..k]),
                        bits(&lane(&d, l)[..k]),
                        "k {k} group {group} lane {l}"
                    );
                    assert_eq!(
                        bits(&se[..k]),
                        bits(&lane(&e, l)[..k]),
                        "k {k} group {group} lane {l}"
                    );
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
                    assert_eq!(
                        scalar[l].largest().to_bits(),
                        hi[l].to_bits(),
                        "k {k} group {group} lane {l}"
                    );
                    compared += 1;
                }
            }
        }
        compared
    }

    #[test]
    fn four_and_eight_lanes_equal_one_lane_bit_for_bit() {
        assert!(lanes_equal_one_lane::<4>() > 4000);
        assert!(lanes_equal_one_lane::<8>() > 8000);
    }

    /// The skipped step: a diagonal matrix stays diagonal, its entries untouched.
    #[test]
    fn a_reduced_column_is_left_as_it_is() {
        let mut a: LaneMat<1> = [[[0.0]; MAX]; MAX];
        for i in 0..4 {
            a[i][i][0] = 1.0 + i as f64;
        }
        let (mut d, mut e) = ([[0.0]; MAX], [[0.0]; MAX]);
        tridiagonalize(&mut a, 4, &mut d, &mut e);
        assert_eq!(&lane(&d, 0)[..4], &[1.0, 2.0, 3.0, 4.0]);
        assert!(lane(&e, 0)[..3].iter().all(|x| *x == 0.0));
    }
}
