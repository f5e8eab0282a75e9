//! lfd-fleet-bench: how long the one-shot fleet view (`lfdctl --remote … fleet --json`'s code,
//! [`Remote::fleet`]) takes to list N robots, and the CPU it spends, for N = 1, 10, 25, 50,
//! interleaved over rounds.
//!
//! The N simulated robots live in a child process (this binary with `--serve N`): one Zenoh
//! session listening on a loopback port, holding per robot what a gateway declares — a
//! `lfd/<id>/status` publication at 10 Hz in the gateway's JSON, a queryable answering
//! `lfd/<id>/status`, and the liveliness token `lfd/<id>`. The parent opens a fresh session per
//! measurement as lfdctl does, so its own CPU time (getrusage) is the fleet view's alone; the
//! child's (from `/proc/<pid>/stat`) is the simulated robots'.
//!
//! `lfd-fleet-bench [--sizes 1,10,25,50] [--rounds 3]`

use std::io::{BufRead, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;
use lfd_gateway::config::GatewayMode;
use lfd_gateway::net::{Auth, open, zenoh_config};
use lfd_gateway::remote::{FLEET_WAIT, Remote};
use lfd_gateway::wire;
use zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "lfd-fleet-bench",
    about = "Fleet view latency and CPU for N robots"
)]
struct Cli {
    /// Fleet sizes, interleaved within each round.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 10, 25, 50])]
    sizes: Vec<usize>,
    /// Rounds (each measures every size once).
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Internal: serve this many simulated robots and print the endpoint.
    #[arg(long, hide = true)]
    serve: Option<usize>,
}

/// The status one simulated robot publishes and answers: the fields of the gateway's status
/// JSON the fleet view reads, with lfdd-like values.
fn status(id: &str, started: Instant) -> String {
    serde_json::json!({
        "state": "holding", "fault": null, "uptime_s": started.elapsed().as_secs_f64(),
        "deadline_misses": 0, "ticks": (started.elapsed().as_millis() as u64),
        "robot_id": id, "prefix": format!("sim-{id}"), "age_ms": 3.0,
    })
    .to_string()
}

fn serve(n: usize) -> anyhow::Result<()> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let config = zenoh_config(
        GatewayMode::Peer,
        std::slice::from_ref(&endpoint),
        &[],
        &Auth::default(),
    )?;
    let session = open(config)?;
    let started = Instant::now();
    let ids: Vec<String> = (0..n).map(|i| format!("sim-{i:03}")).collect();
    let mut publishers = Vec::new();
    let mut keep = Vec::new();
    let mut tokens = Vec::new();
    for id in &ids {
        let key = wire::key(id, "status");
        let answer_id = id.clone();
        keep.push(
            session
                .declare_queryable(&key)
                .callback(move |q| {
                    // The robot's own key, as the gateway answers (the query's may be `lfd/*/…`).
                    let k = wire::key(&answer_id, "status");
                    if let Err(e) = q.reply(k, status(&answer_id, started)).wait() {
                        eprintln!("lfd-fleet-bench: answering: {e}");
                    }
                })
                .wait()
                .map_err(|e| anyhow::anyhow!("declaring {key}: {e}"))?,
        );
        publishers.push(
            session
                .declare_publisher(key.clone())
                .wait()
                .map_err(|e| anyhow::anyhow!("declaring {key}: {e}"))?,
        );
        tokens.push(
            session
                .liveliness()
                .declare_token(wire::robot_key(id))
                .wait()
                .map_err(|e| anyhow::anyhow!("declaring the token of {id}: {e}"))?,
        );
    }
    println!("{endpoint}");
    std::io::stdout().flush()?;
    // 10 Hz, as a gateway publishes; the parent ends this process when it is done.
    let mut next = Instant::now();
    loop {
        for (id, p) in ids.iter().zip(&publishers) {
            p.put(status(id, started))
                .wait()
                .map_err(|e| anyhow::anyhow!("publishing: {e}"))?;
        }
        next += Duration::from_millis(100);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
}

/// This process's user + system CPU time so far.
fn self_cpu() -> Duration {
    // SAFETY: an all-zero rusage is a valid value of the plain C struct; getrusage fills the
    // struct it is given, and RUSAGE_SELF is always valid.
    let ru = unsafe {
        let mut ru: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_SELF, &mut ru);
        ru
    };
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    tv(ru.ru_utime) + tv(ru.ru_stime)
}

/// Another process's user + system CPU time so far (fields 14 and 15 of `/proc/<pid>/stat`).
fn proc_cpu(pid: u32) -> anyhow::Result<Duration> {
    let path = format!("/proc/{pid}/stat");
    let text = std::fs::read_to_string(&path).with_context(|| path.clone())?;
    // The command name (field 2) may hold spaces; the fields after its `)` are plain.
    let rest = text.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11).and_then(|s| s.parse().ok()).unwrap_or(0)
        + f.get(12).and_then(|s| s.parse().ok()).unwrap_or(0);
    // SAFETY: sysconf with a valid name has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as u64;
    Ok(Duration::from_secs_f64(ticks as f64 / hz as f64))
}

/// A child serving `n` robots, and its endpoint.
struct Fleet {
    child: std::process::Child,
    endpoint: String,
}

impl Fleet {
    fn start(n: usize) -> anyhow::Result<Fleet> {
        let mut child = Command::new(std::env::current_exe()?)
            .args(["--serve", &n.to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .spawn()
            .context("starting the simulated robots")?;
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().context("piped")?).read_line(&mut line)?;
        anyhow::ensure!(
            line.starts_with("tcp/"),
            "the simulated robots did not start"
        );
        Ok(Fleet {
            child,
            endpoint: line.trim().to_owned(),
        })
    }
}

impl Drop for Fleet {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One measurement: open a session as lfdctl does and list the fleet until all `n` robots
/// are listed with a status (at most 5 tries: declarations may still be arriving); the time
/// and CPU from opening to the listing.
fn measure(endpoint: &str, n: usize) -> anyhow::Result<(Duration, Duration, usize)> {
    let (t0, c0) = (Instant::now(), self_cpu());
    let remote = Remote::open(&[endpoint.to_owned()], None)?;
    let mut listed = 0;
    for _ in 0..5 {
        let entries = remote.fleet(FLEET_WAIT)?;
        listed = entries.iter().filter(|e| e.status.is_some()).count();
        if listed == n {
            break;
        }
    }
    let (wall, cpu) = (t0.elapsed(), self_cpu() - c0);
    drop(remote);
    Ok((wall, cpu, listed))
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(n) = cli.serve {
        return serve(n);
    }
    anyhow::ensure!(
        !cli.sizes.is_empty() && cli.rounds > 0,
        "--sizes and --rounds must not be empty"
    );
    println!("| round | N | listed | fleet wall ms | fleet CPU ms | robots' CPU % (10 Hz, 2 s) |");
    println!("|---|---|---|---|---|---|");
    let mut all: Vec<(usize, f64, f64, f64)> = Vec::new();
    for round in 1..=cli.rounds {
        for &n in &cli.sizes {
            let fleet = Fleet::start(n)?;
            // The robots' own cost at 10 Hz over a 2 s window before the measurement.
            let (p0, t0) = (proc_cpu(fleet.child.id())?, Instant::now());
            std::thread::sleep(Duration::from_secs(2)); // a measurement window
            let robots_pct =
                (proc_cpu(fleet.child.id())? - p0).as_secs_f64() / t0.elapsed().as_secs_f64() * 1e2;
            let (wall, cpu, listed) = measure(&fleet.endpoint, n)?;
            let (wall_ms, cpu_ms) = (wall.as_secs_f64() * 1e3, cpu.as_secs_f64() * 1e3);
            println!("| {round} | {n} | {listed} | {wall_ms:.1} | {cpu_ms:.1} | {robots_pct:.1} |");
            anyhow::ensure!(listed == n, "only {listed} of {n} robots listed");
            all.push((n, wall_ms, cpu_ms, robots_pct));
        }
    }
    println!();
    println!("| N | fleet wall ms (median) | fleet CPU ms (median) | robots' CPU % (median) |");
    println!("|---|---|---|---|");
    for &n in &cli.sizes {
        let med = |f: fn(&(usize, f64, f64, f64)) -> f64| {
            let mut v: Vec<f64> = all.iter().filter(|r| r.0 == n).map(f).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        println!(
            "| {n} | {:.1} | {:.1} | {:.1} |",
            med(|r| r.1),
            med(|r| r.2),
            med(|r| r.3)
        );
    }
    Ok(())
}
