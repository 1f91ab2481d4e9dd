//! Which instruction set a push runs its layers in, chosen once when the estimator is made.
//!
//! [`Baseline`] is what the build enables for every function: SSE2 on x86-64 (AVX too when the
//! build enables it, e.g. `-C target-cpu=native`), portable code elsewhere. [`Avx`] is the
//! eight-lane form, used by a default x86-64 build when the CPU it runs on has AVX: relay
//! software is rarely built for the exact CPU it ships on, and the eight lanes cut the thesis's
//! three-net push by a quarter (README, Speed). Both give the same bits (tests in `simd`): no FMA,
//! the same operations in the same order, so a model evaluates identically on every machine.
//!
//! A kernel only gets inlined into the layer loops of a caller compiled with its features, so the
//! choice is a type parameter threaded down from the estimator's push: the push is compiled once
//! for [`Baseline`] and once, inside a `#[target_feature(enable = "avx")]` function, for [`Avx`].

use crate::simd;

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Baseline {}
    #[cfg(target_arch = "x86_64")]
    impl Sealed for super::Avx {}
}

/// A set of `f32` kernels (`f64` runs the portable forms whatever the set). Sealed: a set is
/// sound only if the CPU can run it, which [`Avx`] proves by being constructible.
pub trait Kernels: sealed::Sealed + Copy {
    /// `f32` lanes of one register of these kernels.
    const F32_LANES: usize;
    /// `bias + w·x` (see `simd::dot_portable` for the order of the sums).
    fn dot_f32(self, bias: f32, w: &[f32], x: &[f32]) -> f32;
    /// `b + W·x` from input-major weights, one sequential sum per output.
    fn narrow_f32<const OUT: usize>(
        self,
        b: &[f32; OUT],
        wt: &[[f32; OUT]],
        x: &[f32],
    ) -> [f32; OUT];
    /// [`crate::tanh_f32`] of every element.
    fn tanh_f32_in_place(self, v: &mut [f32]);
}

/// The kernels the build enables statically (see the module doc).
#[derive(Debug, Clone, Copy, Default)]
pub struct Baseline;

impl Kernels for Baseline {
    const F32_LANES: usize = simd::F32_LANES;
    #[inline(always)]
    fn dot_f32(self, bias: f32, w: &[f32], x: &[f32]) -> f32 {
        simd::dot_f32(bias, w, x)
    }
    #[inline(always)]
    fn narrow_f32<const OUT: usize>(
        self,
        b: &[f32; OUT],
        wt: &[[f32; OUT]],
        x: &[f32],
    ) -> [f32; OUT] {
        simd::narrow_f32(b, wt, x)
    }
    #[inline(always)]
    fn tanh_f32_in_place(self, v: &mut [f32]) {
        simd::tanh_f32_in_place(v)
    }
}

/// The eight-lane AVX kernels; a value exists only on a CPU (and OS) that runs AVX.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub struct Avx(());

#[cfg(target_arch = "x86_64")]
cpufeatures::new!(cpu_avx, "avx");

#[cfg(target_arch = "x86_64")]
impl Avx {
    /// The AVX kernels if this CPU has AVX and the OS saves its registers (CPUID and XCR0,
    /// checked by `cpufeatures`, no_std and cached after the first call).
    pub fn detect() -> Option<Avx> {
        cpu_avx::get().then_some(Avx(()))
    }

    /// [`detect`](Self::detect), except on the CPUs where the AVX kernels are the slower choice:
    /// AMD's Zen and Zen+ (family 17h, models below 30h) split every 256-bit operation in two,
    /// and there the eight-lane kernels measured 16 % slower than SSE2 (README, Speed).
    pub fn preferred() -> Option<Avx> {
        Self::detect().filter(|_| !splits_256_bit_operations())
    }
}

/// Whether this CPU is a Zen or Zen+ core (see [`zen_or_zen_plus`]).
#[cfg(target_arch = "x86_64")]
fn splits_256_bit_operations() -> bool {
    use core::arch::x86_64::__cpuid;
    let vendor = __cpuid(0);
    zen_or_zen_plus((vendor.ebx, vendor.edx, vendor.ecx), __cpuid(1).eax)
}

/// Whether CPUID's vendor string (leaf 0: EBX, EDX, ECX) and processor signature (leaf 1: EAX)
/// name a Zen or Zen+ core: "AuthenticAMD", family 17h, model below 30h.
#[cfg(target_arch = "x86_64")]
fn zen_or_zen_plus(vendor: (u32, u32, u32), signature: u32) -> bool {
    let amd = vendor == (0x6874_7541, 0x6974_6E65, 0x444D_4163);
    let (base_family, base_model) = ((signature >> 8) & 0xF, (signature >> 4) & 0xF);
    let extended_family = if base_family == 0xF {
        (signature >> 20) & 0xFF
    } else {
        0
    };
    let family = base_family + extended_family;
    let model = ((signature >> 12) & 0xF0) | base_model;
    amd && family == 0x17 && model < 0x30
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::zen_or_zen_plus;

    const AMD: (u32, u32, u32) = (0x6874_7541, 0x6974_6E65, 0x444D_4163); // "AuthenticAMD"
    const INTEL: (u32, u32, u32) = (0x756E_6547, 0x4965_6E69, 0x6C65_746E); // "GenuineIntel"

    #[test]
    fn zen_and_zen_plus_are_told_from_later_cores_by_their_cpuid_signature() {
        // Reference: the processor signatures (CPUID leaf 1, EAX) AMD and Intel publish for
        // these parts (family, model, stepping in the extended/base fields).
        assert!(zen_or_zen_plus(AMD, 0x0080_0F11)); // Ryzen 7 1700, EPYC 7001: Zen, 17h/01h
        assert!(zen_or_zen_plus(AMD, 0x0080_0F82)); // Ryzen 7 2700X: Zen+, 17h/08h
        assert!(zen_or_zen_plus(AMD, 0x0081_0F10)); // Ryzen 5 2400G: Zen, 17h/11h
        assert!(!zen_or_zen_plus(AMD, 0x0083_0F10)); // EPYC 7002: Zen 2, 17h/31h
        assert!(!zen_or_zen_plus(AMD, 0x0087_0F10)); // Ryzen 7 3700X: Zen 2, 17h/71h
        assert!(!zen_or_zen_plus(AMD, 0x00A2_0F10)); // Ryzen 9 5950X: Zen 3, 19h/21h
        assert!(!zen_or_zen_plus(INTEL, 0x0008_06F8)); // Xeon (Sapphire Rapids), 6/8Fh
        // An Intel signature that decodes to family 17h must still not count.
        assert!(!zen_or_zen_plus(INTEL, 0x0080_0F11));
    }
}

#[cfg(target_arch = "x86_64")]
impl Kernels for Avx {
    const F32_LANES: usize = 8;
    #[inline(always)]
    fn dot_f32(self, bias: f32, w: &[f32], x: &[f32]) -> f32 {
        // SAFETY: `self` exists, so the CPU has AVX (`detect`).
        unsafe { simd::avx::dot(bias, w, x) }
    }
    #[inline(always)]
    fn narrow_f32<const OUT: usize>(
        self,
        b: &[f32; OUT],
        wt: &[[f32; OUT]],
        x: &[f32],
    ) -> [f32; OUT] {
        let mut y = *b;
        // SAFETY: as in `dot_f32`.
        unsafe { simd::avx::narrow(&mut y, wt, x) };
        y
    }
    #[inline(always)]
    fn tanh_f32_in_place(self, v: &mut [f32]) {
        // SAFETY: as in `dot_f32`.
        unsafe { simd::avx::tanh_layer(v) }
    }
}
