//! Proves that one controller tick allocates nothing after warm-up, as the real-time loop
//! requires (no allocation after arming). In its own test binary so the counting allocator
//! affects nothing else.

mod common;

use lfd_control::{BarrierLyapunov, SwitchingTerm};
use nalgebra::SVector;

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn tick_allocates_nothing_after_warm_up() {
    // The counter is live: a deliberate allocation is seen.
    let before = CountingAllocator::this_thread();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(CountingAllocator::this_thread() > before);
    drop(probe);

    for switching in [
        SwitchingTerm::Sign,
        SwitchingTerm::BoundaryLayer { width_rad_s: 0.02 },
    ] {
        let mut p = common::baxter_left_params();
        p.switching = switching;
        let mut c = BarrierLyapunov::new(p).unwrap();
        let neutral = SVector::<f64, 7>::from(common::baxter_neutral_rad());
        let run = |c: &mut BarrierLyapunov<7>, ticks: usize| {
            let mut checksum = 0.0;
            for k in 0..ticks {
                let t = k as f64 * 1e-3;
                let w = 2.0 * std::f64::consts::PI / 3.0;
                let mut q_d = neutral;
                q_d[4] = 0.5 * (w * t).sin() + 1.0;
                q_d[5] = 0.5 * (w * t).cos() + 0.2;
                let mut qd_d = SVector::<f64, 7>::zeros();
                qd_d[4] = 0.5 * w * (w * t).cos();
                qd_d[5] = -0.5 * w * (w * t).sin();
                let qdd_d = SVector::<f64, 7>::zeros();
                let q = q_d.add_scalar(0.01 * (t * 3.0).sin());
                let out = c.tick(&q, &qd_d, &q_d, &qd_d, &qdd_d, 1e-3);
                checksum += out.tau_nm.sum();
                // Also the fault paths: a NaN tick and a saturating one.
                if k % 1000 == 999 {
                    let bad = q.add_scalar(f64::NAN);
                    checksum += c.tick(&bad, &qd_d, &q_d, &qd_d, &qdd_d, 1e-3).e1_rad.len() as f64;
                    let far = q.add_scalar(0.15);
                    checksum += c.tick(&far, &qd_d, &q_d, &qd_d, &qdd_d, 1e-3).tau_nm.sum();
                }
            }
            checksum
        };
        run(&mut c, 100); // warm-up (first adapt re-bases the table: no allocation either)
        let before = CountingAllocator::this_thread();
        let checksum = run(&mut c, 5000);
        let after = CountingAllocator::this_thread();
        assert!(checksum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{} allocations in 5000 ticks",
            after - before
        );
    }
}
