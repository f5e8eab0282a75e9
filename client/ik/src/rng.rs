//! A small deterministic PRNG (splitmix64) for restart seeds: reproducible runs without a
//! dependency on `rand`.

use nalgebra::Vector3;

/// splitmix64 (Steele, Lea, Flood 2014): 64-bit state, passes BigCrush, one add and three
/// xor-shift-multiplies per draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose sequence is fixed by `seed`.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random mantissa bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// A direction uniformly distributed on the unit sphere (Archimedes: z uniform in
    /// [−1, 1], azimuth uniform).
    pub fn unit_vector(&mut self) -> Vector3<f64> {
        let z = self.uniform(-1.0, 1.0);
        let (s, c) = self.uniform(0.0, std::f64::consts::TAU).sin_cos();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vector3::new(r * c, r * s, z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_sequence_and_range() {
        // First outputs for seed 0 from the reference implementation (Vigna's splitmix64.c).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let mut r = SplitMix64::new(42);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let x = r.uniform(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&x));
            sum += x;
        }
        // Mean of U(-2, 3) is 0.5; the standard error over 10 000 draws is ~0.014.
        assert!((sum / 10_000.0 - 0.5).abs() < 0.06);
        let mut mean = Vector3::zeros();
        for _ in 0..10_000 {
            let u = r.unit_vector();
            assert!((u.norm() - 1.0).abs() < 1e-12);
            mean += u / 10_000.0;
        }
        assert!(mean.norm() < 0.05, "{mean}");
    }
}
