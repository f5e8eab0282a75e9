//! `[controller]`, read by its owner: overrides over the design, errors with the joint index.

use std::path::Path;

use lfd_config::{Config, ConfigError};
use lfd_control::ControllerSection;
use lfd_model::RobotSection;

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))
}

#[test]
fn controller_overrides_apply_and_are_validated_with_joint_index() {
    let c = parse("[controller]\nk_b_rad = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3]\nswitching = \"sign\"\nlearning = false\n").unwrap();
    let model = c.robot.load_model::<7>("test.toml").unwrap();
    let p = c.controller_params(&model).unwrap();
    assert_eq!(p.k_b_rad, [0.3; 7]);
    assert!(!p.learning);
    assert_eq!(p.switching, lfd_control::SwitchingTerm::Sign);

    let c = parse("[controller]\nk_e = [1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0]\n").unwrap();
    let e = c.controller_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("controller.k_e[2]"), "{e}");
    let c = parse("[controller.cmac]\nlayers = 0\n").unwrap();
    let e = c.controller_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("controller.cmac.layers"), "{e}");
    let c = parse("[controller]\nswitching = \"bang\"\n").unwrap();
    let e = c.controller_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("controller.switching"), "{e}");
    let c = parse("[controller.cmac]\nlayer = 4\n").unwrap();
    let e = c.controller_params(&model).unwrap_err();
    assert_eq!(e.key(), Some("controller.cmac.layer"), "{e}");
    assert!(e.to_string().starts_with("test.toml:2:"), "{e}");
}
