//! `lfdctl model`: inspect the robot model of any joint count `N` — joint table and merged
//! masses (`info`), and the rigid-body terms of eq. 22 at a given state (`dynamics`).

use std::fmt::Write as _;
use std::io::Write as _;

use anyhow::Context;
use lfd_config::{Config, for_joint_count};
use lfd_model::RobotSection;
use lfd_model::nalgebra::{DMatrix, SVector};
use lfd_model::{ArmModel, JointKind};
use serde_json::{Value, json};

use crate::arm::{UsageError, unsupported_joint_count};

/// `lfdctl model …` arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// What to show.
    #[command(subcommand)]
    pub command: ModelCommand,
}

/// Subcommands of `lfdctl model`.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum ModelCommand {
    /// Joints (limits, effort and velocity limits, damping, friction), merged body masses,
    /// total moving mass and end frame.
    Info {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Rigid-body terms at (q, v, a), without damping or friction: M, G, C·v,
    /// τ = M a + C v + G, the end-frame pose (4×4 in the URDF root frame) and the geometric
    /// Jacobian (6×n, linear rows first, in root-frame axes at the end frame's origin:
    /// LOCAL_WORLD_ALIGNED).
    Dynamics {
        /// Joint positions (rad), comma-separated in joint order, one per joint of the arm.
        #[arg(long, allow_hyphen_values = true, value_name = "Q")]
        q: String,
        /// Joint velocities (rad/s), comma-separated; zero if omitted.
        #[arg(long, allow_hyphen_values = true, value_name = "V")]
        v: Option<String>,
        /// Joint accelerations (rad/s²), comma-separated; zero if omitted.
        #[arg(long, allow_hyphen_values = true, value_name = "A")]
        a: Option<String>,
        /// Print JSON with keys M, G, Cv, tau, fk, jacobian.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `lfdctl model` on the arm of `config`, whatever its joint count.
pub fn run(args: &ModelArgs, config: &Config) -> anyhow::Result<()> {
    let n = config.robot.joint_count();
    for_joint_count!(n, run_on(args, config), unsupported_joint_count(n))
}

fn run_on<const N: usize>(args: &ModelArgs, config: &Config) -> anyhow::Result<()> {
    let model = config.robot.load_model::<N>(&config.source)?;
    show(args, &model)
}

/// Prints what `args` asks for about `model`.
fn show<const N: usize>(args: &ModelArgs, model: &ArmModel<N>) -> anyhow::Result<()> {
    let text = match &args.command {
        ModelCommand::Info { json } => {
            if *json {
                to_json(&info_json(model))?
            } else {
                info_text(model)
            }
        }
        ModelCommand::Dynamics { q, v, a, json } => {
            let names = joint_names(model);
            let q = parse_joint_vector("--q", Some(q), &names)?;
            let v = parse_joint_vector("--v", v.as_deref(), &names)?;
            let a = parse_joint_vector("--a", a.as_deref(), &names)?;
            let terms = DynamicsTerms::compute(model, &q, &v, &a);
            if *json {
                to_json(&terms.to_json())?
            } else {
                terms.to_text(&names)
            }
        }
    };
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}") {
        // A closed pipe (`lfdctl model info | head`) is the reader's choice, not a failure.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other.context("writing to stdout"),
    }
}

fn to_json(value: &Value) -> anyhow::Result<String> {
    serde_json::to_string_pretty(value).context("serialising the model output as JSON")
}

fn joint_names<const N: usize>(model: &ArmModel<N>) -> Vec<String> {
    model.joints().iter().map(|j| j.name.clone()).collect()
}

/// Parses `N` comma-separated finite numbers given to `flag`, one per joint named in `names`;
/// `None` means all zeros. Errors are [`UsageError`]s naming the flag, the count or the value.
fn parse_joint_vector<const N: usize>(
    flag: &str,
    text: Option<&str>,
    names: &[String],
) -> anyhow::Result<SVector<f64, N>> {
    let Some(text) = text else {
        return Ok(SVector::zeros());
    };
    let usage = |m: String| anyhow::Error::new(UsageError(m));
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(usage(format!(
            "{flag} expects {N} comma-separated values, one per joint of this {N}-joint arm in \
             order ({}), got {}: '{text}'",
            names.join(","),
            parts.len()
        )));
    }
    let mut out = SVector::<f64, N>::zeros();
    for (i, part) in parts.iter().enumerate() {
        let what = format!("{flag}: value {} ('{part}', joint {})", i + 1, names[i]);
        let value: f64 = part
            .parse()
            .map_err(|_| usage(format!("{what} is not a number")))?;
        if !value.is_finite() {
            return Err(usage(format!("{what} must be finite")));
        }
        out[i] = value;
    }
    Ok(out)
}

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Continuous => "continuous",
        JointKind::Prismatic => "prismatic",
    }
}

fn info_json<const N: usize>(model: &ArmModel<N>) -> Value {
    let joints: Vec<Value> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| {
            json!({
                "name": j.name,
                "kind": kind_name(j.kind),
                // Continuous joints have infinite limits, which JSON writes as null.
                "lower_rad": j.lower_rad,
                "upper_rad": j.upper_rad,
                "effort_nm": j.effort_nm,
                "velocity_rad_s": j.velocity_rad_s,
                "damping_nms_per_rad": j.damping_nms_per_rad,
                "friction_nm": j.friction_nm,
                "axis": [j.axis.x, j.axis.y, j.axis.z],
                "body_mass_kg": model.body_mass_kg(i),
                "body_links": model.body_links(i),
            })
        })
        .collect();
    json!({
        "source": model.source_name(),
        "root_frame": model.root_frame(),
        "end_frame": model.end_frame(),
        "gravity_mps2": model.gravity_mps2().as_slice(),
        "total_moving_mass_kg": model.total_moving_mass_kg(),
        "joint_count": N,
        "joints": joints,
    })
}

fn info_text<const N: usize>(model: &ArmModel<N>) -> String {
    let mut s = String::new();
    let g = model.gravity_mps2();
    // Writing into a String cannot fail.
    let _ = writeln!(s, "model: {}", model.source_name());
    let _ = writeln!(
        s,
        "chain: {} -> {} ({} joints), gravity ({}, {}, {}) m/s²",
        model.root_frame(),
        model.end_frame(),
        N,
        g.x,
        g.y,
        g.z
    );
    // Joint names differ in length between robots (left_s0, shoulder_lift_joint).
    let w = model
        .joints()
        .iter()
        .map(|j| j.name.len())
        .fold(10, usize::max);
    let _ = writeln!(
        s,
        "{:<w$} {:<10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}",
        "joint", "kind", "lower", "upper", "effort", "velocity", "damping", "friction", "body"
    );
    let _ = writeln!(
        s,
        "{:<w$} {:<10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}",
        "", "", "rad", "rad", "N·m", "rad/s", "N·m·s/rad", "N·m", "kg"
    );
    for (i, j) in model.joints().iter().enumerate() {
        let _ = writeln!(
            s,
            "{:<w$} {:<10} {:>9.4} {:>9.4} {:>9.2} {:>9.3} {:>10.3} {:>9.3} {:>9.5}",
            j.name,
            kind_name(j.kind),
            j.lower_rad,
            j.upper_rad,
            j.effort_nm,
            j.velocity_rad_s,
            j.damping_nms_per_rad,
            j.friction_nm,
            model.body_mass_kg(i)
        );
    }
    let _ = write!(
        s,
        "total moving mass: {:.5} kg",
        model.total_moving_mass_kg()
    );
    s
}

/// Rigid-body terms of one `model dynamics` call on an `N`-joint arm.
struct DynamicsTerms<const N: usize> {
    q: SVector<f64, N>,
    v: SVector<f64, N>,
    a: SVector<f64, N>,
    m: DMatrix<f64>,
    g: SVector<f64, N>,
    cv: SVector<f64, N>,
    tau: SVector<f64, N>,
    fk: DMatrix<f64>,
    jacobian: DMatrix<f64>,
}

impl<const N: usize> DynamicsTerms<N> {
    fn compute(
        model: &ArmModel<N>,
        q: &SVector<f64, N>,
        v: &SVector<f64, N>,
        a: &SVector<f64, N>,
    ) -> Self {
        let m = model.mass_matrix(q);
        let g = model.gravity(q);
        let cv = model.coriolis_torque(q, v);
        let (pose, jac) = model.fk_jacobian(q);
        Self {
            q: *q,
            v: *v,
            a: *a,
            tau: m * a + cv + g,
            m: DMatrix::from_column_slice(N, N, m.as_slice()),
            g,
            cv,
            fk: DMatrix::from_column_slice(4, 4, pose.to_homogeneous().as_slice()),
            // Rows: linear then angular velocity, both in root-frame axes, of the end frame's
            // origin (Pinocchio's LOCAL_WORLD_ALIGNED).
            jacobian: DMatrix::from_column_slice(6, N, jac.as_slice()),
        }
    }

    fn to_json(&self) -> Value {
        json!({
            "joint_count": N,
            "q": self.q.as_slice(),
            "v": self.v.as_slice(),
            "a": self.a.as_slice(),
            "M": rows(&self.m),
            "G": self.g.as_slice(),
            "Cv": self.cv.as_slice(),
            "tau": self.tau.as_slice(),
            "fk": rows(&self.fk),
            "jacobian": rows(&self.jacobian),
        })
    }

    fn to_text(&self, names: &[String]) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "rigid-body terms (no damping or friction), joints {}",
            names.join(", ")
        );
        for (label, vec) in [
            ("q (rad)", &self.q),
            ("v (rad/s)", &self.v),
            ("a (rad/s²)", &self.a),
            ("G (N·m)", &self.g),
            ("C v (N·m)", &self.cv),
            ("tau = M a + C v + G (N·m)", &self.tau),
        ] {
            let _ = writeln!(s, "{label}:\n  {}", fmt_row(vec.iter()));
        }
        for (label, mat) in [
            ("M (kg·m²)", &self.m),
            ("fk: end-frame pose in the root frame", &self.fk),
            ("jacobian (rows vx vy vz wx wy wz)", &self.jacobian),
        ] {
            let _ = writeln!(s, "{label}:");
            for r in 0..mat.nrows() {
                let _ = writeln!(s, "  {}", fmt_row(mat.row(r).iter()));
            }
        }
        s.trim_end().to_string()
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

fn fmt_row<'a>(values: impl Iterator<Item = &'a f64>) -> String {
    values
        .map(|v| format!("{v:>12.6}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        model: ModelArgs,
    }

    fn model() -> ArmModel<7> {
        let config = Config::load_for(None, Some("baxter-left")).unwrap();
        config.robot.load_model(&config.source).unwrap()
    }

    fn names() -> Vec<String> {
        ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
            .iter()
            .map(|n| format!("left_{n}"))
            .collect()
    }

    #[test]
    fn parses_joint_vectors_and_names_the_flag_on_errors() {
        let v =
            parse_joint_vector::<7>("--q", Some("0.3, -0.5,0.2,1,-0.4,0.8,0.1"), &names()).unwrap();
        assert_eq!(v[1], -0.5);
        assert_eq!(
            parse_joint_vector::<7>("--v", None, &names()).unwrap(),
            SVector::<f64, 7>::zeros()
        );
        let err = parse_joint_vector::<7>("--v", Some("1,2,3"), &names()).unwrap_err();
        assert!(err.downcast_ref::<UsageError>().is_some());
        let err = err.to_string();
        assert!(
            err.contains("--v") && err.contains("expects 7") && err.contains("got 3"),
            "{err}"
        );
        let err = parse_joint_vector::<7>("--a", Some("0,0,x,0,0,0,0"), &names())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("--a") && err.contains("left_e0") && err.contains("'x'"),
            "{err}"
        );
        assert!(parse_joint_vector::<7>("--q", Some("0,0,0,0,0,0,inf"), &names()).is_err());
    }

    #[test]
    fn clap_accepts_negative_values_and_the_json_has_the_documented_shape() {
        let cli = Cli::try_parse_from(["model", "dynamics", "--q", "-0.1,0,0,0,0,0,0", "--json"])
            .unwrap();
        let ModelCommand::Dynamics { q, v, a, json } = &cli.model.command else {
            panic!("expected dynamics");
        };
        assert!(*json && v.is_none() && a.is_none());
        let m = model();
        let qv = parse_joint_vector::<7>("--q", Some(q), &names()).unwrap();
        let vv = SVector::<f64, 7>::from_element(0.1);
        let av = SVector::<f64, 7>::from_element(0.2);
        let out = DynamicsTerms::compute(&m, &qv, &vv, &av).to_json();
        assert_eq!(out["M"].as_array().unwrap().len(), 7);
        assert_eq!(out["M"][0].as_array().unwrap().len(), 7);
        assert_eq!(out["fk"].as_array().unwrap().len(), 4);
        assert_eq!(out["jacobian"].as_array().unwrap().len(), 6);
        assert_eq!(out["jacobian"][5].as_array().unwrap().len(), 7);
        let tau = m.rnea(&qv, &vv, &av);
        for i in 0..7 {
            assert!((out["tau"][i].as_f64().unwrap() - tau[i]).abs() < 1e-9);
        }
        assert_eq!(out["fk"][3][3].as_f64(), Some(1.0));
        let info = info_json(&m);
        assert_eq!(info["joints"][1]["name"], "left_s1");
        assert_eq!(info["end_frame"], "left_gripper");
        assert!(info_text(&m).contains("left_w2"));
    }

    /// The Jacobian's linear rows are the end frame's origin velocity in root axes: a finite
    /// difference of the fk translation, on a 6-joint arm.
    #[test]
    fn jacobian_linear_rows_are_the_fk_derivative_on_ur5() {
        let config = Config::load_for(None, Some("ur5")).unwrap();
        let m = config.robot.load_model::<6>(&config.source).unwrap();
        let q = SVector::<f64, 6>::from_column_slice(&[0.1, -1.2, 1.3, -1.4, -1.5, 0.2]);
        let zero = SVector::zeros();
        let out = DynamicsTerms::compute(&m, &q, &zero, &zero);
        assert_eq!((out.jacobian.nrows(), out.jacobian.ncols()), (6, 6));
        let h = 1e-6;
        for j in 0..6 {
            let mut dq = zero;
            dq[j] = h;
            let d = (m.fk(&(q + dq)).translation.vector - m.fk(&(q - dq)).translation.vector)
                / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (out.jacobian[(r, j)] - d[r]).abs() < 1e-6,
                    "row {r} col {j}"
                );
            }
        }
        assert!(info_text(&m).contains("shoulder_lift_joint"));
    }
}
