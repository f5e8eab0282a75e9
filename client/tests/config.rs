//! `[client]` is lfd-client's: its defaults, the presets' values over them, and errors that
//! name the key and the layer that set it.

use std::path::Path;

use lfd_client::{ClientConfig, ClientSection, DemonstrationPlacement, ObstacleConfig};
use lfd_config::{Config, ConfigError};

fn client(text: &str) -> Result<ClientConfig, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))
        .unwrap()
        .client()
}

#[test]
fn the_defaults_then_the_preset_then_the_file() {
    // No preset: the embedded defaults' box, task orientation and placement.
    let c = Config::from_toml_str(
        "[robot]\nurdf = \"builtin:ur5\"\njoints = [\"shoulder_pan_joint\"]\nend_frame = \"tool0\"\n",
        "test.toml",
        Path::new("/etc/lfd"),
    )
    .unwrap()
    .client()
    .unwrap();
    assert_eq!(
        (c.workspace_min_m, c.workspace_max_m),
        ([-1.0; 3], [1.0; 3])
    );
    assert_eq!(c.orientation_rpy_rad, [std::f64::consts::PI, 0.0, 0.0]);
    assert_eq!(c.demonstrations, DemonstrationPlacement::IDENTITY);
    assert_eq!((c.lead_ticks, c.max_obstacles, c.tau_s), (10, 16, None));
    let text = "[robot]\npreset = \"panda\"\n[client]\nworkspace_max_m = [0.8, 0.5, 0.7]\n";
    let config = Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd")).unwrap();
    let c = config.client().unwrap();
    assert_eq!(c.workspace_max_m, [0.8, 0.5, 0.7]);
    assert_eq!(c.workspace_min_m, [0.2, -0.5, 0.05], "the preset's");
    assert_eq!(config.origin_of("client.workspace_min_m"), "preset panda");
    assert_eq!(config.origin_of("client.workspace_max_m"), "test.toml");
    assert_eq!(
        client("[client]\nmodel = \"m.toml\"\n")
            .unwrap()
            .model
            .as_deref(),
        Some(Path::new("/etc/lfd/m.toml"))
    );
}

#[test]
fn bad_values_name_their_key_and_layer() {
    for (text, key) in [
        ("[client]\ntau_s = nan\n", "client.tau_s"),
        ("[client]\nlead_ticks = 0\n", "client.lead_ticks"),
        (
            "[client]\nworkspace_max_m = [0.0, 2.0, 2.0]\n",
            "client.workspace_max_m[0]",
        ),
        (
            "[client]\norientation_rpy_rad = [0.0, 9.0, 0.0]\n",
            "client.orientation_rpy_rad[1]",
        ),
        (
            "[client.demonstrations]\nscale = [1.0, 0.0, 1.0]\n",
            "client.demonstrations.scale[1]",
        ),
        (
            "[client]\narrival_tolerance_m = 1.0\n",
            "client.arrival_tolerance_m",
        ),
    ] {
        let e = client(text).unwrap_err();
        assert_eq!(e.key(), Some(key), "{text}: {e}");
        assert!(e.to_string().starts_with("test.toml"), "{e}");
    }
    let e = client("[client]\nlead = 3\n").unwrap_err();
    assert!(
        e.to_string().starts_with("test.toml:2:") && e.to_string().contains("lead"),
        "{e}"
    );
}

#[test]
fn obstacles_and_the_oriented_set_are_read_and_bad_entries_name_their_key() {
    let c = client(
        "[client]\nmax_obstacles = 2\n[client.demonstrations]\noriented = true\n\
         [[client.obstacles]]\nid = 4\ncentre_m = [0.7, 0.3, 0.2]\nradius_m = 0.05\n",
    )
    .unwrap();
    assert!(c.demonstrations.oriented);
    assert_eq!(c.max_obstacles, 2);
    assert_eq!(
        c.obstacles,
        vec![ObstacleConfig {
            id: 4,
            centre_m: [0.7, 0.3, 0.2],
            radius_m: 0.05
        }]
    );
    let entry = |id: u32, r: &str| {
        format!("[[client.obstacles]]\nid = {id}\ncentre_m = [0.7, 0.3, 0.2]\nradius_m = {r}\n")
    };
    let e = client(&format!("[client]\n{}", entry(1, "0.0"))).unwrap_err();
    assert!(
        e.to_string().contains("client.obstacles[0].radius_m"),
        "{e}"
    );
    let e = client(&format!("{}{}", entry(1, "0.1"), entry(1, "0.1"))).unwrap_err();
    assert!(e.to_string().contains("client.obstacles[1].id"), "{e}");
    let e = client(&format!(
        "[client]\nmax_obstacles = 1\n{}{}",
        entry(1, "0.1"),
        entry(2, "0.1")
    ))
    .unwrap_err();
    assert!(e.to_string().contains("client.max_obstacles = 1"), "{e}");
    let e = client("[[client.obstacles]]\nid = 1\ncentre = [0.0, 0.0, 0.0]\nradius_m = 0.1\n")
        .unwrap_err();
    assert!(e.to_string().contains("centre"), "{e}");
}
