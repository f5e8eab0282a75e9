//! `lfdctl learn`: learn the DMP motion model from demonstrations (GMM/GMR, FGMM or LSM), print
//! the Table II reproduction errors, save the model, plot Fig. 9 and Fig. 3/5. The shipped
//! demonstrations (recorded in Baxter's base frame) are placed for the configured robot
//! (`[client.demonstrations]`).

use std::path::PathBuf;

use anyhow::Context as _;
use lfd_config::{ClientConfig, Config};
use lfd_motion::demo::{Demo, check_same_axes, read_dir};
use lfd_motion::fgmm::FgmmSelection;
use lfd_motion::learning::{
    FgmmRegression, LearnOptions, Learning, Method, Mixture, learn, leave_one_out_mse,
    select_components,
};
use lfd_motion::{CentreSpacing, DmpParams};

use crate::svg::{Figure, Panel};

/// The Table II rows of `--compare`: GMM(2), FGMM(2) with the chosen regression, GMM(3), and
/// FGMM(2) with the paper's eq. 18–21 when that is not the chosen one.
fn compare_rows(regression: FgmmRegression) -> Vec<(Method, usize, FgmmRegression)> {
    let mut rows = vec![
        (Method::Gmm, 2, regression),
        (Method::Fgmm, 2, regression),
        (Method::Gmm, 3, regression),
    ];
    if regression != FgmmRegression::Axis {
        rows.push((Method::Fgmm, 2, FgmmRegression::Axis));
    }
    rows
}

/// Arguments of `lfdctl learn`.
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// Directory of demonstration CSV files (`t,x,y,z`, in the robot's URDF root frame, used
    /// as they are); default: the shipped pick-and-place set, placed for the robot.
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Fusion method.
    #[arg(long, default_value = "fgmm", value_parser = ["fgmm", "gmm", "lsm"])]
    pub method: String,
    /// Mixture components (1–64), or `auto`: the fewest in 1..=--max-components whose
    /// leave-one-demonstration-out error is within one standard error of the lowest.
    #[arg(long, default_value = "2", value_parser = parse_components)]
    pub components: Components,
    /// Largest number of components `--components auto` tries.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=16))]
    pub max_components: u64,
    /// Which objective keeps the FGMM among its starts (the GMM itself is one): `conditional`
    /// is Σ log p(f | s), what regression needs; `joint` the fuzzy EM's own likelihood.
    #[arg(long, default_value = "conditional", value_parser = ["conditional", "joint"])]
    pub selection: String,
    /// Seed of the mixture initialization.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the learned model (TOML) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write an SVG plot of demonstrations, reproductions and the (s, f*) fits here.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Table II comparison: GMM(2), FGMM(2), GMM(3).
    #[arg(long)]
    pub compare: bool,
    /// FGMM regression: `conditional` is the exact E[f|s] under the FGMM density (equal to GMR for
    /// straight components), `axis` the paper's eq. 18–21, which approximates it by the curved
    /// principal axes (`--compare` shows both).
    #[arg(long, default_value = "conditional", value_parser = ["axis", "conditional"])]
    pub regression: String,
    /// Basis centres of eq. 4: evenly over the normalized `time` (covers the whole motion) or
    /// over the `phase` s (the literal reading; cannot shape what happens after t ≈ 0.4 τ_s).
    #[arg(long, default_value = "time", value_parser = ["time", "phase"])]
    pub centres: String,
}

/// `--components`: a count or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Components {
    /// This many.
    Fixed(usize),
    /// Chosen by leave-one-out error.
    Auto,
}

fn parse_components(s: &str) -> Result<Components, String> {
    if s == "auto" {
        return Ok(Components::Auto);
    }
    match s.parse::<usize>() {
        Ok(k) if (1..=64).contains(&k) => Ok(Components::Fixed(k)),
        _ => Err(format!("`{s}`: expected an integer in 1..=64 or `auto`")),
    }
}

/// Loads `--demos` as they are, or the embedded set `[client.demonstrations]` selects,
/// placed for the robot.
pub fn load_demos(dir: Option<&PathBuf>, client: &ClientConfig) -> anyhow::Result<Vec<Demo>> {
    if let Some(d) = dir {
        return Ok(read_dir(d)?);
    }
    let demos = lfd_client::shipped_demonstrations(client)?;
    check_same_axes(&demos)?;
    Ok(demos)
}

/// Runs `lfdctl learn` for the robot of `config`.
pub fn run(args: &LearnArgs, config: &Config) -> anyhow::Result<()> {
    let demos = load_demos(args.demos.as_ref(), &config.client)?;
    let base = LearnOptions {
        seed: args.seed,
        fgmm_regression: args.regression.parse()?,
        dmp: DmpParams {
            centres: if args.centres == "phase" {
                CentreSpacing::Phase
            } else {
                CentreSpacing::Time
            },
            ..DmpParams::default()
        },
        ..Default::default()
    };
    let base = LearnOptions {
        fgmm_selection: if args.selection == "joint" {
            FgmmSelection::Joint
        } else {
            FgmmSelection::Conditional
        },
        ..base
    };
    let method = args.method.parse::<Method>()?;
    let (components, auto) = match args.components {
        Components::Fixed(k) => (k, None),
        Components::Auto => {
            let (k, scores) = select_components(
                &demos,
                &LearnOptions { method, ..base },
                args.max_components as usize,
            )
            .context("choosing the number of components by leave-one-out error")?;
            (k, Some(scores))
        }
    };
    let runs = if args.compare {
        let mut rows = compare_rows(base.fgmm_regression);
        if auto.is_some() && !rows.contains(&(method, components, base.fgmm_regression)) {
            rows.push((method, components, base.fgmm_regression));
        }
        rows
    } else {
        vec![(method, components, base.fgmm_regression)]
    };
    let mut learned = Vec::with_capacity(runs.len());
    for &(method, components, fgmm_regression) in &runs {
        let opts = LearnOptions {
            method,
            components,
            fgmm_regression,
            ..base
        };
        let l = learn(&demos, &opts)
            .with_context(|| format!("learning with {method}({components})"))?;
        let mse = l.mse()?;
        let orientation_rms = l.orientation_rms_rad()?;
        // One demonstration leaves nothing to hold out.
        let loo = if demos.len() >= 2 {
            Some(
                leave_one_out_mse(&demos, &opts)
                    .with_context(|| format!("leave-one-out with {method}({components})"))?,
            )
        } else {
            None
        };
        let label = match method {
            Method::Fgmm if fgmm_regression == FgmmRegression::Axis => {
                format!("{method}({components}) eq. 18–21")
            }
            _ => format!("{method}({components})"),
        };
        let regression = (method == Method::Fgmm).then_some(fgmm_regression.name());
        learned.push((l, mse, loo, label, regression, orientation_rms));
    }
    let axes = &demos[0].axes;
    let mse_json = |mse: &[f64]| {
        serde_json::Value::Object(
            axes.iter()
                .cloned()
                .zip(mse.iter().map(|v| serde_json::json!(v)))
                .collect(),
        )
    };
    if args.json {
        let rows: Vec<serde_json::Value> = learned
            .iter()
            .map(|(l, mse, loo, _, regression, orientation_rms)| {
                let mut row = serde_json::json!({
                    "method": l.model.method.name(),
                    "components": l.model.components,
                    "mse": mse_json(mse),
                    "loo_mse": loo.as_deref().map_or(serde_json::Value::Null, mse_json),
                });
                if let Some(r) = regression {
                    row["regression"] = serde_json::json!(r);
                }
                if let Some(o) = orientation_rms {
                    row["orientation_rms_rad"] = serde_json::json!(o);
                }
                row
            })
            .collect();
        let mut out = if args.compare {
            serde_json::json!({ "rows": rows })
        } else {
            rows[0].clone()
        };
        if let Some(scores) = &auto {
            out["components_selected"] = serde_json::json!({
                "components": components,
                "by": "leave-one-out, one-standard-error rule",
                "candidates": scores
                    .iter()
                    .map(|c| serde_json::json!({
                        "components": c.components,
                        "loo_mse_sum": c.loo_mse,
                        "standard_error": c.standard_error,
                    }))
                    .collect::<Vec<_>>(),
            });
        }
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} demonstrations from {}",
            demos.len(),
            args.demos.as_ref().map_or_else(
                || format!("the shipped set, placed for {}", robot_name(config)),
                |d| d.display().to_string()
            )
        );
        if let Some(scores) = &auto {
            let list: Vec<String> = scores
                .iter()
                .map(|c| {
                    format!(
                        "{}: {:.4e} ± {:.1e}",
                        c.components, c.loo_mse, c.standard_error
                    )
                })
                .collect();
            println!(
                "components: {components}, the fewest within one standard error of the lowest \
                 leave-one-out error (summed over axes, m²: {})",
                list.join(", ")
            );
        }
        print!("{:<20}", "method");
        for a in axes {
            print!(" {:>14}", format!("MSE {a} (m²)"));
        }
        for a in axes {
            print!(" {:>14}", format!("LOO {a} (m²)"));
        }
        let oriented = learned.iter().any(|r| r.5.is_some());
        if oriented {
            print!(" {:>16}", "orient. RMS (rad)");
        }
        println!();
        for (_, mse, loo, label, _, orientation_rms) in &learned {
            print!("{label:<20}");
            for v in mse {
                print!(" {v:>14.4e}");
            }
            match loo {
                Some(loo) => loo.iter().for_each(|v| print!(" {v:>14.4e}")),
                None => axes.iter().for_each(|_| print!(" {:>14}", "n/a")),
            }
            if let Some(o) = orientation_rms {
                print!(" {o:>16.4e}");
            }
            println!();
        }
    }
    if let Some(out) = &args.out {
        let (l, ..) = learned
            .iter()
            .find(|(l, ..)| l.model.method == Method::Fgmm)
            .unwrap_or(&learned[0]);
        l.model.save(out)?;
        if !args.json {
            println!("model ({}) written to {}", l.model.method, out.display());
        }
    }
    if let Some(path) = &args.plot {
        plot(&learned.iter().map(|(l, ..)| l).collect::<Vec<_>>(), path)?;
        if !args.json {
            println!("plot written to {}", path.display());
        }
    }
    Ok(())
}

/// The robot as messages name it: its preset, else its URDF.
fn robot_name(config: &Config) -> String {
    config
        .robot
        .preset
        .clone()
        .unwrap_or_else(|| config.robot.urdf.to_string())
}

/// Fig. 9 (demonstrations and reproductions per axis) over Fig. 3/5 (the (s, f*) data, each
/// component's axis and the regressed curves) for one or more learned models.
pub fn plot(learned: &[&Learning], path: &std::path::Path) -> anyhow::Result<()> {
    let first = learned.first().context("nothing to plot")?;
    let n_axes = first.model.axes.len();
    let mut fig = Figure::new(
        "Demonstrations, reproductions and forcing-term fits",
        n_axes,
    );
    let dt = first.normalized[0].dt_s;
    let grey = 7;
    for a in 0..n_axes {
        let name = &first.model.axes[a].name;
        let mut p = Panel::new(
            &format!("{name}: demonstrations and reproductions"),
            "normalized time (s)",
            &format!("{name} (m)"),
        );
        for (i, d) in first.normalized.iter().enumerate() {
            let pts = d.positions[a]
                .iter()
                .enumerate()
                .map(|(k, x)| (k as f64 * dt, *x))
                .collect();
            let s = p.line(if i == 0 { "demonstrations" } else { "" }, pts, grey);
            s.opacity = 0.35;
            s.width = 1.0;
        }
        for (j, l) in learned.iter().enumerate() {
            let n = l.normalized[0].positions[a].len();
            let rep = l.model.reproduce(dt, dt * (n - 1) as f64)?;
            let pts = rep[a]
                .iter()
                .enumerate()
                .map(|(k, x)| (k as f64 * dt, *x))
                .collect();
            p.line(
                &format!("{}({})", l.model.method, l.model.components),
                pts,
                j,
            )
            .width = 2.0;
        }
        fig.panels.push(p);
    }
    for a in 0..n_axes {
        let name = &first.model.axes[a].name;
        let fit = &first.fits[a];
        let mut p = Panel::new(
            &format!("{name}: (s, f*) and regression"),
            "phase s",
            "f*(s) (m)",
        );
        let (lo, hi) = fit
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| {
                (l.min(q[1]), h.max(q[1]))
            });
        let m = 0.1 * (hi - lo).max(1e-6);
        p.y_range = Some((lo - m, hi + m));
        p.x_range = Some((0.0, 1.0));
        let s = p.scatter(
            "data",
            fit.points.iter().map(|q| (q[0], q[1])).collect(),
            grey,
        );
        s.opacity = 0.4;
        s.width = 1.2;
        for (j, l) in learned.iter().enumerate() {
            let f = &l.fits[a];
            let label = format!("{}({})", l.model.method, l.model.components);
            let axes_label = format!("{label} axes");
            match &f.mixture {
                Mixture::Gmm(g) => {
                    for (i, (c, (ar, br))) in g.components.iter().zip(g.axes()).enumerate() {
                        let sd = 2.0 * c.cov[(0, 0)].sqrt();
                        let pts = (0..=20)
                            .map(|k| c.mean[0] - sd + 2.0 * sd * k as f64 / 20.0)
                            .map(|s| (s, ar * s + br))
                            .collect();
                        p.dashed(if i == 0 { &axes_label } else { "" }, pts, j);
                    }
                }
                Mixture::Fgmm(g) => {
                    for i in 0..g.components.len() {
                        let pts = g.axis_curve(i, 60).iter().map(|q| (q[0], q[1])).collect();
                        p.dashed(if i == 0 { &axes_label } else { "" }, pts, j);
                    }
                }
                Mixture::None => {}
            }
            let curve = f
                .curve_s
                .iter()
                .zip(&f.curve_f)
                .map(|(s, v)| (*s, *v))
                .collect();
            p.line(&format!("{label} regression"), curve, j).width = 2.0;
        }
        fig.panels.push(p);
    }
    Ok(fig.save(path)?)
}
