//! `cargo xtask demo`: one episode of OmniWheel with the scripted go-to-goal controller,
//! run and scored through the harness like every experiment.

use anyhow::Context;
use glam::Vec2;
use omninav_env::harness::evaluate;
use omninav_env::{Env, GoToGoal, OmniWheel, OmniWheelConfig, RewardTerms};
use omninav_kinematics::{BodyTwist, Pose};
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
    reward_terms: RewardTerms,
    path_length_m: f32,
    mean_linear_speed_m_s: f32,
}

/// One row of `trajectory.csv`: the state after a step (or at the reset).
struct Row<'a> {
    step: u32,
    pose: Pose,
    velocity: BodyTwist,
    command: BodyTwist,
    reward: f32,
    terms: &'a RewardTerms,
    clearance: f32,
    target: usize,
    movers: &'a mut dyn Iterator<Item = Vec2>,
}

impl Row<'_> {
    fn write(self, csv: &mut String, dt: f32) -> std::fmt::Result {
        let (p, v, c) = (self.pose, self.velocity, self.command);
        write!(
            csv,
            "{},{:.2},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            self.step,
            self.step as f32 * dt,
            p.x,
            p.y,
            p.theta,
            v.vx,
            v.vy,
            v.omega,
            c.vx,
            c.vy,
            c.omega,
            self.reward
        )?;
        for t in self.terms.values() {
            write!(csv, ",{t:.4}")?;
        }
        write!(csv, ",{:.4},{}", self.clearance, self.target)?;
        for m in self.movers {
            write!(csv, ",{:.4},{:.4}", m.x, m.y)?;
        }
        csv.push('\n');
        Ok(())
    }
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let config_path = args
        .config
        .clone()
        .unwrap_or_else(|| omninav_lab::configs_dir().join("env/train.ron"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| omninav_lab::repo_root().join("results/demo"));
    let config = OmniWheelConfig::load(&config_path)?;
    let dt = config.episode.dt;
    let mut ctl = GoToGoal::new(config.robot.limits);
    // The episode runs through the harness, scored as every experiment scores; a local
    // environment only provides the reset state (the trajectory's first row) and the
    // scenario to write out.
    let mut env = OmniWheel::new(config.clone())?;
    let (_, start) = env.reset(Some(args.seed))?;
    let scenario = env.scenario().clone();
    let eval = evaluate(&mut ctl, &config, &[args.seed], true)?;
    let (record, trajectory) = (&eval.records[0], &eval.trajectories[0]);

    let mut csv = String::from("step,time_s,x,y,theta,vx,vy,omega,cmd_vx,cmd_vy,cmd_omega,reward");
    for name in RewardTerms::NAMES {
        write!(csv, ",{name}")?;
    }
    csv.push_str(",clearance,target");
    for i in 0..scenario.moving_obstacles.len() {
        write!(csv, ",mover{i}_x,mover{i}_y")?;
    }
    csv.push('\n');
    Row {
        step: start.step,
        pose: start.pose,
        velocity: start.velocity,
        command: start.command,
        reward: 0.0,
        terms: &start.terms,
        clearance: start.clearance,
        target: env.current_target(),
        movers: &mut env.world().movers().iter().map(|m| m.position),
    }
    .write(&mut csv, dt)?;
    for s in trajectory {
        Row {
            step: s.step,
            pose: s.pose,
            velocity: s.velocity,
            command: s.command,
            reward: s.reward,
            terms: &s.terms,
            clearance: s.clearance,
            target: s.target_index,
            movers: &mut s.movers.iter().copied(),
        }
        .write(&mut csv, dt)?;
    }
    let summary = Summary {
        config: omninav_lab::shown(&config_path),
        seed: args.seed,
        scenario: scenario.name.clone(),
        steps: record.steps,
        success: record.success,
        targets_reached: record.targets_reached,
        targets: record.targets,
        collisions: record.collisions,
        terminated: !record.timed_out,
        truncated: record.timed_out,
        episode_return: record.reward,
        reward_terms: record.terms,
        path_length_m: record.path_length,
        mean_linear_speed_m_s: record.path_length / (record.steps as f32 * dt),
    };

    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let traj = out.join("trajectory.csv");
    std::fs::write(&traj, csv)?;
    let scenario_path = out.join("scenario.ron");
    let pretty = ron::ser::PrettyConfig::default();
    std::fs::write(
        &scenario_path,
        ron::ser::to_string_pretty(&scenario, pretty)?,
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
        let seeds: Vec<u64> = (args.seed..args.seed + args.episodes).collect();
        let records = evaluate(&mut ctl, &config, &seeds, false)?.records;
        let wins = records.iter().filter(|r| r.success).count();
        let collided = records.iter().filter(|r| r.collisions > 0).count();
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
