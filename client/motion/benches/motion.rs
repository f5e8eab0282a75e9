//! Criterion benches of the motion model: one DMP step per axis, and the whole learning from the
//! five shipped-like demonstrations × 3 axes (FGMM(2) with its default conditional-mean regression,
//! target ≤ 5 ms; GMM(2) and FGMM(2) with the paper's eq. 18–21 for reference).

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_motion::learning::{FgmmRegression, LearnOptions, Method, learn};
use lfd_motion::synth::synth_demos;
use lfd_motion::{CartesianDmp, Dmp, DmpParams};
use nalgebra::SVector;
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

fn learning(c: &mut Criterion) {
    let demos = synth_demos(1, 5);
    let mut g = c.benchmark_group("learn_5_demos_3_axes");
    g.sample_size(20);
    for (name, opts) in [
        (
            "fgmm2",
            LearnOptions {
                method: Method::Fgmm,
                components: 2,
                ..Default::default()
            },
        ),
        (
            "fgmm2_eq21",
            LearnOptions {
                method: Method::Fgmm,
                components: 2,
                fgmm_regression: FgmmRegression::Axis,
                ..Default::default()
            },
        ),
        (
            "gmm2",
            LearnOptions {
                method: Method::Gmm,
                components: 2,
                ..Default::default()
            },
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(learn(black_box(&demos), &opts).expect("learns")))
        });
    }
    g.finish();
}

fn cartesian_step(c: &mut Criterion) {
    let w: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin() * 0.3).collect();
    let mut d =
        CartesianDmp::<3>::new(DmpParams::default(), &[w.clone(), w.clone(), w]).expect("valid");
    let (a, b) = (
        SVector::from([0.6, 0.4, 0.1]),
        SVector::from([0.7, 0.2, 0.15]),
    );
    d.reset(&a, &b).expect("finite");
    let mut k = 0u32;
    c.bench_function("cartesian_dmp3_step_1khz", |bch| {
        bch.iter(|| {
            k += 1;
            if k.is_multiple_of(3000) {
                d.reset(&a, &b).expect("finite");
            }
            black_box(d.step(black_box(0.001)).expect("dt > 0"))
        })
    });
}

criterion_group!(benches, dmp_step, cartesian_step, learning);
criterion_main!(benches);
