//! Prints the Table II comparison (MSE per axis in cm², log-likelihoods, iterations, time) on
//! synthetic demonstrations: `cargo run --release -p lfd-motion --example table2 [SEED]`, with
//! `REGRESSION=axis` for the paper's eq. 18–21 instead of the conditional-mean FGMM regression.

use lfd_motion::learning::{FgmmRegression, LearnOptions, Method, Mixture, learn};
use lfd_motion::synth::synth_demos;

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let demos = synth_demos(seed, 5);
    let axis = std::env::var("REGRESSION").is_ok_and(|v| v == "axis");
    let reg = if axis {
        FgmmRegression::Axis
    } else {
        FgmmRegression::ConditionalMean
    };
    for (m, k) in [
        (Method::Lsm, 1),
        (Method::Gmm, 2),
        (Method::Fgmm, 2),
        (Method::Gmm, 3),
        (Method::Fgmm, 3),
    ] {
        let t = std::time::Instant::now();
        let opts = LearnOptions {
            method: m,
            components: k,
            fgmm_regression: reg,
            ..Default::default()
        };
        let l = learn(&demos, &opts).expect("learn");
        let el = t.elapsed();
        let e: Vec<f64> = l
            .mse()
            .expect("mse")
            .iter()
            .map(|v| (v * 1e7).round() / 1e3)
            .collect();
        let lls: Vec<String> = l
            .fits
            .iter()
            .map(|f| match &f.mixture {
                Mixture::Gmm(g) => format!("{:.1}/{}it", g.log_likelihood, g.iterations),
                Mixture::Fgmm(g) => format!(
                    "{:.1}/{}it/{}rej",
                    g.log_likelihood, g.iterations, g.rejected_steps
                ),
                Mixture::None => String::new(),
            })
            .collect();
        println!("{m}({k}) mse cm^2 {e:?} ll {lls:?} {el:?}");
    }
}
