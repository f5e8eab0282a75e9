//! The robot presets shipped in `config/robots/`: each a configuration layer (`<name>.toml`)
//! and the URDF it names as `builtin:<robot>`, both embedded so every binary runs any preset
//! from any directory.

/// One shipped robot preset.
#[derive(Debug, PartialEq, Eq)]
pub struct RobotPreset {
    /// The name `[robot] preset` and `--robot` take.
    pub name: &'static str,
    /// Its configuration layer.
    pub toml: &'static str,
}

impl RobotPreset {
    /// How messages name it.
    pub fn origin(&self) -> String {
        format!("preset {}", self.name)
    }
}

/// The presets, in the order they are listed to users.
pub const PRESETS: [RobotPreset; 4] = [
    RobotPreset {
        name: "baxter-left",
        toml: include_str!("../robots/baxter-left.toml"),
    },
    RobotPreset {
        name: "baxter-right",
        toml: include_str!("../robots/baxter-right.toml"),
    },
    RobotPreset {
        name: "panda",
        toml: include_str!("../robots/panda.toml"),
    },
    RobotPreset {
        name: "ur5",
        toml: include_str!("../robots/ur5.toml"),
    },
];

/// The URDFs a preset (or a user's file) names as `builtin:<name>`, with their licences
/// beside them in `config/robots/<name>/`.
pub const BUILTIN_URDFS: [(&str, &str); 3] = [
    ("baxter", include_str!("../robots/baxter/baxter.urdf")),
    ("panda", include_str!("../robots/panda/panda.urdf")),
    ("ur5", include_str!("../robots/ur5/ur5.urdf")),
];

/// The preset called `name`.
pub fn find(name: &str) -> Option<&'static RobotPreset> {
    PRESETS.iter().find(|p| p.name == name)
}

/// The built-in URDF text called `name` (`builtin:<name>`).
pub fn builtin_urdf(name: &str) -> Option<&'static str> {
    BUILTIN_URDFS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// `"baxter-left", "baxter-right", …` for messages.
pub fn names_quoted() -> String {
    PRESETS
        .iter()
        .map(|p| format!("{:?}", p.name))
        .collect::<Vec<_>>()
        .join(", ")
}
