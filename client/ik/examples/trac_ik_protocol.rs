//! TRAC-IK's benchmark protocol on Baxter's left arm: random reachable poses (FK of
//! uniformly random joint vectors within the limits), tolerance 1e-5 m and rad, 5 ms
//! budget, seed at the joint mid-range. Prints the success-rate table, then the
//! warm-started streaming solve (target moved ~1 mm from the previous solution).
//!
//! `cargo run --release -p lfd-ik --example trac_ik_protocol [-- POSES]` (default 10 000).

use std::path::Path;
use std::time::Instant;

use lfd_ik::{IkParams, IkSolver, SplitMix64};
use lfd_model::{ArmSpec, BaxterArm};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3};

const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/robots/baxter/baxter.urdf"
);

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

fn run(name: &'static str, ik: &mut IkSolver, targets: &[Isometry3<f64>]) -> Row {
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
    let model = BaxterArm::from_urdf_file(Path::new(URDF), &ArmSpec::baxter_left())
        .expect("Baxter URDF loads");
    let mut ik = IkSolver::new(model.clone(), IkParams::cold_start()).expect("params valid");
    let mut rng = SplitMix64::new(2026);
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

    println!(
        "TRAC-IK protocol, Baxter left arm, {poses} random poses, tol 1e-5 m/rad, 5 ms budget, mid-range seed"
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

    // Streaming: from a solved configuration, the target moves ~1 mm (random direction)
    // with the orientation kept; solve_warm from the previous solution.
    let mut stream = IkSolver::new(model.clone(), IkParams::streaming()).expect("params valid");
    let mut times = Vec::new();
    let mut iterations = 0usize;
    let mut failures = 0usize;
    for _ in 0..poses.min(10_000) {
        let q0 = ik.random_configuration(&mut rng);
        let pose = model.fk(&q0);
        let dir = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        )
        .normalize();
        let target = Isometry3::from_parts(
            Translation3::from(pose.translation.vector + dir * 1e-3),
            UnitQuaternion::from(pose.rotation),
        );
        let start = Instant::now();
        let r = stream.solve_warm(&target, &q0);
        times.push(start.elapsed().as_secs_f64());
        match r {
            Ok(s) => iterations += s.iterations,
            Err(_) => failures += 1,
        }
    }
    let n = times.len();
    let mean = times.iter().sum::<f64>() / n as f64;
    times.sort_by(f64::total_cmp);
    println!(
        "\nwarm-started streaming solve (1 mm step, IkParams::streaming, tol {:.0e}): mean {:.2} µs, p50 {:.2} µs, p99 {:.2} µs, max {:.1} µs, mean iterations {:.2}, failures {failures}/{n}",
        stream.params().tolerance_m,
        mean * 1e6,
        times[n / 2] * 1e6,
        times[(n - 1) * 99 / 100] * 1e6,
        times[n - 1] * 1e6,
        iterations as f64 / (n - failures).max(1) as f64
    );
    let _ = SVector::<f64, 7>::zeros();
}
