//! The per-solve paths allocate nothing after construction, on every robot preset: a
//! counting global allocator watches this thread while it solves (cold, warm, unreachable)
//! and differentiates.

use lfd_testkit::presets;

use lfd_ik::{IkParams, IkSolver, SplitMix64};
use lfd_model::ArmModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector6};

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn solving_and_differentiating_do_not_allocate<const N: usize>(preset: &str) {
    let model: ArmModel<N> = presets::preset(preset).model();
    // No wall-clock budget: which targets a budget lets through depends on the machine's load,
    // not on the code (the restarts still bound every solve).
    let params = IkParams {
        time_budget_s: f64::INFINITY,
        ..IkParams::cold_start()
    };
    let mut cold = IkSolver::new(model.clone(), params).unwrap();
    let mut warm = IkSolver::new(model.clone(), IkParams::streaming()).unwrap();
    let mut rng = SplitMix64::new(3);
    let targets: Vec<_> = (0..50)
        .map(|_| model.fk(&cold.random_configuration(&mut rng)))
        .collect();
    let far = Isometry3::from_parts(Translation3::new(3.0, 0.0, 0.0), UnitQuaternion::identity());
    let seed = cold.mid_range_rad();
    let xdot = Vector6::new(0.1, -0.2, 0.05, 0.3, 0.0, -0.1);
    let xddot = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, 0.0);

    let before = CountingAllocator::this_thread();
    let mut solved = 0;
    for t in &targets {
        if let Ok(s) = cold.solve(t, &seed) {
            solved += 1;
            let _ = warm.solve_warm(t, &s.q_rad);
            let qd = warm.joint_velocity(&s.q_rad, &xdot);
            let _ = warm.joint_acceleration(&s.q_rad, &qd, &xddot);
        }
    }
    let unreachable = cold.solve(&far, &seed).is_err();
    let allocations = CountingAllocator::this_thread() - before;

    assert_eq!(allocations, 0, "{preset}");
    // Every path above ran: all targets solved and the far one failed.
    assert_eq!(solved, targets.len(), "{preset}");
    assert!(unreachable, "{preset}");
}

/// One `#[test]` per preset, named after it.
mod solving_and_differentiating_do_not_allocate {
    macro_rules! preset_test {
        ($id:ident, $n:literal, $name:literal) => {
            #[test]
            fn $id() {
                super::solving_and_differentiating_do_not_allocate::<$n>($name);
            }
        };
    }
    crate::presets::for_each_preset!(preset_test);
}
