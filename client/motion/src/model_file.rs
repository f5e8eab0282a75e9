//! The learned-model file: versioned TOML (`format_version = 3`) holding the DMP constants, the
//! weights, start and goal per axis, the method, the number of components, the sources and,
//! when the demonstrations carried orientation, an `[orientation]` table (mean start and goal
//! as `[w, x, y, z]`, three weight vectors).
//!
//! **Versions.** 3 added the optional `[orientation]` table and changed nothing else, so a
//! version-2 file *is* a version-3 file without orientation: it loads, and the loaded model says
//! `format_version = 3` (saving it writes version 3). Any other version is refused naming the
//! versions this build reads.

use std::path::Path;

use crate::error::MotionError;
use crate::learning::LearnedModel;
use crate::quaternion::quaternion_from_wxyz;

/// The format version this crate writes.
pub const FORMAT_VERSION: u32 = 3;

/// The older version it still reads (no `[orientation]` table; see the module doc).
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
        if m.format_version == OLDEST_READ_VERSION && m.orientation.is_some() {
            return Err(err(format!(
                "[orientation] needs format_version = {FORMAT_VERSION}, the file says \
                 {OLDEST_READ_VERSION}"
            )));
        }
        m.format_version = FORMAT_VERSION;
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
        m.axes[0].weights = (0..10)
            .map(|i| r.normal() * 10f64.powi(i * 7 - 30))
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

    #[test]
    fn version_3_with_and_without_orientation_and_version_2_loads() {
        let plain = learn(
            &synth_demos(4, 3),
            &LearnOptions {
                method: Method::Lsm,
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
            let text = m.to_toml().unwrap();
            assert!(text.contains("format_version = 3"));
            assert_eq!(text.contains("[orientation]"), m.orientation.is_some());
            assert_eq!(&LearnedModel::from_toml("m.toml", &text).unwrap(), m);
        }
        // A version-2 file (what this project wrote before orientation) loads as version 3.
        let v2 = plain
            .to_toml()
            .unwrap()
            .replace("format_version = 3", "format_version = 2");
        assert_eq!(LearnedModel::from_toml("old.toml", &v2).unwrap(), plain);
        // ... but cannot carry orientation.
        let bad = oriented
            .to_toml()
            .unwrap()
            .replace("format_version = 3", "format_version = 2");
        let e = LearnedModel::from_toml("m.toml", &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("[orientation] needs format_version = 3"), "{e}");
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
            &text.replace("format_version = 3", "format_version = 1"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("format_version = 1")
                && e.to_string().contains("m.toml")
                && e.to_string().contains("2 to 3"),
            "{e}"
        );
        let e = LearnedModel::from_toml(
            "m.toml",
            &text.replace("format_version = 3", "format_version = 4"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("format_version = 4"), "{e}");
        let e =
            LearnedModel::from_toml("m.toml", &format!("colour = \"red\"\n{text}")).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = LearnedModel::from_toml("m.toml", &text.replace("d1 = 156.25", "d1 = -1.0"))
            .unwrap_err();
        assert!(e.to_string().contains("d1"), "{e}");
        let e = LearnedModel::from_toml("m.toml", &text.replace("n_basis = 10", "n_basis = 9"))
            .unwrap_err();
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
