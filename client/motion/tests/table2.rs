//! Table II on the synthetic pick-and-place demonstrations shipped with the project, over several
//! seeds and demonstration orders: the default FGMM(2) is never worse than GMM(2) on any axis and
//! better in sum; the paper's fit (joint-likelihood selection) beats GMM(2) on every axis and
//! GMM(3) on at least one (BENCHMARKS.md says why the default keeps GMM(2)'s y and z).

use lfd_motion::demo::Demo;
use lfd_motion::fgmm::FgmmSelection;
use lfd_motion::learning::{LearnOptions, Method, learn};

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

fn mse(demos: &[Demo], opts: LearnOptions) -> Vec<f64> {
    learn(demos, &opts).expect("learns").mse().expect("mse")
}

/// The shipped set in three orders (as shipped, reversed, rotated by two): the pooled points'
/// order changes the k-means++ draws and so the fits' starts.
fn orderings() -> Vec<Vec<Demo>> {
    let shipped = shipped();
    let mut reversed = shipped.clone();
    reversed.reverse();
    let mut rotated = shipped.clone();
    rotated.rotate_left(2);
    vec![shipped, reversed, rotated]
}

fn row(method: Method, components: usize, seed: u64, selection: FgmmSelection) -> LearnOptions {
    LearnOptions {
        method,
        components,
        seed,
        fgmm_selection: selection,
        ..Default::default()
    }
}

#[test]
fn fgmm2_never_loses_to_gmm2_and_the_paper_fit_keeps_table_ii_ordering() {
    for (order, demos) in orderings().iter().enumerate() {
        for seed in 1..=4 {
            let gmm2 = mse(demos, row(Method::Gmm, 2, seed, FgmmSelection::Conditional));
            let gmm3 = mse(demos, row(Method::Gmm, 3, seed, FgmmSelection::Conditional));
            // The default (conditional-likelihood selection): never worse than GMM(2) on any
            // axis (it is a candidate), better in sum.
            let fgmm2 = mse(
                demos,
                row(Method::Fgmm, 2, seed, FgmmSelection::Conditional),
            );
            // The paper's fit (joint likelihood): Table II's ordering.
            let joint = mse(demos, row(Method::Fgmm, 2, seed, FgmmSelection::Joint));
            println!(
                "order {order} seed {seed}: GMM(2) {gmm2:.4?} FGMM(2) {fgmm2:.4?} joint {joint:.4?} GMM(3) {gmm3:.4?}"
            );
            for a in 0..3 {
                assert!(
                    fgmm2[a] <= gmm2[a] * (1.0 + 1e-6),
                    "order {order} seed {seed} axis {a}: FGMM(2) {fgmm2:?} vs GMM(2) {gmm2:?}"
                );
                assert!(
                    joint[a] < gmm2[a],
                    "order {order} seed {seed} axis {a}: joint FGMM(2) {joint:?} vs GMM(2) {gmm2:?}"
                );
            }
            let sum = |v: &[f64]| v.iter().sum::<f64>();
            assert!(sum(&fgmm2) < sum(&gmm2), "order {order} seed {seed}");
            let wins = (0..3).filter(|&a| joint[a] <= gmm3[a]).count();
            assert!(
                wins >= 1,
                "order {order} seed {seed}: joint {joint:?} vs GMM(3) {gmm3:?}"
            );
        }
    }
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
