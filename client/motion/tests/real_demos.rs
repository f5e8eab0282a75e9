//! FGMM against GMM on real human demonstrations: the 30 sets of the LASA Handwriting Dataset
//! shipped in config/demos/lasa (7 demonstrations each, `t,x,y`; provenance in its README).
//! On every set FGMM(2)'s summed training error (Table II's measure) is at most 1.25× GMM(2)'s,
//! and it is lower on at least two thirds of the sets; every set learns.

use std::path::PathBuf;

use lfd_motion::demo::read_dir;
use lfd_motion::learning::{LearnOptions, Method, learn};

mod common;

fn sets() -> Vec<PathBuf> {
    common::set_dirs("lasa")
}

#[test]
fn fgmm2_holds_up_against_gmm2_on_every_lasa_set() {
    let sets = sets();
    assert_eq!(sets.len(), 30, "the LASA sets shipped in config/demos/lasa");
    let (mut wins, mut worst) = (0, 0.0f64);
    for dir in &sets {
        let demos = read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert_eq!(demos.len(), 7, "{}", dir.display());
        let total = |method| -> f64 {
            let opts = LearnOptions {
                method,
                components: 2,
                ..Default::default()
            };
            let l =
                learn(&demos, &opts).unwrap_or_else(|e| panic!("{} {method}: {e}", dir.display()));
            l.mse().expect("mse").iter().sum()
        };
        let (gmm2, fgmm2) = (total(Method::Gmm), total(Method::Fgmm));
        let ratio = fgmm2 / gmm2;
        println!(
            "{:<18} GMM(2) {gmm2:.4e} FGMM(2) {fgmm2:.4e} ratio {ratio:.3}",
            dir.file_name().unwrap().to_string_lossy()
        );
        assert!(
            ratio <= 1.25,
            "{}: FGMM(2) {fgmm2:e} is {ratio:.3}× GMM(2) {gmm2:e}",
            dir.display()
        );
        wins += (fgmm2 < gmm2) as usize;
        worst = worst.max(ratio);
    }
    println!(
        "FGMM(2) lower on {wins} of {} sets, worst ratio {worst:.3}",
        sets.len()
    );
    assert!(
        3 * wins >= 2 * sets.len(),
        "FGMM(2) lower on only {wins} of {}",
        sets.len()
    );
}
