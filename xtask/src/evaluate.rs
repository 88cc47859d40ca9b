//! `cargo xtask evaluate`: score one controller — a classical planner, the scripted
//! reference, or a trained checkpoint — on seeded episodes through the harness.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use omninav_agent::{
    Backend, GruActorCritic, MlpActorCritic, PolicyController, PolicyKind, TrainConfig,
};
use omninav_baselines::{AStar, AStarConfig, Apf, ApfConfig, Dwa, DwaConfig};
use omninav_env::config::load_ron;
use omninav_env::harness::{Controller, EpisodeRecord, GoToGoalController, Summary, evaluate};
use omninav_env::{OmniWheelConfig, RewardTerms};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Planner {
    GoToGoal,
    Apf,
    Astar,
    Dwa,
    /// A trained policy: give `--checkpoint`.
    Policy,
}

#[derive(clap::Args)]
pub struct EvaluateArgs {
    /// Which controller.
    #[arg(long, value_enum)]
    planner: Planner,
    /// Environment config (RON).
    #[arg(long, default_value = "configs/env/table6.ron")]
    env: PathBuf,
    /// Number of episodes; episode k uses seed `seed + k`.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Planner parameters (RON); defaults to the paper's values.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Checkpoint folder of a trained policy (for `--planner policy`).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    #[arg(long, default_value = "flex")]
    backend: Backend,
    /// Output folder (default: results/evaluate/<planner>).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn controller(args: &EvaluateArgs, obs_dim: usize) -> anyhow::Result<Box<dyn Controller>> {
    let params = |default: &str| {
        args.params
            .clone()
            .unwrap_or_else(|| PathBuf::from(default))
    };
    Ok(match args.planner {
        Planner::GoToGoal => Box::new(GoToGoalController { speed: 3.26 }),
        Planner::Apf => Box::new(Apf::new(load_ron::<ApfConfig>(&params(
            "configs/baselines/apf.ron",
        ))?)),
        Planner::Astar => Box::new(AStar::new(load_ron::<AStarConfig>(&params(
            "configs/baselines/astar.ron",
        ))?)),
        Planner::Dwa => Box::new(Dwa::new(load_ron::<DwaConfig>(&params(
            "configs/baselines/dwa.ron",
        ))?)),
        Planner::Policy => {
            let dir = args
                .checkpoint
                .clone()
                .context("--planner policy needs --checkpoint DIR")?;
            let dir = omninav_agent::train::checkpoint_to_read(&dir);
            let state = std::fs::read(dir.join("state.json"))
                .with_context(|| format!("reading {}", dir.display()))?;
            let head: serde_json::Value = serde_json::from_slice(&state)?;
            let cfg: TrainConfig = serde_json::from_value(head["config"].clone())?;
            let dev = args.backend.device();
            match cfg.policy.kind {
                PolicyKind::Mlp => Box::new(
                    PolicyController::<MlpActorCritic>::load(&dir, obs_dim, 3, dev)?
                        .with_name("PPO"),
                ),
                PolicyKind::Gru => Box::new(
                    PolicyController::<GruActorCritic>::load(&dir, obs_dim, 3, dev)?
                        .with_name("PPO-GRU"),
                ),
            }
        }
    })
}

fn csv(records: &[EpisodeRecord]) -> anyhow::Result<String> {
    let mut s = String::from(
        "seed,success,collisions,targets_reached,targets,steps,reward,path_length,mean_linear_speed,mean_heading_error,mean_plan_us,max_plan_us",
    );
    for n in RewardTerms::NAMES {
        write!(s, ",{n}")?;
    }
    s.push_str(",error\n");
    for r in records {
        write!(
            s,
            "{},{},{},{},{},{},{:.3},{:.3},{:.4},{:.4},{:.2},{:.2}",
            r.seed,
            r.success,
            r.collisions,
            r.targets_reached,
            r.targets,
            r.steps,
            r.reward,
            r.path_length,
            r.mean_linear_speed,
            r.mean_heading_error,
            r.mean_plan_us,
            r.max_plan_us
        )?;
        for t in r.terms.values() {
            write!(s, ",{t:.3}")?;
        }
        writeln!(s, ",{}", r.error.as_deref().unwrap_or("").replace(',', ";"))?;
    }
    Ok(s)
}

pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    let env = OmniWheelConfig::load(&args.env)?;
    let obs_dim = 2 + env.lidar.sectors + 3;
    let mut ctl = controller(args, obs_dim)?;
    let name = format!("{:?}", args.planner).to_lowercase();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results/evaluate").join(&name));
    std::fs::create_dir_all(&out)?;
    let bar = ProgressBar::new(args.episodes);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} episodes  {msg}",
        )
        .expect("valid template"),
    );
    let mut records = Vec::new();
    for k in 0..args.episodes {
        let e = evaluate(ctl.as_mut(), &env, &[args.seed + k], false)?;
        records.extend(e.records);
        let wins = records.iter().filter(|r| r.success).count();
        bar.set_message(format!(
            "success {:.1}%",
            100.0 * wins as f64 / records.len() as f64
        ));
        bar.inc(1);
    }
    bar.finish();
    let summary = Summary::of(&ctl.name(), &records);
    std::fs::write(out.join("episodes.csv"), csv(&records)?)?;
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let s = &summary;
    println!(
        "{} on {} ({} episodes from seed {}): success {:.1}% [95% CI {:.1}–{:.1}], collisions {:.2} ± {:.2}, reward {:.1} ± {:.1}, speed {:.2} m/s, plan {:.1} µs/step",
        s.controller,
        args.env.display(),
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
    println!("episodes: {}", out.join("episodes.csv").display());
    println!("summary:  {}", out.join("summary.json").display());
    Ok(())
}
