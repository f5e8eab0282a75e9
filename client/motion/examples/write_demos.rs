//! Writes `synth_demos(seed, n)` as demo_1.csv … into a directory (the same as
//! `lfdctl demos synth`, usable before the tool is wired).

use lfd_motion::synth::synth_demos;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().ok_or("usage: write_demos DIR [SEED] [COUNT]")?);
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let n: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    std::fs::create_dir_all(&dir)?;
    for (i, d) in synth_demos(seed, n).iter().enumerate() {
        std::fs::write(dir.join(format!("demo_{}.csv", i + 1)), d.to_csv())?;
    }
    Ok(())
}
