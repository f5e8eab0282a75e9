//! `[plant]`, read by its owner: overrides over the model's defaults, and bad keys named with
//! the layer that set them.

use std::path::Path;

use lfd_config::{Config, ConfigError};
use lfd_model::RobotSection;
use lfd_sim::PlantSection;

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))
}

#[test]
fn plant_section_overrides_and_names_bad_keys() {
    let c = parse("[plant]\npayload_mass_kg = 1.5\n[plant.disturbance]\nseed = 7\n").unwrap();
    let model = c.robot.load_model::<7>("test.toml").unwrap();
    let p = c.plant_params(&model).unwrap();
    assert_eq!(p.payload_mass_kg, 1.5);
    assert_eq!(p.disturbance.seed, 7);
    assert_eq!(p.mass_scale[2], 1.08, "baxter-left's own mass errors");
    let c = parse("[plant]\nmass_scale = [1.0, 1.0, 1.0, 9.0, 1.0, 1.0, 1.0]\n").unwrap();
    let e = c.plant_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("plant.mass_scale[3]"), "{e}");
    assert!(e.to_string().starts_with("test.toml"), "{e}");
    let c = parse("[plant]\nfriction = 1.0\n").unwrap();
    let e = c.plant_params(&model).unwrap_err();
    assert!(matches!(e, ConfigError::Parse { .. }), "{e:?}");
    assert_eq!(e.key(), Some("plant.friction"), "{e}");
    assert!(e.to_string().starts_with("test.toml:2:"), "{e}");
    let c = parse("[plant.disturbance]\nseed = \"x\"\n").unwrap();
    let e = c.plant_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("plant.disturbance.seed"), "{e}");
    let c = parse("[plant]\ncoulomb_friction_nm = [1.0, 1.0]\n").unwrap();
    let e = c.plant_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("plant.coulomb_friction_nm"), "{e}");
}

#[test]
fn a_short_per_joint_array_over_a_preset_names_the_key_and_the_count() {
    let c = parse("[robot]\npreset = \"panda\"\n[plant]\nmass_scale = [1.0, 1.0]\n").unwrap();
    let model = c.robot.load_model::<7>("test.toml").unwrap();
    let e = c.plant_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("plant.mass_scale"), "{e}");
    assert!(e.to_string().contains("7 values"), "{e}");
}
