//! The arm model of a configured `[robot]`: the built-in URDFs, effort overrides, the neutral
//! pose, and errors naming the key.

use std::path::Path;

use lfd_config::{Config, ConfigError, EMBEDDED};
use lfd_model::RobotSection;

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))
}

#[test]
fn a_neutral_pose_outside_the_limits_names_the_joint() {
    let c =
        parse("[robot]\npreset = \"ur5\"\nneutral_rad = [0.0, 0.0, 9.0, 0.0, 0.0, 0.0]\n").unwrap();
    let model = c.robot.load_model::<6>("test.toml").unwrap();
    let e = c.robot.neutral_for(&model, "test.toml").unwrap_err();
    assert_eq!(e.key(), Some("robot.neutral_rad[2]"), "{e}");
    assert!(e.to_string().contains("elbow_joint"), "{e}");
    let e = c.robot.load_model::<7>("test.toml").unwrap_err();
    assert_eq!(e.key(), Some("robot.joints"), "{e}");
}

#[test]
fn builtin_model_loads_with_s1_override() {
    let c = Config::default();
    let model = c.robot.load_model::<7>(EMBEDDED).unwrap();
    assert_eq!(model.joints()[1].effort_nm, 100.0);
}

#[test]
fn missing_urdf_file_is_a_model_error() {
    let c = parse("[robot]\npreset = \"baxter-left\"\nurdf = \"/nonexistent/x.urdf\"\n").unwrap();
    let e = c.robot.load_model::<7>("test.toml").unwrap_err();
    assert!(matches!(e, ConfigError::Model { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/x.urdf"), "{e}");
}
