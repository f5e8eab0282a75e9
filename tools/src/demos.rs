//! `lfdctl demos`: synthetic human demonstrations (see `lfd_motion::synth` for the model).

use std::path::PathBuf;

use anyhow::Context as _;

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
    }
}
