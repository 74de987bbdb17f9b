//! The arithmetic of the overlap scan: four slot centres tested at once
//! (SSE2 everywhere on x86-64, AVX where the processor has it, a scalar
//! loop elsewhere), the floor of both coordinates in one go, and the
//! branch-free minimum image. Every version performs the same IEEE
//! operations in the same order, so they agree bit for bit (tested below).

use glam::DVec2;

use super::layout::Periodic;

/// The centres of four consecutive slots of one cell. An unused slot has its
/// centre at infinity, which fails every distance test, so a scan reads
/// whole lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Line {
    pub(super) x: [f64; 4],
    pub(super) y: [f64; 4],
}

pub(super) const EMPTY_LINE: Line = Line {
    x: [f64::INFINITY; 4],
    y: [f64::INFINITY; 4],
};

/// Which of the four centres of `line` lie closer to `pos` than
/// `sqrt(reach2)`: bit `k` for slot `k`. Each squared distance is
/// `(pos - c).x² + (pos - c).y²`, the same operations in the same order as
/// [`DVec2::length_squared`] of the separation, so equal bit for bit.
#[inline(always)]
pub(super) fn line_hits(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of every x86-64 target; `Line` is 64-byte
        // aligned, so each pair of lanes is 16-byte aligned.
        unsafe {
            let (px, py, r2) = (_mm_set1_pd(pos.x), _mm_set1_pd(pos.y), _mm_set1_pd(reach2));
            let dx01 = _mm_sub_pd(px, _mm_load_pd(line.x.as_ptr()));
            let dx23 = _mm_sub_pd(px, _mm_load_pd(line.x.as_ptr().add(2)));
            let dy01 = _mm_sub_pd(py, _mm_load_pd(line.y.as_ptr()));
            let dy23 = _mm_sub_pd(py, _mm_load_pd(line.y.as_ptr().add(2)));
            let d01 = _mm_add_pd(_mm_mul_pd(dx01, dx01), _mm_mul_pd(dy01, dy01));
            let d23 = _mm_add_pd(_mm_mul_pd(dx23, dx23), _mm_mul_pd(dy23, dy23));
            let lo = _mm_movemask_pd(_mm_cmplt_pd(d01, r2)) as u32;
            let hi = _mm_movemask_pd(_mm_cmplt_pd(d23, r2)) as u32;
            lo | hi << 2
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        line_hits_scalar(line, pos, reach2)
    }
}

/// [`line_hits`] one slot at a time: the portable version, and the
/// reference the SIMD ones are tested against.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
pub(super) fn line_hits_scalar(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    let mut hits = 0;
    for k in 0..4 {
        let d = pos - DVec2::new(line.x[k], line.y[k]);
        hits |= ((d.length_squared() < reach2) as u32) << k;
    }
    hits
}

/// Which of the four slots of `line`, of radii `radii`, lie closer to
/// `pos` than `(radius + radii[k]) + margin`: bit `k` for slot `k`, the
/// squared distance computed as in [`line_hits`].
#[inline(always)]
pub(super) fn line_within(
    line: &Line,
    radii: &[f64; 4],
    pos: DVec2,
    radius: f64,
    margin: f64,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of every x86-64 target; `Line` is 64-byte
        // aligned, so each pair of lanes is 16-byte aligned; `radii` is
        // read unaligned.
        unsafe {
            let (px, py) = (_mm_set1_pd(pos.x), _mm_set1_pd(pos.y));
            let (r, m) = (_mm_set1_pd(radius), _mm_set1_pd(margin));
            let half = |k: usize| {
                let dx = _mm_sub_pd(px, _mm_load_pd(line.x.as_ptr().add(k)));
                let dy = _mm_sub_pd(py, _mm_load_pd(line.y.as_ptr().add(k)));
                let d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
                let reach = _mm_add_pd(_mm_add_pd(r, _mm_loadu_pd(radii.as_ptr().add(k))), m);
                _mm_movemask_pd(_mm_cmplt_pd(d2, _mm_mul_pd(reach, reach))) as u32
            };
            half(0) | half(2) << 2
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        line_within_scalar(line, radii, pos, radius, margin)
    }
}

/// [`line_within`] one slot at a time (the portable version and the
/// reference).
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
pub(super) fn line_within_scalar(
    line: &Line,
    radii: &[f64; 4],
    pos: DVec2,
    radius: f64,
    margin: f64,
) -> u32 {
    let mut hits = 0;
    for (k, r) in radii.iter().enumerate() {
        let d = pos - DVec2::new(line.x[k], line.y[k]);
        let reach = radius + r + margin;
        hits |= ((d.length_squared() < reach * reach) as u32) << k;
    }
    hits
}

/// [`line_hits`] with 256-bit AVX operations: the same operations per lane,
/// so the same answers bit for bit.
///
/// # Safety
/// The processor has AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(super) unsafe fn line_hits_avx(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: `Line` is 64-byte aligned, so both halves are 32-byte aligned.
    unsafe {
        let dx = _mm256_sub_pd(_mm256_set1_pd(pos.x), _mm256_load_pd(line.x.as_ptr()));
        let dy = _mm256_sub_pd(_mm256_set1_pd(pos.y), _mm256_load_pd(line.y.as_ptr()));
        let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_set1_pd(reach2))) as u32
    }
}

/// [`line_hits`] by the minimum image of a periodic box: which of the four
/// centres of `line` lie closer to `pos` than `sqrt(reach2)` across the
/// box's edges. Each lane performs the operations of
/// [`Periodic::image_squared`] (a shift by the box where the separation
/// passes half of it, then the squared length), so the answer equals that
/// test's slot by slot, bit for bit.
///
/// # Safety
/// The processor has AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
pub(super) unsafe fn line_hits_image_avx(
    line: &Line,
    pos: DVec2,
    reach2: f64,
    per: &Periodic,
) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: `Line` is 64-byte aligned, so both halves are 32-byte aligned.
    unsafe {
        let image = |p: f64, c: *const f64, size: f64, half: f64| {
            let d = _mm256_sub_pd(_mm256_set1_pd(p), _mm256_load_pd(c));
            let size = _mm256_set1_pd(size);
            let half = _mm256_set1_pd(half);
            let sub = _mm256_and_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(d, half), size);
            let minus_half = _mm256_sub_pd(_mm256_setzero_pd(), half);
            let add = _mm256_and_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d, minus_half), size);
            _mm256_add_pd(_mm256_sub_pd(d, sub), add)
        };
        let dx = image(pos.x, line.x.as_ptr(), per.size.x, per.half.x);
        let dy = image(pos.y, line.y.as_ptr(), per.size.y, per.half.y);
        let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_set1_pd(reach2))) as u32
    }
}

/// `$test` for each cell of the 3 × 3 block around `$centre` (rows
/// `$stride` apart) until one is true: the centre row first, where the
/// nearest neighbours most likely are. The test is pasted in, once per cell
/// (a closure would be a function of its own, into which an AVX caller's
/// instructions do not inline).
macro_rules! block_order {
    ($centre:expr, $stride:expr, |$cell:ident| $test:expr) => {{
        let (centre, stride): (usize, usize) = ($centre, $stride);
        let (up, down) = (centre - stride, centre + stride);
        block_order!(@any |$cell| $test;
            centre, centre - 1, centre + 1,
            up, up - 1, up + 1,
            down, down - 1, down + 1)
    }};
    (@any |$cell:ident| $test:expr; $($at:expr),+) => {
        false $(|| {
            let $cell = $at;
            $test
        })+
    };
}
pub(super) use block_order;

/// `x.floor() as i32` without the libm call that baseline x86-64 (no
/// SSE4.1 `roundsd`) makes for `floor`; saturates like `as`.
#[inline(always)]
fn fast_floor(x: f64) -> i32 {
    let t = x as i32;
    t.saturating_sub((x < t as f64) as i32)
}

/// `(q.x.floor() as i32, q.y.floor() as i32)`, both at once with SSE2 where
/// that is exact (every value truncates in range); [`fast_floor`] otherwise.
#[inline(always)]
pub(super) fn floor2(q: DVec2) -> (i32, i32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of every x86-64 target.
        let (t, f) = unsafe {
            let v = _mm_set_pd(q.y, q.x);
            let t = _mm_cvttpd_epi32(v);
            // -1 in the lanes that truncated upwards (negative, not whole)
            let up = _mm_castpd_si128(_mm_cmplt_pd(v, _mm_cvtepi32_pd(t)));
            let f = _mm_add_epi32(t, _mm_shuffle_epi32::<0b10_00_10_00>(up));
            let lanes = |x: __m128i| {
                (
                    _mm_cvtsi128_si32(x),
                    _mm_cvtsi128_si32(_mm_shuffle_epi32::<1>(x)),
                )
            };
            (lanes(t), lanes(f))
        };
        // truncation answers i32::MIN for NaN and out-of-range input
        if t.0 != i32::MIN && t.1 != i32::MIN {
            return f;
        }
    }
    (fast_floor(q.x), fast_floor(q.y))
}

/// Whether the processor this runs on has AVX (detected once by `std`).
pub(super) fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Periodic {
    /// [`Periodic::image`] without branches (the separations to neighbours
    /// across an edge fall either side of half a box at random), squared:
    /// `(d - size) + 0`, `(d - 0) + size` or `(d - 0) + 0`. Equal to it
    /// except that -0 may come out as +0, so the squared length is the same
    /// bit for bit; for overlap tests only.
    #[inline(always)]
    pub(super) fn image_squared(&self, d: DVec2) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            // SAFETY: SSE2 is part of every x86-64 target.
            unsafe {
                let v = _mm_set_pd(d.y, d.x);
                let size = _mm_set_pd(self.size.y, self.size.x);
                let half = _mm_set_pd(self.half.y, self.half.x);
                let sub = _mm_and_pd(_mm_cmpgt_pd(v, half), size);
                let add = _mm_and_pd(_mm_cmplt_pd(v, _mm_sub_pd(_mm_setzero_pd(), half)), size);
                let v = _mm_add_pd(_mm_sub_pd(v, sub), add);
                let sq = _mm_mul_pd(v, v);
                _mm_cvtsd_f64(_mm_add_sd(sq, _mm_unpackhi_pd(sq, sq)))
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.image(d).length_squared()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floor_matches_floor() {
        for x in [
            -2.5,
            -2.0,
            -1.0,
            -0.5,
            -0.0,
            0.0,
            0.3,
            1.0,
            1.999,
            7.5,
            1e12,
            -1e12,
            f64::NAN,
        ] {
            assert_eq!(fast_floor(x), x.floor() as i32, "{x}");
        }
    }

    /// The SSE2 and AVX line tests against the scalar one, on centres close
    /// to the threshold (where a different rounding would show), unused
    /// slots, NaN and huge values.
    #[test]
    fn simd_line_tests_equal_the_scalar_one() {
        let mut rng = crate::rng::stream(23, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        let specials = [f64::INFINITY, f64::NAN, 1e300, -1e300, 0.0];
        for k in 0..200_000 {
            let pos = DVec2::new(10.0 * u() - 5.0, 10.0 * u() - 5.0);
            let reach = 0.1 + u();
            let mut line = EMPTY_LINE;
            for lane in 0..4 {
                // mostly at a distance within a few ulps of `reach`
                let angle = std::f64::consts::TAU * u();
                let r = reach * (1.0 + (u() - 0.5) * 1e-15);
                line.x[lane] = pos.x + r * angle.cos();
                line.y[lane] = pos.y + r * angle.sin();
                if k % 7 == lane {
                    line.x[lane] = specials[k % specials.len()];
                }
            }
            let want = line_hits_scalar(&line, pos, reach * reach);
            assert_eq!(
                line_hits(&line, pos, reach * reach),
                want,
                "{line:?} at {pos}"
            );
            #[cfg(target_arch = "x86_64")]
            if has_avx() {
                // SAFETY: AVX was detected.
                let avx = unsafe { line_hits_avx(&line, pos, reach * reach) };
                assert_eq!(avx, want, "{line:?} at {pos}");
            }
        }
    }

    /// The minimum-image line test against [`Periodic::image_squared`] slot
    /// by slot: centres across the edges and inside, near the threshold,
    /// and unused slots.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn simd_image_line_test_equals_the_scalar_one() {
        if !has_avx() {
            return;
        }
        let area = crate::geometry::Aabb::new(DVec2::ZERO, DVec2::new(12.5, 9.0));
        let layout = super::super::GridLayout::periodic(area, 1.0).unwrap();
        let per = layout.periodicity().unwrap();
        let mut rng = crate::rng::stream(31, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        let wrap = |v: f64, size: f64| v - size * (v / size).floor();
        for k in 0..200_000 {
            let pos = DVec2::new(12.5 * u() - 0.2, 9.0 * u() - 0.2);
            let reach = 0.1 + u();
            let mut line = EMPTY_LINE;
            for lane in 0..4 {
                if k % 5 == lane {
                    continue; // unused: at infinity
                }
                let angle = std::f64::consts::TAU * u();
                let r = reach * (1.0 + (u() - 0.5) * 1e-15);
                line.x[lane] = wrap(pos.x + r * angle.cos(), 12.5);
                line.y[lane] = wrap(pos.y + r * angle.sin(), 9.0);
            }
            let want = (0..4).fold(0, |bits, lane| {
                let d = pos - DVec2::new(line.x[lane], line.y[lane]);
                bits | (u32::from(per.image_squared(d) < reach * reach) << lane)
            });
            // SAFETY: AVX was detected.
            let avx = unsafe { line_hits_image_avx(&line, pos, reach * reach, per) };
            assert_eq!(avx, want, "{line:?} at {pos}");
        }
    }

    /// The SSE2 test with a radius per slot against the scalar one, near
    /// the threshold and on unused slots.
    #[test]
    fn simd_line_within_equals_the_scalar_one() {
        let mut rng = crate::rng::stream(29, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        let mut differ = 0;
        for k in 0..200_000 {
            let pos = DVec2::new(10.0 * u() - 5.0, 10.0 * u() - 5.0);
            let (radius, margin) = (0.5 * u(), 0.3 * u());
            let mut line = EMPTY_LINE;
            let mut radii = [0.0; 4];
            for lane in 0..4 {
                if k % 5 == lane {
                    continue; // unused: at infinity, radius 0
                }
                radii[lane] = 0.5 * u();
                let reach = radius + radii[lane] + margin;
                let angle = std::f64::consts::TAU * u();
                let r = reach * (1.0 + (u() - 0.5) * 1e-15);
                line.x[lane] = pos.x + r * angle.cos();
                line.y[lane] = pos.y + r * angle.sin();
            }
            let want = line_within_scalar(&line, &radii, pos, radius, margin);
            assert_eq!(
                line_within(&line, &radii, pos, radius, margin),
                want,
                "{line:?} at {pos}"
            );
            differ += (want != 0 && want != 0b1111) as usize;
        }
        // the threshold cases go both ways
        assert!(differ > 10_000, "{differ}");
    }

    #[test]
    fn floor2_matches_floor_in_both_lanes() {
        let xs = [
            -2.5,
            -2.0,
            -0.5,
            -0.0,
            0.3,
            1.999,
            2147483647.5,
            -2147483648.0,
            -2147483648.5,
            1e12,
            -1e12,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &x in &xs {
            for &y in &xs {
                let want = (x.floor() as i32, y.floor() as i32);
                assert_eq!(floor2(DVec2::new(x, y)), want, "({x}, {y})");
            }
        }
    }
}
