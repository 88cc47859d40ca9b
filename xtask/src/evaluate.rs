//! `cargo xtask evaluate`: score one controller — a classical planner, the scripted
//! reference, or a trained checkpoint — on seeded episodes through the harness.

use crate::args::ActionsArg;
use anyhow::Context;
use clap::ValueEnum;
use omninav_agent::Backend;
use omninav_env::OmniWheelConfig;
use omninav_env::harness::{EpisodeRecord, Summary};
use omninav_lab::Progress;
use omninav_lab::planner::{self, OnnxRef, Planner, PolicyRef};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PlannerArg {
    GoToGoal,
    Apf,
    Astar,
    Dwa,
    /// MPPI-Omni with the fine-grid global path and the movers predicted from the scan.
    Mppi,
    /// ORCA against the tracked movers along the fine-grid global path.
    Orca,
    /// A trained policy: give `--checkpoint`.
    Policy,
    /// An exported policy (`cargo xtask export`) run by tract: give `--model`.
    Onnx,
}

#[derive(clap::Args)]
pub struct EvaluateArgs {
    /// Which controller.
    #[arg(long, value_enum)]
    planner: PlannerArg,
    /// Environment config (RON) [default: <workspace>/configs/env/table6.ron, found from
    /// any directory]. A path you give is relative to the current directory.
    #[arg(long)]
    env: Option<PathBuf>,
    /// Number of episodes; episode k uses seed `seed + k`.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Planner parameters (RON) [default: the paper's values in
    /// <workspace>/configs/baselines/<planner>.ron].
    #[arg(long)]
    params: Option<PathBuf>,
    /// Checkpoint folder of a trained policy (for `--planner policy`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// An exported policy.onnx (for `--planner onnx`).
    #[arg(long)]
    model: Option<PathBuf>,
    /// How a trained policy acts: its mean action, or actions sampled from its Gaussian
    /// with a generator seeded by each episode's seed.
    #[arg(long, value_enum, default_value = "mean")]
    actions: ActionsArg,
    #[arg(long, default_value = "flex")]
    backend: Backend,
    /// Worker threads (default: all cores). Records do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Output folder [default: <workspace>/results/evaluate/<planner>].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The controller `kind` names: a planner with its parameters (`params`, or the paper's
/// values in `configs/baselines/`), the policy of the checkpoint folder `source`, or the
/// exported policy file `source`.
pub fn planner_of(
    kind: PlannerArg,
    params: Option<&Path>,
    source: Option<&Path>,
    actions: ActionsArg,
) -> anyhow::Result<Planner> {
    let params = |default: &str| {
        params.map_or_else(|| omninav_lab::repo_root().join(default), Path::to_path_buf)
    };
    Ok(match kind {
        PlannerArg::GoToGoal
        | PlannerArg::Apf
        | PlannerArg::Astar
        | PlannerArg::Dwa
        | PlannerArg::Mppi
        | PlannerArg::Orca => {
            let name = kind
                .to_possible_value()
                .expect("every planner has a name")
                .get_name()
                .to_string();
            Planner::classical(&name, &params(&format!("configs/baselines/{name}.ron")))?
        }
        PlannerArg::Policy => {
            let dir = source.context("--planner policy needs --checkpoint DIR")?;
            Planner::Policy(PolicyRef::open(dir, None)?.with_actions(actions.into()))
        }
        PlannerArg::Onnx => {
            let model = source.context("--planner onnx needs --model policy.onnx")?;
            anyhow::ensure!(
                matches!(actions, ActionsArg::Mean),
                "an exported policy is scored with its mean action"
            );
            Planner::Onnx(OnnxRef::open(model)?)
        }
    })
}

fn planner(args: &EvaluateArgs) -> anyhow::Result<Planner> {
    let source = match args.planner {
        PlannerArg::Onnx => args.model.as_deref(),
        _ => args.checkpoint.as_deref(),
    };
    planner_of(args.planner, args.params.as_deref(), source, args.actions)
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let env_path = args
        .env
        .clone()
        .unwrap_or_else(|| omninav_lab::configs_dir().join("env/table6.ron"));
    let env = OmniWheelConfig::load(&env_path)?;
    let planner = planner(args)?;
    let name = format!("{:?}", args.planner).to_lowercase();
    let out = args.out.clone().unwrap_or_else(|| {
        omninav_lab::repo_root()
            .join("results/evaluate")
            .join(&name)
    });
    std::fs::create_dir_all(&out)?;
    let seeds: Vec<u64> = (0..args.episodes).map(|k| args.seed + k).collect();
    let bar = crate::term::Terminal.episodes(&planner.name(), args.episodes);
    let jobs = args.jobs.unwrap_or_else(omninav_lab::default_jobs);
    let records = planner::run_episodes(&planner, &env, &seeds, args.backend, jobs, bar.as_ref())?;
    bar.finish();
    let summary = Summary::of(&planner.name(), &records);
    std::fs::write(
        out.join("episodes.csv"),
        planner::records_csv(&records, &[]),
    )?;
    let mut json = serde_json::to_value(&summary)?;
    if let Planner::Policy(p) = &planner {
        json["actions"] = serde_json::to_value(p.actions)?;
    }
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&json)?,
    )?;
    let s = &summary;
    if let Planner::Policy(p) = &planner {
        println!("scored with the policy's {}", p.actions.describe());
    }
    println!(
        "{} on {} ({} episodes from seed {}): success {:.1}% [95% CI {:.1}–{:.1}], collisions {:.2} ± {:.2}, reward {:.1} ± {:.1}, speed {:.2} m/s, plan {:.1} µs/step",
        s.controller,
        omninav_lab::shown(&env_path),
        s.episodes,
        args.seed,
        100.0 * s.success_rate.mean,
        100.0 * s.success_rate.ci95.0,
        100.0 * s.success_rate.ci95.1,
        s.collisions.mean,
        s.collisions.std,
        s.reward.mean,
        s.reward.std,
        s.mean_linear_speed.mean,
        s.mean_plan_us.mean
    );
    let errors: Vec<&EpisodeRecord> = records.iter().filter(|r| r.error.is_some()).collect();
    if let Some(first) = errors.first() {
        println!(
            "planning errors: {} of {} episodes could not start; the first (seed {}): {}",
            errors.len(),
            records.len(),
            first.seed,
            first.error.as_deref().unwrap_or_default()
        );
    }
    println!("episodes: {}", out.join("episodes.csv").display());
    println!("summary:  {}", out.join("summary.json").display());
    Ok(())
}
