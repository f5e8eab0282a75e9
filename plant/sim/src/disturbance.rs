//! The bounded disturbance torque τ_d(t) of eq. 22, deterministic by seed.

use core::f64::consts::TAU;

use lfd_prng::SplitMix64;

use crate::params::{DISTURBANCE_COMPONENTS, DisturbanceParams};

/// τ_d,i(t) = Σ_k a_ik · sin(ω_ik t + φ_ik) with Σ_k a_ik = amplitude_i, hence
/// |τ_d,i(t)| ≤ amplitude_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance<const N: usize> {
    amplitude_nm: [[f64; DISTURBANCE_COMPONENTS]; N],
    omega_rad_s: [[f64; DISTURBANCE_COMPONENTS]; N],
    phase_rad: [[f64; DISTURBANCE_COMPONENTS]; N],
}

impl<const N: usize> Disturbance<N> {
    /// Draws the sinusoids from `params.seed` (validated params assumed).
    pub fn new(params: &DisturbanceParams<N>) -> Self {
        let mut rng = SplitMix64::new(params.seed);
        let mut d = Self {
            amplitude_nm: [[0.0; DISTURBANCE_COMPONENTS]; N],
            omega_rad_s: [[0.0; DISTURBANCE_COMPONENTS]; N],
            phase_rad: [[0.0; DISTURBANCE_COMPONENTS]; N],
        };
        let span_hz = params.max_frequency_hz - params.min_frequency_hz;
        for i in 0..N {
            // Split the bound into positive weights that sum to 1.
            let mut w = [0.0; DISTURBANCE_COMPONENTS];
            for wk in &mut w {
                *wk = 0.2 + rng.next_f64();
            }
            let total: f64 = w.iter().sum();
            for k in 0..DISTURBANCE_COMPONENTS {
                d.amplitude_nm[i][k] = params.amplitude_nm[i] * w[k] / total;
                d.omega_rad_s[i][k] = TAU * (params.min_frequency_hz + span_hz * rng.next_f64());
                d.phase_rad[i][k] = TAU * rng.next_f64();
            }
        }
        d
    }

    /// τ_d at time `t_s`.
    #[inline]
    pub fn torque_nm(&self, t_s: f64) -> [f64; N] {
        let mut tau = [0.0; N];
        for i in 0..N {
            let mut sum = 0.0;
            for k in 0..DISTURBANCE_COMPONENTS {
                let a = self.amplitude_nm[i][k];
                if a != 0.0 {
                    sum += a * (self.omega_rad_s[i][k] * t_s + self.phase_rad[i][k]).sin();
                }
            }
            tau[i] = sum;
        }
        tau
    }

    /// The per-joint bound, Σ_k a_ik.
    pub fn bound_nm(&self) -> [f64; N] {
        let mut b = [0.0; N];
        for i in 0..N {
            b[i] = self.amplitude_nm[i].iter().sum();
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unequal bounds on three joints, the default band and seed.
    fn params() -> DisturbanceParams<3> {
        DisturbanceParams {
            amplitude_nm: [0.5, 0.2, 0.05],
            ..DisturbanceParams::none()
        }
    }

    #[test]
    fn bounded_by_the_amplitude_and_not_trivial() {
        let params = params();
        let d = Disturbance::new(&params);
        for i in 0..3 {
            assert!((d.bound_nm()[i] - params.amplitude_nm[i]).abs() < 1e-12);
        }
        let mut peak = [0.0f64; 3];
        for n in 0..20_000 {
            let t = n as f64 * 1e-3;
            let tau = d.torque_nm(t);
            for i in 0..3 {
                assert!(tau[i].abs() <= params.amplitude_nm[i] + 1e-12);
                peak[i] = peak[i].max(tau[i].abs());
            }
        }
        for i in 0..3 {
            // Over 20 s of 0.1–2 Hz sinusoids the sum reaches a good part of its bound.
            assert!(
                peak[i] > 0.3 * params.amplitude_nm[i],
                "joint {i}: {}",
                peak[i]
            );
        }
    }

    #[test]
    fn deterministic_by_seed() {
        let p = params();
        assert_eq!(Disturbance::new(&p), Disturbance::new(&p));
        let q = DisturbanceParams { seed: 7, ..p };
        assert_ne!(Disturbance::new(&p), Disturbance::new(&q));
    }
}
