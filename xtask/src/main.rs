//! The omninav runner: `cargo xtask <command>`.
//!
//! It owns the outer layer of the project: reading configs, running episodes or
//! experiments, writing results and printing where they went. For now it has the
//! `demo`, `train` and `evaluate` commands; the experiments of the paper arrive as
//! further commands.

mod demo;
mod evaluate;
mod train;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "xtask", about = "omninav experiment runner", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build a scenario, drive it with the scripted go-to-goal controller, print the
    /// episode summary and write the trajectory.
    Demo(demo::DemoArgs),
    /// Train PPO or PPO-GRU on an OmniWheel scenario (metrics, checkpoints, resume).
    Train(train::TrainArgs),
    /// Score a planner or a trained policy on seeded episodes through the one harness.
    Evaluate(evaluate::EvaluateArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Demo(args) => demo::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Evaluate(args) => evaluate::run(&args),
    }
}
