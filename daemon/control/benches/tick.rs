//! One controller tick for Baxter's 7 joints (target ≤ 2 µs), learning on and off.
//! The setpoints (the paper's w0/w1 sinusoids) are precomputed so only the tick is timed.

// Baxter's model and design, as the tests build them.
#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_control::BarrierLyapunov;
use nalgebra::SVector;
use std::hint::black_box;

type V7 = SVector<f64, 7>;

/// One 3 s period of the paper's trajectory at 1 kHz: (q_d, q̇_d, q̈_d).
fn setpoints() -> Vec<(V7, V7, V7)> {
    let neutral = V7::from(common::baxter_neutral_rad());
    let w = 2.0 * std::f64::consts::PI / 3.0;
    (0..3000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let (s, c) = (w * t).sin_cos();
            let mut q = neutral;
            let mut qd = V7::zeros();
            let mut qdd = V7::zeros();
            (q[4], qd[4], qdd[4]) = (0.5 * s + 1.0, 0.5 * w * c, -0.5 * w * w * s);
            (q[5], qd[5], qdd[5]) = (0.5 * c + 0.2, -0.5 * w * s, -0.5 * w * w * c);
            (q, qd, qdd)
        })
        .collect()
}

fn tick(c: &mut Criterion) {
    let sp = setpoints();
    for learning in [true, false] {
        let mut p = common::baxter_left_params();
        p.learning = learning;
        let mut ctl = BarrierLyapunov::new(p).unwrap();
        let mut k = 0usize;
        let name = if learning {
            "tick_7dof_learning"
        } else {
            "tick_7dof_frozen"
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                let (q_d, qd_d, qdd_d) = &sp[k % sp.len()];
                k += 1;
                // A small tracking error, as in steady state.
                let q = q_d.add_scalar(0.003);
                black_box(ctl.tick(black_box(&q), black_box(qd_d), q_d, qd_d, qdd_d, 1e-3))
            })
        });
    }
}

criterion_group!(benches, tick);
criterion_main!(benches);
