//! Table II and leave-one-demonstration-out errors on every demonstration set under a directory
//! (each subdirectory one set of CSVs): `cargo run --release -p lfd-motion --example
//! compare_sets -- config/demos/lasa [--selection joint]`. Prints per set the summed (over axes)
//! training and leave-one-out MSE of GMM(2), FGMM(2) and GMM(3), then the counts.

use std::path::PathBuf;

use lfd_motion::demo::read_dir;
use lfd_motion::fgmm::FgmmSelection;
use lfd_motion::learning::{LearnOptions, Method, learn, leave_one_out_mse};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = args
        .first()
        .ok_or("usage: compare_sets DIR [--selection joint]")?;
    let selection = if args.iter().any(|a| a == "joint") {
        FgmmSelection::Joint
    } else {
        FgmmSelection::Conditional
    };
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let rows = [(Method::Gmm, 2), (Method::Fgmm, 2), (Method::Gmm, 3)];
    println!(
        "| set | GMM(2) train | FGMM(2) train | GMM(3) train | FGMM(2)/GMM(2) | GMM(2) LOO | FGMM(2) LOO | GMM(3) LOO | FGMM(2)/GMM(2) LOO |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let (mut wins, mut loo_wins, mut worst, mut below_gmm3) = (0, 0, 0.0f64, 0);
    for dir in &dirs {
        let demos = read_dir(dir)?;
        let mut train = [0.0; 3];
        let mut loo = [0.0; 3];
        for (i, &(method, components)) in rows.iter().enumerate() {
            let opts = LearnOptions {
                method,
                components,
                fgmm_selection: selection,
                ..Default::default()
            };
            train[i] = learn(&demos, &opts)?.mse()?.iter().sum();
            loo[i] = leave_one_out_mse(&demos, &opts)?.iter().sum();
        }
        let (r, rl) = (train[1] / train[0], loo[1] / loo[0]);
        wins += (train[1] < train[0]) as usize;
        loo_wins += (loo[1] < loo[0]) as usize;
        below_gmm3 += (train[1] <= train[2]) as usize;
        worst = worst.max(r);
        println!(
            "| {} | {:.3e} | {:.3e} | {:.3e} | {r:.3} | {:.3e} | {:.3e} | {:.3e} | {rl:.3} |",
            dir.file_name().unwrap_or_default().to_string_lossy(),
            train[0],
            train[1],
            train[2],
            loo[0],
            loo[1],
            loo[2]
        );
    }
    println!(
        "\n{} sets: FGMM(2) below GMM(2) in training on {wins}, in leave-one-out on {loo_wins}; worst training ratio {worst:.3}; FGMM(2) <= GMM(3) in training on {below_gmm3}",
        dirs.len()
    );
    Ok(())
}
