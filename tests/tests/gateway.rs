//! lfd-gateway end to end: two stacks (robots `a` and `b`) with a gateway each on loopback
//! ports, Zenoh user/password authentication against one dictionary (`operator` may command,
//! `viewer` only read). A remote `lfdctl` without credentials or with a wrong password has its
//! session refused; `viewer` lists both robots in `fleet` and reads status but its goal is
//! refused as forbidden; `operator` moves a's goal while b keeps holding. A remote caller
//! SIGKILLed while its goal is in flight leaves the gateway serving, and a's lfd-client
//! SIGKILLed and restarted is reached through the same gateway. b goes stale when its
//! gateway is killed and comes back when it restarts; neither daemon is disturbed, counted
//! against the same stacks' deadline misses over an equally long window before any gateway
//! ran.

use std::io::BufRead;
use std::net::TcpListener;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use lfd_e2e::{Stack, bin, wait_for};

const GOAL: [f64; 3] = [0.72, 0.20, 0.11];
const OPERATOR_PASSWORD: &str = "e2e-operator-0123456789abcdef";
const VIEWER_PASSWORD: &str = "e2e-viewer-0123456789abcdef";

fn state(s: &serde_json::Value) -> &str {
    s["state"].as_str().unwrap_or("")
}

fn misses(s: &serde_json::Value) -> u64 {
    s["deadline_misses"]
        .as_u64()
        .expect("deadline_misses in status")
}

/// A loopback port nobody listens on now (the OS picks it; the gateway binds it next).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port()
}

fn full_stack(tag: &str, toml: &str, first: bool) -> Stack {
    let mut s = if first {
        Stack::new(tag, toml)
    } else {
        Stack::new_unserialized(tag, toml)
    };
    s.spawn("lfd-plant", &[]);
    s.spawn("lfdd", &[]);
    s.spawn("lfd-client", &[]);
    s
}

fn held(s: &Stack) -> serde_json::Value {
    s.wait_status(Duration::from_secs(40), |v| state(v) == "holding")
        .unwrap_or_else(|| panic!("never held:\n{}", s.log("lfdd")))
}

/// `lfdctl --remote A --remote B ARGS…` (no stack prefix: everything goes over Zenoh).
fn remote(endpoints: &[String], args: &[&str]) -> Command {
    let mut c = Command::new(bin("lfdctl"));
    for e in endpoints {
        c.arg("--remote").arg(e);
    }
    c.args(args)
        .stdin(Stdio::null())
        .env_remove("LFD_USER")
        .env_remove("LFD_PASSWORD_FILE");
    c
}

/// [`remote`] as `user`, its password in `password_file`.
fn remote_as(
    endpoints: &[String],
    args: &[&str],
    user: &str,
    password_file: &std::path::Path,
) -> Command {
    let mut c = remote(endpoints, args);
    c.arg("--user")
        .arg(user)
        .arg("--password-file")
        .arg(password_file);
    c
}

fn run(mut c: Command) -> Output {
    c.output().expect("running lfdctl")
}

fn json(out: &Output) -> Option<serde_json::Value> {
    serde_json::from_slice(&out.stdout).ok()
}

fn fleet_state(fleet: &serde_json::Value, id: &str) -> Option<String> {
    fleet["robots"]
        .as_array()?
        .iter()
        .find(|r| r["id"] == id)
        .map(|r| state(r).to_owned())
}

/// `lfdctl fleet --json --watch`, its lines read on a thread into a channel.
struct Watch {
    child: Child,
    lines: mpsc::Receiver<serde_json::Value>,
}

impl Watch {
    fn start(mut command: Command) -> Watch {
        let mut child = command
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("starting fleet --watch");
        let out = child.stdout.take().expect("piped");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(out).lines().map_while(Result::ok) {
                if let Ok(v) = serde_json::from_str(&line)
                    && tx.send(v).is_err()
                {
                    return;
                }
            }
        });
        Watch { child, lines }
    }

    /// Waits for a line where `id`'s state satisfies `pred`; returns the time it took.
    fn until(&self, timeout: Duration, id: &str, pred: impl Fn(&str) -> bool) -> Option<Duration> {
        let start = Instant::now();
        while let Some(left) = timeout.checked_sub(start.elapsed()) {
            match self.lines.recv_timeout(left) {
                Ok(v) if fleet_state(&v, id).is_some_and(|s| pred(&s)) => {
                    return Some(start.elapsed());
                }
                Ok(_) => {}
                Err(_) => return None,
            }
        }
        None
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Creates `dir` with the Zenoh dictionary `users` of `logins`, one `<user>.pw` password file
/// per login and `wrong.pw` (a password nobody has); returns the dictionary's path.
fn logins(dir: &std::path::Path, logins: &[(&str, &str)]) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let users_file = dir.join("users");
    let lines: String = logins.iter().map(|(u, p)| format!("{u}:{p}\n")).collect();
    std::fs::write(&users_file, lines).unwrap();
    for (user, password) in logins {
        std::fs::write(dir.join(format!("{user}.pw")), format!("{password}\n")).unwrap();
    }
    std::fs::write(dir.join("wrong.pw"), "not-the-password-0123456789\n").unwrap();
    users_file
}

#[test]
fn two_robots_over_zenoh_authenticated_goal_fleet_staleness_and_undisturbed_loops() {
    let dir = std::env::temp_dir().join(format!("lfd-e2e-gw-{}", std::process::id()));
    let users_file = logins(
        &dir,
        &[("operator", OPERATOR_PASSWORD), ("viewer", VIEWER_PASSWORD)],
    );
    let (operator_pw, viewer_pw, wrong_pw) = (
        dir.join("operator.pw"),
        dir.join("viewer.pw"),
        dir.join("wrong.pw"),
    );
    let toml = format!(
        "[gateway.security]\nusers_file = \"{}\"\ncommand_users = [\"operator\"]\n",
        users_file.display()
    );
    let mut a = full_stack("gwa", &toml, true);
    let mut b = full_stack("gwb", &toml, false);
    held(&a);
    held(&b);

    // Baseline: deadline misses over a window with no gateway at all.
    let window = Duration::from_secs(8);
    let (a0, b0) = (misses(&held(&a)), misses(&held(&b)));
    std::thread::sleep(window); // a measurement window, not a wait for a condition
    let (a1, b1) = (misses(&held(&a)), misses(&held(&b)));
    let gateway_start = Instant::now();

    let (pa, pb) = (free_port(), free_port());
    let ea = format!("tcp/127.0.0.1:{pa}");
    let eb = format!("tcp/127.0.0.1:{pb}");
    a.spawn("lfd-gateway", &["--robot-id", "a", "--listen", &ea]);
    b.spawn("lfd-gateway", &["--robot-id", "b", "--listen", &eb]);
    let both = [ea.clone(), eb.clone()];
    let operator = |args: &[&str]| remote_as(&both, args, "operator", &operator_pw);
    let viewer = |args: &[&str]| remote_as(&both, args, "viewer", &viewer_pw);

    // fleet lists both, holding, to a user that may only read.
    let fleet = wait_for(Duration::from_secs(20), || {
        let v = json(&run(viewer(&["fleet", "--json"])))?;
        (fleet_state(&v, "a").as_deref() == Some("holding")
            && fleet_state(&v, "b").as_deref() == Some("holding"))
        .then_some(v)
    })
    .unwrap_or_else(|| {
        let out = run(viewer(&["fleet", "--json"]));
        panic!(
            "fleet never listed a and b holding: {}{}\ngateway a:\n{}\ngateway b:\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
            a.log("lfd-gateway"),
            b.log("lfd-gateway")
        )
    });
    for r in fleet["robots"].as_array().unwrap() {
        assert!(
            r["last_seen_ms"].as_f64().is_some_and(|ms| ms < 1000.0),
            "{fleet}"
        );
    }

    // Remote status is the local one's JSON, plus the robot's id.
    let st = json(&run(viewer(&["--robot", "a", "status", "--json"]))).expect("status");
    assert_eq!(st["robot_id"], "a");
    assert!(st["ticks"].as_u64() > Some(0), "{st}");

    let (x, y, z) = (
        GOAL[0].to_string(),
        GOAL[1].to_string(),
        GOAL[2].to_string(),
    );
    let goal = ["--robot", "a", "goal", &x, &y, &z, "--restart", "--json"];

    // Without credentials, and with a wrong password: Zenoh refuses the session, lfdctl says
    // so and exits non-zero; nothing moves.
    for c in [
        remote(&both, &goal),
        remote_as(&both, &goal, "operator", &wrong_pw),
    ] {
        let out = run(c);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{err}");
        assert!(
            err.contains("refused the session: Zenoh user/password authentication failed"),
            "{err}"
        );
    }
    // A reader is authenticated but may not command: refused at once, with the reason.
    let t0 = Instant::now();
    let out = run(viewer(&goal));
    let v =
        json(&out).unwrap_or_else(|| panic!("no JSON: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(v["accepted"], false, "{v}");
    assert_eq!(v["reason"], "forbidden", "{v}");
    assert!(v["detail"].as_str().unwrap().contains("\"viewer\""), "{v}");
    assert!(!out.status.success());
    println!(
        "viewer's goal refused in {:.0} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    let s = a.status().expect("a's status");
    assert_eq!(state(&s), "holding", "a refused goal moved nothing: {s}");

    // With the operator's credentials: a tracks, b keeps holding.
    let accepted = |a: &Stack| {
        let v = wait_for(Duration::from_secs(20), || {
            let v = json(&run(operator(&goal)))?;
            (v["reason"] != "not-ready").then_some(v)
        });
        let v = v.expect("the client answers the remote goal");
        assert_eq!(
            v["accepted"],
            true,
            "{v}\nclient a:\n{}",
            a.log("lfd-client")
        );
    };
    accepted(&a);
    a.wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .unwrap_or_else(|| panic!("a never tracked: {:?}", a.status()));
    assert_eq!(state(&b.status().expect("b's status")), "holding");

    // A remote caller SIGKILLed while its goal is in flight (it prints `sent N` just before
    // sending goal N; killed on `sent 5`, three times): the gateway keeps serving.
    for round in 0..3 {
        let mut caller = Command::new(bin("lfd-goal-rtt"))
            .args(["--remote", &ea, "--robot", "a", "--user", "operator"])
            .arg("--password-file")
            .arg(&operator_pw)
            .args([
                "--restart",
                "--pause-ms",
                "0",
                "--count",
                "100000",
                "--progress",
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting lfd-goal-rtt");
        let err = std::io::BufReader::new(caller.stderr.take().expect("piped"));
        let mut said = Vec::new();
        let mut in_flight = false;
        for line in err.lines().map_while(Result::ok) {
            if line == "sent 5" {
                in_flight = true;
                break;
            }
            said.push(line);
        }
        caller.kill().expect("SIGKILL the caller");
        let status = caller.wait().expect("reaping the caller");
        assert!(
            in_flight,
            "round {round}: the caller never sent goal 5: {said:?}"
        );
        assert_eq!(
            std::os::unix::process::ExitStatusExt::signal(&status),
            Some(libc::SIGKILL)
        );
    }
    let st = json(&run(viewer(&["--robot", "a", "status", "--json"])))
        .expect("status after the vanished callers");
    assert_eq!(st["robot_id"], "a", "{st}");
    accepted(&a);
    assert!(
        !a.log("lfd-gateway").contains("panicked"),
        "{}",
        a.log("lfd-gateway")
    );

    // a's lfd-client SIGKILLed and started again under the same gateway: the gateway's
    // kept-open goal client reaches the new process (refusals while it starts are retried).
    a.kill("lfd-client").expect("a's client killed");
    a.spawn("lfd-client", &[]);
    let (t0, mut last, mut refused) = (Instant::now(), None, 0);
    let restarted = wait_for(Duration::from_secs(30), || {
        let v = json(&run(operator(&goal)))?;
        if v["accepted"] == true {
            return Some(());
        }
        refused += 1;
        last = Some(v);
        None
    });
    assert!(
        restarted.is_some(),
        "no remote goal accepted after lfd-client restarted: {last:?}\ngateway a:\n{}\nclient a:\n{}",
        a.log("lfd-gateway"),
        a.log("lfd-client")
    );
    println!(
        "remote goal accepted {:.0} ms after lfd-client's restart ({refused} refused, the last: {last:?})",
        t0.elapsed().as_secs_f64() * 1e3
    );
    a.wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .unwrap_or_else(|| panic!("a never tracked the new client: {:?}", a.status()));

    // Gateway b killed: b turns stale in the fleet view within 2 s, its loop runs on.
    let watch = Watch::start(viewer(&["fleet", "--json", "--watch"]));
    watch
        .until(Duration::from_secs(10), "b", |s| s != "stale")
        .expect("the watch sees b");
    let ticks_before = b.status().expect("b")["ticks"].as_u64().unwrap();
    b.kill("lfd-gateway").expect("gateway b killed");
    let stale = watch
        .until(Duration::from_secs(5), "b", |s| s == "stale")
        .expect("b never went stale");
    println!(
        "b stale {:.0} ms after its gateway was killed",
        stale.as_secs_f64() * 1e3
    );
    assert!(
        stale <= Duration::from_secs(2),
        "b stale only after {stale:?}"
    );
    let s = b.status().expect("b's lfdd still answers locally");
    assert_eq!(state(&s), "holding", "{s}");
    assert!(
        s["ticks"].as_u64().unwrap() > ticks_before,
        "b's loop runs on: {s}"
    );

    // Restarted: b is back (the watching session reconnects by itself).
    b.spawn("lfd-gateway", &["--robot-id", "b", "--listen", &eb]);
    let back = watch
        .until(Duration::from_secs(15), "b", |s| s != "stale")
        .unwrap_or_else(|| panic!("b never came back:\n{}", b.log("lfd-gateway")));
    println!(
        "b back {:.0} ms after its gateway restarted",
        back.as_secs_f64() * 1e3
    );
    drop(watch);

    // The window with gateways as long as the baseline's (padded when the steps were quicker).
    if let Some(rest) = window.checked_sub(gateway_start.elapsed()) {
        std::thread::sleep(rest);
    }
    let elapsed = gateway_start.elapsed();
    let (a2, b2) = (misses(&a.status().unwrap()), misses(&b.status().unwrap()));
    let (base_a, base_b) = (a1 - a0, b1 - b0);
    let (with_a, with_b) = (a2 - a1, b2 - b1);
    println!(
        "deadline misses: without gateways {base_a} (a) {base_b} (b) in {:.1} s; \
         with gateways {with_a} (a) {with_b} (b) in {:.1} s",
        window.as_secs_f64(),
        elapsed.as_secs_f64()
    );
    // Generous: this is a shared two-core machine; per second of run, and a fixed allowance.
    let allowed =
        |base: u64| (base as f64 / window.as_secs_f64() * elapsed.as_secs_f64() * 3.0) as u64 + 200;
    assert!(
        with_a <= allowed(base_a),
        "a: {with_a} misses with gateways, {base_a} without"
    );
    assert!(
        with_b <= allowed(base_b),
        "b: {with_b} misses with gateways, {base_b} without"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The site router of README's "A site router", run from the README's own configuration
/// (its dictionary path and port swapped for the test's) by lfd-zenoh-router: a gateway in
/// client mode logs in to it as the robot, the router authenticates everyone and its access
/// control keeps the reader from the command keys; the operator's goal goes through.
#[test]
fn the_readme_site_router_authenticates_and_keeps_readers_from_commands() {
    let dir = std::env::temp_dir().join(format!("lfd-e2e-router-{}", std::process::id()));
    let users_file = logins(
        &dir,
        &[
            ("operator", OPERATOR_PASSWORD),
            ("viewer", VIEWER_PASSWORD),
            ("arm-r", "e2e-arm-r-0123456789abcdef"),
        ],
    );
    let (operator_pw, viewer_pw, robot_pw, wrong_pw) = (
        dir.join("operator.pw"),
        dir.join("viewer.pw"),
        dir.join("arm-r.pw"),
        dir.join("wrong.pw"),
    );

    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"))
        .expect("README.md");
    let block = readme
        .split_once("cat > /etc/zenoh/router.json5 <<'JSON'\n")
        .and_then(|(_, rest)| rest.split_once("\nJSON\n"))
        .map(|(json5, _)| json5)
        .expect("README's router.json5 block");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let config = block
        .replace(
            "\"/etc/zenoh/users\"",
            &format!("{:?}", users_file.display().to_string()),
        )
        .replace("\"tcp/0.0.0.0:7447\"", &format!("{endpoint:?}"));
    assert!(
        !config.contains("/etc/zenoh") && config.contains(&endpoint),
        "README's router block changed shape:\n{block}"
    );
    let router_json5 = dir.join("router.json5");
    std::fs::write(&router_json5, &config).unwrap();
    let router_log = dir.join("router.log");
    let mut router = Command::new(bin("lfd-zenoh-router"))
        .arg("-c")
        .arg(&router_json5)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&router_log).unwrap())
        .spawn()
        .expect("starting lfd-zenoh-router");
    let router_said = || std::fs::read_to_string(&router_log).unwrap_or_default();
    wait_for(Duration::from_secs(20), || {
        router_said().contains("routing as").then_some(())
    })
    .unwrap_or_else(|| panic!("the router never listened:\n{}", router_said()));

    let toml = format!(
        "[gateway]\nmode = \"client\"\nconnect = [\"{endpoint}\"]\n\
         [gateway.security]\nusers_file = {users:?}\ncommand_users = [\"operator\"]\n\
         user = \"arm-r\"\npassword_file = {robot_pw:?}\n",
        users = users_file.display().to_string(),
        robot_pw = robot_pw.display().to_string(),
    );
    let mut r = full_stack("gwr", &toml, true);
    held(&r);
    r.spawn("lfd-gateway", &["--robot-id", "r"]);
    let via = [endpoint.clone()];
    let viewer = |args: &[&str]| remote_as(&via, args, "viewer", &viewer_pw);
    let operator = |args: &[&str]| remote_as(&via, args, "operator", &operator_pw);

    wait_for(Duration::from_secs(20), || {
        let v = json(&run(viewer(&["fleet", "--json"])))?;
        (fleet_state(&v, "r").as_deref() == Some("holding")).then_some(())
    })
    .unwrap_or_else(|| {
        panic!(
            "the router's fleet never listed r holding\ngateway:\n{}\nrouter:\n{}",
            r.log("lfd-gateway"),
            router_said()
        )
    });
    assert!(
        r.log("lfd-gateway")
            .contains("client mode, listening on [], connecting to"),
        "a client gateway listens on nothing by default:\n{}",
        r.log("lfd-gateway")
    );
    let (x, y, z) = (
        GOAL[0].to_string(),
        GOAL[1].to_string(),
        GOAL[2].to_string(),
    );
    let goal = ["--robot", "r", "goal", &x, &y, &z, "--restart", "--json"];
    let out = run(remote_as(&via, &goal, "operator", &wrong_pw));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("refused the session"),
        "a wrong password at the router: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run(viewer(&goal));
    let v =
        json(&out).unwrap_or_else(|| panic!("no JSON: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(
        v["reason"], "forbidden",
        "the router hides commands from readers: {v}"
    );
    assert_eq!(state(&r.status().expect("r's status")), "holding");
    let v = wait_for(Duration::from_secs(20), || {
        let v = json(&run(operator(&goal)))?;
        (v["reason"] != "not-ready").then_some(v)
    })
    .expect("the client answers the goal routed through the router");
    assert_eq!(
        v["accepted"],
        true,
        "{v}\ngateway:\n{}",
        r.log("lfd-gateway")
    );
    r.wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .unwrap_or_else(|| panic!("r never tracked: {:?}", r.status()));

    // SIGTERM: the router closes its session and exits 0.
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(router.id() as i32, libc::SIGTERM) };
    let status = router.wait().expect("waiting for the router");
    assert!(status.success(), "router: {status}\n{}", router_said());
    let _ = std::fs::remove_dir_all(&dir);
}

/// lfdd and lfd-plant link no network code: their binaries hold no `zenoh_transport` or
/// `tokio::runtime` (crate paths in symbols and panic locations; plain "zenoh" would match a
/// checkout's folder name in the debug info), while the gateway's does, so the scan can fail.
#[test]
fn the_real_time_binaries_link_no_zenoh_or_tokio() {
    let holds = |name: &str, needle: &[u8]| {
        let bytes = std::fs::read(bin(name)).expect("reading the binary");
        bytes.windows(needle.len()).any(|w| w == needle)
    };
    let needles = [&b"zenoh_transport"[..], b"tokio::runtime"];
    for needle in needles {
        assert!(
            holds("lfd-gateway", needle),
            "the scan finds what the gateway links"
        );
    }
    for name in ["lfdd", "lfd-plant"] {
        for needle in needles {
            assert!(
                !holds(name, needle),
                "{name} contains {:?}",
                String::from_utf8_lossy(needle)
            );
        }
    }
}
