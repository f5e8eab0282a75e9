//! Solver parameters with validation and two presets: cold start (restarts, for goal checks
//! and benchmarks) and streaming (one warm-started attempt, no jumps).

use nalgebra::SVector;

use crate::error::IkParamsError;

/// Parameters of [`crate::IkSolver`].
///
/// The step is damped least squares (Levenberg–Marquardt) on the weighted 6-D pose error
/// `e = [p_t − p; w_o · log(R_t Rᵀ)]`:
/// `Δq = d + Jwᵀ (Jw Jwᵀ + λ² I)⁻¹ (e − J d)` with `λ² = b · (λ_min² + g ‖e‖²)`, where `b ≥ 1`
/// grows ×4 on a step that increases the error and shrinks on success, `Jw` has the columns
/// of joints held at a limit zeroed, and `d` is the null-space posture bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkParams<const N: usize> {
    /// Converged when the end-frame position error is at most this, m.
    pub tolerance_m: f64,
    /// … and the orientation error (rotation angle) is at most this, rad.
    pub tolerance_rad: f64,
    /// Weight of the orientation rows against the position rows, m/rad. 0 = position-only
    /// IK (orientation free, `tolerance_rad` ignored).
    pub orientation_weight_m_per_rad: f64,
    /// Iterations per attempt (the seeded attempt and each restart).
    pub max_iterations: usize,
    /// Random restarts (uniform within the joint limits) after the seeded attempt fails.
    /// 0 = warm start only.
    pub max_restarts: usize,
    /// Wall-clock budget of one solve, s, checked by the restarts (the seeded attempt always
    /// finishes); `f64::INFINITY` = none.
    pub time_budget_s: f64,
    /// Floor of the damping λ_min, m: keeps steps bounded next to singularities.
    pub damping_min_m: f64,
    /// Error-proportional damping `g` (dimensionless): large errors take short,
    /// gradient-like steps; near the solution the step is Gauss–Newton.
    pub damping_error_gain: f64,
    /// An attempt is abandoned when its error fell by less than this fraction over the
    /// last [`IkParams::stall_iterations`] iterations.
    pub stall_fraction: f64,
    /// Window of the stall test, iterations.
    pub stall_iterations: usize,
    /// Largest joint move of one iteration, rad: a longer step is scaled down.
    pub max_step_rad: f64,
    /// Comfortable posture the null-space bias pulls toward; `None` = the middle of each
    /// joint's range.
    pub q_rest_rad: Option<SVector<f64, N>>,
    /// Per-joint weight of the posture bias (0 = that joint is not biased).
    pub posture_weights: SVector<f64, N>,
    /// Posture gain per metre of task motion, 1/m: one solve moves the posture toward
    /// `q_rest_rad` by the fraction `k · ‖e‖` (at most 1/4) inside the null space, so in
    /// streaming the self-motion is proportional to the end-frame speed and
    /// [`crate::IkSolver::joint_velocity`] reproduces it exactly (`k · ‖ẋ‖ · (q_rest − q)`).
    pub posture_gain_per_m: f64,
    /// Seed of the restart PRNG (splitmix64).
    pub seed: u64,
    /// Manipulability `√det(Jw Jwᵀ)` below which the streaming pseudo-inverse starts to be
    /// damped (Nakamura–Hanafusa).
    pub singular_manipulability: f64,
    /// Damping at zero manipulability for the streaming derivatives, m.
    pub singular_damping_m: f64,
}

impl<const N: usize> Default for IkParams<N> {
    fn default() -> Self {
        Self::cold_start()
    }
}

impl<const N: usize> IkParams<N> {
    /// TRAC-IK's accuracy (1e-5 m and rad), 5 ms budget, restarts: for goal checks,
    /// the first solve of a motion and the benchmark.
    pub fn cold_start() -> Self {
        Self {
            tolerance_m: 1e-5,
            tolerance_rad: 1e-5,
            orientation_weight_m_per_rad: 0.5,
            max_iterations: 30,
            max_restarts: 1000,
            time_budget_s: 5e-3,
            damping_min_m: 1e-3,
            damping_error_gain: 0.1,
            stall_fraction: 1e-2,
            stall_iterations: 10,
            max_step_rad: 0.6,
            q_rest_rad: None,
            posture_weights: SVector::from_element(1.0),
            posture_gain_per_m: 0.3,
            seed: 0x1fd_1c0d,
            singular_manipulability: 1e-4,
            singular_damping_m: 0.02,
        }
    }

    /// One warm-started attempt and no restarts, so the solution stays on the branch of the
    /// seed (a restart could jump to another elbow configuration mid-motion); tolerance
    /// 1e-9 m and rad, at most 100 iterations and no wall-clock budget.
    pub fn streaming() -> Self {
        Self {
            // Tighter than the cold-start tolerance: the residual of each solve is noise in
            // q_d (1e-5 m per 1 ms tick would be 1e-2 m/s), and the last Gauss–Newton
            // iteration that removes it costs about a microsecond.
            tolerance_m: 1e-9,
            tolerance_rad: 1e-9,
            max_iterations: 100,
            max_restarts: 0,
            // The iteration cap bounds the time (~1.3 µs per iteration); a wall-clock
            // budget would turn a preemption of the client thread into a failed tick.
            time_budget_s: f64::INFINITY,
            ..Self::cold_start()
        }
    }

    /// Checks every field; the message names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), IkParamsError> {
        let err = |field, value: f64, allowed| IkParamsError {
            field,
            joint: None,
            value,
            allowed,
        };
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(field, v, "finite and > 0"))
            }
        };
        let non_negative = |field, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(field, v, "finite and >= 0"))
            }
        };
        positive("tolerance_m", self.tolerance_m)?;
        positive("tolerance_rad", self.tolerance_rad)?;
        non_negative(
            "orientation_weight_m_per_rad",
            self.orientation_weight_m_per_rad,
        )?;
        if self.max_iterations == 0 {
            return Err(err("max_iterations", 0.0, ">= 1"));
        }
        if self.time_budget_s.is_nan() || self.time_budget_s <= 0.0 {
            return Err(err(
                "time_budget_s",
                self.time_budget_s,
                "> 0 (f64::INFINITY for none)",
            ));
        }
        positive("damping_min_m", self.damping_min_m)?;
        non_negative("damping_error_gain", self.damping_error_gain)?;
        if !(self.stall_fraction.is_finite() && (0.0..1.0).contains(&self.stall_fraction)) {
            return Err(err("stall_fraction", self.stall_fraction, "in [0, 1)"));
        }
        if self.stall_iterations == 0 {
            return Err(err("stall_iterations", 0.0, ">= 1"));
        }
        positive("max_step_rad", self.max_step_rad)?;
        for (j, w) in self.posture_weights.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(IkParamsError {
                    joint: Some(j),
                    ..err("posture_weights", *w, "finite and >= 0")
                });
            }
        }
        if let Some(q) = &self.q_rest_rad {
            for (j, v) in q.iter().enumerate() {
                if !v.is_finite() {
                    return Err(IkParamsError {
                        joint: Some(j),
                        ..err("q_rest_rad", *v, "finite (and within the joint limits)")
                    });
                }
            }
        }
        non_negative("posture_gain_per_m", self.posture_gain_per_m)?;
        positive("singular_manipulability", self.singular_manipulability)?;
        non_negative("singular_damping_m", self.singular_damping_m)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_bad_fields_are_named() {
        IkParams::<7>::cold_start().validate().unwrap();
        IkParams::<7>::streaming().validate().unwrap();
        let e = IkParams::<7> {
            tolerance_m: -1.0,
            ..IkParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "tolerance_m");
        assert!(e.to_string().contains("tolerance_m = -1"), "{e}");
        let mut p = IkParams::<7>::default();
        p.posture_weights[4] = f64::NAN;
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.joint), ("posture_weights", Some(4)));
        assert!(e.to_string().contains("posture_weights[4]"), "{e}");
        let e = IkParams::<7> {
            time_budget_s: 0.0,
            ..IkParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "time_budget_s");
        let e = IkParams::<7> {
            max_iterations: 0,
            ..IkParams::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "max_iterations");
    }
}
