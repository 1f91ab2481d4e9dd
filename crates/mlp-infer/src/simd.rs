//! The hot loops of a push (dot products of wide layers, the input-major products of narrow
//! layers, tanh over a layer, input scaling), written once portably and once in SSE2 for `f32`
//! on x86-64 (SSE2 is part of the x86-64 baseline, so no runtime detection).
//!
//! Both forms do the same IEEE operations in the same order, lane by lane, so they give the same
//! bits (tests below): a model evaluates identically on every machine and in [`FixedNet`] and
//! [`BoundedNet`]. The SSE2 form exists because LLVM vectorized the portable dot only two lanes
//! wide; it cut the three-net and the bounded push by about a quarter each (README, Speed).
//! Its `unsafe` is entering `#[target_feature(enable = "sse2")]` functions, which the build
//! configuration guarantees (see `sse`), and the `movups` load and store of a four-element array
//! (`_mm_set_ps` and lane extraction, the safe alternatives, compiled to four scalar moves each).
//!
//! The eight-lane forms of `avx`, again with the same bits, are what a build that enables AVX
//! uses statically (`-C target-cpu=native` on a CPU with it), and what [`crate::kernels::Avx`]
//! runs when a default build finds AVX at run time.
//!
//! [`FixedNet`]: crate::FixedNet
//! [`BoundedNet`]: crate::BoundedNet

use crate::real::Real;

/// Partial sums of a dot product: input `i` of the first `n − n % 4` goes to lane `i % LANES`,
/// one SSE register of `f32`.
pub(crate) const LANES: usize = 4;

/// `(((s₀ + s₂) + (s₁ + s₃)) + t₀) + …`: lane `l` sums `w[i]·x[i]` over `i ≡ l (mod 4)` in input
/// order, lane 0 starting from `bias`; the `n % 4` trailing products `tⱼ` are added one by one
/// after the lanes. Each lane is itself two chains, `eₗ` over the even-numbered blocks of four
/// inputs (plus the last block when their count is odd) and `oₗ` over the odd-numbered ones,
/// `sₗ = eₗ + oₗ`: eight independent add chains in two registers, so a 60-input row is eight
/// dependent adds deep instead of fifteen (the first layers were bound by add latency; this cut
/// the three-net push by 6 %). No remainder is padded (a padded tail costs a store-to-load round
/// trip through the stack on every row). `w` and `x` have the same length (callers pass a weight
/// row and its layer input).
#[inline(always)]
pub(crate) fn dot_portable<T: Real>(bias: T, w: &[T], x: &[T]) -> T {
    let (w4, w_rest) = w.as_chunks::<LANES>();
    let (x4, x_rest) = x.as_chunks::<LANES>();
    let (w8, w4_rest) = w4.as_chunks::<2>();
    let (x8, x4_rest) = x4.as_chunks::<2>();
    let mut even = [bias, T::ZERO, T::ZERO, T::ZERO];
    let mut odd = [T::ZERO; LANES];
    let mac = |acc: &mut [T; LANES], a: &[T; LANES], b: &[T; LANES]| {
        for ((s, &a), &b) in acc.iter_mut().zip(a).zip(b) {
            *s = *s + a * b;
        }
    };
    for ([a0, a1], [b0, b1]) in w8.iter().zip(x8) {
        mac(&mut even, a0, b0);
        mac(&mut odd, a1, b1);
    }
    for (a, b) in w4_rest.iter().zip(x4_rest) {
        mac(&mut even, a, b);
    }
    let acc: [T; LANES] = core::array::from_fn(|l| even[l] + odd[l]);
    let mut total = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (&a, &b) in w_rest.iter().zip(x_rest) {
        total = total + a * b;
    }
    total
}

/// `f32` lanes of the kernels this build uses statically.
pub(crate) const F32_LANES: usize = if cfg!(all(target_arch = "x86_64", target_feature = "avx")) {
    8
} else {
    LANES
};

/// Layers with fewer inputs than this and at least [`LANES`] outputs sum each output in plain
/// input order (see [`narrow_portable`]); the others use [`dot_portable`]'s eight chains. The
/// rule depends only on the layer's sizes, so compiled-size and bounded nets give the same bits.
pub(crate) const NARROW: usize = 16;

/// Whether a layer of `inputs` × `outputs` is evaluated by [`narrow_portable`]. A layer of one
/// to three outputs (the output layer) would be one sequential chain per output, slower than
/// the dot's short chains.
pub(crate) const fn is_narrow(inputs: usize, outputs: usize) -> bool {
    inputs < NARROW && outputs >= LANES
}

/// `y = b + W·x` for a narrow layer, `wt` input-major (`wt[i][j]` is the weight from input `i`
/// to output `j`): `yⱼ = ((bⱼ + x₀·w₀ⱼ) + x₁·w₁ⱼ) + …`, one chain per output. A 10-input row
/// as a dot product was mostly reduction and scalar tail; here every input is one broadcast and
/// a multiply-add over four outputs at a time.
#[inline(always)]
pub(crate) fn narrow_portable<T: Real, const OUT: usize>(
    b: &[T; OUT],
    wt: &[[T; OUT]],
    x: &[T],
) -> [T; OUT] {
    let mut y = *b;
    for (row, &xi) in wt.iter().zip(x) {
        for (y, &w) in y.iter_mut().zip(row) {
            *y = *y + xi * w;
        }
    }
    y
}

/// One output of [`narrow_portable`] from a row-major weight row (for bounded nets).
#[inline(always)]
pub(crate) fn narrow_row<T: Real>(bias: T, w: &[T], x: &[T]) -> T {
    w.iter().zip(x).fold(bias, |y, (&w, &xi)| y + xi * w)
}

/// `t = (f − lo)·gain − 1` lane by lane.
#[inline(always)]
pub(crate) fn scale4_portable<T: Real>(
    t: &mut [T; LANES],
    f: &[T; LANES],
    lo: &[T; LANES],
    gain: &[T; LANES],
) {
    for k in 0..LANES {
        t[k] = (f[k] - lo[k]) * gain[k] - T::ONE;
    }
}

/// [`crate::tanh_f32`] on every element.
#[cfg(any(test, not(all(target_arch = "x86_64", target_feature = "sse2"))))]
#[inline(always)]
pub(crate) fn tanh_f32_portable(v: &mut [f32]) {
    for y in v {
        *y = crate::real::tanh_f32(*y);
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx;

// The kernels this build uses: eight lanes with AVX, else four with SSE2, else portable (below).
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
pub(crate) use avx::{dot_f32, narrow_f32, tanh_f32_in_place};
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "sse2",
    not(target_feature = "avx")
))]
pub(crate) use sse::{dot_f32, narrow_f32, tanh_f32_in_place};
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub(crate) use sse::{scale4_f32, sqrt_f32, sqrt_f64};

/// The correctly rounded square root (libm's where there is no SSE2 form).
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn sqrt_f32(x: f32) -> f32 {
    libm::sqrtf(x)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn sqrt_f64(x: f64) -> f64 {
    libm::sqrt(x)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn dot_f32(bias: f32, w: &[f32], x: &[f32]) -> f32 {
    dot_portable(bias, w, x)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn narrow_f32<const OUT: usize>(
    b: &[f32; OUT],
    wt: &[[f32; OUT]],
    x: &[f32],
) -> [f32; OUT] {
    narrow_portable(b, wt, x)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn tanh_f32_in_place(v: &mut [f32]) {
    tanh_f32_portable(v)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
pub(crate) fn scale4_f32(
    t: &mut [f32; LANES],
    f: &[f32; LANES],
    lo: &[f32; LANES],
    gain: &[f32; LANES],
) {
    scale4_portable(t, f, lo, gain)
}

/// Each kernel is a `#[target_feature(enable = "sse2")]` function (where the intrinsics are safe)
/// behind an `#[inline(always)]` wrapper. SSE2 is enabled for the whole build on every x86-64
/// target (the module is compiled only then), so the callee's features are a subset of every
/// caller's and LLVM inlines it like any other function.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse {
    use core::arch::x86_64::{
        __m128, _mm_add_ps, _mm_add_ss, _mm_cvtsd_f64, _mm_cvtss_f32, _mm_div_ps, _mm_loadu_ps,
        _mm_max_ps, _mm_min_ps, _mm_movehl_ps, _mm_mul_ps, _mm_set_ps, _mm_set_sd, _mm_set_ss,
        _mm_set1_ps, _mm_shuffle_ps, _mm_sqrt_pd, _mm_sqrt_ss, _mm_storeu_ps, _mm_sub_ps,
    };

    use super::LANES;
    use crate::real::tanh_coeffs::*;

    #[target_feature(enable = "sse2")]
    #[inline]
    fn load(a: &[f32; LANES]) -> __m128 {
        // SAFETY: `a` is four readable `f32`s; `movups` has no alignment requirement.
        unsafe { _mm_loadu_ps(a.as_ptr()) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn store(v: __m128, a: &mut [f32; LANES]) {
        // SAFETY: `a` is four writable `f32`s; `movups` has no alignment requirement.
        unsafe { _mm_storeu_ps(a.as_mut_ptr(), v) }
    }

    /// [`super::narrow_portable`] for `f32`, four outputs per register.
    #[cfg_attr(target_feature = "avx", allow(dead_code))]
    #[inline(always)]
    pub(crate) fn narrow_f32<const OUT: usize>(
        b: &[f32; OUT],
        wt: &[[f32; OUT]],
        x: &[f32],
    ) -> [f32; OUT] {
        let mut y = *b;
        // SAFETY: as in `dot_f32`, SSE2 is enabled for the whole build.
        unsafe { narrow(&mut y, wt, x) };
        y
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn narrow<const OUT: usize>(y: &mut [f32; OUT], wt: &[[f32; OUT]], x: &[f32]) {
        for (row, &xi) in wt.iter().zip(x) {
            let xv = _mm_set1_ps(xi);
            let (y4, y_rest) = y.as_chunks_mut::<LANES>();
            let (w4, w_rest) = row.as_chunks::<LANES>();
            for (y, w) in y4.iter_mut().zip(w4) {
                store(_mm_add_ps(load(y), _mm_mul_ps(xv, load(w))), y);
            }
            for (y, &w) in y_rest.iter_mut().zip(w_rest) {
                *y += xi * w;
            }
        }
    }

    /// The IEEE square root through the intrinsic rather than libm's, which issues `sqrtss` from
    /// inline asm: the compiler cannot VEX-encode that, and in an AVX build a legacy-SSE
    /// instruction after the 256-bit kernels costs a state transition, about 100 ns per push
    /// whenever no call in between (libm's `atan2f` today) happens to clear the upper halves.
    /// Both forms are correctly rounded, so the bits are the same.
    #[inline(always)]
    pub(crate) fn sqrt_f32(x: f32) -> f32 {
        // SAFETY: as in `dot_f32`, SSE2 is enabled for the whole build.
        unsafe { sqrt_ss(x) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn sqrt_ss(x: f32) -> f32 {
        _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(x)))
    }

    /// [`sqrt_f32`] for `f64`.
    #[inline(always)]
    pub(crate) fn sqrt_f64(x: f64) -> f64 {
        // SAFETY: as in `dot_f32`, SSE2 is enabled for the whole build.
        unsafe { sqrt_sd(x) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn sqrt_sd(x: f64) -> f64 {
        _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x)))
    }

    /// [`super::scale4_portable`] for `f32` in one register.
    #[inline(always)]
    pub(crate) fn scale4_f32(
        t: &mut [f32; LANES],
        f: &[f32; LANES],
        lo: &[f32; LANES],
        gain: &[f32; LANES],
    ) {
        // SAFETY: as in `dot_f32`, SSE2 is enabled for the whole build.
        unsafe { scale4(t, f, lo, gain) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn scale4(t: &mut [f32; LANES], f: &[f32; LANES], lo: &[f32; LANES], gain: &[f32; LANES]) {
        let v = _mm_mul_ps(_mm_sub_ps(load(f), load(lo)), load(gain));
        store(_mm_sub_ps(v, _mm_set1_ps(1.0)), t);
    }

    /// [`super::dot_portable`] for `f32`, the four lanes in one register.
    #[cfg_attr(target_feature = "avx", allow(dead_code))]
    #[inline(always)]
    pub(crate) fn dot_f32(bias: f32, w: &[f32], x: &[f32]) -> f32 {
        // SAFETY: `dot` only requires SSE2, which this build enables statically (the module's
        // `cfg`), so every x86-64 CPU it can run on has it.
        unsafe { dot(bias, w, x) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn dot(bias: f32, w: &[f32], x: &[f32]) -> f32 {
        let (w4, w_rest) = w.as_chunks::<LANES>();
        let (x4, x_rest) = x.as_chunks::<LANES>();
        let (w8, w4_rest) = w4.as_chunks::<2>();
        let (x8, x4_rest) = x4.as_chunks::<2>();
        let mut even = _mm_set_ss(bias);
        let mut odd = _mm_set1_ps(0.0);
        for ([a0, a1], [b0, b1]) in w8.iter().zip(x8) {
            even = _mm_add_ps(even, _mm_mul_ps(load(a0), load(b0)));
            odd = _mm_add_ps(odd, _mm_mul_ps(load(a1), load(b1)));
        }
        finish(even, odd, w4_rest, x4_rest, w_rest, x_rest)
    }

    /// The end of a dot whose pairs of blocks are summed in `even` and `odd`: the last block
    /// of four (if any) into `even`, the lanes reduced in [`super::dot_portable`]'s order, then
    /// the scalar tail.
    #[target_feature(enable = "sse2")]
    #[inline]
    fn finish(
        mut even: __m128,
        odd: __m128,
        w4_rest: &[[f32; LANES]],
        x4_rest: &[[f32; LANES]],
        w_rest: &[f32],
        x_rest: &[f32],
    ) -> f32 {
        for (a, b) in w4_rest.iter().zip(x4_rest) {
            even = _mm_add_ps(even, _mm_mul_ps(load(a), load(b)));
        }
        let acc = _mm_add_ps(even, odd);
        // Lane 0 starts from the bias; [s0 + s2, s1 + s3, ..] then (s0 + s2) + (s1 + s3).
        let pairs = _mm_add_ps(acc, _mm_movehl_ps(acc, acc));
        let mut total = _mm_cvtss_f32(_mm_add_ss(
            pairs,
            _mm_shuffle_ps::<0b01_01_01_01>(pairs, pairs),
        ));
        for (&a, &b) in w_rest.iter().zip(x_rest) {
            total += a * b;
        }
        total
    }

    /// [`crate::tanh_f32`] on four lanes, the same operations in the same order.
    #[target_feature(enable = "sse2")]
    #[inline]
    fn tanh4(x: __m128) -> __m128 {
        let splat = _mm_set1_ps;
        // minps/maxps return their second operand when either is NaN, so NaN passes through
        // exactly as the scalar `if x > CLAMP { CLAMP } else { x }` lets it.
        let x = _mm_min_ps(splat(CLAMP), x);
        let x = _mm_max_ps(splat(-CLAMP), x);
        let (add, mul) = (_mm_add_ps, _mm_mul_ps);
        let t = mul(x, x);
        let t2 = mul(t, t);
        let t4 = mul(t2, t2);
        let pair = |a: f32, b: f32| add(splat(a), mul(splat(b), t));
        let p_lo = add(pair(A1, A3), mul(t2, pair(A5, A7)));
        let p_hi = add(pair(A9, A11), mul(t2, splat(A13)));
        let p = mul(add(p_lo, mul(t4, p_hi)), x);
        let q = add(pair(B0, B2), mul(t2, pair(B4, B6)));
        _mm_div_ps(p, q)
    }

    /// tanh of every element, four at a time.
    #[cfg_attr(target_feature = "avx", allow(dead_code))]
    #[inline(always)]
    pub(crate) fn tanh_f32_in_place(v: &mut [f32]) {
        // SAFETY: as in `dot_f32`, SSE2 is enabled for the whole build.
        unsafe { tanh_layer(v) }
    }

    #[target_feature(enable = "sse2")]
    #[inline]
    fn tanh_layer(v: &mut [f32]) {
        let (chunks, rest) = v.as_chunks_mut::<LANES>();
        for c in chunks {
            store(tanh4(load(c)), c);
        }
        if !rest.is_empty() {
            // One four-lane tanh for the last one to three units (the unused lanes compute
            // tanh 0), rather than up to three scalar ones with a division each.
            let lane = |i: usize| rest.get(i).copied().unwrap_or(0.0);
            let mut t = [0.0; LANES];
            store(
                tanh4(_mm_set_ps(lane(3), lane(2), lane(1), lane(0))),
                &mut t,
            );
            for (y, t) in rest.iter_mut().zip(t) {
                *y = t;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// SplitMix64 in [−2, 2): reproducible inputs, sign and magnitude varied.
    fn values(seed: u64, n: usize) -> Vec<f32> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^= z >> 31;
                (z >> 40) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0
            })
            .collect()
    }

    #[test]
    fn sse_dot_gives_the_bits_of_the_portable_dot_for_every_length() {
        // Reference: the portable four-lane dot (scalar IEEE operations in the documented order);
        // the bound is exact equality because the lanes do the same operations in the same order.
        for n in 0..=130 {
            let (w, x) = (values(n as u64, n), values(1000 + n as u64, n));
            let a = dot_f32(0.25, &w, &x);
            let b = dot_portable(0.25_f32, &w, &x);
            assert_eq!(a.to_bits(), b.to_bits(), "length {n}");
        }
    }

    #[test]
    fn dot_is_within_rounding_of_the_f64_sum() {
        // Reference: the same dot product accumulated in f64 (error of an n-term f32 sum is below
        // n·eps·Σ|wᵢxᵢ|, Higham, Accuracy and Stability of Numerical Algorithms, §4.2).
        let (w, x) = (values(1, 60), values(2, 60));
        let exact: f64 = 0.5
            + w.iter()
                .zip(&x)
                .map(|(&a, &b)| f64::from(a) * f64::from(b))
                .sum::<f64>();
        let bound: f64 = 60.0
            * f64::from(f32::EPSILON)
            * (0.5
                + w.iter()
                    .zip(&x)
                    .map(|(&a, &b)| (f64::from(a) * f64::from(b)).abs())
                    .sum::<f64>());
        assert!((f64::from(dot_f32(0.5, &w, &x)) - exact).abs() <= bound);
    }

    #[test]
    fn layer_tanh_gives_the_bits_of_scalar_tanh_f32() {
        // Reference: crate::tanh_f32, itself checked against libm's f64 tanh (real.rs). Special
        // values included: NaN must stay NaN, ±inf saturate, -0 keeps its sign.
        let mut xs: Vec<f32> = (-4000..=4000).map(|k| k as f32 * 0.0025).collect();
        xs.extend([
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            1e-30,
            -7.9,
            8.0,
        ]);
        for len in [xs.len(), 1, 2, 3, 5, 10] {
            let mut v = xs[..len].to_vec();
            tanh_f32_in_place(&mut v);
            let mut r = xs[..len].to_vec();
            tanh_f32_portable(&mut r);
            for (k, (a, b)) in v.iter().zip(&r).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "x = {} gives {a} vs {b}",
                    xs[k]
                );
            }
        }
    }

    /// The AVX kernels against the portable forms, whatever this build enables: exact equality,
    /// as for the SSE2 forms. Skipped (with a message) on a CPU without AVX.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_kernels_give_the_bits_of_the_portable_forms() {
        if !std::is_x86_feature_detected!("avx") {
            std::eprintln!("skipped: this CPU has no AVX");
            return;
        }
        for n in 0..=130 {
            let (w, x) = (values(n as u64, n), values(1000 + n as u64, n));
            // SAFETY: the CPU has AVX (checked above).
            let a = unsafe { avx::dot(0.25, &w, &x) };
            let b = dot_portable(0.25_f32, &w, &x);
            assert_eq!(a.to_bits(), b.to_bits(), "dot of length {n}");
        }
        fn narrow_check<const OUT: usize>(n_in: usize) {
            let x = values(7 + n_in as u64, n_in);
            let flat = values(100 + OUT as u64, n_in * OUT);
            let wt: Vec<[f32; OUT]> = flat
                .chunks(OUT)
                .map(|r| r.try_into().expect("OUT wide"))
                .collect();
            let b: [f32; OUT] = values(3, OUT).try_into().expect("OUT wide");
            let mut y = b;
            // SAFETY: the CPU has AVX (checked by the caller).
            unsafe { avx::narrow(&mut y, &wt, &x) };
            let want = narrow_portable(&b, &wt, &x);
            assert_eq!(y.map(f32::to_bits), want.map(f32::to_bits), "{n_in}x{OUT}");
        }
        for n_in in [1, 2, 5, 10, 15] {
            narrow_check::<4>(n_in);
            narrow_check::<10>(n_in);
            narrow_check::<17>(n_in);
            narrow_check::<32>(n_in);
        }
        let mut xs: Vec<f32> = (-4000..=4000).map(|k| k as f32 * 0.0025).collect();
        xs.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, 1e-30]);
        for len in [xs.len(), 1, 3, 7, 8, 9, 10, 30] {
            let mut v = xs[..len].to_vec();
            // SAFETY: the CPU has AVX (checked above).
            unsafe { avx::tanh_layer(&mut v) };
            let mut r = xs[..len].to_vec();
            tanh_f32_portable(&mut r);
            for (k, (a, b)) in v.iter().zip(&r).enumerate() {
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "tanh of {} gives {a} vs {b}",
                    xs[k]
                );
            }
        }
    }

    #[test]
    fn sqrt_gives_the_bits_of_libm() {
        // Reference: libm's sqrtf/sqrt (correctly rounded, as IEEE 754 requires of sqrt).
        let mut xs: Vec<f32> = values(5, 4000).iter().map(|v| v.abs() * 3.0).collect();
        xs.extend([
            0.0,
            -0.0,
            1e-40,
            1.0,
            2.0,
            f32::MAX,
            f32::INFINITY,
            -1.0,
            f32::NAN,
        ]);
        for x in xs {
            let (a, b) = (sqrt_f32(x), libm::sqrtf(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "f32 {x}"
            );
            let x = f64::from(x) * 1.000_000_1;
            let (a, b) = (sqrt_f64(x), libm::sqrt(x));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "f64 {x}"
            );
        }
    }

    #[test]
    fn narrow_layer_gives_the_bits_of_one_sequential_sum_per_output() {
        // Reference: bⱼ + x₀·w₀ⱼ + x₁·w₁ⱼ + … summed left to right in f32, written out here; the
        // SSE2 form, the portable form and the bounded nets' row form must all give its bits.
        fn check<const OUT: usize>(n_in: usize) {
            let x = values(7 + n_in as u64, n_in);
            let flat = values(100 + OUT as u64, n_in * OUT);
            let wt: Vec<[f32; OUT]> = flat
                .chunks(OUT)
                .map(|r| r.try_into().expect("OUT wide"))
                .collect();
            let b: [f32; OUT] = values(3, OUT).try_into().expect("OUT wide");
            let sse = narrow_f32(&b, &wt, &x);
            let portable = narrow_portable(&b, &wt, &x);
            for j in 0..OUT {
                let mut want = b[j];
                for i in 0..n_in {
                    want += x[i] * wt[i][j];
                }
                let row: Vec<f32> = (0..n_in).map(|i| wt[i][j]).collect();
                for (what, got) in [
                    ("sse2", sse[j]),
                    ("portable", portable[j]),
                    ("row", narrow_row(b[j], &row, &x)),
                ] {
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "{what} {n_in}x{OUT} output {j}"
                    );
                }
            }
        }
        for n_in in [1, 2, 5, 10, 15] {
            check::<4>(n_in);
            check::<7>(n_in);
            check::<10>(n_in);
            check::<16>(n_in);
        }
        assert!(is_narrow(10, 10) && !is_narrow(60, 10) && !is_narrow(10, 1));
    }
}
