//! Four-lane `f64` arithmetic for the spatial evaluation: a 3-vector in lanes 0–2 (lane 3
//! zero), so that a vector operation is one AVX2 instruction instead of a pair and a scalar.
//!
//! The evaluation is written once over [`Lanes`] and compiled with two backends: [`Avx2`]
//! (`core::arch` intrinsics, used only where the CPU has AVX2) and [`Portable`] (plain
//! arrays). Every operation is lane-wise IEEE arithmetic (no fused multiply-add) or an exact
//! lane permutation, so the two give the same numbers bit for bit.

/// A 3-vector in four lanes (the fourth 0), as stored between passes.
pub(crate) type V4 = [f64; 4];

/// Lane-wise operations on a four-lane vector `V`.
pub(crate) trait Lanes: Copy {
    type V: Copy;
    fn load(self, a: &V4) -> Self::V;
    fn store(self, v: Self::V) -> V4;
    fn splat(self, x: f64) -> Self::V;
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    fn div(self, a: Self::V, b: Self::V) -> Self::V;
    /// `−a` (sign flip).
    fn neg(self, a: Self::V) -> Self::V;
    /// `(a_y, a_z, a_x)` and `(a_z, a_x, a_y)` (lane 3 kept).
    fn yzx(self, a: Self::V) -> Self::V;
    fn zxy(self, a: Self::V) -> Self::V;
    /// Lane `I` of `a` in every lane.
    fn lane<const I: usize>(self, a: Self::V) -> Self::V;
    /// `a` with lane `I` replaced by lane `I` of `b`.
    fn with_lane<const I: usize>(self, a: Self::V, b: Self::V) -> Self::V;
    /// Lane `i` of `a` (`i` a constant after inlining).
    #[inline(always)]
    fn get(self, a: Self::V, i: usize) -> f64 {
        self.store(a)[i]
    }

    #[inline(always)]
    fn scale(self, a: Self::V, s: f64) -> Self::V {
        self.mul(a, self.splat(s))
    }
    /// `a × b` with the products in nalgebra's order (`x = a_y b_z − a_z b_y`, …).
    #[inline(always)]
    fn cross(self, a: Self::V, b: Self::V) -> Self::V {
        self.sub(self.mul(self.yzx(a), self.zxy(b)), self.mul(self.zxy(a), self.yzx(b)))
    }
    /// `A v` of the 3×3 matrix with columns `a`: `(a_0 v_x + a_1 v_y) + a_2 v_z`.
    #[inline(always)]
    fn mat_vec(self, a: &[Self::V; 3], v: Self::V) -> Self::V {
        let t = self.add(self.mul(a[0], self.lane::<0>(v)), self.mul(a[1], self.lane::<1>(v)));
        self.add(t, self.mul(a[2], self.lane::<2>(v)))
    }
    /// [`Lanes::mat_vec`] of a constant vector given by its entries.
    #[inline(always)]
    fn mat_vec3(self, a: &[Self::V; 3], v: &[f64; 3]) -> Self::V {
        let t = self.add(self.scale(a[0], v[0]), self.scale(a[1], v[1]));
        self.add(t, self.scale(a[2], v[2]))
    }
}

/// Plain arrays (any target).
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl Lanes for Portable {
    type V = V4;
    #[inline(always)]
    fn load(self, a: &V4) -> V4 {
        *a
    }
    #[inline(always)]
    fn store(self, v: V4) -> V4 {
        v
    }
    #[inline(always)]
    fn splat(self, x: f64) -> V4 {
        [x; 4]
    }
    #[inline(always)]
    fn add(self, a: V4, b: V4) -> V4 {
        std::array::from_fn(|l| a[l] + b[l])
    }
    #[inline(always)]
    fn sub(self, a: V4, b: V4) -> V4 {
        std::array::from_fn(|l| a[l] - b[l])
    }
    #[inline(always)]
    fn mul(self, a: V4, b: V4) -> V4 {
        std::array::from_fn(|l| a[l] * b[l])
    }
    #[inline(always)]
    fn div(self, a: V4, b: V4) -> V4 {
        std::array::from_fn(|l| a[l] / b[l])
    }
    #[inline(always)]
    fn neg(self, a: V4) -> V4 {
        std::array::from_fn(|l| -a[l])
    }
    #[inline(always)]
    fn yzx(self, a: V4) -> V4 {
        [a[1], a[2], a[0], a[3]]
    }
    #[inline(always)]
    fn zxy(self, a: V4) -> V4 {
        [a[2], a[0], a[1], a[3]]
    }
    #[inline(always)]
    fn lane<const I: usize>(self, a: V4) -> V4 {
        [a[I]; 4]
    }
    #[inline(always)]
    fn with_lane<const I: usize>(self, a: V4, b: V4) -> V4 {
        let mut r = a;
        r[I] = b[I];
        r
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Lanes, V4};
    use std::arch::x86_64::*;

    /// AVX2 intrinsics. Only [`Avx2::new`] makes one, and its caller promises that the CPU
    /// has AVX2; the methods are meant to be inlined into a function compiled with
    /// `#[target_feature(enable = "avx2")]`.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(());

    impl Avx2 {
        /// # Safety
        /// The CPU must support AVX2.
        #[inline(always)]
        pub(crate) unsafe fn new() -> Avx2 {
            Avx2(())
        }
    }

    // SAFETY (every method): an `Avx2` exists only where AVX2 was detected (`Avx2::new`);
    // loads and stores go through references to four `f64`s.
    #[allow(clippy::undocumented_unsafe_blocks, reason = "one SAFETY comment for all, above")]
    impl Lanes for Avx2 {
        type V = __m256d;
        #[inline(always)]
        fn load(self, a: &V4) -> __m256d {
            unsafe { _mm256_loadu_pd(a.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, v: __m256d) -> V4 {
            let mut a = [0.0; 4];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
            a
        }
        #[inline(always)]
        fn splat(self, x: f64) -> __m256d {
            unsafe { _mm256_set1_pd(x) }
        }
        #[inline(always)]
        fn add(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_mul_pd(a, b) }
        }
        #[inline(always)]
        fn div(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_div_pd(a, b) }
        }
        #[inline(always)]
        fn neg(self, a: __m256d) -> __m256d {
            unsafe { _mm256_xor_pd(a, _mm256_set1_pd(-0.0)) }
        }
        #[inline(always)]
        fn yzx(self, a: __m256d) -> __m256d {
            // Lanes (1, 2, 0, 3).
            unsafe { _mm256_permute4x64_pd::<0b11_00_10_01>(a) }
        }
        #[inline(always)]
        fn zxy(self, a: __m256d) -> __m256d {
            // Lanes (2, 0, 1, 3).
            unsafe { _mm256_permute4x64_pd::<0b11_01_00_10>(a) }
        }
        #[inline(always)]
        fn lane<const I: usize>(self, a: __m256d) -> __m256d {
            unsafe {
                match I {
                    0 => _mm256_permute4x64_pd::<0b00_00_00_00>(a),
                    1 => _mm256_permute4x64_pd::<0b01_01_01_01>(a),
                    2 => _mm256_permute4x64_pd::<0b10_10_10_10>(a),
                    _ => _mm256_permute4x64_pd::<0b11_11_11_11>(a),
                }
            }
        }
        #[inline(always)]
        fn with_lane<const I: usize>(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe {
                match I {
                    0 => _mm256_blend_pd::<0b0001>(a, b),
                    1 => _mm256_blend_pd::<0b0010>(a, b),
                    2 => _mm256_blend_pd::<0b0100>(a, b),
                    _ => _mm256_blend_pd::<0b1000>(a, b),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation of the AVX2 backend equals the portable one bit for bit.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn avx2_lanes_equal_portable_lanes() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        // SAFETY: AVX2 was detected.
        let (a, p) = (unsafe { Avx2::new() }, Portable);
        let x: V4 = [1.25, -3.5e-7, 7.0 / 3.0, 0.0];
        let y: V4 = [-0.1, 2.0f64.sqrt(), 1e300, 0.0];
        let bits = |v: V4| v.map(f64::to_bits);
        let (ax, ay) = (a.load(&x), a.load(&y));
        assert_eq!(bits(a.store(a.add(ax, ay))), bits(p.add(x, y)));
        assert_eq!(bits(a.store(a.sub(ax, ay))), bits(p.sub(x, y)));
        assert_eq!(bits(a.store(a.mul(ax, ay))), bits(p.mul(x, y)));
        assert_eq!(bits(a.store(a.div(ax, a.splat(3.0)))), bits(p.div(x, p.splat(3.0))));
        assert_eq!(bits(a.store(a.neg(ax))), bits(p.neg(x)));
        assert_eq!(bits(a.store(a.cross(ax, ay))), bits(p.cross(x, y)));
        assert_eq!(bits(a.store(a.lane::<2>(ax))), bits(p.lane::<2>(x)));
        assert_eq!(bits(a.store(a.with_lane::<1>(ax, ay))), bits(p.with_lane::<1>(x, y)));
        let m = [ax, ay, a.yzx(ax)];
        let mp = [x, y, p.yzx(x)];
        assert_eq!(bits(a.store(a.mat_vec(&m, ay))), bits(p.mat_vec(&mp, y)));
        assert_eq!(bits(a.store(a.zxy(ax))), bits(p.zxy(x)));
    }

    #[test]
    fn portable_lanes_are_the_3_vector_operations() {
        let p = Portable;
        let (x, y) = ([1.0, 2.0, 3.0, 0.0], [-4.0, 0.5, 2.0, 0.0]);
        let c =
            nalgebra::Vector3::new(1.0, 2.0, 3.0).cross(&nalgebra::Vector3::new(-4.0, 0.5, 2.0));
        assert_eq!(p.cross(x, y), [c.x, c.y, c.z, 0.0]);
        let cols = [[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [1.0, 1.0, 1.0, 0.0]];
        assert_eq!(p.mat_vec(&cols, x), [4.0, 7.0, 3.0, 0.0]);
        assert_eq!(p.mat_vec3(&cols, &[1.0, 2.0, 3.0]), [4.0, 7.0, 3.0, 0.0]);
        assert_eq!(p.with_lane::<2>(x, y), [1.0, 2.0, 2.0, 0.0]);
        assert_eq!(p.lane::<1>(y), [0.5; 4]);
    }
}
