//! `sin` and `cos` of a block of angles in one branch-free pass (the compiler vectorises it):
//! the joint angles of one spatial evaluation, where six separate libm `sincos` calls cost
//! about a fifth of the whole evaluation.
//!
//! Method (that of musl's and FreeBSD's libm, here without branches): `k = round(x · 2/π)`
//! by the `1.5 · 2⁵²` trick, `r = x − k π/2` by a three-part Cody–Waite reduction (the first
//! two parts have 33 significant bits, so `k · part` is exact for `|k| < 2²⁰`), then the
//! minimax kernels of `sin r` and `cos r` on `|r| ≤ π/4` (musl `__sin`, `__cos`, error below
//! one ulp) and the quadrant `k mod 4` swaps and negates them. Angles with `|x| >`
//! [`REDUCED_LIMIT`] (or not finite) are taken by `f64::sin_cos` instead. The results are
//! within about one ulp of libm's, not always equal to them; `sin 0 = 0` and `cos 0 = 1`
//! exactly.
//!
//! Why not a crate: the `wide` crate's `f64x4::sin_cos` in place of this pass (same tests
//! pass) made the whole `J_g` + κ call 2.96k instructions instead of 2.43k by callgrind (its
//! vectors are fixed at compile time to SSE2 pairs, so the AVX2 copy gains nothing there),
//! which takes away the margin below the 1 µs target; libm has no vector form.

/// Largest `|x|` (rad) of the reduction; larger or non-finite angles go to `f64::sin_cos`.
pub(crate) const REDUCED_LIMIT: f64 = 1.0e5;

/// `π/2` in three parts: `PIO2_1 + PIO2_2 + PIO2_2T` (musl's `pio2_1`, `pio2_2`, `pio2_2t`).
/// All constants by their bits, as musl gives them (the decimal value in the comment).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000); // 1.57079632673412561417e0
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000); // 6.0771005063039659766e-11
const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073); // 2.02226624879595063154e-21
const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `x + ROUND - ROUND` rounds `x` to the nearest integer for `|x| < 2⁵¹`, and that integer
/// sits in the low bits of `x + ROUND`.
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²

const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549); // -1.66666666666666324348e-01
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6); // 8.33333333332248946124e-03
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5); // -1.98412698298579493134e-04
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D); // 2.75573137070700676789e-06
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB); // -2.50507602534068634195e-08
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C); // 1.58969099521155010221e-10
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C); // 4.16666666666666019037e-02
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177); // -1.38888888888741095749e-03
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590); // 2.48015872894767294178e-05
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD); // -2.75573143513906633035e-07
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4); // 2.08757232129817482790e-09
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4); // -1.13596475577881948265e-11

/// `(sin x, cos x)` of one angle with `|x| ≤` [`REDUCED_LIMIT`] by the reduction and kernels
/// (no check; the block function routes the others to libm).
#[inline(always)]
fn reduced(x: f64) -> (f64, f64) {
    let t = x * FRAC_2_PI + ROUND;
    let quadrant = t.to_bits();
    let k = t - ROUND;
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_2T;
    let z = r * r;
    let w = z * z;
    // musl __sin(r, 0).
    let ps = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let s = r + z * r * (S1 + z * ps);
    // musl __cos(r, 0).
    let pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_hz = 1.0 - hz;
    let c = one_hz + (((1.0 - one_hz) - hz) + z * pc);
    // Quadrant k mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    let odd = quadrant & 1 != 0;
    let (a, b) = if odd { (c, s) } else { (s, c) };
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(a.to_bits() ^ sin_sign), f64::from_bits(b.to_bits() ^ cos_sign))
}

/// Whether `x` is left to libm: `|x| >` [`REDUCED_LIMIT`] or NaN.
/// One comparison, false for NaN, negated (cheaper in the vector loop than two tests).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn outside(x: f64) -> bool {
    !(x.abs() <= REDUCED_LIMIT)
}

/// `sin[i], cos[i]` of `x[i]` for `i < x.len()` (`x.len() ≤ N`, `N` a multiple of 4). The
/// work is done in groups of four: entries from `x.len()` to the next multiple of four get
/// `sin 0 = 0`, `cos 0 = 1`; later ones are left as they are.
#[inline(always)]
pub(crate) fn sin_cos_block<const N: usize>(x: &[f64], sin: &mut [f64; N], cos: &mut [f64; N]) {
    let n = x.len();
    assert!(n <= N);
    let mut wide = false;
    // Groups of four lanes (one AVX2 vector, two SSE2 vectors); only the groups that hold
    // angles are computed, a last partial group padded with zeros.
    for g in 0..n.div_ceil(4) {
        let base = 4 * g;
        let lanes: [f64; 4] = match x.get(base..base + 4) {
            Some(full) => full.try_into().unwrap(),
            None => std::array::from_fn(|l| x.get(base + l).copied().unwrap_or(0.0)),
        };
        let mut s4 = [0.0; 4];
        let mut c4 = [0.0; 4];
        for l in 0..4 {
            (s4[l], c4[l]) = reduced(lanes[l]);
            wide |= outside(lanes[l]);
        }
        sin[base..base + 4].copy_from_slice(&s4);
        cos[base..base + 4].copy_from_slice(&c4);
    }
    if wide {
        for i in 0..n {
            if outside(x[i]) {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of `want` (at least the spacing at 2⁻¹⁰²², so
    /// that values near zero count by an absolute bound of one subnormal-free ulp).
    fn ulps(got: f64, want: f64) -> f64 {
        let spacing = (want.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
        (got - want).abs() / spacing
    }

    #[test]
    fn block_matches_libm_within_about_an_ulp() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut u = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut angles: Vec<f64> = (0..20_000).map(|_| (u() * 2.0 - 1.0) * 20.0).collect();
        angles.extend((0..2_000).map(|_| (u() * 2.0 - 1.0) * REDUCED_LIMIT));
        // Near multiples of π/4 and π/2 (quadrant and kernel boundaries, cancellation).
        for k in -40i32..=40 {
            let c = f64::from(k) * std::f64::consts::FRAC_PI_4;
            for d in [0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-4, -1e-4] {
                angles.push(c + d);
            }
        }
        angles.extend([0.0, -0.0, 1e-300, -1e-300, 1e-8, 3.0, -3.0]);
        let (mut worst_s, mut worst_c) = (0.0f64, 0.0f64);
        for chunk in angles.chunks(12) {
            let (mut s, mut c) = ([0.0; 12], [0.0; 12]);
            sin_cos_block(chunk, &mut s, &mut c);
            for (i, x) in chunk.iter().enumerate() {
                let (ws, wc) = x.sin_cos();
                worst_s = worst_s.max(ulps(s[i], ws));
                worst_c = worst_c.max(ulps(c[i], wc));
            }
        }
        assert!(worst_s <= 1.5 && worst_c <= 1.5, "worst sin {worst_s} ulp, cos {worst_c} ulp");
    }

    #[test]
    fn zero_is_exact_and_large_or_bad_angles_go_to_libm() {
        let x = [0.0, -0.0, 2.0 * REDUCED_LIMIT, -1e300, f64::NAN, f64::INFINITY, 0.5];
        let (mut s, mut c) = ([7.0; 8], [7.0; 8]);
        sin_cos_block(&x, &mut s, &mut c);
        assert_eq!((s[0], c[0]), (0.0, 1.0));
        assert_eq!((s[1], c[1]), (0.0, 1.0));
        for i in 2..4 {
            let (ws, wc) = x[i].sin_cos();
            assert_eq!((s[i].to_bits(), c[i].to_bits()), (ws.to_bits(), wc.to_bits()));
        }
        assert!(s[4].is_nan() && c[4].is_nan() && s[5].is_nan() && c[5].is_nan());
        assert!(ulps(s[6], 0.5f64.sin()) <= 1.0 && ulps(c[6], 0.5f64.cos()) <= 1.0);
        // Past x.len(): sin 0, cos 0 to the end of the group of four.
        assert_eq!((s[7], c[7]), (0.0, 1.0));
        let (mut s, mut c) = ([7.0; 8], [7.0; 8]);
        sin_cos_block(&x[..3], &mut s, &mut c);
        assert_eq!((s[3], c[3], s[4], c[4]), (0.0, 1.0, 7.0, 7.0));
    }
}
