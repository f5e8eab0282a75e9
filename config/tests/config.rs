//! Config loading: defaults, key paths in errors, ranges.

use std::path::Path;

use lfd_config::{
    Config, ConfigError, Coupling, EMBEDDED, ObstacleConfig, UrdfSource, WaitStrategy,
};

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
    assert_eq!(
        empty.daemon.wait,
        WaitStrategy::Hybrid {
            spin_window_ns: 100_000
        }
    );
}

#[test]
fn unknown_key_names_its_path() {
    let e = parse("[daemon]\nrate = 5\n").unwrap_err();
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
fn nested_wrong_type_names_its_path() {
    let e = parse("[daemon.wait]\nspin_window_us = -3\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.wait.spin_window_us"), "{e}");
}

#[test]
fn out_of_range_names_key_value_and_range() {
    let e = parse("[timing]\nrate_hz = 5\n").unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.key(), Some("timing.rate_hz"));
    assert!(msg.contains('5') && msg.contains("[100, 10000]"), "{msg}");

    let e = parse("[daemon.wait]\nstrategy = \"nap\"\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.wait.strategy"));
    assert!(e.to_string().contains("\"nap\""));

    let e = parse("[client]\ntau_s = nan\n").unwrap_err();
    assert_eq!(e.key(), Some("client.tau_s"));
}

#[test]
fn warm_tick_is_on_by_default_with_the_hybrid_wait_and_only_with_it() {
    assert!(Config::default().daemon.warm_tick);
    let c = parse("[daemon]\nwarm_tick = false\n").unwrap();
    assert!(!c.daemon.warm_tick);
    let c = parse("[daemon.wait]\nstrategy = \"sleep\"\n").unwrap();
    assert!(!c.daemon.warm_tick, "off by default with another wait");
    let e = parse("[daemon]\nwarm_tick = true\n[daemon.wait]\nstrategy = \"sleep\"\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.warm_tick"), "{e}");
    assert!(e.to_string().contains("hybrid"), "{e}");
    let e = parse("[daemon]\nwarm_tick = 1\n").unwrap_err();
    assert_eq!(e.key(), Some("daemon.warm_tick"), "{e}");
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
fn file_keys_override_the_preset_and_errors_name_the_layer() {
    let c = parse("[robot]\npreset = \"panda\"\n[client]\nworkspace_max_m = [0.8, 0.5, 0.7]\n")
        .unwrap();
    assert_eq!(c.client.workspace_max_m, [0.8, 0.5, 0.7]);
    assert_eq!(c.client.workspace_min_m, [0.2, -0.5, 0.05], "the preset's");
    assert_eq!(c.origin_of("client.workspace_min_m"), "preset panda");
    assert_eq!(c.origin_of("client.workspace_max_m"), "test.toml");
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

#[test]
fn every_preset_loads_with_its_demo_goals_inside_its_workspace() {
    for p in lfd_config::PRESETS.iter() {
        let c = Config::load_for(None, Some(p.name)).unwrap();
        assert_eq!(c.robot.preset.as_deref(), Some(p.name));
        let goal = c.demo.goal_m.expect("every preset has demo goals");
        for i in 0..3 {
            assert!(
                (c.client.workspace_min_m[i]..=c.client.workspace_max_m[i]).contains(&goal[i]),
                "{}: demo goal outside the workspace",
                p.name
            );
        }
    }
    let ur5 = Config::load_for(None, Some("ur5")).unwrap();
    assert_eq!(ur5.robot.joint_count(), 6);
    assert_eq!(ur5.robot.end_frame, "tool0");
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

#[test]
fn obstacles_and_the_oriented_set_are_read_and_bad_entries_name_their_key() {
    let c = parse(
        "[client]\nmax_obstacles = 2\n[client.demonstrations]\noriented = true\n\
         [[client.obstacles]]\nid = 4\ncentre_m = [0.7, 0.3, 0.2]\nradius_m = 0.05\n",
    )
    .unwrap();
    assert!(c.client.demonstrations.oriented);
    assert_eq!(c.client.max_obstacles, 2);
    assert_eq!(
        c.client.obstacles,
        vec![ObstacleConfig {
            id: 4,
            centre_m: [0.7, 0.3, 0.2],
            radius_m: 0.05
        }]
    );
    let entry = |id: u32, r: &str| {
        format!("[[client.obstacles]]\nid = {id}\ncentre_m = [0.7, 0.3, 0.2]\nradius_m = {r}\n")
    };
    let e = parse(&format!("[client]\n{}", entry(1, "0.0"))).unwrap_err();
    assert!(
        e.to_string().contains("client.obstacles[0].radius_m"),
        "{e}"
    );
    let e = parse(&format!("{}{}", entry(1, "0.1"), entry(1, "0.1"))).unwrap_err();
    assert!(e.to_string().contains("client.obstacles[1].id"), "{e}");
    let e = parse(&format!(
        "[client]\nmax_obstacles = 1\n{}{}",
        entry(1, "0.1"),
        entry(2, "0.1")
    ))
    .unwrap_err();
    assert!(e.to_string().contains("client.max_obstacles = 1"), "{e}");
    let e = parse("[[client.obstacles]]\nid = 1\ncentre = [0.0, 0.0, 0.0]\nradius_m = 0.1\n")
        .unwrap_err();
    assert!(e.to_string().contains("centre"), "{e}");
}

#[test]
fn gateway_defaults_to_loopback_with_commands_refused_and_errors_name_the_key() {
    let g = Config::default().gateway;
    assert_eq!(g.listen, vec!["tcp/127.0.0.1:7447".to_owned()]);
    assert_eq!(g.mode, lfd_config::GatewayMode::Peer);
    assert_eq!((g.arm_state_hz, g.read_only), (50.0, false));
    assert_eq!((g.users_file, g.command_users.len()), (None, 0));
    // A client listens on nothing unless told: its router may want the port on this host.
    let g = parse("[gateway]\nmode = \"client\"\nconnect = [\"tcp/router:7447\"]\n")
        .unwrap()
        .gateway;
    assert_eq!(
        (g.mode, g.listen.len()),
        (lfd_config::GatewayMode::Client, 0)
    );
    let g = parse(
        "[gateway]\nmode = \"client\"\nconnect = [\"tcp/router:7447\"]\nlisten = [\"tcp/0.0.0.0:7448\"]\n",
    )
    .unwrap()
    .gateway;
    assert_eq!(g.listen, vec!["tcp/0.0.0.0:7448".to_owned()]);
    let g = parse(
        "[gateway.security]\nusers_file = \"users\"\ncommand_users = [\"op\"]\n\
         user = \"arm\"\npassword_file = \"arm.pw\"\n",
    )
    .unwrap()
    .gateway;
    assert_eq!(g.users_file.as_deref(), Some(Path::new("/etc/lfd/users")));
    assert_eq!(
        g.password_file.as_deref(),
        Some(Path::new("/etc/lfd/arm.pw"))
    );
    assert_eq!(
        (g.command_users, g.user),
        (vec!["op".to_owned()], Some("arm".into()))
    );
    for (text, key) in [
        ("[gateway]\nrobot_id = \"a/b\"\n", "gateway.robot_id"),
        ("[gateway]\nmode = \"router\"\n", "gateway.mode"),
        (
            "[gateway]\nlisten = [\"udp/1.2.3.4:7447\"]\n",
            "gateway.listen[0]",
        ),
        (
            "[gateway]\nconnect = [\"tcp/host\"]\n",
            "gateway.connect[0]",
        ),
        ("[gateway]\nmode = \"client\"\n", "gateway.connect"),
        ("[gateway]\narm_state_hz = 0.0\n", "gateway.arm_state_hz"),
        (
            "[gateway.security]\ncommand_users = [\"op\"]\n",
            "gateway.security.command_users",
        ),
        (
            "[gateway.security]\nusers_file = \"u\"\ncommand_users = [\"o p\"]\n",
            "gateway.security.command_users[0]",
        ),
        (
            "[gateway.security]\nuser = \"arm\"\n",
            "gateway.security.password_file",
        ),
        (
            "[gateway.security]\npassword_file = \"p\"\n",
            "gateway.security.user",
        ),
    ] {
        let e = parse(text).unwrap_err();
        assert_eq!(e.key(), Some(key), "{text}: {e}");
    }
    let e = parse("[gateway.security]\nread_onl = true\n").unwrap_err();
    assert!(e.to_string().contains("read_onl"), "{e}");
}

/// The dictionary is read by the gateway only (`GatewayConfig::users`); its errors name the
/// config file, the key, the dictionary and its line, and a command user must be in it.
#[test]
fn gateway_users_file_is_read_and_checked_with_file_and_line() {
    let dir = std::env::temp_dir().join(format!("lfd-config-users-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let users = dir.join("users");
    let load = |command_users: &str| {
        Config::from_toml_str(
            &format!(
                "[gateway.security]\nusers_file = \"users\"\ncommand_users = {command_users}\n"
            ),
            "gw.toml",
            &dir,
        )
        .unwrap()
        .gateway
    };
    std::fs::write(&users, "op:0123456789abcdef\nviewer:fedcba9876543210\n").unwrap();
    assert_eq!(load("[\"op\"]").users("gw.toml").unwrap(), ["op", "viewer"]);
    let e = load("[\"root\"]").users("gw.toml").unwrap_err();
    assert_eq!(e.key(), Some("gateway.security.command_users[0]"), "{e}");
    assert!(e.to_string().contains("op, viewer"), "{e}");
    std::fs::write(&users, "op:0123456789abcdef\nviewer fedcba9876543210\n").unwrap();
    let e = load("[]").users("gw.toml").unwrap_err();
    assert!(matches!(e, ConfigError::Credentials { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.starts_with("gw.toml: key `gateway.security.users_file`: ")
            && msg.contains(&format!("{}:2: no `:`", users.display())),
        "{msg}"
    );
    std::fs::remove_file(&users).unwrap();
    let e = load("[]").users("gw.toml").unwrap_err();
    assert!(e.to_string().contains("cannot read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
