//! The learned-model file: versioned TOML (`format_version = 5`) holding the DMP constants, the
//! weights, start and goal per axis, the method, the number of components, the sources, the
//! demonstrations' `[timing]` (mean duration and its spread) and, when the demonstrations
//! carried orientation, an `[orientation]` table (mean start and goal as `[w, x, y, z]`, three
//! weight vectors) and, when the default learning chose the DMP form, the
//! `[[tuning.candidates]]` (DMP form and resampling) it chose among.
//!
//! **Versions.** 3 added the optional `[orientation]` table, 4 the `[timing]` table, 5 the
//! `[dmp] start_goal_term` key (absent: 1, the paper's eq. 1, the only form before) and the optional
//! `[tuning]` table; none changed anything else, so an older file is a newer one without
//! them: it loads, and the loaded model says `format_version = 5` (saving it writes version
//! 5). A model without
//! `[timing]` runs at `dmp.tau_s` (1 s) unless given a τ_s ([`LearnedModel::default_tau_s`]).
//! Any other version is refused naming the versions this build reads.

use std::path::Path;

use crate::error::MotionError;
use crate::learning::LearnedModel;
use crate::quaternion::quaternion_from_wxyz;

/// The format version this crate writes.
pub const FORMAT_VERSION: u32 = 5;

/// The oldest version it still reads (no `[orientation]`, no `[timing]`; see the module doc).
pub const OLDEST_READ_VERSION: u32 = 2;

impl LearnedModel {
    /// TOML text of the model (f64 values are written in shortest round-trip form).
    pub fn to_toml(&self) -> Result<String, MotionError> {
        toml::to_string(self).map_err(|e| MotionError::ModelFile {
            path: "<string>".into(),
            message: e.to_string(),
        })
    }

    /// Parses a model; `path` names it in errors. Checks the version before the schema, rejects
    /// unknown keys and validates the DMP constants and the weights' length.
    pub fn from_toml(path: &str, text: &str) -> Result<LearnedModel, MotionError> {
        let err = |message: String| MotionError::ModelFile {
            path: path.to_string(),
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| err(e.to_string()))?;
        match table.get("format_version") {
            Some(toml::Value::Integer(v))
                if (OLDEST_READ_VERSION as i64..=FORMAT_VERSION as i64).contains(v) => {}
            Some(v) => {
                return Err(err(format!(
                    "format_version = {v}: this build reads format_version \
                     {OLDEST_READ_VERSION} to {FORMAT_VERSION}"
                )));
            }
            None => return Err(err("missing key `format_version`".into())),
        }
        let mut m: LearnedModel = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        for (what, present, needs) in [
            ("[orientation]", m.orientation.is_some(), 3),
            ("[timing]", m.timing.is_some(), 4),
            (
                "[dmp] start_goal_term other than 1",
                m.dmp.start_goal_term != 1.0,
                5,
            ),
            ("[tuning]", m.tuning.is_some(), 5),
        ] {
            if present && m.format_version < needs {
                return Err(err(format!(
                    "{what} needs format_version >= {needs}, the file says {}",
                    m.format_version
                )));
            }
        }
        m.format_version = FORMAT_VERSION;
        if let Some(t) = &m.timing {
            if !(t.duration_s.is_finite() && t.duration_s > 0.0) {
                return Err(err(format!(
                    "[timing] duration_s = {}: must be finite and > 0",
                    t.duration_s
                )));
            }
            if !(t.duration_spread_s.is_finite() && t.duration_spread_s >= 0.0) {
                return Err(err(format!(
                    "[timing] duration_spread_s = {}: must be finite and >= 0",
                    t.duration_spread_s
                )));
            }
        }
        m.dmp.validate().map_err(|e| err(format!("[dmp]: {e}")))?;
        for a in &m.axes {
            if a.weights.len() != m.dmp.n_basis {
                return Err(err(format!(
                    "axis `{}`: {} weights but dmp.n_basis = {}",
                    a.name,
                    a.weights.len(),
                    m.dmp.n_basis
                )));
            }
            if let Some(v) = [a.start, a.goal]
                .iter()
                .chain(&a.weights)
                .find(|v| !v.is_finite())
            {
                return Err(err(format!("axis `{}`: value {v} is not finite", a.name)));
            }
        }
        if let Some(o) = &m.orientation {
            for (key, q) in [("start_wxyz", o.start_wxyz), ("goal_wxyz", o.goal_wxyz)] {
                quaternion_from_wxyz(q).map_err(|e| err(format!("[orientation] {key}: {e}")))?;
            }
            for (j, w) in o.weights.iter().enumerate() {
                if w.len() != m.dmp.n_basis {
                    return Err(err(format!(
                        "[orientation] weights[{j}]: {} weights but dmp.n_basis = {}",
                        w.len(),
                        m.dmp.n_basis
                    )));
                }
                if let Some(v) = w.iter().find(|v| !v.is_finite()) {
                    return Err(err(format!(
                        "[orientation] weights[{j}]: value {v} is not finite"
                    )));
                }
            }
        }
        Ok(m)
    }

    /// Writes the model to `path`.
    pub fn save(&self, path: &Path) -> Result<(), MotionError> {
        let text = self.to_toml()?;
        std::fs::write(path, text).map_err(|e| MotionError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Reads a model from `path`.
    pub fn load(path: &Path) -> Result<LearnedModel, MotionError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| MotionError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Self::from_toml(&name, &text)
    }
}

#[cfg(test)]
mod tests {
    use crate::learning::{LearnOptions, Method, learn};
    use crate::synth::{synth_demos, synth_oriented_demos};
    use lfd_prng::SplitMix64;

    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let l = learn(
            &synth_demos(4, 3),
            &LearnOptions {
                method: Method::Gmm,
                ..Default::default()
            },
        )
        .unwrap();
        let mut m = l.model;
        // Awkward floats too: tiny, huge, negative zero-adjacent, many digits.
        let mut r = SplitMix64::new(8);
        m.axes[0].weights = (0..m.dmp.n_basis as i32)
            .map(|i| r.normal() * 10f64.powi(i * 3 - 30))
            .collect();
        m.axes[1].start = 0.1 + 0.2;
        let text = m.to_toml().unwrap();
        let back = LearnedModel::from_toml("m.toml", &text).unwrap();
        assert_eq!(back, m);
        for (a, b) in back.axes[0].weights.iter().zip(&m.axes[0].weights) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        let dir =
            std::env::temp_dir().join(format!("lfd-motion-model-{}.toml", std::process::id()));
        m.save(&dir).unwrap();
        assert_eq!(LearnedModel::load(&dir).unwrap(), m);
        std::fs::remove_file(&dir).unwrap();
    }

    /// The model's text as version 4 wrote it: without the `[dmp] start_goal_term` key (the
    /// paper's form), with `version`.
    fn as_version_4(m: &LearnedModel, version: u32) -> String {
        assert!(m.tuning.is_none() && m.dmp.start_goal_term == 1.0);
        m.to_toml()
            .unwrap()
            .replace("start_goal_term = 1.0\n", "")
            .replace("format_version = 5", &format!("format_version = {version}"))
    }

    /// The model's text without its `[timing]` table, as versions 2 and 3 wrote it.
    fn without_timing(m: &LearnedModel, version: u32) -> String {
        let text = as_version_4(m, 4);
        let start = text.find("[timing]").unwrap();
        let end = text[start..]
            .find("\n\n")
            .map_or(text.len(), |e| start + e + 2);
        format!("{}{}", &text[..start], &text[end..])
            .replace("format_version = 4", &format!("format_version = {version}"))
    }

    #[test]
    fn version_5_and_its_tuning_round_trip_and_version_4_needs_the_paper_form() {
        let demos = synth_demos(4, 3);
        let m = learn(&demos, &LearnOptions::default()).unwrap().model;
        let choice = m.tuning.as_ref().expect("the default chooses");
        assert_eq!(choice.candidates.len(), 2);
        assert_eq!(
            choice.candidates[choice.chosen].start_goal_term,
            m.dmp.start_goal_term
        );
        let text = m.to_toml().unwrap();
        assert!(
            text.contains("format_version = 5") && text.contains("[[tuning.candidates]]"),
            "{text}"
        );
        assert_eq!(LearnedModel::from_toml("m.toml", &text).unwrap(), m);
        // Either named form is written and read back; a version-4 file knows only the paper's
        // (without the key), and λ is validated.
        for f in crate::dmp::Formulation::ALL {
            let fixed = learn(
                &demos,
                &LearnOptions {
                    tuning: crate::learning::Tuning::Fixed,
                    dmp: crate::DmpParams {
                        start_goal_term: f.start_goal_term(),
                        ..LearnOptions::default().dmp
                    },
                    ..Default::default()
                },
            )
            .unwrap()
            .model;
            let text = fixed.to_toml().unwrap();
            assert_eq!(LearnedModel::from_toml("m.toml", &text).unwrap(), fixed);
            let v4 = text.replace("format_version = 5", "format_version = 4");
            match f {
                crate::dmp::Formulation::Paper => {
                    let old = LearnedModel::from_toml("m.toml", &as_version_4(&fixed, 4)).unwrap();
                    assert_eq!(old, fixed);
                }
                crate::dmp::Formulation::GoalOnly => {
                    let e = LearnedModel::from_toml("m.toml", &v4)
                        .unwrap_err()
                        .to_string();
                    assert!(e.contains("start_goal_term") && e.contains(">= 5"), "{e}");
                    let bad = text.replace("start_goal_term = 0.0", "start_goal_term = 1.5");
                    let e = LearnedModel::from_toml("m.toml", &bad)
                        .unwrap_err()
                        .to_string();
                    assert!(e.contains("start_goal_term") && e.contains("[0, 1]"), "{e}");
                }
            }
        }
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("format_version = 5", "format_version = 4"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(">= 5"), "{e}");
    }

    #[test]
    fn version_4_with_and_without_orientation_and_versions_2_and_3_load() {
        let plain = learn(
            &synth_demos(4, 3),
            &LearnOptions {
                method: Method::Lsm,
                tuning: crate::learning::Tuning::Fixed,
                ..Default::default()
            },
        )
        .unwrap()
        .model;
        let oriented = learn(
            &synth_oriented_demos(4, 3),
            &LearnOptions {
                method: Method::Gmm,
                ..Default::default()
            },
        )
        .unwrap()
        .model;
        assert!(plain.orientation.is_none() && oriented.orientation.is_some());
        for m in [&plain, &oriented] {
            let text = as_version_4(m, 4);
            assert!(text.contains("format_version = 4") && text.contains("[timing]"));
            assert_eq!(text.contains("[orientation]"), m.orientation.is_some());
            assert_eq!(&LearnedModel::from_toml("m.toml", &text).unwrap(), m);
            // The demonstrations' mean duration is the default τ_s.
            let t = m.timing.unwrap();
            assert!(t.duration_s > 1.5 && t.duration_spread_s >= 0.0, "{t:?}");
            assert_eq!(m.default_tau_s(), t.duration_s);
        }
        // Versions 2 and 3 (what this project wrote before timing) load as version 4, without
        // timing, and run at the DMP's τ_s of 1 s.
        for version in [2, 3] {
            let old =
                LearnedModel::from_toml("old.toml", &without_timing(&plain, version)).unwrap();
            assert_eq!(old.timing, None);
            assert_eq!(old.default_tau_s(), 1.0);
            assert_eq!(
                old,
                LearnedModel {
                    timing: None,
                    ..plain.clone()
                }
            );
        }
        let v3 = LearnedModel::from_toml("old.toml", &without_timing(&oriented, 3)).unwrap();
        assert_eq!(v3.orientation, oriented.orientation);
        // ... but version 2 cannot carry orientation, nor version 3 timing.
        let e = LearnedModel::from_toml("m.toml", &without_timing(&oriented, 2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("[orientation] needs format_version >= 3"), "{e}");
        let bad = as_version_4(&plain, 3);
        let e = LearnedModel::from_toml("m.toml", &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("[timing] needs format_version >= 4"), "{e}");
        // Timing values are validated.
        for (from, to) in [
            ("duration_s = ", "duration_s = -"),
            ("duration_spread_s = ", "duration_spread_s = -"),
        ] {
            let text = plain.to_toml().unwrap().replacen(from, to, 1);
            let e = LearnedModel::from_toml("m.toml", &text)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("[timing]") && e.contains(from.trim_end_matches(" = ")),
                "{e}"
            );
        }
        // Orientation values are validated.
        let text = oriented.to_toml().unwrap();
        let o = oriented.orientation.as_ref().unwrap();
        let mut m = oriented.clone();
        m.orientation.as_mut().unwrap().start_wxyz = [1.0, 1.0, 0.0, 0.0];
        let e = LearnedModel::from_toml("m.toml", &m.to_toml().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("start_wxyz") && e.contains("norm"), "{e}");
        let mut m = oriented.clone();
        m.orientation.as_mut().unwrap().weights[2].pop();
        let e = LearnedModel::from_toml("m.toml", &m.to_toml().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("weights[2]") && e.contains("n_basis"), "{e}");
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("[orientation]", "[orientation]\ncolour = 1"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("colour"), "{e}");
        assert_eq!(o.weights[0].len(), oriented.dmp.n_basis);
    }

    #[test]
    fn bad_files_rejected_clearly() {
        let l = learn(
            &synth_demos(4, 2),
            &LearnOptions {
                method: Method::Lsm,
                ..Default::default()
            },
        )
        .unwrap();
        let text = l.model.to_toml().unwrap();
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("format_version = 5", "format_version = 1"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("format_version = 1")
                && e.to_string().contains("m.toml")
                && e.to_string().contains("2 to 5"),
            "{e}"
        );
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("format_version = 5", "format_version = 6"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("format_version = 6"), "{e}");
        let e =
            LearnedModel::from_toml("m.toml", &format!("colour = \"red\"\n{text}")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = LearnedModel::from_toml("m.toml", &text.replace("d1 = 156.25", "d1 = -1.0"))
            .unwrap_err();
        assert!(e.to_string().contains("d1"), "{e}");
        let n = format!("n_basis = {}", l.model.dmp.n_basis);
        let e = LearnedModel::from_toml("m.toml", &text.replace(&n, "n_basis = 9")).unwrap_err();
        assert!(e.to_string().contains("n_basis = 9"), "{e}");
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("centres = \"time\"", "centres = \"log\""),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("centres") && e.to_string().contains("log"),
            "{e}"
        );
        assert!(LearnedModel::from_toml("m.toml", "x = ").is_err());
    }
}
