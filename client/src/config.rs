//! `[client]`: what lfd-client streams and where it may go — the workspace, the task
//! orientation, the placement of the shipped demonstrations, the obstacles — read from its
//! section of the configuration ([`ClientSection`] on `lfd_config::Config`). lfdctl's demo,
//! learning and rollout read it too, so they learn and move as the client does.

use std::path::PathBuf;

use lfd_config::{Config, ConfigError, Section};
use serde::Deserialize;

/// The `[client]` section of a configuration.
pub trait ClientSection {
    /// `[client]` validated: errors name `client.<key>` and the layer that set it.
    fn client(&self) -> Result<ClientConfig, ConfigError>;
}

impl ClientSection for Config {
    fn client(&self) -> Result<ClientConfig, ConfigError> {
        let s = self.section("client");
        validate(&s, s.read()?)
    }
}

/// `[client]`, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ClientConfig {
    /// Learned model file; `None`: the default learning from the shipped demonstrations at start.
    pub model: Option<PathBuf>,
    /// How many ticks ahead setpoints are streamed.
    pub lead_ticks: u32,
    /// Motion duration scale τ_s (eq. 1–2) overriding the learned model's own (the
    /// demonstrations' mean duration); `None`: the model's.
    pub tau_s: Option<f64>,
    /// Fixed gripper orientation (the paper keeps [−π, 0, 0]).
    pub orientation_rpy_rad: [f64; 3],
    /// End-frame distance to the goal counted as arrival.
    pub arrival_tolerance_m: f64,
    /// End-frame angle to the goal orientation counted as arrival.
    pub arrival_tolerance_rad: f64,
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_min_m: [f64; 3],
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_max_m: [f64; 3],
    /// Where the shipped demonstrations are placed for this robot.
    pub demonstrations: DemonstrationPlacement,
    /// Most obstacles the client holds at once (`lfdctl obstacle add` beyond it is refused).
    pub max_obstacles: usize,
    /// Obstacles present from the start (`[[client.obstacles]]`).
    pub obstacles: Vec<ObstacleConfig>,
}

/// One `[[client.obstacles]]` entry: a sphere the motion keeps out of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleConfig {
    /// Identifier (`lfdctl obstacle move|remove ID`), unique.
    pub id: u32,
    /// Centre in the URDF root frame, m.
    pub centre_m: [f64; 3],
    /// Radius, m, in (0, 2].
    pub radius_m: f64,
}

/// `[client.demonstrations]`: which shipped set, and where it goes. A demonstrated position p is
/// used as `to_m + scale ⊙ (p − from_m)` — the shipped pick-and-place demonstrations, recorded
/// in Baxter's base frame, moved (and mirrored by a negative scale) to where another arm can do
/// them. A demonstrated orientation q is used as M(q ∗ q̄_from) ∗ q_task: its rotation away from
/// the demonstrations' task orientation q_from (`from_rpy_rad`, Baxter's gripper down), mirrored
/// like the positions (M), applied to this robot's task orientation `client.orientation_rpy_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationPlacement {
    /// Use the set with orientation (`config/demos/pick-and-place-oriented`).
    pub oriented: bool,
    /// Per-axis scale (negative mirrors).
    pub scale: [f64; 3],
    /// A point in the demonstrations' frame, m.
    pub from_m: [f64; 3],
    /// Where that point goes in this robot's URDF root frame, m.
    pub to_m: [f64; 3],
    /// The task orientation the demonstrations were recorded with (roll, pitch, yaw).
    pub from_rpy_rad: [f64; 3],
}

impl DemonstrationPlacement {
    /// Leaves every position where it is; the position-only set.
    pub const IDENTITY: Self = Self {
        oriented: false,
        scale: [1.0; 3],
        from_m: [0.0; 3],
        to_m: [0.0; 3],
        from_rpy_rad: [-std::f64::consts::PI, 0.0, 0.0],
    };

    /// Whether positions are left exactly as recorded (scale 1, from = to).
    pub fn moves_nothing(&self) -> bool {
        self.scale == [1.0; 3] && self.from_m == self.to_m
    }

    /// Where the demonstrated position `p_m` goes.
    pub fn place(&self, p_m: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.to_m[i] + self.scale[i] * (p_m[i] - self.from_m[i]))
    }

    /// Where the demonstrated orientation `q` goes for a robot whose task orientation is
    /// `task_rpy_rad` (see the type's doc).
    pub fn place_orientation(
        &self,
        q: &nalgebra::UnitQuaternion<f64>,
        task_rpy_rad: [f64; 3],
    ) -> nalgebra::UnitQuaternion<f64> {
        use nalgebra::{Quaternion, UnitQuaternion};
        let rpy = |[r, p, y]: [f64; 3]| UnitQuaternion::from_euler_angles(r, p, y);
        let delta = q * rpy(self.from_rpy_rad).inverse();
        // Reflecting a rotation by S = diag(±1) maps its axis v to det(S)·S·v, angle kept.
        let s = self.scale.map(f64::signum);
        let det = s[0] * s[1] * s[2];
        let v = delta.imag();
        let mirrored = UnitQuaternion::new_unchecked(Quaternion::new(
            delta.w,
            det * s[0] * v.x,
            det * s[1] * v.y,
            det * s[2] * v.z,
        ));
        mirrored * rpy(task_rpy_rad)
    }

    /// The shipped set this placement uses (file name, CSV text).
    pub fn shipped_texts(&self) -> &'static [(&'static str, &'static str)] {
        if self.oriented {
            &lfd_config::SHIPPED_ORIENTED_DEMOS
        } else {
            &lfd_config::SHIPPED_DEMOS
        }
    }

    /// The repository folder of [`DemonstrationPlacement::shipped_texts`] (for messages).
    pub fn shipped_dir(&self) -> &'static str {
        if self.oriented {
            "config/demos/pick-and-place-oriented"
        } else {
            "config/demos/pick-and-place"
        }
    }
}

/// `[client.demonstrations]`: where the shipped demonstrations are placed for this robot.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDemonstrations {
    oriented: Option<bool>,
    scale: Option<[f64; 3]>,
    from_m: Option<[f64; 3]>,
    to_m: Option<[f64; 3]>,
    from_rpy_rad: Option<[f64; 3]>,
}

/// One `[[client.obstacles]]` entry as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    id: u32,
    centre_m: [f64; 3],
    radius_m: f64,
}

/// `[client]` as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClient {
    model: Option<String>,
    lead_ticks: Option<u32>,
    tau_s: Option<f64>,
    orientation_rpy_rad: Option<[f64; 3]>,
    arrival_tolerance_m: Option<f64>,
    arrival_tolerance_rad: Option<f64>,
    workspace_min_m: Option<[f64; 3]>,
    workspace_max_m: Option<[f64; 3]>,
    demonstrations: Option<RawDemonstrations>,
    max_obstacles: Option<u32>,
    obstacles: Option<Vec<RawObstacle>>,
}

/// The workspace box: finite corners within ±5 m, each minimum below its maximum.
fn workspace(s: &Section<'_>, c: &RawClient) -> Result<([f64; 3], [f64; 3]), ConfigError> {
    let min = s.xyz(
        "client.workspace_min_m",
        s.required("client.workspace_min_m", c.workspace_min_m)?,
        5.0,
    )?;
    let max = s.xyz(
        "client.workspace_max_m",
        s.required("client.workspace_max_m", c.workspace_max_m)?,
        5.0,
    )?;
    if let Some(i) = (0..3).find(|&i| min[i] >= max[i]) {
        return Err(s.invalid(
            &format!("client.workspace_max_m[{i}]"),
            max[i],
            format!("greater than client.workspace_min_m[{i}] = {}", min[i]),
        ));
    }
    Ok((min, max))
}

/// `[client.demonstrations]`: finite vectors, no scale so small it collapses an axis.
fn placement(s: &Section<'_>, d: RawDemonstrations) -> Result<DemonstrationPlacement, ConfigError> {
    let v = |key: &str, v: Option<[f64; 3]>, bound: f64| s.xyz(key, s.required(key, v)?, bound);
    let p = DemonstrationPlacement {
        oriented: s.required("client.demonstrations.oriented", d.oriented)?,
        scale: v("client.demonstrations.scale", d.scale, 10.0)?,
        from_m: v("client.demonstrations.from_m", d.from_m, 5.0)?,
        to_m: v("client.demonstrations.to_m", d.to_m, 5.0)?,
        from_rpy_rad: v("client.demonstrations.from_rpy_rad", d.from_rpy_rad, 7.0)?,
    };
    if let Some(i) = p.scale.iter().position(|x| x.abs() < 1e-3) {
        return Err(s.invalid(
            &format!("client.demonstrations.scale[{i}]"),
            p.scale[i],
            "a scale of magnitude in [0.001, 10] (negative mirrors)",
        ));
    }
    Ok(p)
}

fn validate(s: &Section<'_>, c: RawClient) -> Result<ClientConfig, ConfigError> {
    let (workspace_min_m, workspace_max_m) = workspace(s, &c)?;
    let max_obstacles = s.int_in(
        "client.max_obstacles",
        c.max_obstacles,
        1..=256,
        "an integer in [1, 256]",
    )? as usize;
    let tolerance =
        |key: &str, v: Option<f64>, hi: f64| s.finite_in(key, s.required(key, v)?, 1e-5, hi);
    Ok(ClientConfig {
        workspace_min_m,
        workspace_max_m,
        demonstrations: placement(s, c.demonstrations.unwrap_or_default())?,
        model: c.model.as_deref().map(|p| s.path("client.model", p)),
        lead_ticks: s.int_in(
            "client.lead_ticks",
            c.lead_ticks,
            1..=1000,
            "an integer in [1, 1000]",
        )?,
        tau_s: c
            .tau_s
            .map(|t| s.finite_in("client.tau_s", t, 0.05, 100.0))
            .transpose()?,
        orientation_rpy_rad: s.xyz(
            "client.orientation_rpy_rad",
            s.required("client.orientation_rpy_rad", c.orientation_rpy_rad)?,
            7.0,
        )?,
        arrival_tolerance_m: tolerance("client.arrival_tolerance_m", c.arrival_tolerance_m, 0.1)?,
        arrival_tolerance_rad: tolerance(
            "client.arrival_tolerance_rad",
            c.arrival_tolerance_rad,
            0.5,
        )?,
        max_obstacles,
        obstacles: obstacles(s, c.obstacles, max_obstacles)?,
    })
}

/// `[[client.obstacles]]`: finite centres inside ±5 m, radii in (0, 2] m, unique ids, at
/// most `max_obstacles`.
fn obstacles(
    s: &Section<'_>,
    raw: Option<Vec<RawObstacle>>,
    max_obstacles: usize,
) -> Result<Vec<ObstacleConfig>, ConfigError> {
    let raw = raw.unwrap_or_default();
    if raw.len() > max_obstacles {
        return Err(s.invalid(
            "client.obstacles",
            raw.len(),
            format!("at most client.max_obstacles = {max_obstacles} entries"),
        ));
    }
    let mut out: Vec<ObstacleConfig> = Vec::with_capacity(raw.len());
    for (k, o) in raw.into_iter().enumerate() {
        let key = format!("client.obstacles[{k}]");
        let centre_m = s.xyz(&format!("{key}.centre_m"), o.centre_m, 5.0)?;
        if !(o.radius_m.is_finite() && o.radius_m > 0.0 && o.radius_m <= 2.0) {
            return Err(s.invalid(&format!("{key}.radius_m"), o.radius_m, "in (0, 2] m"));
        }
        if out.iter().any(|p| p.id == o.id) {
            return Err(s.invalid(&format!("{key}.id"), o.id, "an id no other obstacle has"));
        }
        out.push(ObstacleConfig {
            id: o.id,
            centre_m,
            radius_m: o.radius_m,
        });
    }
    Ok(out)
}
