//! Eight-lane AVX forms of the SSE2 kernels, used by builds that enable AVX (`-C
//! target-cpu=native` on a CPU that has it, or `-C target-feature=+avx`), and by default builds
//! through [`crate::kernels::Avx`] when the CPU has AVX.
//!
//! They give the bits of the SSE2 and portable forms, so a model evaluates identically whichever
//! build runs it: the dot's eight partial sums are already two four-lane registers over
//! alternating blocks of four inputs (`even`, `odd` in [`super::dot_portable`]), which is one
//! eight-lane register over blocks of eight; the narrow product and tanh work lane by lane. No
//! FMA: a fused multiply-add rounds once where the other forms round twice.
//!
//! The kernels are `#[target_feature(enable = "avx")]` functions. The safe wrappers below exist
//! only in builds where AVX is enabled statically; elsewhere `kernels::Avx` calls the kernels,
//! its existence proving the CPU has AVX.

use core::arch::x86_64::{
    __m256, _mm_add_ps, _mm_add_ss, _mm_cvtss_f32, _mm_loadu_ps, _mm_movehl_ps, _mm_mul_ps,
    _mm_shuffle_ps, _mm256_add_ps, _mm256_castps256_ps128, _mm256_div_ps, _mm256_extractf128_ps,
    _mm256_loadu_ps, _mm256_max_ps, _mm256_min_ps, _mm256_mul_ps, _mm256_set1_ps, _mm256_setr_ps,
    _mm256_storeu_ps,
};

use crate::real::tanh_coeffs::*;

const WIDE: usize = 8;

#[target_feature(enable = "avx")]
#[inline]
fn load8(a: &[f32; WIDE]) -> __m256 {
    // SAFETY: `a` is eight readable `f32`s; `vmovups` has no alignment requirement.
    unsafe { _mm256_loadu_ps(a.as_ptr()) }
}

#[target_feature(enable = "avx")]
#[inline]
fn store8(v: __m256, a: &mut [f32; WIDE]) {
    // SAFETY: `a` is eight writable `f32`s; `vmovups` has no alignment requirement.
    unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) }
}

/// [`super::dot_portable`]: lanes 0–3 of `acc` are its `even` sums, lanes 4–7 its `odd` ones.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn dot(bias: f32, w: &[f32], x: &[f32]) -> f32 {
    let (w8, w_rest8) = w.as_chunks::<WIDE>();
    let (x8, x_rest8) = x.as_chunks::<WIDE>();
    let (w4, w_rest) = w_rest8.as_chunks::<4>();
    let (x4, x_rest) = x_rest8.as_chunks::<4>();
    let mut acc = _mm256_setr_ps(bias, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (a, b) in w8.iter().zip(x8) {
        acc = _mm256_add_ps(acc, _mm256_mul_ps(load8(a), load8(b)));
    }
    let mut even = _mm256_castps256_ps128(acc);
    let odd = _mm256_extractf128_ps::<1>(acc);
    // At most one block of four is left; like the portable form's, it goes to the even sums.
    for (a, b) in w4.iter().zip(x4) {
        // SAFETY: `a` and `b` are four readable `f32`s; `vmovups` has no alignment requirement.
        let (a, b) = unsafe { (_mm_loadu_ps(a.as_ptr()), _mm_loadu_ps(b.as_ptr())) };
        even = _mm_add_ps(even, _mm_mul_ps(a, b));
    }
    let acc = _mm_add_ps(even, odd);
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

/// [`super::narrow_portable`], eight outputs per register.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn narrow<const OUT: usize>(y: &mut [f32; OUT], wt: &[[f32; OUT]], x: &[f32]) {
    for (row, &xi) in wt.iter().zip(x) {
        let xv = _mm256_set1_ps(xi);
        let (y8, y_rest) = y.as_chunks_mut::<WIDE>();
        let (w8, w_rest) = row.as_chunks::<WIDE>();
        for (y, w) in y8.iter_mut().zip(w8) {
            store8(_mm256_add_ps(load8(y), _mm256_mul_ps(xv, load8(w))), y);
        }
        for (y, &w) in y_rest.iter_mut().zip(w_rest) {
            *y += xi * w;
        }
    }
}

/// [`crate::tanh_f32`] on eight lanes, the same operations in the same order.
#[target_feature(enable = "avx")]
#[inline]
fn tanh8(x: __m256) -> __m256 {
    let splat = _mm256_set1_ps;
    // As in the SSE2 form: min/max return their second operand when either is NaN.
    let x = _mm256_min_ps(splat(CLAMP), x);
    let x = _mm256_max_ps(splat(-CLAMP), x);
    let (add, mul) = (_mm256_add_ps, _mm256_mul_ps);
    let t = mul(x, x);
    let t2 = mul(t, t);
    let t4 = mul(t2, t2);
    let pair = |a: f32, b: f32| add(splat(a), mul(splat(b), t));
    let p_lo = add(pair(A1, A3), mul(t2, pair(A5, A7)));
    let p_hi = add(pair(A9, A11), mul(t2, splat(A13)));
    let p = mul(add(p_lo, mul(t4, p_hi)), x);
    let q = add(pair(B0, B2), mul(t2, pair(B4, B6)));
    _mm256_div_ps(p, q)
}

/// tanh of every element, eight at a time; the last one to seven in one padded register.
#[target_feature(enable = "avx")]
#[inline]
pub(crate) fn tanh_layer(v: &mut [f32]) {
    let (chunks, rest) = v.as_chunks_mut::<WIDE>();
    for c in chunks {
        store8(tanh8(load8(c)), c);
    }
    if !rest.is_empty() {
        let mut t = [0.0; WIDE];
        t[..rest.len()].copy_from_slice(rest);
        store8(tanh8(load8(&t)), &mut t);
        rest.copy_from_slice(&t[..rest.len()]);
    }
}

/// [`super::dot_portable`] for `f32`.
#[cfg(target_feature = "avx")]
#[inline(always)]
pub(crate) fn dot_f32(bias: f32, w: &[f32], x: &[f32]) -> f32 {
    // SAFETY: this wrapper is compiled only when the build enables AVX for every function.
    unsafe { dot(bias, w, x) }
}

/// [`super::narrow_portable`] for `f32`.
#[cfg(target_feature = "avx")]
#[inline(always)]
pub(crate) fn narrow_f32<const OUT: usize>(
    b: &[f32; OUT],
    wt: &[[f32; OUT]],
    x: &[f32],
) -> [f32; OUT] {
    let mut y = *b;
    // SAFETY: as in `dot_f32`.
    unsafe { narrow(&mut y, wt, x) };
    y
}

/// [`crate::tanh_f32`] on every element.
#[cfg(target_feature = "avx")]
#[inline(always)]
pub(crate) fn tanh_f32_in_place(v: &mut [f32]) {
    // SAFETY: as in `dot_f32`.
    unsafe { tanh_layer(v) }
}
