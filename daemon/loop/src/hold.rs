//! The reference when no setpoint drives the arm: stand still, or come to rest smoothly.
//!
//! Falling back to hold from a moving reference must not step the joint velocity (a velocity step
//! would jolt the arm), so each joint keeps its reference velocity and decelerates at a bounded rate
//! until it stops; position and velocity stay continuous, only the acceleration steps.

use crate::{JointVector, Reference};

/// A per-joint constant-deceleration stop, or a fixed hold once stopped.
#[derive(Debug, Clone, Copy)]
pub struct HoldReference<const N: usize> {
    current: Reference<N>,
    decel_rad_s2: f64,
}

impl<const N: usize> HoldReference<N> {
    /// Holds still at `q`.
    pub fn at(q: JointVector<N>, decel_rad_s2: f64) -> Self {
        HoldReference {
            current: Reference::at_rest(q),
            decel_rad_s2,
        }
    }

    /// Starts bringing `from` (the last reference tracked) to rest.
    pub fn from_motion(from: Reference<N>, decel_rad_s2: f64) -> Self {
        HoldReference {
            current: from,
            decel_rad_s2,
        }
    }

    /// Advances by `dt_s` and returns the reference for this tick.
    #[inline]
    pub fn step(&mut self, dt_s: f64) -> Reference<N> {
        let mut next = self.current;
        for i in 0..N {
            let v = self.current.qdot_rad_s[i];
            let dv = self.decel_rad_s2 * dt_s;
            if v.abs() <= dv {
                // Stops within this tick: land exactly at rest where the ramp ends.
                let t_stop = v.abs() / self.decel_rad_s2;
                next.q_rad[i] += 0.5 * v * t_stop;
                next.qdot_rad_s[i] = 0.0;
                next.qddot_rad_s2[i] = 0.0;
            } else {
                let a = -v.signum() * self.decel_rad_s2;
                next.q_rad[i] += v * dt_s + 0.5 * a * dt_s * dt_s;
                next.qdot_rad_s[i] = v + a * dt_s;
                next.qddot_rad_s2[i] = a;
            }
        }
        self.current = next;
        next
    }

    /// The reference of the last step.
    pub fn current(&self) -> &Reference<N> {
        &self.current
    }

    /// Whether every joint has stopped.
    pub fn at_rest(&self) -> bool {
        self.current.qdot_rad_s.iter().all(|v| *v == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type JointVector = crate::JointVector<4>;

    #[test]
    fn holding_still_stays_still() {
        let q = JointVector::from_fn(|i, _| i as f64 * 0.1);
        let mut h = HoldReference::at(q, 4.0);
        for _ in 0..100 {
            let r = h.step(0.001);
            assert_eq!(r.q_rad, q);
            assert_eq!(r.qdot_rad_s, JointVector::zeros());
        }
    }

    #[test]
    fn decelerates_without_velocity_step_and_stops_where_the_ramp_says() {
        let mut from = Reference::at_rest(JointVector::zeros());
        from.qdot_rad_s[0] = 1.0;
        from.qdot_rad_s[3] = -0.5;
        let decel = 4.0;
        let mut h = HoldReference::from_motion(from, decel);
        let dt = 0.001;
        let mut last_v = from.qdot_rad_s;
        for _ in 0..1000 {
            let r = h.step(dt);
            let dv = (r.qdot_rad_s - last_v).abs().max();
            assert!(dv <= decel * dt + 1e-12, "velocity stepped by {dv}");
            last_v = r.qdot_rad_s;
        }
        assert!(h.at_rest());
        // Distance of a constant-deceleration stop: v²/(2a).
        assert!((h.current().q_rad[0] - 1.0 / 8.0).abs() < 1e-9);
        assert!((h.current().q_rad[3] + 0.25 / 8.0).abs() < 1e-9);
    }
}
