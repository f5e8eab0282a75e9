//! Criterion benches of the motion model: one DMP step per axis; one client step of the pose
//! generator (position, orientation, and 0, 1 or 4 obstacles, target ≤ 1 µs); and the whole
//! learning from the five shipped-like demonstrations × 3 axes (FGMM(2) with its default
//! conditional-mean regression, target ≤ 5 ms; GMM(2) and FGMM(2) with the paper's eq. 18–21
//! for reference).

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_motion::learning::{FgmmRegression, LearnOptions, Method, learn};
use lfd_motion::obstacle::{AvoidanceParams, Obstacle, Obstacles};
use lfd_motion::rollout::{PoseDmp, PoseTarget};
use lfd_motion::synth::{gripper_down, synth_demos, synth_oriented_demos};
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

/// One 1 ms client tick of `PoseDmp` for the model learned from the oriented demonstrations,
/// restarted every 3 s; the obstacles sit on and beside the reproduced path, so the coupling
/// acts during much of the motion.
fn pose_step(c: &mut Criterion) {
    let model = learn(&synth_oriented_demos(1, 5), &LearnOptions::default())
        .expect("learns")
        .model;
    let target = PoseTarget {
        start_m: None,
        start_orientation: None,
        goal_m: None,
        goal_orientation: None,
        tau_s: None,
        task_orientation: gripper_down(),
    };
    let mut g = c.benchmark_group("pose_dmp_step_1khz");
    for n in [0usize, 1, 4] {
        let mut obstacles = Obstacles::with_capacity(4).expect("capacity");
        let path = PoseDmp::new(
            &model,
            &target,
            obstacles.clone(),
            AvoidanceParams::default(),
        )
        .expect("pose DMP");
        // Obstacles around the middle of the path (0.4 τ_s in), 5 cm apart.
        let mut probe = path.clone();
        for _ in 0..(400.0 * probe.tau_s()) as usize {
            probe.step(0.001).expect("step");
        }
        let mid = probe.sample().position_m;
        for i in 0..n {
            obstacles
                .add(Obstacle {
                    id: i as u32,
                    centre_m: [mid[0], mid[1] + 0.05 * i as f64, mid[2]],
                    radius_m: 0.03,
                })
                .expect("room");
        }
        let fresh =
            PoseDmp::new(&model, &target, obstacles, AvoidanceParams::default()).expect("pose DMP");
        let mut d = fresh.clone();
        let mut k = 0u32;
        g.bench_function(format!("{n}_obstacles"), |b| {
            b.iter(|| {
                k += 1;
                if k.is_multiple_of(3000) {
                    d = fresh.clone();
                }
                black_box(d.step(black_box(0.001)).expect("dt > 0"))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, dmp_step, cartesian_step, pose_step, learning);
criterion_main!(benches);
