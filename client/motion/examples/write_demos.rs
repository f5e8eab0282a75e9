//! Writes `synth_demos(seed, n)` as demo_1.csv … into a directory (the same as
//! `lfdctl demos synth`, usable before the tool is wired); with `wrist-turn MEAN.csv`, the
//! 90° wrist-turn set of `synth::wrist_turn_demos` instead and its mean demonstration
//! (`heldout::mean_demo`, normalized dt 0.01) into MEAN.csv, for the comparison with
//! movement_primitives in BENCHMARKS.md.

use lfd_motion::heldout::mean_demo;
use lfd_motion::synth::{synth_demos, wrist_turn_demos};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: write_demos DIR [SEED] [COUNT] [wrist-turn MEAN.csv]";
    let dir = std::path::PathBuf::from(args.next().ok_or(usage)?);
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let n: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let wrist = args.next().is_some_and(|a| a == "wrist-turn");
    let demos = if wrist {
        wrist_turn_demos(seed, n)
    } else {
        synth_demos(seed, n)
    };
    std::fs::create_dir_all(&dir)?;
    for (i, d) in demos.iter().enumerate() {
        std::fs::write(dir.join(format!("demo_{}.csv", i + 1)), d.to_csv())?;
    }
    if wrist {
        let mean = args.next().ok_or(usage)?;
        std::fs::write(mean, mean_demo(&demos, 0.01)?.to_csv())?;
    }
    Ok(())
}
