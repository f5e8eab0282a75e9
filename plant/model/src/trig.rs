//! `sin` and `cos` of one joint angle together, for the kinematic recursions.
//!
//! Every kinematics/dynamics call needs the sine and cosine of all N joint angles; through
//! libm that is a large share of an FK call. Joint angles are small, so a Cody–Waite
//! reduction by π/2 and the fdlibm minimax kernels (`__kernel_sin`, `__kernel_cos`, error
//! < 1 ulp on [−π/4, π/4]) give both values with one shared reduction. Arguments outside
//! ±2²⁰·π/2 (never a joint angle) fall back to the standard library.

// fdlibm's constants are quoted digit for digit so they can be checked against the source.
#![allow(clippy::excessive_precision)]

/// High 33 bits of π/2: `n · PIO2_1` is exact for |n| < 2²⁰.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
/// π/2 − PIO2_1, high part.
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11;
/// Remaining tail of π/2.
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
const ROUNDER: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²
const MAX_REDUCED: f64 = 1_048_576.0 * core::f64::consts::FRAC_PI_2;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// sin(x + y) for |x + y| ≤ π/4, `y` the tail of the reduced argument (fdlibm `__kernel_sin`).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(x + y) for |x + y| ≤ π/4 (fdlibm `__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `(sin x, cos x)`.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > MAX_REDUCED {
        return x.sin_cos();
    }
    sin_cos_reduced(x)
}

/// `(sin xᵢ, cos xᵢ)` of every element, bitwise equal to [`sin_cos`]. With one range check
/// for the whole array the per-element code is branch-free, so the compiler evaluates two
/// angles per SSE2 register: a dynamics call needs all N joints' values at once.
#[inline(always)]
pub(crate) fn sin_cos_array<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    // `!(|x| <= MAX)` also catches NaN.
    if !x.iter().all(|v| v.abs() <= MAX_REDUCED) {
        for i in 0..N {
            (sin[i], cos[i]) = sin_cos(x[i]);
        }
        return (sin, cos);
    }
    // Two at a time: LLVM's SLP vectoriser packs the two copies into SSE2 pairs, while it
    // leaves a plain loop over N scalar.
    let mut i = 0;
    while i + 1 < N {
        let (s0, c0) = sin_cos_reduced(x[i]);
        let (s1, c1) = sin_cos_reduced(x[i + 1]);
        sin[i] = s0;
        sin[i + 1] = s1;
        cos[i] = c0;
        cos[i + 1] = c1;
        i += 2;
    }
    if i < N {
        (sin[i], cos[i]) = sin_cos_reduced(x[i]);
    }
    (sin, cos)
}

/// `(sin x, cos x)` for finite |x| ≤ MAX_REDUCED, without branches.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    // Round to nearest by the 1.5·2⁵² trick (`f64::round` is a libm call on baseline
    // x86-64): the sum's unit is 1, so its low mantissa bits hold n in two's complement.
    let shifted = x * TWO_OVER_PI + ROUNDER;
    let n = shifted - ROUNDER;
    // x − n·π/2 in double-double: hi + lo.
    let r1 = x - n * PIO2_1; // exact
    let w = n * PIO2_2;
    let hi = r1 - w;
    let lo = ((r1 - hi) - w) - n * PIO2_2T;
    let (s, c) = (kernel_sin(hi, lo).to_bits(), kernel_cos(hi, lo).to_bits());
    // Quadrant k = n mod 4 rotates (s, c): odd k swaps them, then k ∈ {2, 3} negates the
    // sine and k ∈ {1, 2} the cosine. Bit operations rather than a match keep a loop over
    // angles vectorisable.
    let k = shifted.to_bits();
    let swap = 0u64.wrapping_sub(k & 1);
    let sin = (s & !swap) | (c & swap);
    let cos = (c & !swap) | (s & swap);
    (
        f64::from_bits(sin ^ ((k & 2) << 62)),
        f64::from_bits(cos ^ (((k + 1) & 2) << 62)),
    )
}

#[cfg(test)]
mod tests {
    use super::{sin_cos, sin_cos_array};

    #[test]
    fn agrees_with_libm_to_an_ulp_or_two() {
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 4.0 * f64::EPSILON,
                "sin {x}: {s} vs {}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= 4.0 * f64::EPSILON,
                "cos {x}: {c} vs {}",
                x.cos()
            );
            x += 0.000_731;
        }
        for x in [0.0, -0.0, 1e-300, core::f64::consts::FRAC_PI_4, 1e7, -3e9] {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 4.0 * f64::EPSILON
                    && (c - x.cos()).abs() <= 4.0 * f64::EPSILON
            );
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn array_form_is_bitwise_the_scalar_one() {
        let check = |x: [f64; 7]| {
            let (s, c) = sin_cos_array(&x);
            for i in 0..7 {
                let (si, ci) = sin_cos(x[i]);
                assert_eq!(s[i].to_bits(), si.to_bits(), "sin {}", x[i]);
                assert_eq!(c[i].to_bits(), ci.to_bits(), "cos {}", x[i]);
            }
        };
        let mut x = -40.0;
        while x < 40.0 {
            check(core::array::from_fn(|i| x + 0.37 * i as f64));
            x += 0.001_37;
        }
        check([
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            core::f64::consts::FRAC_PI_2,
            -3.0,
            3.0,
        ]);
        // One out-of-range element sends the whole array to the scalar fallback.
        check([0.3, 1e7, -3e9, f64::NAN, f64::INFINITY, -0.5, 2.0]);
    }
}
