//! CPU-time measurement of one DMP step and of the FGMM(2) learning, independent of machine load
//! (user CPU time of this thread, via `getrusage` semantics of `std::time` not being available:
//! uses the process CPU clock through /proc/self/stat ticks as a coarse check).

use lfd_motion::learning::{LearnOptions, Method, learn};
use lfd_motion::synth::synth_demos;
use lfd_motion::{Dmp, DmpParams};
use std::hint::black_box;

fn cpu_s() -> f64 {
    // utime + stime in clock ticks (fields 14 and 15 of /proc/self/stat), 100 Hz.
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let t = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (t(11) + t(12)) / 100.0
}

fn main() {
    let w: Vec<f64> = (0..10).map(|i| (i as f64 * 0.7).sin() * 0.3).collect();
    let mut d = Dmp::new(DmpParams::default(), &w).expect("valid");
    let n = 20_000_000u64;
    let c0 = cpu_s();
    for k in 0..n {
        if k % 3000 == 0 {
            d.reset(0.2, 0.6).expect("finite");
        }
        black_box(d.step(black_box(0.001)).expect("dt"));
    }
    let c1 = cpu_s();
    println!(
        "dmp step: {:.1} ns CPU per step",
        (c1 - c0) / n as f64 * 1e9
    );
    let mut c = lfd_motion::CartesianDmp::<3>::new(
        DmpParams::default(),
        &[w.clone(), w.clone(), w.clone()],
    )
    .expect("valid");
    let (a, b) = (
        nalgebra::SVector::from([0.6, 0.4, 0.1]),
        nalgebra::SVector::from([0.7, 0.2, 0.15]),
    );
    let c0 = cpu_s();
    for k in 0..n {
        if k % 3000 == 0 {
            c.reset(&a, &b).expect("finite");
        }
        black_box(c.step(black_box(0.001)).expect("dt"));
    }
    let c1 = cpu_s();
    println!(
        "cartesian dmp<3> step: {:.1} ns CPU per step ({:.1} per axis)",
        (c1 - c0) / n as f64 * 1e9,
        (c1 - c0) / n as f64 * 1e9 / 3.0
    );
    let demos = synth_demos(1, 5);
    for (name, method) in [("fgmm(2)", Method::Fgmm), ("gmm(2)", Method::Gmm)] {
        let opts = LearnOptions {
            method,
            components: 2,
            ..Default::default()
        };
        let reps = 200;
        let c0 = cpu_s();
        for _ in 0..reps {
            black_box(learn(&demos, &opts).expect("learn"));
        }
        let c1 = cpu_s();
        println!(
            "{name} learning, 5 demos x 3 axes: {:.2} ms CPU",
            (c1 - c0) / reps as f64 * 1e3
        );
    }
}
