//! Files the daemon leaves in its state directory: `stats.json`, one `.hgrm` per histogram,
//! `telemetry.csv`. Snapshots are written to a temporary name and renamed, so a reader (or a
//! crash) never sees a half-written file.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use lfd_ipc::{DaemonState, FaultReason};

use crate::telemetry::{LoopStats, TickRecord};

/// The statistics as JSON: `{"ticks":…,"deadline_misses":…,"histograms":{…}}`.
pub fn stats_json(stats: &LoopStats, state: u32, fault: u32) -> serde_json::Value {
    let mut hist = serde_json::Map::new();
    for (name, h) in stats.histograms() {
        hist.insert(name.to_owned(), h.summary().to_json());
    }
    let c = &stats.counters;
    serde_json::json!({
        "state": DaemonState::try_from(state).map_or("unknown", |s| s.as_str()),
        "fault": FaultReason::try_from(fault).ok().filter(|f| *f != FaultReason::None).map(|f| f.as_str()),
        "ticks": c.ticks,
        "uptime_s": c.uptime_ns as f64 * 1e-9,
        "deadline_misses": c.deadline_misses,
        "overruns": c.overruns,
        "plant_late": c.plant_late,
        "setpoint_underruns": c.setpoint_underruns,
        "setpoints_accepted": c.setpoints_accepted,
        "setpoints_rejected": c.setpoints_rejected,
        "faults": c.faults,
        "records_dropped": c.records_dropped,
        "replay_dropped": c.replay_dropped,
        "plant_states_refused": c.plant_states_refused,
        "setpoints_refused_arm": c.setpoints_refused_arm,
        "histograms": hist,
    })
}

/// Creates `dir` (and parents) owner-only (0700): nothing lfd writes is world-readable.
pub fn create_private_dir(dir: &Path) -> io::Result<()> {
    use std::os::unix::fs::{DirBuilderExt, PermissionsExt};
    fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)?;
    fs::set_permissions(dir, fs::Permissions::from_mode(0o700))
}

/// Creates (truncates) an owner-only (0600) file.
pub fn create_private_file(path: &Path) -> io::Result<fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(path)
}

fn write_atomic(path: &Path, contents: &[u8], sync: bool) -> io::Result<()> {
    let tmp = path.with_extension("tmp");
    {
        let mut f = create_private_file(&tmp)?;
        f.write_all(contents)?;
        if sync {
            f.sync_data()?;
        }
    }
    fs::rename(&tmp, path)
}

/// Writes `stats.json` and the `.hgrm` files into `dir` (renamed into place, so never half
/// written); `sync` waits for the disk (the final snapshot), the periodic ones do not, to keep
/// kernel I/O work off the machine's real-time CPUs.
pub fn write_snapshot(
    dir: &Path,
    stats: &LoopStats,
    state: u32,
    fault: u32,
    sync: bool,
) -> io::Result<()> {
    create_private_dir(dir)?;
    let json = serde_json::to_vec_pretty(&stats_json(stats, state, fault))?;
    write_atomic(&dir.join("stats.json"), &json, sync)?;
    for (name, h) in stats.histograms() {
        write_atomic(
            &dir.join(format!("{name}.hgrm")),
            h.to_hgrm().as_bytes(),
            sync,
        )?;
    }
    Ok(())
}

/// The telemetry CSV of an `N`-joint arm: one row per `every` ticks, flushed on exit.
pub struct TelemetryWriter<const N: usize> {
    out: BufWriter<fs::File>,
    every: u64,
    path: PathBuf,
}

impl<const N: usize> TelemetryWriter<N> {
    /// Creates (truncates) `dir/telemetry.csv` and writes its header: `<field>_<j>` for the
    /// joints `j` in `0..N` of each per-joint field.
    pub fn create(dir: &Path, every: u32) -> io::Result<Self> {
        create_private_dir(dir)?;
        let path = dir.join("telemetry.csv");
        let mut out = BufWriter::with_capacity(1 << 16, create_private_file(&path)?);
        let mut header = String::from("t_s,tick,state,fault");
        for field in ["q", "q_d", "e1", "tau", "w_norm"] {
            for j in 0..N {
                header.push_str(&format!(",{field}_{j}"));
            }
        }
        header.push_str(",wake_error_ns,compute_ns,plant_rtt_ns,plant_silent_ticks\n");
        out.write_all(header.as_bytes())?;
        Ok(TelemetryWriter {
            out,
            every: u64::from(every.max(1)),
            path,
        })
    }

    /// Where it writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `r` if its tick is on the decimation grid.
    pub fn record(&mut self, r: &TickRecord<N>, start_ns: u64) -> io::Result<()> {
        if !r.tick.is_multiple_of(self.every) {
            return Ok(());
        }
        let mut line = format!(
            "{:.6},{},{},{}",
            r.woke_ns.saturating_sub(start_ns) as f64 * 1e-9,
            r.tick,
            DaemonState::try_from(r.state).map_or("unknown", |s| s.as_str()),
            FaultReason::try_from(r.fault).map_or("unknown", |s| s.as_str()),
        );
        for arr in [&r.q_rad, &r.q_d_rad, &r.e1_rad, &r.tau_nm, &r.weight_norms] {
            for v in arr.iter() {
                line.push_str(&format!(",{v:.9}"));
            }
        }
        line.push_str(&format!(
            ",{},{},{},{}\n",
            r.wake_error_ns, r.compute_ns, r.plant_rtt_ns, r.plant_silent_ticks
        ));
        self.out.write_all(line.as_bytes())
    }

    /// Flushes to the kernel (visible to readers, survives a crash of this process).
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flushes and waits for the disk (on exit).
    pub fn sync(&mut self) -> io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()
    }
}
