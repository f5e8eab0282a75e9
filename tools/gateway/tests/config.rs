//! `[gateway]` is lfd-gateway's: loopback and refused commands by default, and errors that
//! name the key.

use std::path::Path;

use lfd_config::{Config, ConfigError};
use lfd_gateway::config::{GatewayConfig, GatewayMode, GatewaySection};

fn parse(text: &str) -> Result<GatewayConfig, ConfigError> {
    Config::from_toml_str(text, "test.toml", Path::new("/etc/lfd"))?.gateway()
}

#[test]
fn gateway_defaults_to_loopback_with_commands_refused_and_errors_name_the_key() {
    let g = Config::default().gateway().unwrap();
    assert_eq!(g.listen, vec!["tcp/127.0.0.1:7447".to_owned()]);
    assert_eq!(g.mode, GatewayMode::Peer);
    assert_eq!((g.arm_state_hz, g.read_only), (50.0, false));
    assert_eq!((g.users_file, g.command_users.len()), (None, 0));
    // A client listens on nothing unless told: its router may want the port on this host.
    let g = parse("[gateway]\nmode = \"client\"\nconnect = [\"tcp/router:7447\"]\n").unwrap();
    assert_eq!((g.mode, g.listen.len()), (GatewayMode::Client, 0));
    let g = parse(
        "[gateway]\nmode = \"client\"\nconnect = [\"tcp/router:7447\"]\nlisten = [\"tcp/0.0.0.0:7448\"]\n",
    )
    .unwrap();
    assert_eq!(g.listen, vec!["tcp/0.0.0.0:7448".to_owned()]);
    let g = parse(
        "[gateway.security]\nusers_file = \"users\"\ncommand_users = [\"op\"]\n\
         user = \"arm\"\npassword_file = \"arm.pw\"\n",
    )
    .unwrap();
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
        .gateway()
        .unwrap()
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
