//! `lfdctl learn`: learn the DMP motion model from demonstrations (GMM/GMR, FGMM or LSM, or the
//! one of them that generalizes best), print the held-out generalization error
//! (`lfd_motion::heldout`) and Table II's reproduction error, save the model, plot Fig. 9 and
//! Fig. 3/5. The shipped
//! demonstrations (recorded in Baxter's base frame) are placed for the configured robot
//! (`[client.demonstrations]`).

use std::path::PathBuf;

use anyhow::Context as _;
use lfd_client::{ClientConfig, ClientSection};
use lfd_config::Config;
use lfd_motion::demo::{Demo, check_same_axes, read_dir};
use lfd_motion::fgmm::FgmmSelection;
use lfd_motion::heldout::{Candidate, HeldOut, heldout, select};
use lfd_motion::learning::{
    FgmmRegression, LearnOptions, Learning, Method, Mixture, Tuning, TuningChoice, learn,
};
use lfd_motion::{CentreSpacing, DmpParams, Formulation};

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
    /// Fusion method, or `auto`: LSM, GMM and FGMM (with `--components`, or 1..=--max-components
    /// with `--components auto`), whichever has the lowest held-out error.
    #[arg(long, default_value = "lsm", value_parser = ["auto", "fgmm", "gmm", "lsm"])]
    pub method: String,
    /// Mixture components (1–64), or `auto`: the count in 1..=--max-components with the
    /// lowest held-out error (position and, with orientation, angle).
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
    /// Compare GMM(2), FGMM(2), GMM(3) (and FGMM(2) by eq. 18–21) by held-out error and by
    /// Table II's error.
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
    /// DMP form: `paper` is eq. 1, `goal-only` eq. 1 without its −d1(x_g − x_0)s term
    /// (Ijspeert et al. 2013, movement_primitives' default), for every method; `auto` (LSM
    /// only, the mixtures then run the paper's) scales that term by the λ in [0, 1] and picks
    /// the resampling with the lowest held-out error among the demonstrations being learned
    /// from (the model file's [tuning]).
    #[arg(long, default_value = "auto", value_parser = ["auto", "paper", "goal-only"])]
    pub formulation: String,
}

/// `--components`: a count or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Components {
    /// This many.
    Fixed(usize),
    /// Chosen by held-out error.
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

/// The learning options every row shares, from the flags.
fn base_options(args: &LearnArgs) -> anyhow::Result<LearnOptions> {
    let (tuning, formulation) = match args.formulation.as_str() {
        "auto" => (Tuning::CrossValidated, Formulation::Paper),
        f => (Tuning::Fixed, f.parse::<Formulation>()?),
    };
    Ok(LearnOptions {
        tuning,
        seed: args.seed,
        fgmm_regression: args.regression.parse()?,
        fgmm_selection: if args.selection == "joint" {
            FgmmSelection::Joint
        } else {
            FgmmSelection::Conditional
        },
        dmp: DmpParams {
            centres: if args.centres == "phase" {
                CentreSpacing::Phase
            } else {
                CentreSpacing::Time
            },
            start_goal_term: formulation.start_goal_term(),
            ..LearnOptions::default().dmp
        },
        ..Default::default()
    })
}

/// The candidates `--method`/`--components` ask to choose among (`None`: nothing to choose),
/// the simpler first so that a tie goes to it.
fn candidates(args: &LearnArgs, method: Option<Method>) -> Option<Vec<(Method, usize)>> {
    let max = args.max_components as usize;
    let ks: Vec<usize> = match args.components {
        Components::Fixed(k) => vec![k],
        Components::Auto => (1..=max).collect(),
    };
    match method {
        Some(_) if args.components != Components::Auto => None,
        Some(m) => Some(ks.into_iter().map(|k| (m, k)).collect()),
        None => {
            let mut c = vec![(Method::Lsm, 0)];
            for k in ks {
                c.extend([(Method::Gmm, k), (Method::Fgmm, k)]);
            }
            Some(c)
        }
    }
}

/// One learned row: the learning and its errors.
struct Row {
    learning: Learning,
    label: String,
    regression: Option<&'static str>,
    /// Table II's error per axis (m²), the paper's figure.
    mse: Vec<f64>,
    orientation_rms: Option<f64>,
    /// The headline: held-out generalization (`None` for one demonstration).
    heldout: Option<HeldOut>,
}

fn learn_row(demos: &[Demo], opts: &LearnOptions) -> anyhow::Result<Row> {
    let (method, components) = (opts.method, opts.components);
    let learning =
        learn(demos, opts).with_context(|| format!("learning with {method}({components})"))?;
    // One demonstration leaves nothing to hold out.
    let heldout = if demos.len() >= 2 {
        Some(
            heldout(demos, opts)
                .with_context(|| format!("holding out with {method}({components})"))?,
        )
    } else {
        None
    };
    let shown = learning.model.components;
    let label = match method {
        Method::Fgmm if opts.fgmm_regression == FgmmRegression::Axis => {
            format!("{method}({shown}) eq. 18–21")
        }
        _ => format!("{method}({shown})"),
    };
    Ok(Row {
        mse: learning.mse()?,
        orientation_rms: learning.orientation_rms_rad()?,
        regression: (method == Method::Fgmm).then_some(opts.fgmm_regression.name()),
        label,
        heldout,
        learning,
    })
}

/// Runs `lfdctl learn` for the robot of `config`.
pub fn run(args: &LearnArgs, config: &Config) -> anyhow::Result<()> {
    let demos = load_demos(args.demos.as_ref(), &config.client()?)?;
    let base = base_options(args)?;
    let method = (args.method != "auto")
        .then(|| args.method.parse::<Method>())
        .transpose()?;
    let selection = match candidates(args, method) {
        Some(c) => Some(select(&demos, &base, &c).context("choosing by held-out error")?),
        None => None,
    };
    let (method, components) = match &selection {
        Some((i, scored)) => (scored[*i].method, scored[*i].components.max(1)),
        None => (method.unwrap_or(Method::Lsm), fixed(args.components)),
    };
    let chosen = (method, components, base.fgmm_regression);
    let mut runs = if args.compare {
        compare_rows(base.fgmm_regression)
    } else {
        vec![]
    };
    let primary = runs.iter().position(|r| *r == chosen).unwrap_or_else(|| {
        runs.push(chosen);
        runs.len() - 1
    });
    let rows = runs
        .iter()
        .map(|&(method, components, fgmm_regression)| {
            learn_row(
                &demos,
                &LearnOptions {
                    method,
                    components,
                    fgmm_regression,
                    ..base
                },
            )
        })
        .collect::<anyhow::Result<Vec<Row>>>()?;
    if args.json {
        print_json(args, &demos[0].axes, &rows, primary, selection.as_ref())?;
    } else {
        let from = args.demos.as_ref().map_or_else(
            || format!("the shipped set, placed for {}", robot_name(config)),
            |d| d.display().to_string(),
        );
        println!("{} demonstrations from {from}", demos.len());
        print_table(&demos[0].axes, &rows, selection.as_ref());
    }
    if let Some(out) = &args.out {
        let model = &rows[primary].learning.model;
        model.save(out)?;
        if !args.json {
            println!(
                "model ({}) written to {}",
                rows[primary].label,
                out.display()
            );
        }
    }
    if let Some(path) = &args.plot {
        plot(&rows.iter().map(|r| &r.learning).collect::<Vec<_>>(), path)?;
        if !args.json {
            println!("plot written to {}", path.display());
        }
    }
    Ok(())
}

/// The component count of a fixed `--components` (auto always goes through [`select`]).
fn fixed(c: Components) -> usize {
    match c {
        Components::Fixed(k) => k,
        Components::Auto => 2,
    }
}

/// What [`select`] returned: the chosen index and every candidate.
type Selection = (usize, Vec<Candidate>);

fn heldout_json(h: Option<&HeldOut>) -> serde_json::Value {
    match h {
        None => serde_json::json!({ "heldout_rms_m": null, "heldout_rot_rms_rad": null }),
        Some(h) => serde_json::json!({
            "heldout_rms_m": h.rms_m,
            "heldout_rot_rms_rad": h.rot_rms_rad,
            "heldout_per_demo": h.per_demo.iter().map(|e| serde_json::json!({
                "rms_m": e.rms_m, "rot_rms_rad": e.rot_rms_rad,
            })).collect::<Vec<_>>(),
        }),
    }
}

/// `--json`: one row (or `rows` with `--compare`, `primary` the one saved), the selection.
fn print_json(
    args: &LearnArgs,
    axes: &[String],
    rows: &[Row],
    primary: usize,
    selection: Option<&Selection>,
) -> anyhow::Result<()> {
    let rows_json: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let mut row = heldout_json(r.heldout.as_ref());
            row["method"] = serde_json::json!(r.learning.model.method.name());
            row["components"] = serde_json::json!(r.learning.model.components);
            row["start_goal_term"] = serde_json::json!(r.learning.model.dmp.start_goal_term);
            if let Some(t) = &r.learning.model.tuning {
                row["tuning"] = tuning_json(t);
            }
            row["mse"] = axes.iter().cloned().zip(r.mse.iter().map(|v| serde_json::json!(v))).collect();
            row["mse_is"] = serde_json::json!("Table II (the paper's): the mean reproduction against every demonstration, m² per axis");
            if let Some(t) = r.learning.model.timing {
                row["duration_s"] = serde_json::json!(t.duration_s);
                row["duration_spread_s"] = serde_json::json!(t.duration_spread_s);
            }
            if let Some(reg) = r.regression {
                row["regression"] = serde_json::json!(reg);
            }
            if let Some(o) = r.orientation_rms {
                row["orientation_rms_rad"] = serde_json::json!(o);
            }
            row
        })
        .collect();
    let mut out = if args.compare {
        serde_json::json!({ "rows": rows_json, "primary": primary })
    } else {
        rows_json[0].clone()
    };
    if let Some((i, scored)) = selection {
        out["selected"] = serde_json::json!({
            "method": scored[*i].method.name(),
            "components": scored[*i].components,
            "by": "lowest held-out score: heldout_rms_m / reach_m + heldout_rot_rms_rad / reach_rad",
            "candidates": scored.iter().map(|c| {
                let mut v = match &c.heldout {
                    Ok(h) => heldout_json(Some(h)),
                    Err(e) => serde_json::json!({ "error": e.to_string() }),
                };
                v["method"] = serde_json::json!(c.method.name());
                v["components"] = serde_json::json!(c.components);
                v["score"] = if c.score.is_finite() {
                    serde_json::json!(c.score)
                } else {
                    serde_json::Value::Null
                };
                v
            }).collect::<Vec<_>>(),
        });
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}

/// What the default learning chose its DMP form and resampling by (`tuning` in the JSON).
fn tuning_json(t: &TuningChoice) -> serde_json::Value {
    let c = &t.candidates[t.chosen];
    serde_json::json!({
        "start_goal_term": c.start_goal_term,
        "dt_s": c.dt_s,
        "by": "per dt_s, the start_goal_term of least held-out squared position error among the demonstrations learned from; then the lowest held-out score: heldout_rms_m / reach_m + heldout_rot_rms_rad / reach_rad",
        "candidates": t.candidates.iter().map(|c| serde_json::json!({
            "start_goal_term": c.start_goal_term,
            "dt_s": c.dt_s,
            "heldout_rms_m": c.heldout_rms_m,
            "heldout_rot_rms_rad": c.heldout_rot_rms_rad,
            "score": c.score,
        })).collect::<Vec<_>>(),
    })
}

/// The text table: held-out figures first (the headline), then Table II's error.
fn print_table(axes: &[String], rows: &[Row], selection: Option<&Selection>) {
    for r in rows {
        if let Some(t) = &r.learning.model.tuning {
            let c = &t.candidates[t.chosen];
            let list: Vec<String> = t
                .candidates
                .iter()
                .map(|c| format!("dt {} λ {:.3}: {:.4}", c.dt_s, c.start_goal_term, c.score))
                .collect();
            println!(
                "{}: start-goal term λ = {:.3}, resampling dt {}, the lowest held-out score \
                 among the demonstrations ({})",
                r.label,
                c.start_goal_term,
                c.dt_s,
                list.join(", ")
            );
        }
    }
    if let Some((i, scored)) = selection {
        let list: Vec<String> = scored
            .iter()
            .map(|c| format!("{}({}) {:.4}", c.method, c.components, c.score))
            .collect();
        println!(
            "chosen: {}({}), the lowest held-out score (position / reach + angle / reach: {})",
            scored[*i].method,
            scored[*i].components,
            list.join(", ")
        );
    }
    let oriented = rows.iter().any(|r| r.orientation_rms.is_some());
    print!("{:<20} {:>16}", "method", "held-out RMS (m)");
    if oriented {
        print!(" {:>18}", "held-out rot (rad)");
    }
    for a in axes {
        print!(" {:>18}", format!("Table II MSE {a} (m²)"));
    }
    if oriented {
        print!(" {:>18}", "Table II rot (rad)");
    }
    println!();
    for r in rows {
        print!("{:<20}", r.label);
        match &r.heldout {
            Some(h) => print!(" {:>16.4e}", h.rms_m),
            None => print!(" {:>16}", "n/a"),
        }
        if oriented {
            match r.heldout.as_ref().and_then(|h| h.rot_rms_rad) {
                Some(v) => print!(" {v:>18.4e}"),
                None => print!(" {:>18}", "n/a"),
            }
        }
        r.mse.iter().for_each(|v| print!(" {v:>18.4e}"));
        if let Some(o) = r.orientation_rms {
            print!(" {o:>18.4e}");
        }
        println!();
    }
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
    for a in 0..n_axes {
        fig.panels.push(reproduction_panel(learned, a)?);
    }
    for a in 0..n_axes {
        fig.panels.push(forcing_panel(learned, a));
    }
    Ok(fig.save(path)?)
}

/// The colour of the demonstrations and the data.
const GREY: usize = 7;

fn label(l: &Learning) -> String {
    format!("{}({})", l.model.method, l.model.components)
}

/// Fig. 9 for axis `a`: the normalized demonstrations and each model's reproduction.
fn reproduction_panel(learned: &[&Learning], a: usize) -> anyhow::Result<Panel> {
    let first = learned[0];
    let dt = first.normalized[0].dt_s;
    let name = &first.model.axes[a].name;
    let mut p = Panel::new(
        &format!("{name}: demonstrations and reproductions"),
        "normalized time (s)",
        &format!("{name} (m)"),
    );
    let timed = |xs: &[f64]| -> Vec<(f64, f64)> {
        xs.iter()
            .enumerate()
            .map(|(k, x)| (k as f64 * dt, *x))
            .collect()
    };
    for (i, d) in first.normalized.iter().enumerate() {
        let s = p.line(
            if i == 0 { "demonstrations" } else { "" },
            timed(&d.positions[a]),
            GREY,
        );
        s.opacity = 0.35;
        s.width = 1.0;
    }
    for (j, l) in learned.iter().enumerate() {
        let n = l.normalized[0].positions[a].len();
        let rep = l.model.reproduce(dt, dt * (n - 1) as f64)?;
        p.line(&label(l), timed(&rep[a]), j).width = 2.0;
    }
    Ok(p)
}

/// Fig. 3/5 for axis `a`: the pooled (s, f*) data, each mixture component's axis and each
/// model's regressed curve.
fn forcing_panel(learned: &[&Learning], a: usize) -> Panel {
    let first = learned[0];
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
        GREY,
    );
    s.opacity = 0.4;
    s.width = 1.2;
    for (j, l) in learned.iter().enumerate() {
        let f = &l.fits[a];
        let axes_label = format!("{} axes", label(l));
        for (i, pts) in component_axes(&f.mixture).into_iter().enumerate() {
            p.dashed(if i == 0 { &axes_label } else { "" }, pts, j);
        }
        let curve = f
            .curve_s
            .iter()
            .zip(&f.curve_f)
            .map(|(s, v)| (*s, *v))
            .collect();
        p.line(&format!("{} regression", label(l)), curve, j).width = 2.0;
    }
    p
}

/// Each mixture component's axis in the (s, f*) plane: a GMM component's regression line over
/// ±2 standard deviations in s, an FGMM component's curved principal axis.
fn component_axes(mixture: &Mixture) -> Vec<Vec<(f64, f64)>> {
    match mixture {
        Mixture::Gmm(g) => g
            .components
            .iter()
            .zip(g.axes())
            .map(|(c, (ar, br))| {
                let sd = 2.0 * c.cov[(0, 0)].sqrt();
                (0..=20)
                    .map(|k| c.mean[0] - sd + 2.0 * sd * k as f64 / 20.0)
                    .map(|s| (s, ar * s + br))
                    .collect()
            })
            .collect(),
        Mixture::Fgmm(g) => (0..g.components.len())
            .map(|i| g.axis_curve(i, 60).iter().map(|q| (q[0], q[1])).collect())
            .collect(),
        Mixture::None => Vec::new(),
    }
}
