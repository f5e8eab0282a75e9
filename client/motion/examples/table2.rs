//! Prints the Table II comparison on synthetic demonstrations (diagnostics while developing).

use lfd_motion::learning::{FgmmRegression, LearnOptions, Method, Mixture, learn};
use lfd_motion::synth::synth_demos;

fn main() {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    if std::env::var("STRAIGHT").is_ok() {
        straight_check();
        return;
    }
    if let Some(a) = std::env::args().nth(2) {
        dump(a.parse().unwrap_or(2));
        return;
    }
    let demos = synth_demos(seed, 5);
    let cond = std::env::var("REGRESSION").is_ok_and(|v| v == "conditional");
    let reg = if cond {
        FgmmRegression::ConditionalMean
    } else {
        FgmmRegression::Axis
    };
    for (m, k) in [
        (Method::Lsm, 1),
        (Method::Gmm, 2),
        (Method::Fgmm, 2),
        (Method::Gmm, 3),
        (Method::Fgmm, 3),
    ] {
        let t = std::time::Instant::now();
        let fz: f64 = std::env::var("FUZZ")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(2.0);
        let l = learn(
            &demos,
            &LearnOptions {
                method: m,
                components: k,
                fuzziness: fz,
                fgmm_regression: reg,
                ..Default::default()
            },
        )
        .expect("learn");
        let el = t.elapsed();
        let e = l.mse().expect("mse");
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
        println!(
            "{m}({k}) mse cm^2 {:?} ll {lls:?} {el:?}",
            e.iter()
                .map(|v| (v * 1e4 * 1000.0).round() / 1000.0)
                .collect::<Vec<_>>()
        );
    }
}

/// Prints curves of axis `a` for inspection.
#[allow(dead_code)]
pub fn dump(a: usize) {
    let demos = synth_demos(1, 5);
    let lsm = learn(
        &demos,
        &LearnOptions {
            method: Method::Lsm,
            ..Default::default()
        },
    )
    .expect("learn");
    let g = learn(
        &demos,
        &LearnOptions {
            method: Method::Gmm,
            components: 2,
            ..Default::default()
        },
    )
    .expect("learn");
    let f = learn(
        &demos,
        &LearnOptions {
            method: Method::Fgmm,
            components: 2,
            ..Default::default()
        },
    )
    .expect("learn");
    if let Mixture::Fgmm(m) = &f.fits[a].mixture {
        println!("{:#?}", m.components);
        println!("{:?}", m.standardizer);
    }
    for k in (0..101).step_by(4) {
        println!(
            "t {:.2} s {:.4} mean {:.4} gmm {:.4} fgmm {:.4}",
            k as f64 * 0.01,
            lsm.fits[a].curve_s[k],
            lsm.fits[a].curve_f[k],
            g.fits[a].curve_f[k],
            f.fits[a].curve_f[k]
        );
    }
}

/// Compares GMR with the FGMM regression (eq. 18–21) on the same, straight, GMM components.
#[allow(dead_code)]
pub fn straight_check() {
    use lfd_motion::fgmm::{Fgmm, Sgm};
    use lfd_motion::mixture::{Standardizer, eigen_sym2};
    let demos = synth_demos(1, 5);
    let g = learn(
        &demos,
        &LearnOptions {
            method: Method::Gmm,
            components: 2,
            ..Default::default()
        },
    )
    .expect("learn");
    let mut l2 = g.clone();
    for (a, fit) in g.fits.iter().enumerate() {
        let Mixture::Gmm(gm) = &fit.mixture else {
            continue;
        };
        let st = Standardizer {
            mean: [0.0, 0.0],
            scale: [1.0, 1.0],
        };
        let comps = gm
            .components
            .iter()
            .map(|c| {
                let ([l1, l2], q) = eigen_sym2(&c.cov);
                Sgm {
                    weight: c.weight,
                    t: c.mean,
                    q,
                    a: 0.0,
                    b: 0.0,
                    var_arc: l1,
                    var_normal: l2,
                }
            })
            .collect();
        let f = Fgmm {
            components: comps,
            standardizer: st,
            log_likelihood: 0.0,
            iterations: 0,
            rejected_steps: 0,
        };
        let curve: Vec<f64> = fit.curve_s.iter().map(|s| f.regress(*s)).collect();
        l2.model.axes[a].weights =
            lfd_motion::dmp::fit_weights(&l2.model.dmp, &fit.curve_s, &curve).expect("fit");
    }
    println!(
        "gmr {:?}",
        g.mse()
            .expect("mse")
            .iter()
            .map(|v| v * 1e4)
            .collect::<Vec<_>>()
    );
    println!(
        "eq21 on the same straight components {:?}",
        l2.mse()
            .expect("mse")
            .iter()
            .map(|v| v * 1e4)
            .collect::<Vec<_>>()
    );
}
