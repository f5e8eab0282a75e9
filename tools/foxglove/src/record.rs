//! `lfd-foxglove record`: the stack's topics to an MCAP file until SIGTERM/SIGINT or
//! `--seconds`, then the file finalized (summary, indexes); a Foxglove layout beside it.
//!
//! The file is written in chunks of 256 KiB that end at least once a second, so a recorder killed with
//! SIGKILL leaves a file readable (by a linear reader) up to its last chunk. A write error
//! (a full disk) ends the recording with the error named; lfdd is another process and never
//! waits for the recorder (its supervisor's publish overwrites the oldest sample when the
//! recorder falls behind).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use foxglove::{Context, McapAttachment, McapWriteOptions, McapWriterHandle};

use crate::arm::RecordedArm;
use crate::channels::{Channels, Converter, now_unix_ns};
use crate::source::Source;

/// `lfd-foxglove record`.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// The MCAP file to write (replaced if it exists); the layout goes beside it as
    /// `<FILE stem>.layout.json`.
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
    /// Stop after this many seconds (default: at SIGTERM/SIGINT).
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    pub seconds: Option<f64>,
    /// Log joint states, link transforms and the loop's time series every this many ticks
    /// (1: every tick; the default 5 is 200 Hz at lfdd's 1 kHz).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub every_ticks: u64,
}

fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}`: expected a finite number of seconds > 0")),
    }
}

/// How often the chunk in progress is ended and written: the most a SIGKILL loses.
const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// How often the topics are drained (the telemetry buffer holds 256 ms).
const POLL_PERIOD: Duration = Duration::from_millis(2);

/// A writer that keeps the first I/O error it saw, so that one the SDK only logs is still
/// reported to the user.
struct CheckedWriter {
    inner: BufWriter<File>,
    error: Arc<Mutex<Option<String>>>,
}

impl CheckedWriter {
    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r
            && let Ok(mut slot) = self.error.lock()
        {
            slot.get_or_insert_with(|| e.to_string());
        }
        r
    }
}

impl Write for CheckedWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl Seek for CheckedWriter {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

/// `<out stem>.layout.json` beside `out`.
pub fn layout_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}.layout.json"))
}

/// Records `prefix` with the arm of `config`; returns once the file is finalized. Every
/// error names the file.
pub fn run(args: &RecordArgs, config: &lfd_config::Config, prefix: &str) -> anyhow::Result<()> {
    record(args, config, prefix).with_context(|| format!("recording to {}", args.out.display()))
}

/// The MCAP file's writer.
type Mcap = McapWriterHandle<CheckedWriter>;

fn record(args: &RecordArgs, config: &lfd_config::Config, prefix: &str) -> anyhow::Result<()> {
    lfd_rt::signals::install_stop_handler().context("signal handlers")?;
    // The default niceness on purpose: the loop and the plant are SCHED_FIFO and preempt it
    // anyway, while at nice 19 a busy host starves it into losing samples (measured in
    // BENCHMARKS.md).
    let arm = RecordedArm::load(config)?;
    let layout = layout_path(&args.out);
    let layout_json = crate::layout::layout(arm.joint_names.len(), &arm.root_frame);
    std::fs::write(&layout, serde_json::to_vec_pretty(&layout_json)?)
        .with_context(|| format!("writing the layout {}", layout.display()))?;
    let error = Arc::new(Mutex::new(None));
    let ctx = Context::new();
    let channels = Channels::new(&ctx)?;
    let mcap = create_file(&ctx, &args.out, &error)?;
    write_header(&mcap, args, config, prefix, &arm, &layout)?;
    let mut conv = Converter::new(arm, channels, args.every_ticks);
    conv.log_robot_description();
    let source = Source::open(prefix)?;
    let write_error = || error.lock().ok().and_then(|e| e.clone());
    let result = record_until_stop(
        args,
        prefix,
        &layout,
        &source,
        &mut conv,
        &mcap,
        &write_error,
    );
    // What arrived before the stop still goes in; then the summary and indexes.
    let drained = result.and_then(|()| source.poll(&mut conv).map(|_| ()));
    let closed = mcap.close().map(|_| ());
    let c = conv.counts();
    eprintln!(
        "lfd-foxglove: {} telemetry samples received, {} logged, {} lost",
        c.samples, c.logged, c.lost
    );
    if let Some(e) = write_error() {
        bail!("writing {} failed: {e}", args.out.display());
    }
    drained?;
    closed.with_context(|| format!("finalizing {}", args.out.display()))?;
    Ok(())
}

/// Creates `out` as an MCAP file written through a [`CheckedWriter`] keeping its first error
/// in `error`.
fn create_file(
    ctx: &Arc<Context>,
    out: &Path,
    error: &Arc<Mutex<Option<String>>>,
) -> anyhow::Result<Mcap> {
    let file = File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let writer = CheckedWriter {
        inner: BufWriter::with_capacity(1 << 16, file),
        error: error.clone(),
    };
    // Uncompressed on purpose, and said explicitly: mcap's default compression is zstd once any
    // crate of the build enables its `zstd` feature (lfd-import does, to read ros2 bags), and a
    // recorder's chunks cost no compression CPU beside the loop.
    let options = McapWriteOptions::new()
        .compression(None)
        .chunk_size(Some(256 << 10))
        .profile("lfd");
    ctx.mcap_writer_with_options(options)
        .create(writer)
        .with_context(|| format!("starting the MCAP file {}", out.display()))
}

/// The URDF as an attachment and the recording's metadata (prefix, robot, joints, layout).
fn write_header(
    mcap: &Mcap,
    args: &RecordArgs,
    config: &lfd_config::Config,
    prefix: &str,
    arm: &RecordedArm,
    layout: &Path,
) -> anyhow::Result<()> {
    let now = now_unix_ns();
    mcap.attach(&McapAttachment {
        log_time: now,
        create_time: now,
        name: "robot.urdf".into(),
        media_type: "application/xml".into(),
        data: arm.urdf.as_bytes().into(),
    })?;
    let layout_name = layout
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let robot = config.robot.preset.clone().unwrap_or_default();
    mcap.write_metadata(
        "lfd",
        BTreeMap::from([
            ("prefix".to_owned(), prefix.to_owned()),
            ("robot".to_owned(), robot),
            ("urdf_source".to_owned(), arm.urdf_source.clone()),
            ("root_frame".to_owned(), arm.root_frame.clone()),
            ("joints".to_owned(), arm.joint_names.join(",")),
            ("every_ticks".to_owned(), args.every_ticks.to_string()),
            ("layout".to_owned(), layout_name),
        ]),
    )?;
    Ok(())
}

/// Drains the topics into the file until a stop signal, `--seconds` or an error; the chunk in
/// progress is ended every [`FLUSH_PERIOD`].
fn record_until_stop(
    args: &RecordArgs,
    prefix: &str,
    layout: &Path,
    source: &Source,
    conv: &mut Converter,
    mcap: &Mcap,
    write_error: &dyn Fn() -> Option<String>,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut next_flush = start + FLUSH_PERIOD;
    let mut announced = false;
    loop {
        if let Some(sig) = lfd_rt::signals::stop_requested() {
            eprintln!(
                "lfd-foxglove: signal {sig}: finalizing {}",
                args.out.display()
            );
            return Ok(());
        }
        if args
            .seconds
            .is_some_and(|s| start.elapsed().as_secs_f64() >= s)
        {
            return Ok(());
        }
        source.poll(conv)?;
        if !announced && conv.counts().samples > 0 {
            announced = true;
            eprintln!(
                "lfd-foxglove: recording '{prefix}' to {} (layout {})",
                args.out.display(),
                layout.display()
            );
        }
        if Instant::now() >= next_flush {
            next_flush += FLUSH_PERIOD;
            mcap.flush().map_err(|e| anyhow::anyhow!(e))?;
        }
        if let Some(e) = write_error() {
            return Err(anyhow::anyhow!("{e}"));
        }
        std::thread::sleep(POLL_PERIOD);
    }
}
