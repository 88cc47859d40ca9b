//! `cargo xtask demo`: one episode of OmniWheel with the scripted controller.

use anyhow::Context;
use omninav_env::{Env, GoToGoal, OmniWheel, OmniWheelConfig, RewardTerms};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Environment config (RON) [default: <workspace>/configs/env/train.ron, found from any
    /// directory]. A path you give is relative to the current directory.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Episode seed: the same seed gives the same scenario and trajectory.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder [default: <workspace>/results/demo].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Further episodes (seeds seed+1, seed+2, ...) to score the controller on; only
    /// the first episode's trajectory is written.
    #[arg(long, default_value_t = 1)]
    episodes: u64,
}

#[derive(Serialize)]
struct Summary {
    config: String,
    seed: u64,
    scenario: String,
    steps: u32,
    success: bool,
    targets_reached: usize,
    targets: usize,
    collisions: u32,
    terminated: bool,
    truncated: bool,
    episode_return: f32,
    reward_terms: RewardTermSums,
    path_length_m: f32,
    mean_linear_speed_m_s: f32,
}

#[derive(Serialize, Default)]
struct RewardTermSums {
    attraction: f32,
    repulsion: f32,
    dynamic: f32,
    heading: f32,
    smoothness: f32,
    yaw: f32,
    time: f32,
    event: f32,
}

impl RewardTermSums {
    fn add(&mut self, t: &RewardTerms) {
        self.attraction += t.attraction;
        self.repulsion += t.repulsion;
        self.dynamic += t.dynamic;
        self.heading += t.heading;
        self.smoothness += t.smoothness;
        self.yaw += t.yaw;
        self.time += t.time;
        self.event += t.event;
    }
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let config_path = args
        .config
        .clone()
        .unwrap_or_else(|| crate::experiments::configs_dir().join("env/train.ron"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::experiments::repo_root().join("results/demo"));
    let config = OmniWheelConfig::load(&config_path)?;
    let mut env = OmniWheel::new(config)?;
    let ctl = GoToGoal::new(env.layout());
    let (mut obs, info) = env.reset(Some(args.seed))?;
    let movers = env.scenario().moving_obstacles.len();

    let mut csv = String::from("step,time_s,x,y,theta,vx,vy,omega,cmd_vx,cmd_vy,cmd_omega,reward");
    for name in RewardTerms::NAMES {
        write!(csv, ",{name}")?;
    }
    csv.push_str(",clearance,target");
    for i in 0..movers {
        write!(csv, ",mover{i}_x,mover{i}_y")?;
    }
    csv.push('\n');
    let dt = env.config().episode.dt;
    let row = |csv: &mut String,
               info: &omninav_env::StepInfo,
               reward: f32,
               env: &OmniWheel|
     -> std::fmt::Result {
        let p = info.pose;
        let v = info.velocity;
        let c = info.command;
        write!(
            csv,
            "{},{:.2},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            info.step,
            info.step as f32 * dt,
            p.x,
            p.y,
            p.theta,
            v.vx,
            v.vy,
            v.omega,
            c.vx,
            c.vy,
            c.omega,
            reward
        )?;
        for t in info.terms.values() {
            write!(csv, ",{t:.4}")?;
        }
        write!(csv, ",{:.4},{}", info.clearance, env.current_target())?;
        for m in env.world().movers() {
            write!(csv, ",{:.4},{:.4}", m.position.x, m.position.y)?;
        }
        csv.push('\n');
        Ok(())
    };
    row(&mut csv, &info, 0.0, &env)?;

    let mut sums = RewardTermSums::default();
    let mut path = 0.0f32;
    let mut prev = info.pose.position();
    let last = loop {
        let s = env.step(&ctl.act(&obs))?;
        sums.add(&s.info.terms);
        path += (s.info.pose.position() - prev).length();
        prev = s.info.pose.position();
        row(&mut csv, &s.info, s.reward, &env)?;
        if s.terminated || s.truncated {
            break s;
        }
        obs = s.observation;
    };
    let info = last.info;
    let targets = env.scenario().targets.len();
    let summary = Summary {
        config: crate::experiments::shown(&config_path),
        seed: args.seed,
        scenario: env.scenario().name.clone(),
        steps: info.step,
        success: info.success(),
        targets_reached: info.targets_reached,
        targets,
        collisions: info.collisions,
        terminated: last.terminated,
        truncated: last.truncated,
        episode_return: info.episode_return,
        reward_terms: sums,
        path_length_m: path,
        mean_linear_speed_m_s: path / (info.step as f32 * dt),
    };

    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let traj = out.join("trajectory.csv");
    std::fs::write(&traj, csv)?;
    let scenario_path = out.join("scenario.ron");
    let pretty = ron::ser::PrettyConfig::default();
    std::fs::write(
        &scenario_path,
        ron::ser::to_string_pretty(env.scenario(), pretty)?,
    )?;
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)?;

    println!(
        "OmniWheel demo: scripted go-to-goal controller on {}",
        summary.scenario
    );
    println!(
        "  outcome: {} ({}/{} targets, {} collision{}, {} steps, {:.1} s)",
        if summary.success {
            "success"
        } else {
            "failure"
        },
        summary.targets_reached,
        summary.targets,
        summary.collisions,
        if summary.collisions == 1 { "" } else { "s" },
        summary.steps,
        summary.steps as f32 * dt
    );
    println!(
        "  return {:.1}; path {:.1} m at {:.2} m/s mean",
        summary.episode_return, summary.path_length_m, summary.mean_linear_speed_m_s
    );
    let t = &summary.reward_terms;
    println!(
        "  reward terms: attraction {:.1}, repulsion {:.1}, dynamic {:.1}, heading {:.1}, smoothness {:.1}, yaw {:.2}, time {:.1}, events {:.0}",
        t.attraction, t.repulsion, t.dynamic, t.heading, t.smoothness, t.yaw, t.time, t.event
    );
    if args.episodes > 1 {
        let (mut wins, mut collided) = (0u64, 0u64);
        for k in 0..args.episodes {
            let (mut obs, _) = env.reset(Some(args.seed + k))?;
            loop {
                let s = env.step(&ctl.act(&obs))?;
                if s.terminated || s.truncated {
                    wins += u64::from(s.info.success());
                    collided += u64::from(s.info.collisions > 0);
                    break;
                }
                obs = s.observation;
            }
        }
        println!(
            "  over {} episodes (seeds {}..{}): success {:.1}%, episodes with a collision {:.1}%",
            args.episodes,
            args.seed,
            args.seed + args.episodes - 1,
            100.0 * wins as f64 / args.episodes as f64,
            100.0 * collided as f64 / args.episodes as f64
        );
    }
    println!("trajectory: {}", traj.display());
    println!("scenario:   {}", scenario_path.display());
    println!("summary:    {}", summary_path.display());
    Ok(())
}
