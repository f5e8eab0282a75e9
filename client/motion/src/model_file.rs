//! The learned-model file: versioned TOML (`format_version = 1`) holding the DMP constants, the
//! weights, start and goal per axis, the method, the number of components and the sources.

use std::path::Path;

use crate::error::MotionError;
use crate::learning::LearnedModel;

/// The only format version this crate reads and writes.
pub const FORMAT_VERSION: u32 = 2;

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
            Some(toml::Value::Integer(v)) if *v == FORMAT_VERSION as i64 => {}
            Some(v) => {
                return Err(err(format!(
                    "format_version = {v}: this build reads only format_version = {FORMAT_VERSION}"
                )));
            }
            None => return Err(err("missing key `format_version`".into())),
        }
        let m: LearnedModel = toml::from_str(text).map_err(|e| err(e.to_string()))?;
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
    use crate::synth::synth_demos;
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
            &text.replace("format_version = 2", "format_version = 1"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("format_version = 1") && e.to_string().contains("m.toml"),
            "{e}"
        );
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
