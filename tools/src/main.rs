//! lfdctl: the one command-line tool of lfd (model, learn, sim, goal, status, stats, demo).

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "lfdctl", version, about = "Learning from demonstration on a hard real-time loop")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {}
}
