//! Every robot preset builds its model, its plant and its loop core from the configuration.

use lfd_config::{Config, ConfigError};
use lfd_loop::CoreSection;
use lfd_model::RobotSection;
use lfd_sim::PlantSection;

#[test]
fn every_preset_loads_its_model_and_designs_its_controller() {
    fn check<const N: usize>(c: &Config) -> Result<(), ConfigError> {
        let model = c.robot.load_model::<N>(&c.source)?;
        let neutral = c.robot.neutral_for(&model, &c.source)?;
        let plant = c.plant_params(&model)?;
        assert_eq!(plant.initial_q_rad, neutral, "{:?}", c.robot.preset);
        c.core_params(&model)?;
        Ok(())
    }
    for p in lfd_config::PRESETS.iter() {
        let c = Config::load_for(None, Some(p.name)).unwrap();
        let n = c.robot.joint_count();
        let r = lfd_config::for_joint_count!(
            n,
            check(&c),
            ConfigError::Parse {
                file: String::new(),
                key: String::new(),
                line_col: None,
                message: format!("{n} joints"),
            }
        );
        r.unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
}
