//! A small unit-quaternion toolkit for the orientation DMP ([`crate::orientation`]): the
//! logarithmic and exponential maps, sign unwrapping of sampled orientations, the angular
//! distance, the intrinsic mean, resampling by slerp and the validation of raw (w, x, y, z) rows.
//!
//! **Convention (half angle, as in Ude et al. 2014).** A unit quaternion
//! q = (cos(θ/2), sin(θ/2)·n) rotates by θ about the unit axis n. Its logarithm is
//! log q = (θ/2)·n — *half* the rotation vector — and exp u = (cos|u|, sin|u|·u/|u|), so
//! exp(log q) = q and 2·log q is the rotation vector θ·n ([`rotation_vector`]).
//! q and −q are the same rotation; [`log_map`] takes the representative with w ≥ 0, so it
//! always returns the *shortest* rotation (θ ∈ [0, π], |log q| ≤ π/2) and is sign-invariant:
//! log(−q) = log(q). This is what keeps the DMP free of artefacts when samples, start or goal
//! arrive with either sign (e.g. across ±180°).
//!
//! Angular velocities are spatial (world frame): q̇ = ½ ω ∗ q, so over a step dt with constant ω
//! q(t + dt) = exp(½ ω dt) ∗ q(t).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::error::MotionError;

/// How far |q| of a raw (w, x, y, z) row may be from 1 before it is refused rather than
/// normalized (recordings printed with 4 decimals are within 2e-4).
pub const UNIT_NORM_TOLERANCE: f64 = 1e-3;

/// log q = (θ/2)·n (half-angle convention, see the module doc) of the representative with w ≥ 0:
/// the shortest rotation, |log q| ∈ [0, π/2], and log(−q) = log(q).
pub fn log_map(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = (q.w, q.imag());
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let n = v.norm();
    if n < 1e-12 {
        // atan2(n, w)/n = 1/w + O(n²); w ≈ 1 here.
        return v / w.max(1e-300);
    }
    v * (n.atan2(w) / n)
}

/// exp u = (cos|u|, sin|u|·u/|u|) (half-angle convention: exp(θ n / 2) rotates by θ about n).
pub fn exp_map(u: &Vector3<f64>) -> UnitQuaternion<f64> {
    let a = u.norm();
    let sinc = if a < 1e-6 {
        1.0 - a * a / 6.0
    } else {
        a.sin() / a
    };
    let v = u * sinc;
    UnitQuaternion::new_normalize(Quaternion::new(a.cos(), v.x, v.y, v.z))
}

/// Rotation vector θ·n = 2·log q of the shortest rotation q represents (θ ∈ [0, π]).
pub fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    2.0 * log_map(q)
}

/// The quaternion exp(r/2) rotating by |r| about r/|r|.
pub fn from_rotation_vector(r: &Vector3<f64>) -> UnitQuaternion<f64> {
    exp_map(&(0.5 * r))
}

/// Angle in [0, π] of the rotation taking `a` to `b` (sign-invariant in both): 2·|log(b ∗ ā)|.
pub fn angular_distance_rad(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = b * a.inverse();
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// Flips signs along a sampled orientation so that consecutive samples' 4-D dot product is
/// ≥ 0 (q and −q are the same rotation; recordings often jump between them). The first sample
/// keeps its sign.
pub fn unwrap_signs(qs: &mut [UnitQuaternion<f64>]) {
    for k in 1..qs.len() {
        if qs[k].coords.dot(&qs[k - 1].coords) < 0.0 {
            qs[k] = UnitQuaternion::new_unchecked(-qs[k].into_inner());
        }
    }
}

/// A unit quaternion from a raw row (w, x, y, z): every component finite and |q| within
/// [`UNIT_NORM_TOLERANCE`] of 1 (then normalized exactly), else an error naming the problem.
pub fn quaternion_from_wxyz(wxyz: [f64; 4]) -> Result<UnitQuaternion<f64>, MotionError> {
    const NAMES: [&str; 4] = [
        "quaternion w",
        "quaternion x",
        "quaternion y",
        "quaternion z",
    ];
    for (name, v) in NAMES.iter().zip(wxyz) {
        if !v.is_finite() {
            return Err(MotionError::InvalidParam {
                field: name,
                value: v,
                allowed: "finite",
            });
        }
    }
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_NORM_TOLERANCE {
        return Err(MotionError::InvalidParam {
            field: "quaternion norm",
            value: norm,
            allowed: "within 1e-3 of 1 (a unit quaternion w, x, y, z)",
        });
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// Intrinsic (Karcher) mean on SO(3): the rotation m minimizing Σ θ(q_i, m)², by the fixed
/// point m ← exp(mean_i log(q_i ∗ m̄)) ∗ m started at the first sample. Sign-invariant; meant
/// for the starts or goals of several demonstrations (all within 90° of each other).
pub fn mean_quaternion(qs: &[UnitQuaternion<f64>]) -> Result<UnitQuaternion<f64>, MotionError> {
    let first = qs
        .first()
        .ok_or_else(|| MotionError::Demos("no orientations to average".into()))?;
    let mut m = *first;
    for _ in 0..100 {
        let mut acc = Vector3::zeros();
        for q in qs {
            acc += log_map(&(q * m.inverse()));
        }
        let step = acc / qs.len() as f64;
        m = exp_map(&step) * m;
        if step.norm() < 1e-14 {
            break;
        }
    }
    Ok(m)
}

/// Spherical interpolation from `a` (w = 0) to `b` (w = 1) along the shortest rotation:
/// exp(w·log(b ∗ ā)) ∗ a.
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, w: f64) -> UnitQuaternion<f64> {
    exp_map(&(w * log_map(&(b * a.inverse())))) * a
}

/// A recorded orientation (times `t_s`, strictly increasing) with its time normalized to [0, 1]
/// and resampled every `dt_s` (1/dt_s rounded to the nearest integer of intervals) by slerp
/// between the neighbouring samples — the orientation analogue of
/// [`crate::demo::Demo::normalize`]. The result is sign-unwrapped.
pub fn normalize_orientations(
    t_s: &[f64],
    qs: &[UnitQuaternion<f64>],
    dt_s: f64,
) -> Result<Vec<UnitQuaternion<f64>>, MotionError> {
    if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 0.5) {
        return Err(MotionError::InvalidParam {
            field: "dt_s",
            value: dt_s,
            allowed: "finite, in (0, 0.5]",
        });
    }
    if t_s.len() != qs.len() || qs.len() < 2 {
        return Err(MotionError::InvalidParam {
            field: "orientation samples",
            value: qs.len() as f64,
            allowed: ">= 2, as many as sample times",
        });
    }
    if let Some(w) = t_s.windows(2).find(|w| !(w[1] > w[0] && w[1].is_finite())) {
        return Err(MotionError::InvalidParam {
            field: "t_s",
            value: w[1],
            allowed: "finite and strictly increasing",
        });
    }
    let n = (1.0 / dt_s).round() as usize;
    let dt = 1.0 / n as f64;
    let (t0, dur) = (t_s[0], t_s[t_s.len() - 1] - t_s[0]);
    let mut out = Vec::with_capacity(n + 1);
    let mut seg = 0;
    for k in 0..=n {
        let t = t0 + dur * (k as f64 * dt);
        while seg + 2 < t_s.len() && t_s[seg + 1] < t {
            seg += 1;
        }
        let (ta, tb) = (t_s[seg], t_s[seg + 1]);
        let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
        out.push(slerp(&qs[seg], &qs[seg + 1], w));
    }
    unwrap_signs(&mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_prng::SplitMix64;
    use std::f64::consts::PI;

    fn random_unit(r: &mut SplitMix64) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(Quaternion::new(
            r.normal(),
            r.normal(),
            r.normal(),
            r.normal(),
        ))
    }

    fn random_vec(r: &mut SplitMix64, max_norm: f64) -> Vector3<f64> {
        let v = Vector3::new(r.normal(), r.normal(), r.normal()).normalize();
        v * r.uniform(0.0, max_norm)
    }

    #[test]
    fn log_exp_round_trip_and_match_nalgebra() {
        let mut r = SplitMix64::new(11);
        let mut worst = [0.0f64; 4];
        for _ in 0..10_000 {
            // exp(log q) = ±q, and log is sign-invariant.
            let q = random_unit(&mut r);
            let back = exp_map(&log_map(&q));
            worst[0] = worst[0].max(back.coords.dot(&q.coords).abs().mul_add(-1.0, 1.0).abs());
            let neg = UnitQuaternion::new_unchecked(-q.into_inner());
            assert_eq!(log_map(&q), log_map(&neg));
            // 2 log q is nalgebra's scaled axis (shortest rotation, θ ∈ [0, π]).
            worst[1] = worst[1].max((rotation_vector(&q) - q.scaled_axis()).norm());
            // log(exp u) = u for |u| < π/2 (θ < π).
            let u = random_vec(&mut r, 0.5 * PI - 1e-6);
            worst[2] = worst[2].max((log_map(&exp_map(&u)) - u).norm());
            // exp against nalgebra's from_scaled_axis, compared as rotation matrices.
            let rv = random_vec(&mut r, 3.0);
            let m1 = from_rotation_vector(&rv).to_rotation_matrix();
            let m2 = UnitQuaternion::from_scaled_axis(rv).to_rotation_matrix();
            worst[3] = worst[3].max((m1.matrix() - m2.matrix()).abs().max());
        }
        println!(
            "round trip: |1-|<exp log q, q>|| {:.1e}, |2 log q - scaled_axis| {:.1e}, \
             |log exp u - u| {:.1e}, |R(exp) - R(nalgebra)| {:.1e}",
            worst[0], worst[1], worst[2], worst[3]
        );
        assert!(worst.iter().all(|w| *w < 1e-12), "{worst:?}");
        // Tiny and zero angles are exact to rounding.
        for a in [0.0, 1e-300, 1e-15, 1e-9, 1e-7, 1e-5] {
            let u = Vector3::new(a, -0.5 * a, 0.25 * a);
            let e = (log_map(&exp_map(&u)) - u).norm();
            assert!(e <= 1e-15 * (1.0 + a), "a {a}: {e}");
        }
        // Closed form: a rotation by θ about z is (cos θ/2, 0, 0, sin θ/2).
        for th in [0.1, 1.0, 3.0, PI] {
            let q = exp_map(&Vector3::new(0.0, 0.0, 0.5 * th));
            assert!(
                (q.w - (0.5 * th).cos()).abs() < 1e-15 && (q.k - (0.5 * th).sin()).abs() < 1e-15
            );
        }
    }

    #[test]
    fn angular_distance_matches_rotation_matrices() {
        let mut r = SplitMix64::new(12);
        let mut worst = 0.0f64;
        for _ in 0..5000 {
            let (a, b) = (random_unit(&mut r), random_unit(&mut r));
            // Closed form from rotation matrices: cos θ = (tr(Rₐᵀ R_b) − 1)/2.
            let m = a.to_rotation_matrix().matrix().transpose() * b.to_rotation_matrix().matrix();
            let th = ((m.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
            let d = angular_distance_rad(&a, &b);
            worst = worst.max((d - th).abs());
            let nb = UnitQuaternion::new_unchecked(-b.into_inner());
            assert!((angular_distance_rad(&a, &nb) - d).abs() < 1e-14);
            assert!((0.0..=PI).contains(&d));
        }
        println!("angular distance vs rotation matrices: worst {worst:.1e} rad");
        // acos near θ = 0 and π loses about sqrt(eps) in the reference.
        assert!(worst < 1e-7, "{worst}");
        let a = random_unit(&mut r);
        assert!(angular_distance_rad(&a, &a) < 1e-15);
    }

    #[test]
    fn unwrap_makes_consecutive_dots_non_negative() {
        let mut r = SplitMix64::new(13);
        // A smooth rotation sampled with random signs.
        let clean: Vec<UnitQuaternion<f64>> = (0..200)
            .map(|k| from_rotation_vector(&Vector3::new(0.3, -0.2, 1.0).scale(k as f64 * 0.05)))
            .collect();
        let mut scrambled: Vec<UnitQuaternion<f64>> = clean
            .iter()
            .map(|q| {
                if r.next_f64() < 0.5 {
                    UnitQuaternion::new_unchecked(-q.into_inner())
                } else {
                    *q
                }
            })
            .collect();
        scrambled[0] = clean[0];
        unwrap_signs(&mut scrambled);
        let mut flips = 0;
        for k in 1..scrambled.len() {
            assert!(scrambled[k].coords.dot(&scrambled[k - 1].coords) >= 0.0);
            // The rotation path is 10 rad long, so the clean samples cross w = 0: unwrapping
            // reproduces the continuous lift exactly.
            assert!((scrambled[k].coords - clean[k].coords).norm() < 1e-15);
            if clean[k].w.signum() != clean[k - 1].w.signum() {
                flips += 1;
            }
        }
        assert!(flips >= 1, "the path crosses w = 0");
        unwrap_signs(&mut []);
    }

    #[test]
    fn raw_rows_are_validated() {
        let q = quaternion_from_wxyz([0.5, 0.5, 0.5, 0.5]).unwrap();
        assert!((q.into_inner().norm() - 1.0).abs() < 1e-15);
        assert!(quaternion_from_wxyz([1.0005, 0.0, 0.0, 0.0]).is_ok());
        let e = quaternion_from_wxyz([1.0, 0.1, 0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("norm") && e.contains("1e-3"), "{e}");
        let e = quaternion_from_wxyz([0.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("norm"), "{e}");
        let e = quaternion_from_wxyz([1.0, f64::NAN, 0.0, 0.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("quaternion x") && e.contains("finite"), "{e}");
        let e = quaternion_from_wxyz([1.0, 0.0, 0.0, f64::INFINITY])
            .unwrap_err()
            .to_string();
        assert!(e.contains("quaternion z"), "{e}");
    }

    #[test]
    fn mean_and_resampling() {
        let mut r = SplitMix64::new(14);
        let centre = random_unit(&mut r);
        // Symmetric perturbations average back to the centre, whatever the signs.
        let qs: Vec<UnitQuaternion<f64>> = [1.0, -1.0]
            .iter()
            .flat_map(|s| {
                [Vector3::x(), Vector3::y(), Vector3::z()]
                    .map(|a| from_rotation_vector(&(a * 0.2 * *s)) * centre)
            })
            .enumerate()
            .map(|(i, q)| {
                if i % 2 == 0 {
                    UnitQuaternion::new_unchecked(-q.into_inner())
                } else {
                    q
                }
            })
            .collect();
        let m = mean_quaternion(&qs).unwrap();
        println!("mean error {:.1e} rad", angular_distance_rad(&m, &centre));
        assert!(angular_distance_rad(&m, &centre) < 1e-12);
        assert!(mean_quaternion(&[]).is_err());
        // Resampling a constant-rate rotation recorded at uneven times is exact.
        let w = Vector3::new(0.0, 0.0, 2.5);
        let t: Vec<f64> = (0..40)
            .map(|k| 0.1 * k as f64 + 0.03 * (k as f64).sin())
            .collect();
        let rec: Vec<UnitQuaternion<f64>> =
            t.iter().map(|t| from_rotation_vector(&(w * *t))).collect();
        let out = normalize_orientations(&t, &rec, 0.01).unwrap();
        assert_eq!(out.len(), 101);
        let dur = t[39] - t[0];
        let worst = out
            .iter()
            .enumerate()
            .map(|(k, q)| {
                angular_distance_rad(
                    q,
                    &from_rotation_vector(&(w * (t[0] + dur * k as f64 * 0.01))),
                )
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst}");
        assert!(normalize_orientations(&t[..1], &rec[..1], 0.01).is_err());
        assert!(normalize_orientations(&[0.0, 0.0], &rec[..2], 0.01).is_err());
        assert!(normalize_orientations(&t, &rec, 0.0).is_err());
    }
}
