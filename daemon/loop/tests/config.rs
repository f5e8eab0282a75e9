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

fn parse(text: &str) -> Result<Config, ConfigError> {
    Config::from_toml_str(text, "test.toml", std::path::Path::new("/etc/lfd"))
}

/// `[daemon]` is lfd-loop's: its keys, ranges and the layer each came from.
#[test]
fn the_daemon_section_is_read_with_key_paths_layers_and_lines() {
    use lfd_loop::DaemonSection;
    use lfd_rt::WaitStrategy;
    let d = Config::default().daemon().unwrap();
    assert_eq!(
        d.wait,
        WaitStrategy::Hybrid {
            spin_window_ns: 100_000
        }
    );
    assert_eq!((d.plant_timeout_ns, d.setpoint_buffer), (15_000_000, 64));
    assert_eq!(d.realtime.cpu, Some(1));
    // An unknown key: the file, its line and the key path, from this section's owner.
    let e = parse("[daemon]\nrate = 5\n").unwrap().daemon().unwrap_err();
    assert!(matches!(e, ConfigError::Parse { .. }), "{e:?}");
    assert!(e.to_string().starts_with("test.toml:2:"), "{e}");
    assert!(e.to_string().contains("rate"), "{e}");
    let e = parse("[daemon.wait]\nspin_window_us = -3\n")
        .unwrap()
        .daemon()
        .unwrap_err();
    assert_eq!(e.key(), Some("daemon.wait.spin_window_us"), "{e}");
    let e = parse("[daemon.wait]\nstrategy = \"nap\"\n")
        .unwrap()
        .daemon()
        .unwrap_err();
    assert_eq!(e.key(), Some("daemon.wait.strategy"));
    assert!(e.to_string().contains("\"nap\""), "{e}");
    for (text, key) in [
        ("[daemon]\nsetpoint_buffer = 2\n", "daemon.setpoint_buffer"),
        (
            "[daemon]\noverrun_fault_streak = 0\n",
            "daemon.overrun_fault_streak",
        ),
        (
            "[daemon]\nplant_timeout_ms = nan\n",
            "daemon.plant_timeout_ms",
        ),
        (
            "[daemon.realtime]\npriority = 100\n",
            "daemon.realtime.priority",
        ),
        (
            "[daemon]\nreplay_logs_kept = 101\n",
            "daemon.replay_logs_kept",
        ),
    ] {
        let e = parse(text).unwrap().daemon().unwrap_err();
        assert_eq!(e.key(), Some(key), "{text}: {e}");
        assert!(e.to_string().starts_with("test.toml"), "{e}");
    }
    let d = parse("[daemon]\nstate_dir = \"state\"\n")
        .unwrap()
        .daemon()
        .unwrap();
    assert_eq!(
        d.state_dir.as_deref(),
        Some(std::path::Path::new("/etc/lfd/state"))
    );
}

#[test]
fn warm_tick_is_on_by_default_with_the_hybrid_wait_and_only_with_it() {
    use lfd_loop::DaemonSection;
    assert!(Config::default().daemon().unwrap().warm_tick);
    let d = |text: &str| parse(text).unwrap().daemon();
    assert!(!d("[daemon]\nwarm_tick = false\n").unwrap().warm_tick);
    assert!(
        !d("[daemon.wait]\nstrategy = \"sleep\"\n")
            .unwrap()
            .warm_tick,
        "off by default with another wait"
    );
    let e = d("[daemon]\nwarm_tick = true\n[daemon.wait]\nstrategy = \"sleep\"\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.warm_tick"), "{e}");
    assert!(e.to_string().contains("hybrid"), "{e}");
    let e = d("[daemon]\nwarm_tick = 1\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.warm_tick"), "{e}");
}
