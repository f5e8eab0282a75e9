//! Random directions for perturbing poses (benchmarks, tests), drawn from lfd's one PRNG.

use lfd_prng::SplitMix64;
use nalgebra::Vector3;

/// A direction uniformly distributed on the unit sphere (Archimedes: z uniform in [−1, 1],
/// azimuth uniform).
pub fn unit_vector(rng: &mut SplitMix64) -> Vector3<f64> {
    let z = rng.uniform(-1.0, 1.0);
    let (s, c) = rng.uniform(0.0, std::f64::consts::TAU).sin_cos();
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * c, r * s, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_vectors_are_unit_and_unbiased() {
        let mut r = SplitMix64::new(42);
        let mut mean = Vector3::zeros();
        for _ in 0..10_000 {
            let u = unit_vector(&mut r);
            assert!((u.norm() - 1.0).abs() < 1e-12);
            mean += u / 10_000.0;
        }
        assert!(mean.norm() < 0.05, "{mean}");
    }
}
