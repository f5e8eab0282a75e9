//! Learning one DMP per axis from several demonstrations (section II-B–D) and the reproduction
//! error of Table II.
//!
//! Pipeline per axis: every demonstration is normalized to 1 s and resampled (dt 0.01 by
//! default); its f*(s) is computed by eq. 6 from its own start and goal; the (s, f*) points of all
//! demonstrations are pooled and fitted by a mixture (GMM or FGMM); the regressed curve, sampled
//! at the phases of the time grid, is turned into DMP weights by least squares (eq. 3). `Lsm`
//! skips the mixture and fits the mean f* directly.
//!
//! Orientation (demonstrations with `qw,qx,qy,qz` columns): the orientation DMP of
//! [`crate::orientation`] has one forcing component per rotation-vector component; each
//! demonstration's targets come from [`orientation_forcing_targets`] (its own start and goal),
//! and each component is pooled and fitted exactly like a position axis (same method, components,
//! seed and selection). Start and goal are the intrinsic means ([`mean_quaternion`]) of the
//! demonstrations' starts and goals. Without orientation columns the model has none and the
//! caller keeps its constant task orientation.

use std::fmt;
use std::str::FromStr;

use nalgebra::UnitQuaternion;

use crate::demo::{Demo, NormalizedDemo, check_same_axes};
use crate::dmp::{Dmp, DmpParams, ForcingTargets, fit_weights, forcing_targets};
use crate::error::MotionError;
use crate::fgmm::{Fgmm, FgmmOptions, FgmmSelection};
use crate::gmm::Gmm;
use crate::mixture::{EmOptions, Point};
use crate::orientation::{OrientationDmp, orientation_forcing_targets};
use crate::quaternion::{angular_distance_rad, mean_quaternion, quaternion_from_wxyz};

/// Names of the orientation forcing components in [`AxisFit::name`]: the x, y, z components of
/// the rotation vector 2 log(g ∗ q̄) (rad).
pub const ORIENTATION_COMPONENTS: [&str; 3] = ["rot_x", "rot_y", "rot_z"];

/// How the demonstrations' f* are fused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Least squares on the mean f* (no mixture).
    Lsm,
    /// GMM + GMR (eq. 7–12).
    Gmm,
    /// FGMM + FGMM regression (eq. 13–21).
    Fgmm,
}

impl Method {
    /// Lower-case name as used on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Lsm => "lsm",
            Method::Gmm => "gmm",
            Method::Fgmm => "fgmm",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = MotionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "lsm" => Ok(Method::Lsm),
            "gmm" => Ok(Method::Gmm),
            "fgmm" => Ok(Method::Fgmm),
            _ => Err(MotionError::Demos(format!(
                "unknown method `{s}`: expected lsm, gmm or fgmm"
            ))),
        }
    }
}

/// Options of [`learn`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearnOptions {
    /// Fusion method.
    pub method: Method,
    /// Mixture components n_g (ignored by `Lsm`).
    pub components: usize,
    /// Seed of the mixture initializations.
    pub seed: u64,
    /// Resampling step of the normalized (1 s) demonstrations.
    pub dt_s: f64,
    /// DMP constants.
    pub dmp: DmpParams,
    /// GMM restarts.
    pub gmm_restarts: usize,
    /// FGMM restarts.
    pub fgmm_restarts: usize,
    /// FGMM fuzziness m.
    pub fuzziness: f64,
    /// Which FGMM regression turns the mixture into the f̄*(s) curve.
    pub fgmm_regression: FgmmRegression,
    /// Which objective picks the FGMM among its starts.
    pub fgmm_selection: FgmmSelection,
    /// Whether `Lsm` chooses its formulation by inner held-out error (ignored by the mixtures).
    pub tuning: Tuning,
}

/// What `Method::Lsm` settles before fitting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tuning {
    /// The default: for each resampling step of [`TUNING_DT_S`], the factor λ of eq. 1's
    /// start-goal term ([`DmpParams::start_goal_term`]: 1 the paper's, 0 without it) that
    /// minimizes the held-out squared position error among the demonstrations being learned
    /// from, each held out in turn — a least-squares fit in closed form, because the held-out
    /// reproduction is linear in λ (eq. 6's targets, their least-squares weights and eq. 1's
    /// input all are), clamped to [0, 1]; then the step whose λ has the lowest held-out score
    /// ([`crate::heldout::select`]'s; a tie keeps the earlier). Fewer than
    /// [`MIN_TUNING_DEMOS`] keep the paper's form at the first step. `opts.dt_s` and `dmp.start_goal_term` are
    /// ignored; the candidates' figures are kept in [`LearnedModel::tuning`].
    #[default]
    CrossValidated,
    /// Learn with `dt_s` and `dmp.start_goal_term` as given.
    Fixed,
}

/// The fewest demonstrations [`Tuning::CrossValidated`] tunes with: holding one of two out
/// leaves a model of a single demonstration, whose held-out error says little about a mean's.
pub const MIN_TUNING_DEMOS: usize = 3;

/// The resampling steps [`Tuning::CrossValidated`] chooses among, the usual first. Eq. 6
/// differentiates the linearly interpolated demonstration twice: a grid as coarse as the
/// demonstration's own samples (the shipped real sets have 72–205) differentiates it poorly,
/// a finer one amplifies its noise; which matters more depends on the demonstrations.
pub const TUNING_DT_S: [f64; 2] = [0.01, 0.004];

/// One candidate of [`Tuning::CrossValidated`] and how it generalized among the training
/// demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningCandidate {
    /// The resampling step of the normalized demonstrations.
    pub dt_s: f64,
    /// The fitted factor λ of eq. 1's start-goal term.
    pub start_goal_term: f64,
    /// Its held-out RMS position error among the training demonstrations (m).
    pub heldout_rms_m: f64,
    /// Its held-out RMS angle (rad), with orientation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heldout_rot_rms_rad: Option<f64>,
    /// The score it was chosen by (lowest wins; see [`crate::heldout::select`]).
    pub score: f64,
}

/// The record of a [`Tuning::CrossValidated`] choice (model file format 5).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningChoice {
    /// Index of the chosen candidate (its λ is `dmp.start_goal_term`).
    pub chosen: usize,
    /// Every candidate in the order tried.
    pub candidates: Vec<TuningCandidate>,
}

/// The regression used with `Method::Fgmm`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FgmmRegression {
    /// The paper's eq. 18–21: the components' curved axes weighted by arc-length Gaussians.
    /// A principal axis is not the conditional-mean line: where a component stands steeply over
    /// s (the end of the motion, s → 0) its axis swings far from the data, and the reproduction
    /// with it (measured on the shipped demonstrations: y 34 cm² against GMM(2)'s 2.3).
    Axis,
    /// E[f | s] under the FGMM density by quadrature ([`Fgmm::regress_conditional_mean`]), the
    /// quantity eq. 18–21 approximate; identical to GMR for straight components. The default.
    #[default]
    #[serde(rename = "conditional")]
    ConditionalMean,
}

impl FgmmRegression {
    /// Name as accepted by [`FromStr`] (`axis`, `conditional`).
    pub fn name(self) -> &'static str {
        match self {
            FgmmRegression::Axis => "axis",
            FgmmRegression::ConditionalMean => "conditional",
        }
    }
}

impl FromStr for FgmmRegression {
    type Err = MotionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "axis" => Ok(FgmmRegression::Axis),
            "conditional" => Ok(FgmmRegression::ConditionalMean),
            _ => Err(MotionError::Demos(format!(
                "unknown FGMM regression `{s}`: expected axis or conditional"
            ))),
        }
    }
}

/// Basis functions of the default learning ([`LearnOptions::default`]).
pub const DEFAULT_N_BASIS: usize = 20;

impl Default for LearnOptions {
    /// The learning that generalizes best on the shipped real sets: `Lsm` (the mean f*) with
    /// [`DEFAULT_N_BASIS`] basis functions, lower in held-out error than GMM(2) and FGMM(2)
    /// on almost every set and as close to a demonstrated rotation as movement_primitives'
    /// CartesianDMP (BENCHMARKS.md, "Generalization"). The mixture settings are those the
    /// `Gmm` and `Fgmm` methods use when asked for.
    fn default() -> Self {
        Self {
            method: Method::Lsm,
            components: 2,
            seed: 1,
            dt_s: 0.01,
            dmp: DmpParams {
                n_basis: DEFAULT_N_BASIS,
                ..DmpParams::default()
            },
            gmm_restarts: EmOptions::default().restarts,
            fgmm_restarts: FgmmOptions::default().em.restarts,
            fuzziness: 2.0,
            fgmm_regression: FgmmRegression::ConditionalMean,
            fgmm_selection: FgmmSelection::Conditional,
            tuning: Tuning::CrossValidated,
        }
    }
}

/// The fitted mixture of one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Mixture {
    /// No mixture (`Lsm`).
    None,
    /// GMM.
    Gmm(Gmm),
    /// FGMM.
    Fgmm(Fgmm),
}

/// What one axis' learning produced (kept for plots and diagnostics).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisFit {
    /// Axis name.
    pub name: String,
    /// Pooled (s, f*) data of all demonstrations.
    pub points: Vec<Point>,
    /// The mixture.
    pub mixture: Mixture,
    /// Phases at which the regressed curve was sampled.
    pub curve_s: Vec<f64>,
    /// Regressed f̄*(s) (or the mean f* for `Lsm`).
    pub curve_f: Vec<f64>,
}

/// One axis of a learned model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisModel {
    /// Axis name (`x`, `y`, `z`).
    pub name: String,
    /// Mean start x_0 over the demonstrations (m).
    pub start: f64,
    /// Mean goal x_g over the demonstrations (m).
    pub goal: f64,
    /// DMP weights ω_s.
    pub weights: Vec<f64>,
}

/// The orientation part of a learned model (the orientation DMP of [`crate::orientation`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationModel {
    /// Intrinsic mean of the demonstrations' start orientations, (w, x, y, z).
    pub start_wxyz: [f64; 4],
    /// Intrinsic mean of the demonstrations' goal orientations, (w, x, y, z).
    pub goal_wxyz: [f64; 4],
    /// DMP weights per rotation-vector component x, y, z (rad).
    pub weights: [Vec<f64>; 3],
}

fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

impl OrientationModel {
    /// The mean start orientation (validated unit quaternion).
    pub fn start(&self) -> Result<UnitQuaternion<f64>, MotionError> {
        quaternion_from_wxyz(self.start_wxyz)
    }

    /// The mean goal orientation (validated unit quaternion).
    pub fn goal(&self) -> Result<UnitQuaternion<f64>, MotionError> {
        quaternion_from_wxyz(self.goal_wxyz)
    }
}

/// How long the demonstrations took (model file format 4): the learned DMP runs over the
/// normalized duration, so this is what makes the model replay at the demonstrated pace.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Mean duration of the demonstrations (s).
    pub duration_s: f64,
    /// Standard deviation of their durations (s; 0 for one demonstration).
    pub duration_spread_s: f64,
}

impl Timing {
    /// The mean and standard deviation of the demonstrations' durations.
    pub fn of(demos: &[Demo]) -> Result<Timing, MotionError> {
        if demos.is_empty() {
            return Err(MotionError::Demos("no demonstrations".into()));
        }
        let n = demos.len() as f64;
        let mean = demos.iter().map(Demo::duration_s).sum::<f64>() / n;
        let var = if demos.len() > 1 {
            demos
                .iter()
                .map(|d| (d.duration_s() - mean).powi(2))
                .sum::<f64>()
                / (n - 1.0)
        } else {
            0.0
        };
        Ok(Timing {
            duration_s: mean,
            duration_spread_s: var.sqrt(),
        })
    }
}

/// A learned motion model: what the streamer needs to generate the motion.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedModel {
    /// File format version ([`crate::model_file::FORMAT_VERSION`]).
    pub format_version: u32,
    /// Fusion method.
    pub method: Method,
    /// Mixture components (0 for `Lsm`).
    pub components: usize,
    /// Seed used.
    pub seed: u64,
    /// Source demonstration files.
    pub source_files: Vec<String>,
    /// DMP constants.
    pub dmp: DmpParams,
    /// Per-axis start, goal and weights.
    pub axes: Vec<AxisModel>,
    /// The orientation DMP, when the demonstrations carried orientation (absent in the TOML
    /// otherwise, and in every format-version-2 file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationModel>,
    /// The demonstrations' timing (absent in files before format version 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
    /// How `dmp.start_goal_term` and the resampling were chosen, when they were
    /// ([`Tuning::CrossValidated`] with at least [`MIN_TUNING_DEMOS`] demonstrations; absent in
    /// files before format version 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning: Option<TuningChoice>,
}

impl LearnedModel {
    /// The duration factor τ_s (s) the model runs at unless told otherwise: the demonstrations'
    /// mean duration (the DMP was learned over one normalized τ_s), or `dmp.tau_s` (1 s as
    /// learned) for a file without timing.
    pub fn default_tau_s(&self) -> f64 {
        self.timing
            .map_or(self.dmp.tau_s, |t| t.duration_s * self.dmp.tau_s)
    }

    /// A fresh DMP for axis `i` positioned at the model's start with the model's goal.
    pub fn axis_dmp(&self, i: usize) -> Result<Dmp, MotionError> {
        let a = self.axes.get(i).ok_or(MotionError::InvalidParam {
            field: "axis",
            value: i as f64,
            allowed: "an index below the number of axes",
        })?;
        let mut d = Dmp::new(self.dmp, &a.weights)?;
        d.reset(a.start, a.goal)?;
        Ok(d)
    }

    /// A fresh orientation DMP at the model's mean start orientation with its mean goal, or
    /// `None` when the model has no orientation.
    pub fn orientation_dmp(&self) -> Result<Option<OrientationDmp>, MotionError> {
        let Some(o) = &self.orientation else {
            return Ok(None);
        };
        let mut d = OrientationDmp::new(self.dmp, &o.weights)?;
        d.reset(&o.start()?, &o.goal()?)?;
        Ok(Some(d))
    }

    /// Reproduced orientation from the mean start to the mean goal, sampled every `dt_s` over
    /// `duration_s` (1 ms sub-steps as [`LearnedModel::reproduce`]); `None` without orientation.
    pub fn reproduce_orientation(
        &self,
        dt_s: f64,
        duration_s: f64,
    ) -> Result<Option<Vec<UnitQuaternion<f64>>>, MotionError> {
        let Some(mut d) = self.orientation_dmp()? else {
            return Ok(None);
        };
        sampled(
            &mut d,
            dt_s,
            duration_s,
            |d, h| d.step(h).map(drop),
            |d| d.state().q,
        )
        .map(Some)
    }

    /// Reproduction x̂ per axis from the mean start to the mean goal, sampled every `dt_s` over
    /// `duration_s` (integrated at 1 ms sub-steps, so the result does not depend on `dt_s`).
    pub fn reproduce(&self, dt_s: f64, duration_s: f64) -> Result<Vec<Vec<f64>>, MotionError> {
        (0..self.axes.len())
            .map(|i| {
                sampled(
                    &mut self.axis_dmp(i)?,
                    dt_s,
                    duration_s,
                    |d, h| d.step(h).map(drop),
                    |d| d.state().position,
                )
            })
            .collect()
    }
}

/// `read(dmp)` at the start and then every `dt_s` over `duration_s`, `dmp` advanced by `step`
/// in 1 ms sub-steps (so the samples do not depend on `dt_s`).
pub(crate) fn sampled<D, T>(
    dmp: &mut D,
    dt_s: f64,
    duration_s: f64,
    mut step: impl FnMut(&mut D, f64) -> Result<(), MotionError>,
    read: impl Fn(&D) -> T,
) -> Result<Vec<T>, MotionError> {
    let n = (duration_s / dt_s).round() as usize;
    let sub = ((dt_s / 1e-3).round() as usize).max(1);
    let h = dt_s / sub as f64;
    let mut out = Vec::with_capacity(n + 1);
    out.push(read(dmp));
    for _ in 0..n {
        for _ in 0..sub {
            step(dmp, h)?;
        }
        out.push(read(dmp));
    }
    Ok(out)
}

/// The result of [`learn`].
#[derive(Debug, Clone, PartialEq)]
pub struct Learning {
    /// The model.
    pub model: LearnedModel,
    /// Per-axis fits.
    pub fits: Vec<AxisFit>,
    /// Per orientation component fits ([`ORIENTATION_COMPONENTS`]); empty without orientation.
    pub orientation_fits: Vec<AxisFit>,
    /// The normalized demonstrations used.
    pub normalized: Vec<NormalizedDemo>,
}

impl Learning {
    /// Table II reproduction error per axis (see [`mse`]).
    pub fn mse(&self) -> Result<Vec<f64>, MotionError> {
        mse(&self.model, &self.normalized)
    }

    /// The orientation reproduction error (see [`orientation_rms_rad`]).
    pub fn orientation_rms_rad(&self) -> Result<Option<f64>, MotionError> {
        orientation_rms_rad(&self.model, &self.normalized)
    }
}

/// The orientation analogue of [`mse`]: the RMS over demonstrations and samples of the angle
/// (rad) between each demonstration's orientation and the model's reproduction from the mean
/// start to the mean goal over the normalized duration. `None` when the model has no
/// orientation; an error when it has but a demonstration has none.
pub fn orientation_rms_rad(
    model: &LearnedModel,
    demos: &[NormalizedDemo],
) -> Result<Option<f64>, MotionError> {
    let first = demos
        .first()
        .ok_or_else(|| MotionError::Demos("no demonstrations".into()))?;
    let dt = first.dt_s;
    let n = first.positions.first().map_or(0, Vec::len);
    let Some(rep) = model.reproduce_orientation(dt, dt * (n.saturating_sub(1)) as f64)? else {
        return Ok(None);
    };
    let (mut sum, mut count) = (0.0, 0usize);
    for d in demos {
        let qs = d.orientations.as_ref().ok_or_else(|| {
            MotionError::Demos("the model has orientation but a demonstration has none".into())
        })?;
        for (q, r) in qs.iter().zip(&rep) {
            sum += angular_distance_rad(q, r).powi(2);
            count += 1;
        }
    }
    Ok(Some((sum / count.max(1) as f64).sqrt()))
}

/// Table II: per axis, the mean over demonstrations of the mean over time of (x_i(t) − x̂(t))², x̂
/// the reproduction from the mean start to the mean goal over the normalized duration.
pub fn mse(model: &LearnedModel, demos: &[NormalizedDemo]) -> Result<Vec<f64>, MotionError> {
    let first = demos
        .first()
        .ok_or_else(|| MotionError::Demos("no demonstrations".into()))?;
    let dt = first.dt_s;
    let n = first.positions.first().map_or(0, Vec::len);
    let rep = model.reproduce(dt, dt * (n.saturating_sub(1)) as f64)?;
    Ok((0..model.axes.len())
        .map(|a| {
            demos
                .iter()
                .map(|d| {
                    let x = &d.positions[a];
                    x.iter()
                        .zip(&rep[a])
                        .map(|(xi, r)| (xi - r).powi(2))
                        .sum::<f64>()
                        / x.len() as f64
                })
                .sum::<f64>()
                / demos.len() as f64
        })
        .collect())
}

/// The regressed forcing curve f̄*(s) at the phases `curve_s` from the pooled (s, f*) `points`
/// of several demonstrations' `targets`, and the mixture it came from.
fn fit_forcing(
    points: &[Point],
    targets: &[ForcingTargets],
    curve_s: &[f64],
    opts: &LearnOptions,
) -> Result<(Mixture, Vec<f64>), MotionError> {
    let nd = targets.len() as f64;
    let em = EmOptions {
        components: opts.components,
        seed: opts.seed,
        ..EmOptions::default()
    };
    Ok(match opts.method {
        Method::Lsm => {
            let mean: Vec<f64> = (0..curve_s.len())
                .map(|k| targets.iter().map(|t| t.f[k]).sum::<f64>() / nd)
                .collect();
            (Mixture::None, mean)
        }
        Method::Gmm => {
            let g = Gmm::fit(
                points,
                &EmOptions {
                    restarts: opts.gmm_restarts,
                    ..em
                },
            )?;
            let c = curve_s.iter().map(|s| g.regress(*s)).collect();
            (Mixture::Gmm(g), c)
        }
        Method::Fgmm => {
            let fo = FgmmOptions::default();
            let f = Fgmm::fit(
                points,
                &FgmmOptions {
                    em: EmOptions {
                        restarts: opts.fgmm_restarts,
                        max_iter: fo.em.max_iter,
                        tol: fo.em.tol,
                        ..em
                    },
                    fuzziness: opts.fuzziness,
                    gmm_restarts: opts.gmm_restarts,
                    selection: opts.fgmm_selection,
                    ..fo
                },
            )?;
            let c = match opts.fgmm_regression {
                FgmmRegression::Axis => curve_s.iter().map(|s| f.regress(*s)).collect(),
                FgmmRegression::ConditionalMean => curve_s
                    .iter()
                    .map(|s| f.regress_conditional_mean(*s))
                    .collect(),
            };
            (Mixture::Fgmm(f), c)
        }
    })
}

/// One forcing component (a position axis or an orientation component) of [`learn`]: its f*
/// targets pooled over the demonstrations, the mixture fit, the regressed curve and the DMP
/// weights.
fn fit_component(
    targets: &[ForcingTargets],
    name: &str,
    opts: &LearnOptions,
) -> Result<(Vec<f64>, AxisFit), MotionError> {
    let curve_s = targets[0].s.clone();
    let points: Vec<Point> = targets
        .iter()
        .flat_map(|t| t.s.iter().zip(&t.f).map(|(s, f)| [*s, *f]))
        .collect();
    let (mixture, curve_f) = fit_forcing(&points, targets, &curve_s, opts)?;
    let weights = fit_weights(&opts.dmp, &curve_s, &curve_f)?;
    Ok((
        weights,
        AxisFit {
            name: name.to_owned(),
            points,
            mixture,
            curve_s,
            curve_f,
        },
    ))
}

/// Per component, every demonstration's orientation targets; the mean start and goal (w, x,
/// y, z).
type OrientationTargetSet = ([Vec<ForcingTargets>; 3], [f64; 4], [f64; 4]);

/// The orientation forcing targets of every demonstration split into the three components (as
/// position-axis targets with start and goal 0), and the mean start and goal; `None` when the
/// demonstrations carry no orientation.
fn orientation_targets(
    normalized: &[NormalizedDemo],
    opts: &LearnOptions,
) -> Result<Option<OrientationTargetSet>, MotionError> {
    let mut per_demo = Vec::with_capacity(normalized.len());
    for d in normalized {
        let Some(qs) = &d.orientations else {
            return Ok(None);
        };
        per_demo.push(orientation_forcing_targets(&opts.dmp, qs, d.dt_s)?);
    }
    let start = mean_quaternion(&per_demo.iter().map(|t| t.start).collect::<Vec<_>>())?;
    let goal = mean_quaternion(&per_demo.iter().map(|t| t.goal).collect::<Vec<_>>())?;
    let split = std::array::from_fn(|j| {
        per_demo
            .iter()
            .map(|t| ForcingTargets {
                s: t.s.clone(),
                f: t.f[j].clone(),
                start: 0.0,
                goal: 0.0,
            })
            .collect()
    });
    Ok(Some((split, wxyz(&start), wxyz(&goal))))
}

/// Fits every component on its own thread (the first on this one): they are independent.
fn fit_all(
    jobs: &[(String, Vec<ForcingTargets>)],
    opts: &LearnOptions,
) -> Result<Vec<(Vec<f64>, AxisFit)>, MotionError> {
    let results: Vec<Result<(Vec<f64>, AxisFit), MotionError>> = std::thread::scope(|scope| {
        let others: Vec<_> = jobs[1..]
            .iter()
            .map(|(name, t)| scope.spawn(move || fit_component(t, name, opts)))
            .collect();
        let mut results = vec![fit_component(&jobs[0].1, &jobs[0].0, opts)];
        results.extend(others.into_iter().map(|h| {
            h.join()
                .unwrap_or_else(|_| Err(MotionError::Degenerate("an axis' fit panicked".into())))
        }));
        results
    });
    results.into_iter().collect()
}

/// Learns a model from demonstrations (all with the same axes, all or none with orientation).
pub fn learn(demos: &[Demo], opts: &LearnOptions) -> Result<Learning, MotionError> {
    if opts.method != Method::Lsm || opts.tuning == Tuning::Fixed {
        return learn_fixed(demos, opts);
    }
    opts.dmp.validate()?;
    let with = |start_goal_term, dt_s| LearnOptions {
        dt_s,
        tuning: Tuning::Fixed,
        dmp: DmpParams {
            start_goal_term,
            ..opts.dmp
        },
        ..*opts
    };
    if demos.len() < MIN_TUNING_DEMOS {
        return learn_fixed(demos, &with(1.0, TUNING_DT_S[0]));
    }
    let reach = crate::heldout::reach(demos);
    let mut candidates = Vec::with_capacity(TUNING_DT_S.len());
    for dt_s in TUNING_DT_S {
        let (lambda, rms_m) = fit_start_goal_term(demos, &|l| with(l, dt_s))?;
        // The angle is not linear in λ: held out once more at the fitted λ.
        let (heldout_rms_m, heldout_rot_rms_rad) = if demos[0].orientations.is_some() {
            let h = crate::heldout::heldout(demos, &with(lambda, dt_s))?;
            (h.rms_m, h.rot_rms_rad)
        } else {
            (rms_m, None)
        };
        candidates.push(TuningCandidate {
            dt_s,
            start_goal_term: lambda,
            heldout_rms_m,
            heldout_rot_rms_rad,
            score: crate::heldout::score(heldout_rms_m, heldout_rot_rms_rad, reach),
        });
    }
    // The first of the lowest: a tie keeps the earlier candidate.
    let chosen = (1..candidates.len()).fold(0, |b, i| {
        if candidates[i].score < candidates[b].score {
            i
        } else {
            b
        }
    });
    let c = candidates[chosen];
    let mut l = learn_fixed(demos, &with(c.start_goal_term, c.dt_s))?;
    l.model.tuning = Some(TuningChoice { chosen, candidates });
    Ok(l)
}

/// The λ of [`Tuning::CrossValidated`]: each demonstration k reproduced (as
/// [`crate::heldout::heldout`] does) by the models learned from the others with λ = 0 and
/// λ = 1, x̂(λ) = x̂₀ + λ (x̂₁ − x̂₀) exactly; λ minimizes Σ |x̂(λ) − x_k|² over every k and sample.
/// Returns λ and the held-out RMS position error at it (m; what `heldout` gives, by the same
/// linearity, up to rounding).
fn fit_start_goal_term(
    demos: &[Demo],
    with: &dyn Fn(f64) -> LearnOptions,
) -> Result<(f64, f64), MotionError> {
    let (mut aa, mut ab, mut bb, mut samples) = (0.0, 0.0, 0.0, 0usize);
    for k in 0..demos.len() {
        let rest = crate::heldout::all_but(demos, k);
        let nd = demos[k].normalize(crate::heldout::HELDOUT_DT_S)?;
        let duration = demos[k].duration_s();
        let run = |l: f64| -> Result<_, MotionError> {
            crate::heldout::position_run(&learn_fixed(&rest, &with(l))?.model, &nd, duration)
        };
        for ((x, p0), (_, p1)) in run(0.0)?.iter().zip(&run(1.0)?) {
            for ((xi, a), b) in x.iter().zip(p0).zip(p1) {
                aa += (b - a) * (b - a);
                ab += (a - xi) * (b - a);
                bb += (a - xi) * (a - xi);
            }
        }
        samples += nd.positions.first().map_or(0, Vec::len);
    }
    // No effect of λ at all (every start-goal span equal): keep the paper's form.
    let lambda = if aa > 0.0 {
        (-ab / aa).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let sq = (bb + 2.0 * lambda * ab + lambda * lambda * aa).max(0.0);
    Ok((lambda, (sq / samples.max(1) as f64).sqrt()))
}

/// [`learn`] with the options as given (no tuning).
fn learn_fixed(demos: &[Demo], opts: &LearnOptions) -> Result<Learning, MotionError> {
    opts.dmp.validate()?;
    check_same_axes(demos)?;
    let normalized = demos
        .iter()
        .map(|d| d.normalize(opts.dt_s))
        .collect::<Result<Vec<_>, _>>()?;
    let axes_names = &demos[0].axes;
    let dt = normalized[0].dt_s;
    let mut jobs = Vec::with_capacity(axes_names.len() + 3);
    let mut ends = Vec::with_capacity(axes_names.len());
    for (a, name) in axes_names.iter().enumerate() {
        let targets: Vec<ForcingTargets> = normalized
            .iter()
            .map(|d| forcing_targets(&opts.dmp, &d.positions[a], dt))
            .collect::<Result<_, _>>()?;
        let nd = targets.len() as f64;
        let start = targets.iter().map(|t| t.start).sum::<f64>() / nd;
        let goal = targets.iter().map(|t| t.goal).sum::<f64>() / nd;
        ends.push((start, goal));
        jobs.push((name.clone(), targets));
    }
    let orientation = orientation_targets(&normalized, opts)?;
    let mut ends_wxyz = None;
    if let Some((split, start, goal)) = orientation {
        for (name, t) in ORIENTATION_COMPONENTS.iter().zip(split) {
            jobs.push((name.to_string(), t));
        }
        ends_wxyz = Some((start, goal));
    }
    let mut fitted = fit_all(&jobs, opts)?;
    let orientation_fitted = fitted.split_off(axes_names.len());
    let mut fits = Vec::with_capacity(axes_names.len());
    let mut axes = Vec::with_capacity(axes_names.len());
    for ((weights, fit), (start, goal)) in fitted.into_iter().zip(ends) {
        axes.push(AxisModel {
            name: fit.name.clone(),
            start,
            goal,
            weights,
        });
        fits.push(fit);
    }
    let (orientation_weights, orientation_fits): (Vec<Vec<f64>>, Vec<AxisFit>) =
        orientation_fitted.into_iter().unzip();
    let orientation = ends_wxyz.map(|(start_wxyz, goal_wxyz)| {
        let mut w = orientation_weights.into_iter();
        OrientationModel {
            start_wxyz,
            goal_wxyz,
            weights: std::array::from_fn(|_| w.next().unwrap_or_default()),
        }
    });
    let model = LearnedModel {
        format_version: crate::model_file::FORMAT_VERSION,
        method: opts.method,
        components: if opts.method == Method::Lsm {
            0
        } else {
            opts.components
        },
        seed: opts.seed,
        source_files: demos.iter().map(|d| d.source.clone()).collect(),
        dmp: opts.dmp,
        axes,
        orientation,
        timing: Some(Timing::of(demos)?),
        tuning: None,
    };
    Ok(Learning {
        model,
        fits,
        orientation_fits,
        normalized,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::synth_demos;

    fn demo(name: &str, f: impl Fn(f64) -> f64) -> Demo {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.02).collect();
        let x = t.iter().map(|&t| f(t / 3.98)).collect();
        Demo {
            source: name.into(),
            axes: vec!["x".into()],
            t_s: t,
            positions: vec![x],
            orientations: None,
        }
    }

    fn all_methods(demos: &[Demo]) -> Vec<Result<Learning, MotionError>> {
        [(Method::Lsm, 1), (Method::Gmm, 2), (Method::Fgmm, 2)]
            .iter()
            .map(|&(m, k)| {
                learn(
                    demos,
                    &LearnOptions {
                        method: m,
                        components: k,
                        ..Default::default()
                    },
                )
            })
            .collect()
    }

    #[test]
    fn degenerate_demonstration_sets() {
        let smooth = |u: f64| 0.1 + 0.2 * (u * u * (3.0 - 2.0 * u));
        // One demonstration, and identical demonstrations: sound models reproducing it closely.
        for demos in [
            vec![demo("a", smooth)],
            vec![demo("a", smooth), demo("b", smooth), demo("c", smooth)],
        ] {
            for l in all_methods(&demos) {
                let l = l.unwrap();
                let e = l.mse().unwrap();
                assert!(e[0] < 1e-4, "{}: {e:?}", l.model.method);
                assert!(
                    (l.model.axes[0].start - 0.1).abs() < 1e-12
                        && (l.model.axes[0].goal - 0.3).abs() < 1e-9
                );
            }
        }
        // Start equal to goal with motion in between, and no motion at all.
        let bump = |u: f64| 0.2 + 0.05 * (std::f64::consts::PI * u).sin().powi(2);
        for demos in [
            vec![demo("a", bump), demo("b", bump)],
            vec![demo("a", |_| 0.2), demo("b", |_| 0.2)],
        ] {
            for l in all_methods(&demos) {
                let l = l.unwrap();
                let rep = l.model.reproduce(0.01, 2.0).unwrap();
                assert!(rep[0].iter().all(|x| x.is_finite()));
                assert!((rep[0].last().unwrap() - 0.2).abs() < 1e-3);
            }
        }
        // More components than distinct points: a clear error.
        let few = Demo {
            source: "few".into(),
            axes: vec!["x".into()],
            t_s: vec![0.0, 1.0, 2.0],
            positions: vec![vec![0.0, 0.0, 0.0]],
            orientations: None,
        };
        let e = learn(
            &[few],
            &LearnOptions {
                method: Method::Gmm,
                components: 5,
                dt_s: 0.5,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("distinct"), "{e}");
        // Differing axes.
        let mut other = demo("b", smooth);
        other.axes = vec!["y".into()];
        assert!(learn(&[demo("a", smooth), other], &LearnOptions::default()).is_err());
        assert!(learn(&[], &LearnOptions::default()).is_err());
    }

    /// A wrist turn about `axis` by `turn_rad` on a minimum-jerk profile over normalized time,
    /// after gripper-down, with `noise_rad` per sample, over `duration_s` at 100 Hz, on a
    /// position path of its own.
    fn oriented_demo(
        name: &str,
        turn_rad: f64,
        duration_s: f64,
        offset_m: f64,
        noise: &mut lfd_prng::SplitMix64,
    ) -> Demo {
        let n = (duration_s * 100.0).round() as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        let mj = |u: f64| u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let down = crate::synth::gripper_down();
        let axis = nalgebra::Vector3::new(0.2, -0.1, 1.0).normalize();
        let qs = t
            .iter()
            .map(|&ts| {
                let u = ts / t[n - 1];
                let e = nalgebra::Vector3::new(noise.normal(), noise.normal(), noise.normal());
                crate::quaternion::from_rotation_vector(&(e * 2e-4 + axis * turn_rad * mj(u)))
                    * down
            })
            .collect();
        let path = |c: f64| {
            t.iter()
                .map(|&ts| c + offset_m * mj(ts / t[n - 1]))
                .collect()
        };
        Demo {
            source: name.into(),
            axes: vec!["x".into(), "y".into(), "z".into()],
            t_s: t.clone(),
            positions: vec![path(0.6), path(0.3), path(0.1)],
            orientations: Some(qs),
        }
    }

    #[test]
    fn orientation_learned_from_several_demonstrations() {
        let mut noise = lfd_prng::SplitMix64::new(5);
        // Three demonstrations of the same 80-degree turn at different paces and paths.
        let demos: Vec<Demo> = [(3.0, 0.10), (4.2, 0.12), (5.1, 0.08)]
            .iter()
            .enumerate()
            .map(|(i, &(dur, off))| {
                oriented_demo(&format!("d{i}"), 80f64.to_radians(), dur, off, &mut noise)
            })
            .collect();
        // Two components underfit a minimum-jerk turn's f*(s) (as they do a position axis):
        // measured 0.040 rad (GMM) and 0.025 rad (FGMM); the bound is for enough components.
        let cases = [
            (Method::Lsm, 1, 0.01),
            (Method::Gmm, 5, 0.01),
            (Method::Fgmm, 4, 0.01),
            (Method::Gmm, 2, 0.05),
            (Method::Fgmm, 2, 0.05),
        ];
        for (m, k, bound) in cases {
            let l = learn(
                &demos,
                &LearnOptions {
                    method: m,
                    components: k,
                    ..Default::default()
                },
            )
            .unwrap();
            let rms = l.orientation_rms_rad().unwrap().unwrap();
            let o = l.model.orientation.as_ref().unwrap();
            let turn = angular_distance_rad(&o.start().unwrap(), &o.goal().unwrap());
            println!(
                "{m}({k}): orientation RMS {rms:.2e} rad over 3 demonstrations, learned turn \
                 {:.3} deg, {} component fits",
                turn.to_degrees(),
                l.orientation_fits.len()
            );
            assert!(rms <= bound, "{m}({k}): {rms}");
            assert!((turn.to_degrees() - 80.0).abs() < 0.05);
            assert_eq!(l.orientation_fits.len(), 3);
            assert_eq!(l.orientation_fits[2].name, "rot_z");
        }
        // The shipped-style synthetic set (5 demonstrations, varied timing and turn).
        // The shipped-style synthetic set: the timing of the carry (and the turn with it)
        // varies between demonstrations, so the mean reproduction is further from each.
        let l = learn(
            &crate::synth::synth_oriented_demos(1, 5),
            &LearnOptions::default(),
        )
        .unwrap();
        let rms = l.orientation_rms_rad().unwrap().unwrap();
        println!("synthetic pick-and-place with wrist turn, fgmm(2): orientation RMS {rms:.4} rad");
        assert!(rms < 0.15, "{rms}");
        // Position-only demonstrations: no orientation part.
        let plain = learn(&crate::synth::synth_demos(1, 3), &LearnOptions::default()).unwrap();
        assert!(plain.model.orientation.is_none() && plain.orientation_fits.is_empty());
        assert_eq!(plain.orientation_rms_rad().unwrap(), None);
    }

    #[test]
    fn the_held_out_reproduction_is_linear_in_the_start_goal_term() {
        // The premise of the closed-form λ of `Tuning::CrossValidated`: learned from some
        // demonstrations and run from another's start to its goal, the reproduction at λ is
        // the one at 0 plus λ times the difference to the one at 1.
        let demos = synth_demos(6, 4);
        let nd = demos[0].normalize(crate::heldout::HELDOUT_DT_S).unwrap();
        let run = |l: f64| {
            let opts = LearnOptions {
                tuning: Tuning::Fixed,
                dt_s: 0.004,
                dmp: DmpParams {
                    start_goal_term: l,
                    ..LearnOptions::default().dmp
                },
                ..Default::default()
            };
            let m = learn(&demos[1..], &opts).unwrap().model;
            crate::heldout::position_run(&m, &nd, demos[0].duration_s()).unwrap()
        };
        let (r0, r1, r3) = (run(0.0), run(1.0), run(0.3));
        let mut moved = 0.0f64;
        for ((a, b), c) in r0.iter().zip(&r1).zip(&r3) {
            for ((x0, x1), x3) in a.1.iter().zip(&b.1).zip(&c.1) {
                assert!((x0 + 0.3 * (x1 - x0) - x3).abs() < 1e-12, "{x0} {x1} {x3}");
                moved = moved.max((x1 - x0).abs());
            }
        }
        // ... and λ matters here: the held-out start and goal differ from the mean ones.
        assert!(moved > 1e-3, "{moved}");
        // The default fits λ and records it with the candidates' figures.
        let l = learn(&demos, &LearnOptions::default()).unwrap();
        let t = l.model.tuning.as_ref().unwrap();
        assert_eq!(t.candidates.len(), TUNING_DT_S.len());
        let c = t.candidates[t.chosen];
        assert_eq!(c.start_goal_term, l.model.dmp.start_goal_term);
        assert!((0.0..=1.0).contains(&c.start_goal_term));
        assert!(t.candidates.iter().all(|o| o.score >= c.score));
        let h = crate::heldout::heldout(
            &demos,
            &LearnOptions {
                tuning: Tuning::Fixed,
                dt_s: c.dt_s,
                dmp: l.model.dmp,
                ..Default::default()
            },
        )
        .unwrap();
        assert!((h.rms_m - c.heldout_rms_m).abs() < 1e-12, "{h:?} {c:?}");
        // Too few demonstrations to hold one out of a mean: the paper's form, no record.
        let two = learn(&demos[..2], &LearnOptions::default()).unwrap().model;
        assert_eq!((two.dmp.start_goal_term, two.tuning), (1.0, None));
    }

    #[test]
    fn table_ii_on_synthetic_demos() {
        let demos = synth_demos(1, 5);
        for (m, k) in [
            (Method::Lsm, 0),
            (Method::Gmm, 2),
            (Method::Fgmm, 2),
            (Method::Gmm, 3),
            (Method::Fgmm, 3),
        ] {
            let l = learn(
                &demos,
                &LearnOptions {
                    method: m,
                    components: k.max(1),
                    ..Default::default()
                },
            )
            .unwrap();
            let e = l.mse().unwrap();
            println!(
                "{m}({k}): {:?}",
                e.iter().map(|v| v * 1e4).collect::<Vec<_>>()
            );
            assert!(e.iter().all(|v| v.is_finite() && *v < 0.01));
        }
    }
}
