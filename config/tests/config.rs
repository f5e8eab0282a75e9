//! Config loading: defaults, key paths in errors, ranges.

use std::path::Path;

use lfd_config::{Config, ConfigError, Coupling, EMBEDDED, UrdfSource};

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))
}

#[test]
fn embedded_preset_equals_an_empty_file() {
    let empty = Config::from_toml_str("", EMBEDDED, Path::new("")).unwrap();
    assert_eq!(Config::default(), empty);
    assert_eq!(empty.timing.rate_hz, 1000);
    assert_eq!(empty.timing.period_ns, 1_000_000);
    assert_eq!(empty.timing.coupling, Coupling::Lockstep);
    assert_eq!(empty.robot.urdf, UrdfSource::Builtin("baxter".into()));
    assert_eq!(empty.robot.preset.as_deref(), Some("baxter-left"));
    assert_eq!(empty.robot.joints[1], "left_s1");
    assert_eq!(empty.robot.end_frame, "left_gripper");
}

#[test]
fn unknown_key_names_its_path() {
    let e = parse("[timing]\nrate = 5\n").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("test.toml"), "{msg}");
    assert!(msg.contains("rate"), "{msg}");
    assert!(matches!(e, ConfigError::Parse { .. }), "{e:?}");
}

#[test]
fn wrong_type_names_its_path() {
    let e = parse("[timing]\nrate_hz = \"fast\"\n").unwrap_err();
    assert_eq!(e.key(), Some("timing.rate_hz"), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("test.toml:2:"), "{msg}");
}

#[test]
fn out_of_range_names_key_value_and_range() {
    let e = parse("[timing]\nrate_hz = 5\n").unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.key(), Some("timing.rate_hz"));
    assert!(msg.contains('5') && msg.contains("[100, 10000]"), "{msg}");

    let e = parse("[timing]\ncoupling = \"loose\"\n").unwrap_err();
    assert_eq!(e.key(), Some("timing.coupling"));
    assert!(e.to_string().contains("\"loose\""));
}

#[test]
fn syntax_error_reports_line() {
    let e = parse("[timing\nrate_hz = 1000\n").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("test.toml:1:"), "{msg}");
}

#[test]
fn right_arm_preset_and_relative_paths() {
    let c = parse("[robot]\npreset = \"baxter-right\"\nurdf = \"robots/b.urdf\"\n").unwrap();
    assert_eq!(c.robot.joints[0], "right_s0");
    assert_eq!(c.robot.end_frame, "right_gripper");
    assert_eq!(
        c.robot.urdf,
        UrdfSource::File("/etc/lfd/robots/b.urdf".into())
    );
    assert_eq!(
        c.robot.effort_limit_overrides_nm,
        vec![("right_s1".to_owned(), 100.0)]
    );
}

#[test]
fn a_user_urdf_without_a_preset_needs_joints_and_an_end_frame() {
    let e = parse("[robot]\nurdf = \"/x/arm.urdf\"\n").unwrap_err();
    assert_eq!(e.key(), Some("robot.joints"), "{e}");
    let e = parse("[robot]\nurdf = \"/x/arm.urdf\"\njoints = [\"a\"]\n").unwrap_err();
    assert_eq!(e.key(), Some("robot.end_frame"), "{e}");
    let eight = "[robot]\nurdf = \"/x/arm.urdf\"\nend_frame = \"t\"\njoints = [\"a\",\"b\",\"c\",\"d\",\"e\",\"f\",\"g\",\"h\"]\n";
    let e = parse(eight).unwrap_err();
    assert_eq!(e.key(), Some("robot.joints"), "{e}");
    assert!(e.to_string().contains("1 to 7"), "{e}");
    let e = parse("[robot]\npreset = \"kuka\"\n").unwrap_err();
    assert_eq!(e.key(), Some("robot.preset"), "{e}");
    let e = parse("[robot]\nurdf = \"builtin:kuka\"\n").unwrap_err();
    assert_eq!(e.key(), Some("robot.urdf"), "{e}");
}

/// A section's owner reads it layer by layer: a key its struct does not know is reported
/// against the layer that has it, with the key path (and the line, in a file).
#[test]
fn a_section_read_by_its_owner_names_the_layer_key_and_line() {
    #[derive(Debug, Default, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Timing {
        rate_hz: Option<u32>,
        coupling: Option<String>,
    }
    let c = parse("[timing]\nrate_hz = 500\n").unwrap();
    let t: Timing = c.section("timing").read().unwrap();
    assert_eq!(
        (t.rate_hz, t.coupling.as_deref()),
        (Some(500), Some("lockstep")),
        "the file's key over the defaults', the defaults' where the file has none"
    );
    #[derive(Debug, Default, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct RateOnly {
        #[allow(dead_code)]
        rate_hz: Option<u32>,
    }
    let e = c.section("timing").read::<RateOnly>().unwrap_err();
    assert_eq!(e.key(), Some("timing.coupling"), "{e}");
    assert!(e.to_string().starts_with(EMBEDDED), "{e}");

    // `[controller]` is lfd-control's: the load takes any table there, its owner refuses.
    #[derive(Debug, Default, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Gains {
        k_e: Option<Vec<f64>>,
    }
    let c = parse("[controller]\nk_e = [1.0]\n").unwrap();
    let g: Gains = c.section("controller").read().unwrap();
    assert_eq!(g.k_e, Some(vec![1.0]));
    let c = parse("[robot]\npreset = \"panda\"\n[controller]\nk_x = 1.0\n").unwrap();
    let e = c.section("controller").read::<Gains>().unwrap_err();
    assert_eq!(e.key(), Some("controller.k_x"), "{e}");
    assert!(e.to_string().starts_with("test.toml:4:"), "{e}");
    let e = c.section("robot").invalid("robot.preset", "\"panda\"", "x");
    assert!(e.to_string().starts_with("test.toml"), "{e}");
    let e = c
        .section("client")
        .invalid("client.arrival_tolerance_m", -1.0, "positive");
    assert!(e.to_string().starts_with(EMBEDDED), "{e}");
    let e = c
        .section("client")
        .invalid("client.workspace_min_m", -1.0, "x");
    assert!(e.to_string().starts_with("preset panda"), "{e}");
    let absent: Gains = c.section("no_such_section").read().unwrap();
    assert_eq!(absent.k_e, None);
}

#[test]
fn missing_config_file_names_it() {
    let e = Config::from_file(Path::new("/nonexistent/lfd.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/lfd.toml"), "{e}");
}

/// Every section is named at load, so a misspelt one is refused there; its keys are its
/// owner's to check (lfd-loop's `[daemon]` here), at the owner's read.
#[test]
fn a_misspelt_section_is_refused_and_a_section_s_keys_are_left_to_its_owner() {
    let e = parse("[deamon]\nauto_reset = true\n").unwrap_err();
    assert!(e.to_string().contains("deamon"), "{e}");
    assert!(parse("[daemon]\nrate = 5\n").is_ok());
    // What the shared checks say when the embedded defaults lack a key they should set.
    let c = parse("").unwrap();
    let e = c
        .section("daemon")
        .required::<u32>("daemon.setpoint_buffer", None)
        .unwrap_err();
    assert_eq!(e.key(), Some("daemon.setpoint_buffer"));
    assert!(e.to_string().starts_with(EMBEDDED), "{e}");
}
