//! The reproduction of the mean demonstration of the 90° wrist-turn set
//! (`synth::wrist_turn_demos(SEED, 5)`) at its duration, from its mean start to its mean goal:
//! `cargo run --release -p lfd-motion --example wrist_turn -- [SEED] [N_BASIS]`. Prints the RMS
//! position (mm) and angle (mrad) against the mean demonstration (`heldout::mean_demo`) per
//! learning, to hold against movement_primitives' CartesianDMP (BENCHMARKS.md).

use lfd_motion::DmpParams;
use lfd_motion::heldout::{generalization_error, heldout, mean_demo};
use lfd_motion::learning::{LearnOptions, Method, learn};
use lfd_motion::synth::wrist_turn_demos;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let n_basis: usize = args
        .next()
        .map_or(Ok(DmpParams::default().n_basis), |s| s.parse())?;
    let demos = wrist_turn_demos(seed, 5);
    let base = LearnOptions {
        dmp: DmpParams {
            n_basis,
            ..DmpParams::default()
        },
        ..Default::default()
    };
    let mean = mean_demo(&demos, base.dt_s)?;
    println!(
        "seed {seed}, n_basis {n_basis}, mean duration {:.4} s",
        mean.duration_s()
    );
    let rows = [
        ("default", base.method, base.components),
        ("lsm", Method::Lsm, 1),
        ("gmm(2)", Method::Gmm, 2),
        ("fgmm(2)", Method::Fgmm, 2),
        ("gmm(5)", Method::Gmm, 5),
        ("fgmm(5)", Method::Fgmm, 5),
    ];
    for (name, method, components) in rows {
        let opts = LearnOptions {
            method,
            components,
            ..base
        };
        let (model, h) = match (learn(&demos, &opts), heldout(&demos, &opts)) {
            (Ok(l), Ok(h)) => (l.model, h),
            (Err(e), _) | (_, Err(e)) => {
                println!("{name:<10} {e}");
                continue;
            }
        };
        let e = generalization_error(&model, &mean, opts.dt_s)?;
        println!(
            "{name:<10} mean demonstration: {:.3} mm, {:.3} mrad; held out: {:.3} mm, {:.3} mrad",
            e.rms_m * 1e3,
            e.rot_rms_rad.unwrap_or(f64::NAN) * 1e3,
            h.rms_m * 1e3,
            h.rot_rms_rad.unwrap_or(f64::NAN) * 1e3
        );
    }
    Ok(())
}
