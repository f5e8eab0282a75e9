//! One controller tick for Baxter's 7 joints (target ≤ 2 µs, issue 4), with learning on.

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_control::{BarrierLyapunov, ControllerParams};
use nalgebra::SVector;
use std::hint::black_box;

fn tick(c: &mut Criterion) {
    for learning in [true, false] {
        let mut p = ControllerParams::baxter_left();
        p.learning = learning;
        let mut ctl = BarrierLyapunov::new(p).unwrap();
        let neutral = SVector::<f64, 7>::from([0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0]);
        let w = 2.0 * std::f64::consts::PI / 3.0;
        let mut k = 0u64;
        let name = if learning {
            "tick_7dof_learning"
        } else {
            "tick_7dof_frozen"
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                // A moving setpoint, as in the paper's experiment, so cells change over time.
                let t = (k % 3000) as f64 * 1e-3;
                k += 1;
                let mut q_d = neutral;
                q_d[4] = 0.5 * (w * t).sin() + 1.0;
                q_d[5] = 0.5 * (w * t).cos() + 0.2;
                let mut qd_d = SVector::<f64, 7>::zeros();
                qd_d[4] = 0.5 * w * (w * t).cos();
                qd_d[5] = -0.5 * w * (w * t).sin();
                let mut qdd_d = SVector::<f64, 7>::zeros();
                qdd_d[4] = -w * w * (q_d[4] - 1.0);
                qdd_d[5] = -w * w * (q_d[5] - 0.2);
                let q = q_d.add_scalar(0.003);
                black_box(ctl.tick(
                    black_box(&q),
                    black_box(&qd_d),
                    black_box(&q_d),
                    black_box(&qd_d),
                    black_box(&qdd_d),
                    1e-3,
                ))
            })
        });
    }
}

criterion_group!(benches, tick);
criterion_main!(benches);
