//! The configuration is three TOML layers merged key by key: the embedded defaults
//! (`config/presets/default.toml`), the robot preset (`config/robots/<name>.toml`), and the
//! user's file, each later layer winning. Every layer is checked on its own first (unknown keys
//! and wrong types are reported against the layer that has them); a value's range error names
//! the layer that set it.

use toml::{Table, Value};

use crate::ConfigError;
use crate::preset::{self, RobotPreset};

/// The merged configuration and where each of its keys came from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layers {
    /// The three layers, lowest first: the name used in messages, the text, the table.
    layers: Vec<(String, String, Table)>,
    /// All layers merged.
    pub merged: Table,
    /// The preset applied, if any.
    pub preset: Option<&'static RobotPreset>,
}

impl Layers {
    /// Builds the layers for the user's `text` (named `file`): the preset is `robot` if given
    /// (`--robot`), else the file's `[robot] preset`, else none when the file names its own
    /// `[robot] urdf`, else the defaults' preset.
    pub fn build(
        defaults: &str,
        defaults_name: &str,
        text: &str,
        file: &str,
        robot: Option<&str>,
    ) -> Result<Layers, ConfigError> {
        let base = parse_table(defaults, defaults_name)?;
        let user = parse_table(text, file)?;
        let named = |t: &Table| -> Option<Value> {
            t.get("robot")
                .and_then(Value::as_table)
                .and_then(|r| r.get("preset"))
                .cloned()
        };
        let user_has_urdf = user
            .get("robot")
            .and_then(Value::as_table)
            .is_some_and(|r| r.contains_key("urdf"));
        let (choice, chooser, key) = match (robot, named(&user)) {
            (Some(r), _) => (Some(Value::String(r.to_owned())), "--robot", "--robot"),
            (None, Some(v)) => (Some(v), file, "robot.preset"),
            (None, None) if user_has_urdf => (None, file, "robot.preset"),
            (None, None) => (named(&base), defaults_name, "robot.preset"),
        };
        let preset = match choice {
            None => None,
            Some(Value::String(name)) => Some(preset::find(&name).ok_or_else(|| {
                ConfigError::invalid(
                    chooser,
                    key,
                    format!("{name:?}"),
                    format!("one of {}", preset::names_quoted()),
                )
            })?),
            Some(other) => {
                return Err(ConfigError::invalid(
                    chooser,
                    key,
                    other,
                    format!("a preset name, one of {}", preset::names_quoted()),
                ));
            }
        };
        let mut layers = vec![(defaults_name.to_owned(), defaults.to_owned(), base)];
        if let Some(p) = preset {
            let table = parse_table(p.toml, &p.origin())?;
            layers.push((p.origin(), p.toml.to_owned(), table));
        }
        layers.push((file.to_owned(), text.to_owned(), user));
        let mut merged = Table::new();
        for (_, _, t) in &layers {
            merge(&mut merged, t);
        }
        Ok(Layers {
            layers,
            merged,
            preset,
        })
    }

    /// The name of the highest layer that sets `key` (a dotted path, `[i]` indices ignored),
    /// or the user's file if none does (a key left at a built-in default).
    pub fn origin(&self, key: &str) -> &str {
        let path: Vec<&str> = key
            .split('.')
            .map(|k| k.split('[').next().unwrap_or(k))
            .collect();
        self.layers
            .iter()
            .rev()
            .find(|(_, _, t)| lookup(t, &path))
            .or(self.layers.last())
            .map_or("", |(n, _, _)| n.as_str())
    }

    /// Each layer's name and text, lowest first.
    pub fn texts(&self) -> impl Iterator<Item = (&str, &str)> {
        self.layers.iter().map(|(n, t, _)| (n.as_str(), t.as_str()))
    }
}

fn parse_table(text: &str, name: &str) -> Result<Table, ConfigError> {
    // Syntax errors with their position come from the raw parser, which knows the text.
    crate::raw::parse(text, name)?;
    text.parse::<Table>().map_err(|e| ConfigError::Parse {
        file: name.to_owned(),
        key: String::new(),
        line_col: None,
        message: e.message().to_owned(),
    })
}

/// Deep merge: tables merge key by key, anything else (arrays included) is replaced.
fn merge(into: &mut Table, from: &Table) {
    for (k, v) in from {
        match (into.get_mut(k), v) {
            (Some(Value::Table(a)), Value::Table(b)) => merge(a, b),
            _ => {
                into.insert(k.clone(), v.clone());
            }
        }
    }
}

fn lookup(t: &Table, path: &[&str]) -> bool {
    match path {
        [] => true,
        [k, rest @ ..] => match t.get(*k) {
            Some(Value::Table(sub)) => lookup(sub, rest),
            Some(_) => rest.is_empty(),
            None => false,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFAULTS: &str = "[robot]\npreset = \"baxter-left\"\n[timing]\nrate_hz = 1000\n";

    #[test]
    fn later_layers_win_key_by_key_and_origins_follow() {
        let l = Layers::build(
            DEFAULTS,
            "defaults",
            "[client]\ntau_s = 2.0\n[timing]\nrate_hz = 500\n",
            "user.toml",
            Some("panda"),
        )
        .unwrap();
        assert_eq!(l.preset.unwrap().name, "panda");
        let robot = l.merged["robot"].as_table().unwrap();
        assert_eq!(robot["end_frame"].as_str(), Some("panda_hand_tcp"));
        assert_eq!(l.merged["timing"]["rate_hz"].as_integer(), Some(500));
        assert_eq!(l.origin("timing.rate_hz"), "user.toml");
        assert_eq!(l.origin("robot.joints[3]"), "preset panda");
        assert_eq!(l.origin("client.tau_s"), "user.toml");
        assert_eq!(l.origin("daemon.auto_reset"), "user.toml");
    }

    #[test]
    fn a_user_urdf_without_a_preset_gets_none_and_a_named_one_is_looked_up() {
        let own = "[robot]\nurdf = \"my.urdf\"\n";
        let l = Layers::build(DEFAULTS, "defaults", own, "u.toml", None).unwrap();
        assert!(l.preset.is_none());
        let l = Layers::build(DEFAULTS, "defaults", "", "u.toml", None).unwrap();
        assert_eq!(l.preset.unwrap().name, "baxter-left");
        let named = "[robot]\npreset = \"ur5\"\n";
        let l = Layers::build(DEFAULTS, "defaults", named, "u.toml", None).unwrap();
        assert_eq!(l.preset.unwrap().name, "ur5");
    }

    #[test]
    fn an_unknown_preset_names_the_key_and_the_choices() {
        let bad = "[robot]\npreset = \"kuka\"\n";
        let e = Layers::build(DEFAULTS, "defaults", bad, "u.toml", None)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("u.toml") && e.contains("robot.preset"), "{e}");
        assert!(e.contains("\"kuka\"") && e.contains("\"ur5\""), "{e}");
        let e = Layers::build(DEFAULTS, "defaults", "", "u.toml", Some("kuka"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("--robot"), "{e}");
    }
}
