//! Client setpoints buffered by the tick they are due, validated on arrival.
//!
//! The client streams setpoints a few ticks ahead; the loop takes exactly the one due this
//! tick. Storage is a fixed ring (allocated once at construction) indexed by
//! `tick % capacity`, so offering and taking never allocate. A setpoint that is not finite,
//! lies outside the joint limits, jumps further than the BLF bound from its predecessor (or
//! from the measured position when it has none), is already overdue or lies beyond the ring
//! is rejected with a [`SetpointRejectReason`] and never reaches the controller.

use crate::codes::SetpointRejectReason;

use crate::{JointVector, Reference};

/// A setpoint that would start tracking (no predecessor, daemon holding) must lie within this
/// fraction of the BLF bound k_b of the hold reference on every joint.
pub const START_FRACTION_OF_BOUND: f64 = 0.25;

/// What a setpoint must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimits<const N: usize> {
    /// Joint lower position limits (rad; -∞ for a continuous joint).
    pub lower_rad: JointVector<N>,
    /// Joint upper position limits (rad; +∞ for a continuous joint).
    pub upper_rad: JointVector<N>,
    /// Largest accepted |Δq_d| to the previous setpoint or the measured position: the BLF
    /// bound k_b, which the tracking error may never reach.
    pub max_jump_rad: JointVector<N>,
}

#[derive(Debug, Clone, Copy)]
struct Slot<const N: usize> {
    tick: u64,
    occupied: bool,
    last_of_motion: bool,
    reference: Reference<N>,
}

/// The preallocated ring of future setpoints.
#[derive(Debug, Clone)]
pub struct SetpointBuffer<const N: usize> {
    slots: Box<[Slot<N>]>,
    limits: SetpointLimits<N>,
    /// The last setpoint taken by the loop, with its tick.
    last_taken: Option<(u64, Reference<N>)>,
}

impl<const N: usize> SetpointBuffer<N> {
    /// A ring holding `capacity` ticks ahead (allocates here, never again).
    pub fn new(capacity: usize, limits: SetpointLimits<N>) -> Self {
        let empty = Slot {
            tick: 0,
            occupied: false,
            last_of_motion: false,
            reference: Reference::at_rest(JointVector::zeros()),
        };
        SetpointBuffer {
            slots: vec![empty; capacity.max(1)].into_boxed_slice(),
            limits,
            last_taken: None,
        }
    }

    /// Ticks ahead the ring covers.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// Validates and stores a setpoint due at `due_tick`, the loop being at `now_tick` with the
    /// arm measured at `q_now`. `last_of_motion` marks the final setpoint of a motion.
    /// `start_from` is the hold reference while holding: a setpoint without predecessor would
    /// start tracking and must lie within [`START_FRACTION_OF_BOUND`]·k_b of it.
    pub fn offer(
        &mut self,
        due_tick: u64,
        reference: Reference<N>,
        last_of_motion: bool,
        now_tick: u64,
        q_now: &JointVector<N>,
        start_from: Option<&JointVector<N>>,
    ) -> Result<(), SetpointRejectReason> {
        if !reference.is_finite() {
            return Err(SetpointRejectReason::NonFinite);
        }
        if due_tick < now_tick {
            return Err(SetpointRejectReason::Stale);
        }
        if due_tick - now_tick >= self.slots.len() as u64 {
            return Err(SetpointRejectReason::Future);
        }
        for i in 0..N {
            let q = reference.q_rad[i];
            if q < self.limits.lower_rad[i] || q > self.limits.upper_rad[i] {
                return Err(SetpointRejectReason::OutsideJointLimits);
            }
        }
        let (previous, fraction) = match due_tick.checked_sub(1).and_then(|t| self.peek(t)) {
            Some(p) => (p.q_rad, 1.0),
            None => match start_from {
                Some(h) => (*h, START_FRACTION_OF_BOUND),
                None => (*q_now, 1.0),
            },
        };
        for i in 0..N {
            if (reference.q_rad[i] - previous[i]).abs() >= fraction * self.limits.max_jump_rad[i] {
                return Err(SetpointRejectReason::JumpBeyondBound);
            }
        }
        let n = self.slots.len() as u64;
        self.slots[(due_tick % n) as usize] = Slot {
            tick: due_tick,
            occupied: true,
            last_of_motion,
            reference,
        };
        Ok(())
    }

    /// Whether a setpoint for `tick` is stored or was the last one taken.
    pub fn holds(&self, tick: u64) -> bool {
        self.peek(tick).is_some()
    }

    /// The setpoint stored for `tick`, or the last one taken if that was for `tick`.
    pub(crate) fn peek(&self, tick: u64) -> Option<&Reference<N>> {
        let slot = &self.slots[(tick % self.slots.len() as u64) as usize];
        if slot.occupied && slot.tick == tick {
            return Some(&slot.reference);
        }
        match &self.last_taken {
            Some((t, r)) if *t == tick => Some(r),
            _ => None,
        }
    }

    /// Removes and returns the setpoint due at `tick`, if one arrived, and whether it is the
    /// last of its motion.
    #[inline]
    pub fn take_due(&mut self, tick: u64) -> Option<(Reference<N>, bool)> {
        let n = self.slots.len() as u64;
        let slot = &mut self.slots[(tick % n) as usize];
        if slot.occupied && slot.tick == tick {
            slot.occupied = false;
            self.last_taken = Some((tick, slot.reference));
            Some((slot.reference, slot.last_of_motion))
        } else {
            None
        }
    }

    /// Whether any setpoint is waiting (due now or later).
    pub fn has_pending(&self, now_tick: u64) -> bool {
        self.slots.iter().any(|s| s.occupied && s.tick >= now_tick)
    }

    /// Drops everything (on entering SafeStop or Holding).
    pub fn clear(&mut self) {
        for s in self.slots.iter_mut() {
            s.occupied = false;
        }
        self.last_taken = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type JointVector = crate::JointVector<7>;

    fn limits() -> SetpointLimits<7> {
        SetpointLimits {
            lower_rad: JointVector::repeat(-1.0),
            upper_rad: JointVector::repeat(1.0),
            max_jump_rad: JointVector::repeat(0.1),
        }
    }

    fn at(q: f64) -> Reference<7> {
        Reference::at_rest(JointVector::repeat(q))
    }

    #[test]
    fn takes_exactly_the_due_setpoint() {
        let mut b = SetpointBuffer::new(8, limits());
        let q0 = JointVector::zeros();
        for k in 10..15 {
            b.offer(k, at(0.01 * (k - 9) as f64), false, 10, &q0, None)
                .unwrap();
        }
        assert_eq!(b.take_due(9), None);
        assert_eq!(b.take_due(10), Some((at(0.01), false)));
        assert_eq!(b.take_due(10), None, "taken once");
        assert_eq!(b.take_due(12), Some((at(0.03), false)));
        assert!(b.has_pending(13));
        b.clear();
        assert!(!b.has_pending(13));
    }

    #[test]
    fn rejects_each_bad_kind_with_its_reason() {
        let mut b = SetpointBuffer::new(8, limits());
        let q0 = JointVector::zeros();
        let mut nan = at(0.0);
        nan.qdot_rad_s[2] = f64::NAN;
        assert_eq!(
            b.offer(10, nan, false, 10, &q0, None),
            Err(SetpointRejectReason::NonFinite)
        );
        let mut inf = at(0.0);
        inf.qddot_rad_s2[6] = f64::INFINITY;
        assert_eq!(
            b.offer(10, inf, false, 10, &q0, None),
            Err(SetpointRejectReason::NonFinite)
        );
        assert_eq!(
            b.offer(9, at(0.0), false, 10, &q0, None),
            Err(SetpointRejectReason::Stale)
        );
        assert_eq!(
            b.offer(18, at(0.0), false, 10, &q0, None),
            Err(SetpointRejectReason::Future)
        );
        assert_eq!(
            b.offer(10, at(1.5), false, 10, &JointVector::repeat(1.45), None),
            Err(SetpointRejectReason::OutsideJointLimits)
        );
        assert_eq!(
            b.offer(10, at(0.2), false, 10, &q0, None),
            Err(SetpointRejectReason::JumpBeyondBound)
        );
        // Against its predecessor, not the measured position.
        b.offer(10, at(0.05), false, 10, &q0, None).unwrap();
        b.offer(11, at(0.1), false, 10, &q0, None).unwrap();
        assert_eq!(
            b.offer(12, at(0.25), false, 10, &q0, None),
            Err(SetpointRejectReason::JumpBeyondBound)
        );
        // Nothing rejected was stored.
        assert_eq!(b.take_due(12), None);
    }

    #[test]
    fn predecessor_already_taken_still_counts() {
        let mut b = SetpointBuffer::new(4, limits());
        let q0 = JointVector::zeros();
        b.offer(5, at(0.09), false, 5, &q0, None).unwrap();
        assert!(b.take_due(5).is_some());
        // 0.09 → 0.15 is a small step from the taken predecessor though far from q0.
        b.offer(6, at(0.15), false, 5, &q0, None).unwrap();
    }
}
