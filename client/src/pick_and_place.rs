//! The pick-and-place goal sequence of repeated cycles (`lfdctl soak`): a "place" goal drawn
//! uniformly from a conservative box around the shipped demonstrations' goals, then a "home"
//! goal near their start, again and again, both placed for the robot like the demonstrations
//! themselves (`[client.demonstrations]`). The sequence is a function of the seed only, so the
//! real stack and an in-process client play the same goals.

use crate::DemonstrationPlacement;

/// Place goals are drawn from this box (the demonstrations' frame, Baxter's base, m; placed
/// for the robot like them): inside the spread of the shipped demonstrations' goals, so every
/// goal is reachable with the configured orientation.
pub const PLACE_MIN_M: [f64; 3] = [0.65, 0.05, 0.05];
/// Upper corner of the place box, m.
pub const PLACE_MAX_M: [f64; 3] = [0.80, 0.35, 0.20];
/// The home goal, near the demonstrations' start (their frame), m.
pub const HOME_M: [f64; 3] = [0.66, 0.45, 0.13];

/// Which goal a cycle moves to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CycleKind {
    /// A random goal in the place box.
    Place,
    /// [`HOME_M`].
    Home,
}

impl CycleKind {
    /// The name reports use: `place` or `home`.
    pub fn as_str(self) -> &'static str {
        match self {
            CycleKind::Place => "place",
            CycleKind::Home => "home",
        }
    }
}

/// The deterministic goal sequence: place, home, place, home, …
pub struct GoalSequence {
    rng: lfd_prng::SplitMix64,
    index: usize,
    placement: DemonstrationPlacement,
}

impl GoalSequence {
    /// The sequence for `seed`, placed by `placement` (an affine map per axis, so a uniform
    /// draw in the box stays uniform in the placed box).
    pub fn new(seed: u64, placement: DemonstrationPlacement) -> Self {
        GoalSequence {
            rng: lfd_prng::SplitMix64::new(seed),
            index: 0,
            placement,
        }
    }
}

impl Iterator for GoalSequence {
    type Item = (CycleKind, [f64; 3]);

    fn next(&mut self) -> Option<Self::Item> {
        let i = self.index;
        self.index += 1;
        if i % 2 == 1 {
            return Some((CycleKind::Home, self.placement.place(HOME_M)));
        }
        let g = std::array::from_fn(|a| self.rng.uniform(PLACE_MIN_M[a], PLACE_MAX_M[a]));
        Some((CycleKind::Place, self.placement.place(g)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_config::Config;

    fn sequence(seed: u64) -> GoalSequence {
        GoalSequence::new(seed, DemonstrationPlacement::IDENTITY)
    }

    #[test]
    fn goal_sequence_is_deterministic_alternating_and_inside_the_box() {
        let a: Vec<_> = sequence(7).take(200).collect();
        let b: Vec<_> = sequence(7).take(200).collect();
        assert_eq!(a, b);
        let c: Vec<_> = sequence(8).take(200).collect();
        assert_ne!(a, c);
        for (i, (kind, g)) in a.iter().enumerate() {
            if i % 2 == 1 {
                assert_eq!((*kind, *g), (CycleKind::Home, HOME_M));
            } else {
                assert_eq!(*kind, CycleKind::Place);
                for k in 0..3 {
                    assert!(g[k] >= PLACE_MIN_M[k] && g[k] < PLACE_MAX_M[k], "{g:?}");
                }
            }
        }
        // The draws spread over the box rather than clustering in one corner.
        for k in 0..3 {
            let mid = 0.5 * (PLACE_MIN_M[k] + PLACE_MAX_M[k]);
            let below = a.iter().step_by(2).filter(|(_, g)| g[k] < mid).count();
            assert!(
                (30..=70).contains(&below),
                "axis {k}: {below} of 100 below mid"
            );
        }
    }

    /// On another robot the goals are those of the demonstrations' frame, placed like them.
    #[test]
    fn goals_are_placed_for_the_robot() {
        let config = Config::load_for(None, Some("baxter-right")).unwrap();
        let p = crate::ClientSection::client(&config)
            .unwrap()
            .demonstrations;
        let here: Vec<_> = GoalSequence::new(7, p).take(20).collect();
        for ((kind, g), (k0, g0)) in here.iter().zip(sequence(7)) {
            assert_eq!(*kind, k0);
            assert_eq!(*g, p.place(g0));
            // The right arm's goals are the left arm's mirrored (y < 0).
            assert!(g[1] < 0.0, "{g:?}");
        }
    }
}
