//! Held-out generalization: how well a model learned from some demonstrations reproduces
//! another one it never saw, asked for as a user would ask for it — from that demonstration's
//! start, to its goal, over its duration.
//!
//! For each demonstration k the model learned from all the others (same options) runs from k's
//! first pose to k's last pose at τ_s = k's duration (1 ms sub-steps), and is compared with k
//! at the same fractions of the motion (k resampled on normalized time, [`Demo::normalize`]):
//! the RMS over the samples of the position distance (m) and, with orientation, of the angle
//! (rad). The figures over all demonstrations are the RMS over every held-out sample (each
//! demonstration weighs the same: all have the same number of normalized samples).
//!
//! Unlike Table II's error ([`crate::learning::mse`]: the one reproduction from the mean start
//! to the mean goal against every demonstration), this does not grow with the spread of the
//! demonstrations' starts and goals, which no model is asked to learn.

use crate::demo::Demo;
use crate::dmp::Dmp;
use crate::error::MotionError;
use crate::learning::{LearnOptions, LearnedModel, Method, learn, sampled};
use crate::orientation::OrientationDmp;
use crate::quaternion::{angular_distance_rad, mean_quaternion};

/// The normalized sample spacing the held-out figures compare on (101 samples of the motion),
/// whatever the learning resampled at, so that every learning is measured on the same grid.
pub const HELDOUT_DT_S: f64 = 0.01;

/// One demonstration's held-out error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldOutError {
    /// RMS position distance over the normalized samples (m).
    pub rms_m: f64,
    /// RMS angle over the normalized samples (rad); `None` without orientation.
    pub rot_rms_rad: Option<f64>,
}

/// The held-out errors of a demonstration set (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    /// Per demonstration, in the order given.
    pub per_demo: Vec<HeldOutError>,
    /// RMS position distance over every held-out sample (m): `heldout_rms_m`.
    pub rms_m: f64,
    /// RMS angle over every held-out sample (rad): `heldout_rot_rms_rad`.
    pub rot_rms_rad: Option<f64>,
}

impl HeldOut {
    /// The figures over all demonstrations from the per-demonstration ones.
    fn from_per_demo(per_demo: Vec<HeldOutError>) -> HeldOut {
        let n = per_demo.len().max(1) as f64;
        let rms = |v: &mut dyn Iterator<Item = f64>| (v.map(|e| e * e).sum::<f64>() / n).sqrt();
        let rms_m = rms(&mut per_demo.iter().map(|e| e.rms_m));
        let rot_rms_rad = per_demo
            .iter()
            .map(|e| e.rot_rms_rad)
            .collect::<Option<Vec<f64>>>()
            .map(|v| rms(&mut v.into_iter()));
        HeldOut {
            per_demo,
            rms_m,
            rot_rms_rad,
        }
    }
}

/// Per axis, a demonstration's normalized samples and the reproduction at the same instants.
pub(crate) type AxisRuns = Vec<(Vec<f64>, Vec<f64>)>;

/// `model`'s position axes run from the start to the goal of `nd` (a demonstration normalized
/// by [`Demo::normalize`]) over `duration_s` (1 ms sub-steps), sampled at `nd`'s fractions of
/// the motion: (demonstration, reproduction) per axis.
pub(crate) fn position_run(
    model: &LearnedModel,
    nd: &crate::demo::NormalizedDemo,
    duration_s: f64,
) -> Result<AxisRuns, MotionError> {
    let n = nd.positions.first().map_or(0, Vec::len);
    let (params, dt_run, t_run) = run_setup(model, nd, duration_s);
    model
        .axes
        .iter()
        .zip(&nd.positions)
        .map(|(a, x)| {
            let mut d = Dmp::new(params, &a.weights)?;
            d.reset(x[0], x[n - 1])?;
            let rep = sampled(
                &mut d,
                dt_run,
                t_run,
                |d, h| d.step(h).map(drop),
                |d| d.state().position,
            )?;
            Ok((x.clone(), rep))
        })
        .collect()
}

/// `model`'s constants for a run over `duration_s`, and the run's sample spacing and length (s)
/// at `nd`'s normalized spacing.
fn run_setup(
    model: &LearnedModel,
    nd: &crate::demo::NormalizedDemo,
    duration_s: f64,
) -> (crate::DmpParams, f64, f64) {
    let mut params = model.dmp;
    params.tau_s = duration_s * model.dmp.tau_s;
    (params, nd.dt_s * duration_s, duration_s)
}

/// The score candidates are chosen by (lowest wins): the held-out position error as a share of
/// the demonstrations' reach ([`reach`]), plus, with orientation, the angle's share of theirs.
pub(crate) fn score(rms_m: f64, rot_rms_rad: Option<f64>, (reach_m, reach_rad): (f64, f64)) -> f64 {
    rms_m / reach_m + rot_rms_rad.map_or(0.0, |r| r / reach_rad)
}

/// How far `model`, run from `demo`'s start to its goal over its duration, is from `demo` at
/// the same fractions of the motion (`dt_s`: the normalized sample spacing, [`HELDOUT_DT_S`]
/// in [`heldout`]).
pub fn generalization_error(
    model: &LearnedModel,
    demo: &Demo,
    dt_s: f64,
) -> Result<HeldOutError, MotionError> {
    let nd = demo.normalize(dt_s)?;
    if nd.positions.len() != model.axes.len() {
        return Err(MotionError::Demos(format!(
            "{}: {} axes, the model has {}",
            demo.source,
            nd.positions.len(),
            model.axes.len()
        )));
    }
    let n = nd.positions.first().map_or(0, Vec::len);
    let mut sq = vec![0.0; n];
    for (x, rep) in position_run(model, &nd, demo.duration_s())? {
        for ((s, xi), r) in sq.iter_mut().zip(&x).zip(&rep) {
            *s += (xi - r).powi(2);
        }
    }
    let rms_m = (sq.iter().sum::<f64>() / n.max(1) as f64).sqrt();
    let rot_rms_rad = match (&model.orientation, &nd.orientations) {
        (Some(o), Some(qs)) => {
            let (params, dt_run, t_run) = run_setup(model, &nd, demo.duration_s());
            let mut d = OrientationDmp::new(params, &o.weights)?;
            d.reset(&qs[0], &qs[qs.len() - 1])?;
            let rep = sampled(
                &mut d,
                dt_run,
                t_run,
                |d, h| d.step(h).map(drop),
                |d| d.state().q,
            )?;
            let sum: f64 = qs
                .iter()
                .zip(&rep)
                .map(|(q, r)| angular_distance_rad(q, r).powi(2))
                .sum();
            Some((sum / qs.len().max(1) as f64).sqrt())
        }
        (Some(_), None) => {
            return Err(MotionError::Demos(format!(
                "{}: the model has orientation, the demonstration none",
                demo.source
            )));
        }
        (None, _) => None,
    };
    Ok(HeldOutError { rms_m, rot_rms_rad })
}

/// The mean demonstration: at each normalized sample (every `dt_s` of normalized time) the mean
/// position and the intrinsic mean orientation of `demos`, over their mean duration. A model
/// run with its defaults (mean start, mean goal, the demonstrated duration) is compared with it
/// by [`generalization_error`]: how closely it reproduces what it was shown on average.
pub fn mean_demo(demos: &[Demo], dt_s: f64) -> Result<Demo, MotionError> {
    crate::demo::check_same_axes(demos)?;
    let nd = demos
        .iter()
        .map(|d| d.normalize(dt_s))
        .collect::<Result<Vec<_>, _>>()?;
    let timing = crate::learning::Timing::of(demos)?;
    let n = nd[0].positions[0].len();
    let k = nd.len() as f64;
    let positions = (0..nd[0].positions.len())
        .map(|a| {
            (0..n)
                .map(|i| nd.iter().map(|d| d.positions[a][i]).sum::<f64>() / k)
                .collect()
        })
        .collect();
    let orientations = match nd
        .iter()
        .map(|d| d.orientations.as_ref())
        .collect::<Option<Vec<_>>>()
    {
        Some(qs) => Some(
            (0..n)
                .map(|i| mean_quaternion(&qs.iter().map(|q| q[i]).collect::<Vec<_>>()))
                .collect::<Result<Vec<_>, _>>()?,
        ),
        None => None,
    };
    Ok(Demo {
        source: "mean demonstration".into(),
        axes: demos[0].axes.clone(),
        t_s: (0..n)
            .map(|i| i as f64 * nd[0].dt_s * timing.duration_s)
            .collect(),
        positions,
        orientations,
    })
}

/// Every demonstration but the `k`-th, in order.
pub(crate) fn all_but(demos: &[Demo], k: usize) -> Vec<Demo> {
    demos
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != k)
        .map(|(_, d)| d.clone())
        .collect()
}

/// The held-out errors of `demos` learned with `opts` (see the module doc); at least 2
/// demonstrations.
pub fn heldout(demos: &[Demo], opts: &LearnOptions) -> Result<HeldOut, MotionError> {
    if demos.len() < 2 {
        return Err(MotionError::Demos(format!(
            "holding one out needs at least 2 demonstrations, got {}",
            demos.len()
        )));
    }
    let per_demo = (0..demos.len())
        .map(|k| {
            let model = learn(&all_but(demos, k), opts)?.model;
            generalization_error(&model, &demos[k], HELDOUT_DT_S)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(HeldOut::from_per_demo(per_demo))
}

/// One candidate of [`select`]: what it is and how it generalized.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Fusion method.
    pub method: Method,
    /// Mixture components (0 for `Lsm`).
    pub components: usize,
    /// Its held-out errors, or why it could not be learned (a degenerate mixture: more
    /// components than the data support).
    pub heldout: Result<HeldOut, MotionError>,
    /// `heldout_rms_m / reach_m + heldout_rot_rms_rad / reach_rad` (see [`select`]); infinite
    /// for a candidate that could not be learned.
    pub score: f64,
}

/// How far the demonstrations move, to weigh position against orientation error: the mean
/// over demonstrations of the largest distance (m) and angle (rad) of a sample from its start
/// (each at least 1 µm, 1 µrad; the angle 0 without orientation).
pub fn reach(demos: &[Demo]) -> (f64, f64) {
    let n = demos.len().max(1) as f64;
    let (mut m, mut rad) = (0.0, 0.0);
    for d in demos {
        let k = d.t_s.len();
        m += (0..k)
            .map(|i| {
                d.positions
                    .iter()
                    .map(|x| (x[i] - x[0]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        if let Some(qs) = &d.orientations {
            rad += qs
                .iter()
                .map(|q| angular_distance_rad(q, &qs[0]))
                .fold(0.0, f64::max);
        }
    }
    ((m / n).max(1e-6), (rad / n).max(1e-6))
}

/// Learns with every `(method, components)` of `candidates` (the rest of `base`), holds each
/// demonstration out in turn, and picks the lowest score: the held-out position error as a
/// fraction of the demonstrations' reach plus, with orientation, the held-out angle as a
/// fraction of theirs ([`reach`]), so neither unit decides alone. Ties go to the earlier
/// candidate (list the simpler first); a candidate whose mixture degenerates on some subset is
/// passed over. Returns the index of the chosen one and every score.
pub fn select(
    demos: &[Demo],
    base: &LearnOptions,
    candidates: &[(Method, usize)],
) -> Result<(usize, Vec<Candidate>), MotionError> {
    let reach = reach(demos);
    let mut scored = Vec::with_capacity(candidates.len());
    for &(method, components) in candidates {
        let opts = LearnOptions {
            method,
            components: components.max(1),
            ..*base
        };
        let heldout = match heldout(demos, &opts) {
            Err(e @ MotionError::Degenerate(_)) => Err(e),
            other => Ok(other?),
        };
        let score = heldout
            .as_ref()
            .map_or(f64::INFINITY, |h| score(h.rms_m, h.rot_rms_rad, reach));
        scored.push(Candidate {
            method,
            components: if method == Method::Lsm { 0 } else { components },
            heldout,
            score,
        });
    }
    let best = scored
        .iter()
        .enumerate()
        .filter(|(_, c)| c.heldout.is_ok())
        .min_by(|a, b| a.1.score.total_cmp(&b.1.score).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i)
        .ok_or_else(|| MotionError::Demos("no candidate could be learned".into()))?;
    Ok((best, scored))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{synth_demos, synth_oriented_demos};

    #[test]
    fn a_model_learned_from_the_demonstration_itself_reproduces_it_closely() {
        // Learned from k alone and run from k's own start, goal and duration, the error is what
        // the basis functions cannot represent: small. Held out, it is larger.
        let demos = synth_oriented_demos(2, 4);
        let opts = LearnOptions {
            method: Method::Lsm,
            ..Default::default()
        };
        let own = learn(&demos[..1], &opts).unwrap().model;
        let e = generalization_error(&own, &demos[0], opts.dt_s).unwrap();
        let h = heldout(&demos, &opts).unwrap();
        println!("own {e:?}, held out {:?} / {:?}", h.rms_m, h.rot_rms_rad);
        assert!(e.rms_m < 5e-3 && e.rot_rms_rad.unwrap() < 0.02, "{e:?}");
        assert!(h.rms_m > e.rms_m && h.rot_rms_rad.unwrap() > e.rot_rms_rad.unwrap());
        assert_eq!(h.per_demo.len(), 4);
        let pooled = (h.per_demo.iter().map(|e| e.rms_m.powi(2)).sum::<f64>() / 4.0).sqrt();
        assert!((pooled - h.rms_m).abs() < 1e-15);
    }

    #[test]
    fn the_run_uses_the_held_out_start_goal_and_duration() {
        // A demonstration moved by 10 cm and slowed down by half: a model that ignored its
        // start or duration would be centimetres off; this one is as close as on the original.
        let demos = synth_demos(3, 3);
        let opts = LearnOptions {
            method: Method::Gmm,
            ..Default::default()
        };
        let model = learn(&demos[1..], &opts).unwrap().model;
        let e0 = generalization_error(&model, &demos[0], opts.dt_s).unwrap();
        let mut moved = demos[0].clone();
        for x in &mut moved.positions[0] {
            *x += 0.1;
        }
        for t in &mut moved.t_s {
            *t *= 1.5;
        }
        let e1 = generalization_error(&model, &moved, opts.dt_s).unwrap();
        assert!(e0.rot_rms_rad.is_none());
        assert!(
            (e1.rms_m - e0.rms_m).abs() < 1e-3 * e0.rms_m.max(1e-6),
            "{e0:?} {e1:?}"
        );
    }

    #[test]
    fn select_keeps_the_lowest_score() {
        let demos = synth_oriented_demos(4, 4);
        let base = LearnOptions::default();
        let candidates = [(Method::Lsm, 0), (Method::Gmm, 1), (Method::Gmm, 3)];
        let (i, scored) = select(&demos, &base, &candidates).unwrap();
        let (reach_m, reach_rad) = reach(&demos);
        // The pick-and-place moves some 40 cm and turns the wrist by 75°.
        assert!((0.2..0.6).contains(&reach_m) && (reach_rad - 75f64.to_radians()).abs() < 0.1);
        for c in &scored {
            let h = c.heldout.as_ref().unwrap();
            let expect = h.rms_m / reach_m + h.rot_rms_rad.unwrap() / reach_rad;
            assert!((c.score - expect).abs() < 1e-12);
            assert!(c.score >= scored[i].score);
        }
        assert_eq!(scored[0].components, 0);
        assert_eq!(
            scored[2].heldout,
            Ok(heldout(
                &demos,
                &LearnOptions {
                    method: Method::Gmm,
                    components: 3,
                    ..base
                }
            )
            .unwrap())
        );
        assert!(select(&demos, &base, &[]).is_err());
    }

    #[test]
    fn too_few_or_mismatched_demonstrations_are_refused() {
        let demos = synth_demos(1, 2);
        let opts = LearnOptions::default();
        assert!(
            heldout(&demos[..1], &opts)
                .unwrap_err()
                .to_string()
                .contains("at least 2")
        );
        let oriented = learn(&synth_oriented_demos(1, 2), &opts).unwrap().model;
        let e = generalization_error(&oriented, &demos[0], 0.01).unwrap_err();
        assert!(e.to_string().contains("orientation"), "{e}");
    }
}
