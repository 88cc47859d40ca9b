//! The omninav runner: `cargo xtask <command>`, the command line over the experiments
//! library (`omninav-lab`).
//!
//! It owns argument parsing, the terminal (progress bars, printing where outputs went)
//! and the commands that are tools rather than experiments (demo, evaluate, train,
//! bench-training). It holds no experiment, simulation or learning of its own: every
//! number comes from the crates below through the one harness.

mod args;
mod bench_training;
mod demo;
mod evaluate;
mod export;
mod replay;
mod rows;
mod term;
mod train;
mod units;

use args::ExperimentArgs;
use clap::{Parser, Subcommand};
use omninav_lab::{Experiment, Lab};
use std::sync::Arc;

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
    /// Train PPO, PPO-GRU or PPO-LSTM on an OmniWheel scenario (metrics, checkpoints, resume).
    Train(train::TrainArgs),
    /// Score a planner or a trained policy on seeded episodes through the one harness.
    Evaluate(evaluate::EvaluateArgs),
    /// A trained policy as ONNX (MLP, GRU or LSTM; normaliser inside the graph; the
    /// contract in its metadata), checked against the engine with tract before it is
    /// written (docs/DEPLOYING.md).
    Export(export::ExportArgs),
    /// Watch an episode: one seeded episode driven by one or more controllers (`--vs`),
    /// written as one self-contained HTML player (no network needed).
    Replay(replay::ReplayArgs),
    /// E1a-E1c: train PPO and PPO-GRU, training curves (Fig. 10), crossing-obstacle
    /// trajectories (Fig. 11) and Table 6.
    Ablation(ExperimentArgs),
    /// E2a-E2d: PPO-GRU against APF, A* and DWA: U-trap (Fig. 12), non-convex maps,
    /// the 50 x 50 m scene (Fig. 13), success against obstacle speed (Fig. 15).
    CompareBaselines(ExperimentArgs),
    /// E3: Table 7, velocity and heading-error curves and snapshots (Fig. 16-18).
    DynamicTest(ExperimentArgs),
    /// E4a-E4b: success over inertia lag x friction (Fig. 19) and a slippery-floor
    /// episode with commanded vs actual velocity (Fig. 20-23).
    SweepFrictionInertia(ExperimentArgs),
    /// Not in the paper: observation normalisation on/off, each snapshot scored with the
    /// mean action and with sampled actions (the study behind docs/AGENT.md's protocol).
    ProtocolStudy(StudyArgs),
    /// Not in the paper (issue 16): when does memory matter? PPO, PPO-GRU, the frame-stack
    /// MLP (any policies of the profile's `memory_ablation`) scored under degraded
    /// observations and against obstacle speed, and trained under one condition. Trains
    /// more policies than `reproduce`, which does not run it.
    MemoryAblation(StudyArgs),
    /// Not in the paper (issue 15): a generalist PPO-GRU trained on a mixture of worlds
    /// with randomised physics against the open-map PPO-GRU and APF, A*, DWA on U-trap
    /// families, dead-end corridors, Table 6 and the E4a grid. Not run by `reproduce`.
    Generalise(StudyArgs),
    /// Not in the paper (issue 28): which reading of the paper gives its fingerprints
    /// (episodes in 2M steps, reward plateaus, collisions per Table 6 episode)? Trains
    /// each reading's PPO and PPO-GRU, scores them on Table 6 under the reading, ranks
    /// every reading and rule against the paper and scores the pre-registered
    /// predictions. Not run by `reproduce`.
    RegimeStudy(StudyArgs),
    /// Time training end to end (steps/s, CPU use, peak memory) for the Table 4 configs,
    /// and optionally the Python anchors in the same run.
    BenchTraining(bench_training::BenchTrainingArgs),
    /// Two table rows of a published summary.json compared at the seed level (the
    /// seed-aware interval of the difference, the verdict): any published verdict,
    /// recomputed from the published files.
    CompareRows(rows::CompareRowsArgs),
    /// The work units of an experiment command (each training run, each evaluation cell)
    /// with content-addressed ids and dependencies, written under `<out>/units/` with a
    /// Slurm submission script; `run-unit` runs one, the command with `--assemble` then
    /// assembles the outputs (docs/SCALING.md).
    Plan(units::PlanArgs),
    /// Runs one work unit of `plan` into the results folder's policies or cache.
    RunUnit(units::RunUnitArgs),
    /// Every experiment of the paper above (not the protocol study, the memory
    /// ablation or the generalisation study), in order, sharing the trained policies; writes an
    /// overview of which of the paper's claims hold.
    Reproduce(ReproduceArgs),
}

#[derive(clap::Args)]
struct ReproduceArgs {
    #[command(flatten)]
    common: ExperimentArgs,
    /// Also copy every report, summary and figure, with the overview as README.md, to
    /// this folder (how docs/results/quick/ is made).
    #[arg(long)]
    publish: Option<std::path::PathBuf>,
}

/// A study `reproduce` does not run: its own run, and optionally its own publication.
#[derive(clap::Args)]
struct StudyArgs {
    #[command(flatten)]
    common: ExperimentArgs,
    /// Also copy the study's report, summary, figures, episode CSVs (over 1 MiB gzipped)
    /// and replays to `<this folder>/<study>/`, and list it in the folder's README.md
    /// (how docs/results/paper/generalise/ is made).
    #[arg(long)]
    publish: Option<std::path::PathBuf>,
}

/// Opens the profile the flags name, with progress on the terminal.
fn lab(args: &ExperimentArgs) -> anyhow::Result<Lab> {
    Lab::open(&args.options(), Arc::new(term::Terminal))
}

fn main() -> anyhow::Result<()> {
    let experiment = |args: &ExperimentArgs, e: Experiment| lab(args)?.run(e);
    let study = |args: &StudyArgs, e: Experiment| {
        let lab = lab(&args.common)?;
        lab.run(e)?;
        match &args.publish {
            Some(dest) => lab.publish_study(e, dest),
            None => Ok(()),
        }
    };
    match Cli::parse().command {
        Command::Demo(args) => demo::run(&args),
        Command::Train(args) => train::run(&args),
        Command::BenchTraining(args) => bench_training::run(&args),
        Command::Evaluate(args) => evaluate::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::CompareRows(args) => rows::run(&args),
        Command::Plan(args) => units::plan(&args),
        Command::RunUnit(args) => units::run_unit(&args),
        Command::Ablation(args) => experiment(&args, Experiment::Ablation),
        Command::CompareBaselines(args) => experiment(&args, Experiment::CompareBaselines),
        Command::DynamicTest(args) => experiment(&args, Experiment::DynamicTest),
        Command::SweepFrictionInertia(args) => experiment(&args, Experiment::SweepFrictionInertia),
        Command::ProtocolStudy(args) => study(&args, Experiment::ProtocolStudy),
        Command::MemoryAblation(args) => study(&args, Experiment::MemoryAblation),
        Command::Generalise(args) => study(&args, Experiment::Generalise),
        Command::RegimeStudy(args) => study(&args, Experiment::RegimeStudy),
        Command::Reproduce(args) => {
            let lab = lab(&args.common)?;
            let start = std::time::Instant::now();
            lab.reproduce(args.publish.as_deref())?;
            println!(
                "reproduce ({}): every experiment done in {:.0} s; outputs under {}",
                lab.ctx.profile_name,
                start.elapsed().as_secs_f64(),
                lab.ctx.options.out.display()
            );
            Ok(())
        }
    }
}
