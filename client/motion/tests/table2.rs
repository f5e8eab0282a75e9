//! Table II on the demonstrations shipped with the project (the accuracy target): FGMM(2)
//! beats GMM(2) on every axis and is at least as good as GMM(3) on two of the three.

use lfd_motion::demo::Demo;
use lfd_motion::learning::{FgmmRegression, LearnOptions, Method, learn};

fn shipped() -> Vec<Demo> {
    [
        (
            "demo_1.csv",
            include_str!("../../../config/demos/pick-and-place/demo_1.csv"),
        ),
        (
            "demo_2.csv",
            include_str!("../../../config/demos/pick-and-place/demo_2.csv"),
        ),
        (
            "demo_3.csv",
            include_str!("../../../config/demos/pick-and-place/demo_3.csv"),
        ),
        (
            "demo_4.csv",
            include_str!("../../../config/demos/pick-and-place/demo_4.csv"),
        ),
        (
            "demo_5.csv",
            include_str!("../../../config/demos/pick-and-place/demo_5.csv"),
        ),
    ]
    .iter()
    .map(|(n, t)| Demo::parse_csv(n, t).expect("shipped demonstration parses"))
    .collect()
}

fn mse(demos: &[Demo], method: Method, components: usize, reg: FgmmRegression) -> Vec<f64> {
    let opts = LearnOptions {
        method,
        components,
        fgmm_regression: reg,
        ..Default::default()
    };
    learn(demos, &opts).expect("learns").mse().expect("mse")
}

#[test]
fn fgmm2_beats_gmm2_everywhere_and_gmm3_on_two_axes() {
    let demos = shipped();
    let reg = LearnOptions::default().fgmm_regression;
    let gmm2 = mse(&demos, Method::Gmm, 2, reg);
    let fgmm2 = mse(&demos, Method::Fgmm, 2, reg);
    let gmm3 = mse(&demos, Method::Gmm, 3, reg);
    for a in 0..3 {
        assert!(
            fgmm2[a] < gmm2[a],
            "axis {a}: FGMM(2) {fgmm2:?} vs GMM(2) {gmm2:?}"
        );
    }
    let wins = (0..3).filter(|&a| fgmm2[a] <= gmm3[a]).count();
    assert!(wins >= 2, "FGMM(2) {fgmm2:?} vs GMM(3) {gmm3:?}");
}

#[test]
fn time_spaced_centres_follow_the_whole_demonstration() {
    // The late lift to the canister (t ≈ 0.5–0.7) is out of reach of phase-spaced centres: the
    // least-squares reproduction's z error drops several-fold with time-spaced ones.
    let demos = shipped();
    let z = |centres| {
        let opts = LearnOptions {
            method: Method::Lsm,
            dmp: lfd_motion::DmpParams {
                centres,
                ..Default::default()
            },
            ..Default::default()
        };
        learn(&demos, &opts).expect("learns").mse().expect("mse")[2]
    };
    let (time, phase) = (
        z(lfd_motion::CentreSpacing::Time),
        z(lfd_motion::CentreSpacing::Phase),
    );
    assert!(time * 4.0 < phase, "z MSE time {time} vs phase {phase}");
}
