//! `lfdctl demos`: synthetic human demonstrations (see `lfd_motion::synth` for the model), and
//! demonstrations imported from robot logs in MCAP files (see `lfd_import`).

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};
use lfd_import::{ImportOptions, Split, TimeSource};

use crate::arm::{UsageError, parse_positive};

/// Arguments of `lfdctl demos`.
#[derive(clap::Args, Debug)]
pub struct DemosArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: DemosCommand,
}

/// Subcommands of `lfdctl demos`.
#[derive(clap::Subcommand, Debug)]
pub enum DemosCommand {
    /// Generate pick-and-place demonstrations of Baxter's left gripper as demo_1.csv … in DIR.
    Synth {
        /// Seed of the generator (the shipped files use 1).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Number of demonstrations.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
        count: u64,
        /// Add orientation columns `qw,qx,qy,qz`: gripper down with a 75° wrist turn about the
        /// vertical during the carry (the positions stay those without the flag).
        #[arg(long)]
        orientation: bool,
    },
    /// Import demonstrations from a pose stream in an MCAP file (ROS 2
    /// geometry_msgs/msg/PoseStamped in CDR, or foxglove.PoseInFrame in JSON or protobuf) as
    /// demo_1.csv …
    /// (`t,x,y,z,qw,qx,qy,qz`, t from 0) in DIR, one per stretch between pauses.
    Import {
        /// The MCAP file.
        file: PathBuf,
        /// The pose topic, e.g. /tracker/pose.
        #[arg(long, required_unless_present = "list")]
        topic: Option<String>,
        /// Keep only poses whose frame id (header.frame_id) is F.
        #[arg(long, value_name = "F")]
        frame: Option<String>,
        /// Output directory (created if missing; refused if it already holds *.csv files).
        #[arg(long, value_name = "DIR", required_unless_present = "list")]
        out: Option<PathBuf>,
        /// A pause of at least this long between two poses starts a new demonstration, s.
        #[arg(long, value_name = "S", default_value = "1", value_parser = parse_positive)]
        split_gap_s: f64,
        /// The whole stream is one demonstration (no splitting at pauses).
        #[arg(long, conflicts_with = "split_gap_s")]
        per_file: bool,
        /// Sample times from the message's stamp (`header`, when the pose was measured) or
        /// the MCAP log time (`log`, when the recorder received it).
        #[arg(long, default_value = "header", value_parser = ["header", "log"])]
        time: String,
        /// Print the file's topics, schemas, encodings and message counts instead.
        #[arg(long, conflicts_with_all = ["topic", "out", "frame", "per_file"])]
        list: bool,
    },
}

/// Runs `lfdctl demos`.
pub fn run(args: &DemosArgs) -> anyhow::Result<()> {
    match &args.command {
        DemosCommand::Synth {
            seed,
            out,
            count,
            orientation,
        } => {
            std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
            let demos = if *orientation {
                lfd_motion::synth::synth_oriented_demos(*seed, *count as usize)
            } else {
                lfd_motion::synth::synth_demos(*seed, *count as usize)
            };
            for (i, d) in demos.iter().enumerate() {
                let path = out.join(format!("demo_{}.csv", i + 1));
                std::fs::write(&path, d.to_csv())
                    .with_context(|| format!("writing {}", path.display()))?;
                println!(
                    "{} ({:.2} s, {} samples)",
                    path.display(),
                    d.duration_s(),
                    d.t_s.len()
                );
            }
            Ok(())
        }
        DemosCommand::Import {
            file,
            topic,
            frame,
            out,
            split_gap_s,
            per_file,
            time,
            list,
        } => {
            if *list {
                return list_topics(file);
            }
            let (Some(topic), Some(out)) = (topic, out) else {
                bail!(UsageError("--topic and --out are required".into()));
            };
            let options = ImportOptions {
                topic: topic.clone(),
                frame: frame.clone(),
                split: if *per_file {
                    Split::PerFile
                } else {
                    Split::Gap {
                        gap_s: *split_gap_s,
                    }
                },
                time: if time == "log" {
                    TimeSource::Log
                } else {
                    TimeSource::Header
                },
            };
            import(file, &options, out)
        }
    }
}

fn list_topics(file: &Path) -> anyhow::Result<()> {
    let channels = lfd_import::list_channels(file)?;
    println!("topic\tschema\tschema encoding\tmessage encoding\tmessages");
    for c in &channels {
        println!(
            "{}\t{}\t{}\t{}\t{}",
            c.topic, c.schema_name, c.schema_encoding, c.message_encoding, c.message_count
        );
    }
    Ok(())
}

/// Imports, writes demo_<n>.csv with the CSV writer `lfdctl learn` reads, and reads the folder
/// back with that reader, so a file written here is one `learn` accepts.
fn import(file: &Path, options: &ImportOptions, out: &Path) -> anyhow::Result<()> {
    let demos = lfd_import::import_demos(file, options)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let existing = std::fs::read_dir(out)
        .with_context(|| format!("reading {}", out.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .min();
    if let Some(p) = existing {
        bail!(
            "{} already holds {}: `lfdctl learn --demos` would mix it with the imported \
             demonstrations; choose an empty --out",
            out.display(),
            p.display()
        );
    }
    for (i, d) in demos.iter().enumerate() {
        let path = out.join(format!("demo_{}.csv", i + 1));
        std::fs::write(&path, d.to_csv()).with_context(|| format!("writing {}", path.display()))?;
        println!(
            "{} ({:.2} s, {} samples, from {})",
            path.display(),
            d.duration_s(),
            d.t_s.len(),
            d.source
        );
    }
    let read = lfd_motion::demo::read_dir(out).with_context(|| {
        format!(
            "reading back the written demonstrations in {}",
            out.display()
        )
    })?;
    if read.len() != demos.len() {
        bail!(
            "{} holds {} demonstrations after writing {}",
            out.display(),
            read.len(),
            demos.len()
        );
    }
    Ok(())
}
