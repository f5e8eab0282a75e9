//! Held-out generalization (`lfd_motion::heldout`) on every demonstration set under a directory
//! (each subdirectory one set of CSVs): `cargo run --release -p lfd-motion --example
//! compare_sets -- config/demos/lasa [--selection joint] [--max-components K] [--n-basis N]`. Prints per set
//! the held-out RMS position error (mm; and angle, mrad, with orientation) of LSM, GMM(2),
//! FGMM(2), GMM(3) and of the default learning (`--method auto`: the lowest held-out score over
//! LSM, GMM(1..=K), FGMM(1..=K), K = 5 unless given), then how often each is below GMM(2).

use std::path::PathBuf;

use lfd_motion::demo::read_dir;
use lfd_motion::fgmm::FgmmSelection;
use lfd_motion::heldout::{HeldOut, heldout, select};
use lfd_motion::learning::{LearnOptions, Method};

fn cell(h: &HeldOut) -> String {
    match h.rot_rms_rad {
        Some(r) => format!("{:.3} / {:.2}", h.rms_m * 1e3, r * 1e3),
        None => format!("{:.3}", h.rms_m * 1e3),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = args
        .first()
        .ok_or("usage: compare_sets DIR [--selection joint] [--max-components K]")?;
    let base = LearnOptions {
        fgmm_selection: if args.iter().any(|a| a == "joint") {
            FgmmSelection::Joint
        } else {
            FgmmSelection::Conditional
        },
        ..Default::default()
    };
    let flag = |name: &str, default: usize| -> Result<usize, Box<dyn std::error::Error>> {
        match args.iter().position(|a| a == name) {
            Some(i) => Ok(args.get(i + 1).ok_or(format!("{name} N"))?.parse()?),
            None => Ok(default),
        }
    };
    let max_k = flag("--max-components", 5)?;
    let base = LearnOptions {
        dmp: lfd_motion::DmpParams {
            n_basis: flag("--n-basis", base.dmp.n_basis)?,
            ..base.dmp
        },
        ..base
    };
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let rows = [
        (Method::Lsm, 0),
        (Method::Gmm, 2),
        (Method::Fgmm, 2),
        (Method::Gmm, 3),
    ];
    let mut candidates = vec![(Method::Lsm, 0)];
    for k in 1..=max_k {
        candidates.extend([(Method::Gmm, k), (Method::Fgmm, k)]);
    }
    println!(
        "| set | LSM | GMM(2) | FGMM(2) | GMM(3) | auto (chosen) | auto / GMM(2) | FGMM(2) / GMM(2) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (mut auto_wins, mut fgmm_wins, mut worst_auto, mut worst_fgmm) = (0, 0, 0.0f64, 0.0f64);
    for dir in &dirs {
        let demos = read_dir(dir)?;
        let mut h = Vec::with_capacity(rows.len());
        for &(method, components) in &rows {
            let opts = LearnOptions {
                method,
                components: components.max(1),
                ..base
            };
            h.push(heldout(&demos, &opts)?);
        }
        let (i, scored) = select(&demos, &base, &candidates)?;
        let auto = &scored[i];
        let auto_h = auto.heldout.as_ref().map_err(|e| e.to_string())?;
        let (ra, rf) = (auto_h.rms_m / h[1].rms_m, h[2].rms_m / h[1].rms_m);
        auto_wins += usize::from(ra < 1.0);
        fgmm_wins += usize::from(rf < 1.0);
        worst_auto = worst_auto.max(ra);
        worst_fgmm = worst_fgmm.max(rf);
        println!(
            "| {} | {} | {} | {} | {} | {} ({}({})) | {ra:.3} | {rf:.3} |",
            dir.file_name().unwrap_or_default().to_string_lossy(),
            cell(&h[0]),
            cell(&h[1]),
            cell(&h[2]),
            cell(&h[3]),
            cell(auto_h),
            auto.method,
            auto.components
        );
    }
    println!(
        "\n{} sets (held-out RMS position, mm; / angle, mrad): auto below GMM(2) on {auto_wins}, \
         worst auto/GMM(2) {worst_auto:.3}; FGMM(2) below GMM(2) on {fgmm_wins}, worst \
         {worst_fgmm:.3}",
        dirs.len()
    );
    Ok(())
}
