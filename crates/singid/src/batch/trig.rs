//! Sine and cosine of all joint angles at once, for the per-configuration loop.
//!
//! The arguments are reduced by `π/2` in three parts (Cody–Waite) and evaluated with the
//! minimax polynomials of fdlibm's `__kernel_sin` and `__kernel_cos` on `[−π/4, π/4]`; the
//! loop has no branch and no call, so the compiler vectorises it. Angles of magnitude above
//! [`REDUCED_RANGE`] (far outside any joint range) go to `f64::sin_cos`. The reduction's own
//! error is under `1e-20`, so the result is within two units in the last place of
//! `f64::sin_cos` away from the zeros of sine and cosine and within `2.3e-16` absolutely
//! everywhere (the tests measure both).
// Index loops over the joint arrays.
#![allow(clippy::needless_range_loop)]
// fdlibm's coefficients, digit for digit.
#![allow(clippy::excessive_precision)]
// Always inlined into the kernel, whose compile-time sizes then unroll every loop.
#![allow(clippy::inline_always)]

/// Arguments up to this magnitude are reduced here; the reduction error is then under `1e-20`.
pub const REDUCED_RANGE: f64 = 1e5;

/// `2/π`.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `π/2` in three parts: the first 33 bits, the next 33 and the rest (fdlibm `pio2_1..3`).
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
/// `1.5 · 2⁵²`: adding and subtracting it rounds to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_17e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_93e-08;
const S6: f64 = 1.589_690_995_211_550_406_44e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_57e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_09e-09;
const C6: f64 = -1.135_964_755_778_819_482_94e-11;

/// `sin r` and `cos r` for `|r| ≤ π/4 (1 + 1e-15)`.
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let sin_poly = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let sin = r + r * z * (S1 + z * sin_poly);
    let cos_poly = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // fdlibm's split of 1 − z/2 keeps the error under one unit for |r| up to π/4.
    let half = 0.5 * z;
    let w = 1.0 - half;
    let cos = w + (((1.0 - w) - half) + z * cos_poly);
    (sin, cos)
}

/// `(sin q_j, cos q_j)` for every entry of `q`.
#[cfg(test)]
fn sin_cos<const N: usize>(q: &[f64]) -> ([f64; N], [f64; N]) {
    let angles: [[f64; 1]; N] = std::array::from_fn(|j| [q[j]]);
    let (sin, cos) = sin_cos_lanes(&angles);
    (sin.map(|x| x[0]), cos.map(|x| x[0]))
}

/// `(sin q_j[l], cos q_j[l])` for every entry of `q`; each entry's result depends on that entry
/// alone, whatever `N` and `L`.
#[inline(always)]
pub fn sin_cos_lanes<const N: usize, const L: usize>(q: &[[f64; L]; N]) -> ([[f64; L]; N], [[f64; L]; N]) {
    let mut sin = [[0.0; L]; N];
    let mut cos = [[0.0; L]; N];
    let mut wide = false;
    // One flat loop over every entry, which the loop vectoriser takes whole.
    for ((&x, sin), cos) in q
        .as_flattened()
        .iter()
        .zip(sin.as_flattened_mut())
        .zip(cos.as_flattened_mut())
    {
        wide |= x.abs() > REDUCED_RANGE || x.is_nan();
        let shifted = x * TWO_OVER_PI + ROUNDER;
        let k = shifted - ROUNDER;
        let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
        let (s, c) = kernel(r);
        // Quadrant k mod 4: (s, c), (c, −s), (−s, −c), (−c, s). The shifted sum holds k in
        // its last mantissa bits (its unit in the last place is 1, and ROUNDER ≡ 0 mod 4),
        // which a vector integer `and` reads without a float-to-integer conversion.
        let quadrant = shifted.to_bits() & 3;
        let swap = quadrant & 1 == 1;
        let (s, c) = if swap { (c, -s) } else { (s, c) };
        let flip = if quadrant & 2 == 2 { -1.0 } else { 1.0 };
        *sin = flip * s;
        *cos = flip * c;
    }
    if wide {
        for j in 0..N {
            for l in 0..L {
                if q[j][l].abs() > REDUCED_RANGE || q[j][l].is_nan() {
                    (sin[j][l], cos[j][l]) = q[j][l].sin_cos();
                }
            }
        }
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of `exact` (its spacing, floored at the subnormals').
    fn ulps(got: f64, exact: f64) -> f64 {
        let spacing = (exact.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
        (got - exact).abs() / spacing
    }

    fn check(xs: &[f64]) -> (f64, f64) {
        let mut worst_ulps = 0.0_f64;
        let mut worst_abs = 0.0_f64;
        for chunk in xs.chunks_exact(4) {
            let (s, c) = sin_cos::<4>(chunk);
            for (j, &x) in chunk.iter().enumerate() {
                let (es, ec) = x.sin_cos();
                worst_ulps = worst_ulps.max(ulps(s[j], es)).max(ulps(c[j], ec));
                worst_abs = worst_abs.max((s[j] - es).abs()).max((c[j] - ec).abs());
            }
        }
        (worst_ulps, worst_abs)
    }

    #[test]
    fn agrees_with_the_standard_library_over_joint_ranges() {
        // 400k points over ±4π, with the multiples of π/4 and their neighbours.
        let mut xs: Vec<f64> = (0..400_000_i32)
            .map(|i| {
                -4.0 * std::f64::consts::PI + 8.0 * std::f64::consts::PI * (f64::from(i) + 0.5) / 400_000.0
            })
            .collect();
        for k in -16..=16 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_4;
            for d in [-2.0, -1.0, 0.0, 1.0, 2.0] {
                xs.push(x + d * f64::EPSILON * x.abs().max(1.0));
            }
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, -1e-8]);
        while xs.len() % 4 != 0 {
            xs.push(0.5);
        }
        let (worst_ulps, worst_abs) = check(&xs);
        // Near multiples of π the sine's own magnitude is ~1e-16 and fdlibm's reduction tail is
        // dropped: the absolute error bound is the contract there.
        assert!(worst_abs <= 2.3e-16, "abs {worst_abs:e}");
        let away: Vec<f64> = xs
            .iter()
            .copied()
            .filter(|x| {
                let r = (x / std::f64::consts::FRAC_PI_2).round() * std::f64::consts::FRAC_PI_2 - x;
                r.abs() > 1e-3
            })
            .collect();
        let (away_ulps, _) = check(&away[..away.len() / 4 * 4]);
        assert!(away_ulps <= 2.0, "ulps {away_ulps}");
        eprintln!(
            "worst {worst_ulps} ulp overall, {away_ulps} ulp away from the zeros, {worst_abs:e} absolute"
        );
    }

    #[test]
    fn large_and_tiny_arguments() {
        let xs = [1e5, -1e5, 99_999.7, 3e5, -7e8, 1e300, 1e-310, 12_345.678];
        for chunk in xs.chunks_exact(4) {
            let (s, c) = sin_cos::<4>(chunk);
            for (j, &x) in chunk.iter().enumerate() {
                let (es, ec) = x.sin_cos();
                assert!((s[j] - es).abs() <= 1e-15, "{x}: {} {es}", s[j]);
                assert!((c[j] - ec).abs() <= 1e-15, "{x}: {} {ec}", c[j]);
            }
        }
    }
}
