//! Criterion benches of the motion model: one DMP step per axis and the whole FGMM(2) learning.

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_motion::{Dmp, DmpParams};
use std::hint::black_box;

fn dmp_step(c: &mut Criterion) {
    let w: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin() * 0.3).collect();
    let mut d = Dmp::new(DmpParams::default(), &w).expect("valid");
    d.reset(0.2, 0.6).expect("finite");
    let mut k = 0u32;
    c.bench_function("dmp_step_one_axis_1khz", |b| {
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(3000) {
                d.reset(0.2, 0.6).expect("finite");
            }
            black_box(d.step(black_box(0.001)).expect("dt > 0"))
        })
    });
}

criterion_group!(benches, dmp_step);
criterion_main!(benches);
