//! TRAC-IK's benchmark protocol on Baxter's left arm: random reachable poses (FK of
//! uniformly random joint vectors within the limits), tolerance 1e-5 m and rad, 5 ms
//! budget, seed at the joint mid-range. Prints the success-rate table, then the
//! warm-started streaming solve (target moved ~1 mm from the previous solution).
//!
//! `cargo run --release -p lfd-ik --example trac_ik_protocol [-- POSES [SEED]]` (default
//! 10 000 poses, seed 2026). Last, the reachability of a table-top box with the paper's
//! gripper-down orientation (rpy [−π, 0, 0]).

use std::time::Instant;

use lfd_ik::{IkParams, IkSolver, SplitMix64};
use nalgebra::{Isometry3, Translation3};

struct Row {
    name: &'static str,
    solved: usize,
    total: usize,
    mean_s: f64,
    p50_s: f64,
    p99_s: f64,
    max_s: f64,
    mean_iterations: f64,
}

fn run(name: &'static str, ik: &mut IkSolver<7>, targets: &[Isometry3<f64>]) -> Row {
    let seed = ik.mid_range_rad();
    let mut times = Vec::with_capacity(targets.len());
    let mut solved = 0;
    let mut iterations = 0usize;
    for t in targets {
        let start = Instant::now();
        let r = ik.solve(t, &seed);
        times.push(start.elapsed().as_secs_f64());
        match r {
            Ok(s) => {
                solved += 1;
                iterations += s.iterations;
            }
            Err(lfd_ik::IkError::Unreachable { iterations: i, .. }) => iterations += i,
            Err(e) => panic!("unexpected error on a reachable pose: {e}"),
        }
    }
    let mean_s = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
    Row {
        name,
        solved,
        total: targets.len(),
        mean_s,
        p50_s: pct(0.5),
        p99_s: pct(0.99),
        max_s: times[times.len() - 1],
        mean_iterations: iterations as f64 / targets.len() as f64,
    }
}

fn main() {
    let poses: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("POSES is a count"))
        .unwrap_or(10_000);
    let model = lfd_testkit::baxter_left();
    let mut ik = IkSolver::new(model.clone(), IkParams::cold_start()).expect("params valid");
    let rng_seed: u64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().expect("SEED is an integer"))
        .unwrap_or(2026);
    let mut rng = SplitMix64::new(rng_seed);
    let targets: Vec<_> = (0..poses)
        .map(|_| model.fk(&ik.random_configuration(&mut rng)))
        .collect();

    let mut rows = vec![run("lfd-ik DLS + restarts (cold_start)", &mut ik, &targets)];
    let mut no_restarts = IkSolver::new(
        model.clone(),
        IkParams {
            max_restarts: 0,
            max_iterations: 1000,
            ..IkParams::cold_start()
        },
    )
    .expect("params valid");
    rows.push(run("lfd-ik DLS, no restarts", &mut no_restarts, &targets));
    // The same solver without the wall clock: on a loaded machine a preemption can eat the
    // 5 ms budget, so this row separates the algorithm from the machine.
    let mut untimed = IkSolver::new(
        model.clone(),
        IkParams {
            time_budget_s: f64::INFINITY,
            ..IkParams::cold_start()
        },
    )
    .expect("params valid");
    rows.push(run(
        "lfd-ik cold_start without time budget (≤ 1000 restarts)",
        &mut untimed,
        &targets,
    ));

    println!(
        "TRAC-IK protocol, Baxter left arm, {poses} random poses (PRNG seed {rng_seed}), tol 1e-5 m/rad, 5 ms budget, mid-range seed"
    );
    println!(
        "| solver | success | mean | p50 | p99 | max | mean iterations |\n|---|---|---|---|---|---|---|"
    );
    for r in &rows {
        println!(
            "| {} | {:.2} % ({}/{}) | {:.1} µs | {:.1} µs | {:.1} µs | {:.1} µs | {:.1} |",
            r.name,
            100.0 * r.solved as f64 / r.total as f64,
            r.solved,
            r.total,
            r.mean_s * 1e6,
            r.p50_s * 1e6,
            r.p99_s * 1e6,
            r.max_s * 1e6,
            r.mean_iterations
        );
    }
    println!("| TRAC-IK (published, Baxter) | 99.62 % | 430 µs | | | | |");
    println!("| KDL (published, Baxter) | 61 % | 2200 µs | | | | |");

    // Streaming: from a configuration, the target moves 1 mm in a random direction with the
    // orientation kept; solve_warm from that configuration (the previous solution).
    let cases: Vec<_> = (0..poses)
        .map(|_| {
            let q0 = ik.random_configuration(&mut rng);
            let pose = model.fk(&q0);
            let target = Isometry3::from_parts(
                Translation3::from(pose.translation.vector + lfd_ik::unit_vector(&mut rng) * 1e-3),
                pose.rotation,
            );
            let sigma_min = model.jacobian(&q0).svd(false, false).singular_values.min();
            (q0, target, sigma_min)
        })
        .collect();
    println!("\nWarm-started streaming solve, target 1 mm from the seed's pose, solve_warm");
    println!(
        "| parameters | configurations | solved | mean | p50 | p99 | max | mean iterations |\n|---|---|---|---|---|---|---|---|"
    );
    for (label, tol) in [
        ("streaming(), tol 1e-9", 1e-9),
        ("streaming(), tol 1e-5", 1e-5),
    ] {
        let mut warm = IkSolver::new(
            model.clone(),
            IkParams {
                tolerance_m: tol,
                tolerance_rad: tol,
                ..IkParams::streaming()
            },
        )
        .expect("params valid");
        for (set, min_sigma) in [("all", 0.0), ("σ_min(J) ≥ 0.02", 0.02)] {
            let mut times = Vec::new();
            let mut iterations = 0usize;
            let mut solved = 0usize;
            for (q0, target, sigma) in &cases {
                if *sigma < min_sigma {
                    continue;
                }
                let start = Instant::now();
                let r = warm.solve_warm(target, q0);
                times.push(start.elapsed().as_secs_f64());
                if let Ok(s) = r {
                    solved += 1;
                    iterations += s.iterations;
                }
            }
            let n = times.len();
            let mean = times.iter().sum::<f64>() / n as f64;
            times.sort_by(f64::total_cmp);
            println!(
                "| {label} | {set} ({n}) | {:.2} % | {:.2} µs | {:.2} µs | {:.2} µs | {:.1} µs | {:.2} |",
                100.0 * solved as f64 / n as f64,
                mean * 1e6,
                times[n / 2] * 1e6,
                times[(n - 1) * 99 / 100] * 1e6,
                times[n - 1] * 1e6,
                iterations as f64 / solved.max(1) as f64
            );
        }
    }

    // Gripper pointing down over a table-top box in front of the left arm (base frame):
    // which goals `lfdctl goal` can accept.
    let down = nalgebra::UnitQuaternion::from_euler_angles(-std::f64::consts::PI, 0.0, 0.0);
    let (mut reachable, mut total, mut time_s) = (0usize, 0usize, 0.0);
    let seed = ik.mid_range_rad();
    for ix in 0..=10 {
        for iy in 0..=10 {
            for iz in 0..=5 {
                let p = Translation3::new(
                    0.3 + 0.06 * ix as f64,
                    -0.1 + 0.08 * iy as f64,
                    -0.3 + 0.1 * iz as f64,
                );
                let start = Instant::now();
                reachable += usize::from(ik.reachable_with(&Isometry3::from_parts(p, down), &seed));
                time_s += start.elapsed().as_secs_f64();
                total += 1;
            }
        }
    }
    println!(
        "\nGripper down (rpy [−π, 0, 0]) over x 0.3..0.9, y −0.1..0.7, z −0.3..0.2 m (grid of {total}): {reachable} reachable ({:.1} %), mean check {:.1} µs",
        100.0 * reachable as f64 / total as f64,
        time_s / total as f64 * 1e6
    );
}
