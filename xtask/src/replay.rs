//! `cargo xtask replay`: one seeded episode driven by one or more controllers, recorded
//! through the harness and written as a self-contained HTML player.

use crate::args::ActionsArg;
use crate::evaluate::{PlannerArg, planner_of};
use anyhow::Context;
use omninav_agent::Backend;
use omninav_env::OmniWheelConfig;
use omninav_lab::Planner;
use omninav_lab::episodes::Episode;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct ReplayArgs {
    /// The first controller (as for `evaluate`).
    #[arg(long, value_enum)]
    planner: PlannerArg,
    /// Checkpoint folder of a trained policy (for `--planner policy`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Planner parameters (RON) for `--planner` [default: configs/baselines/<planner>.ron].
    #[arg(long)]
    params: Option<PathBuf>,
    /// More controllers on the same episode, each `go-to-goal`, `apf`, `astar`, `dwa`,
    /// `mppi`, `orca` (the shipped parameters) or `policy:<checkpoint folder>`. Repeatable.
    #[arg(long = "vs", value_name = "CONTROLLER")]
    vs: Vec<String>,
    /// Environment config (RON) [default: <workspace>/configs/env/table6.ron].
    #[arg(long)]
    env: Option<PathBuf>,
    /// The episode's seed (the same scenario for every controller).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// How trained policies act: their mean action, or actions sampled with a generator
    /// seeded by the episode's seed.
    #[arg(long, value_enum, default_value = "mean")]
    actions: ActionsArg,
    #[arg(long, default_value = "flex")]
    backend: Backend,
    /// The page's heading [default: the environment file and the seed].
    #[arg(long)]
    title: Option<String>,
    /// Output file [default: <workspace>/results/replay/<env>-seed<seed>.html].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the recorded episodes as JSON: the harness's records and steps at full
    /// precision, one entry per controller.
    #[arg(long, value_name = "FILE")]
    trajectories: Option<PathBuf>,
}

/// A `--vs` value as a controller.
fn controller(spec: &str, actions: ActionsArg) -> anyhow::Result<Planner> {
    if let Some(dir) = spec.strip_prefix("policy:") {
        return planner_of(PlannerArg::Policy, None, Some(Path::new(dir)), actions);
    }
    if let Some(model) = spec.strip_prefix("onnx:") {
        return planner_of(PlannerArg::Onnx, None, Some(Path::new(model)), actions);
    }
    let kind = <PlannerArg as clap::ValueEnum>::from_str(spec, true).map_err(|_| {
        anyhow::anyhow!(
            "--vs {spec:?}: expected go-to-goal, apf, astar, dwa, mppi, orca, policy:<checkpoint folder> or onnx:<policy.onnx>"
        )
    })?;
    if matches!(kind, PlannerArg::Policy | PlannerArg::Onnx) {
        anyhow::bail!(
            "--vs {spec} needs its source: policy:<checkpoint folder> or onnx:<policy.onnx>"
        );
    }
    planner_of(kind, None, None, actions)
}

/// Track names: a policy is named with its folder, so two seeds of one policy differ;
/// a name that still repeats gets its position.
fn names(planners: &[Planner]) -> Vec<String> {
    let base: Vec<String> = planners
        .iter()
        .map(|p| match p {
            Planner::Policy(r) => {
                let folder = r
                    .checkpoint
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default();
                format!("{} ({folder})", p.name())
            }
            _ => p.name(),
        })
        .collect();
    base.iter()
        .enumerate()
        .map(|(i, n)| {
            if base.iter().filter(|m| *m == n).count() > 1 {
                format!("{n} #{}", i + 1)
            } else {
                n.clone()
            }
        })
        .collect()
}

pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let env_path = args
        .env
        .clone()
        .unwrap_or_else(|| omninav_lab::configs_dir().join("env/table6.ron"));
    let env = OmniWheelConfig::load(&env_path)?;
    let mut planners = vec![planner_of(
        args.planner,
        args.params.as_deref(),
        args.checkpoint.as_deref(),
        args.actions,
    )?];
    for spec in &args.vs {
        planners.push(controller(spec, args.actions)?);
    }
    let mut episodes = Vec::new();
    for (p, name) in planners.iter().zip(names(&planners)) {
        let mut e = Episode::record(p, &env, args.seed, args.backend)
            .with_context(|| format!("running {name} on seed {}", args.seed))?;
        e.planner = name;
        episodes.push(e);
    }
    let shown_env = omninav_lab::shown(&env_path);
    let stem = env_path
        .file_stem()
        .map_or("episode".into(), |s| s.to_string_lossy().into_owned());
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| format!("{stem}, episode seed {}", args.seed));
    let subtitle = format!(
        "{shown_env}, seed {}; trained policies act with their {}",
        args.seed,
        omninav_agent::ActionMode::from(args.actions).describe()
    );
    let html = omninav_lab::replays::page(&title, &subtitle, &env, &episodes)?;
    let out = args.out.clone().unwrap_or_else(|| {
        omninav_lab::repo_root()
            .join("results/replay")
            .join(format!("{stem}-seed{}.html", args.seed))
    });
    omninav_lab::files::write_atomic(&out, html.as_bytes())?;
    for e in &episodes {
        println!(
            "{}: {} in {} steps, {} collisions, {}/{} targets",
            e.planner,
            omninav_lab::replays::outcome(&e.record),
            e.record.steps,
            e.record.collisions,
            e.record.targets_reached,
            e.record.targets
        );
    }
    if let Some(path) = &args.trajectories {
        let json: Vec<serde_json::Value> = episodes
            .iter()
            .map(|e| {
                serde_json::json!({
                    "planner": e.planner, "record": e.record, "steps": e.steps,
                    "scenario": e.scenario,
                })
            })
            .collect();
        omninav_lab::files::write_atomic(path, serde_json::to_string(&json)?.as_bytes())?;
        println!("trajectories: {}", path.display());
    }
    println!(
        "replay: {} ({:.0} kB; open it in a browser, no network needed)",
        out.display(),
        html.len() as f64 / 1000.0
    );
    Ok(())
}
