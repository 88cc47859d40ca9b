//! `cargo xtask export`: a trained policy as ONNX (`omninav-deploy`), checked against the
//! engine with tract before it is written, and optionally the engine's rollout trace that
//! another runtime (onnxruntime from Python) is held against.

use anyhow::Context;
use omninav_agent::{AnyController, Backend};
use omninav_deploy::{OnnxPolicy, Trace, export_checkpoint};
use omninav_env::{ACTION_DIM, ObservationLayout, OmniWheelConfig};
use std::path::PathBuf;

/// The largest difference of any action component allowed between the engine and an
/// exported policy (issue 30).
pub const TOLERANCE: f32 = 1e-5;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// Checkpoint folder (a training run's `checkpoint/` or a shipped policy's folder:
    /// state.json, model.bpk, env.ron).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Output file [default: <checkpoint>/policy.onnx].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Environment of the check and the trace [default: <workspace>/configs/env/table6.ron].
    #[arg(long)]
    env: Option<PathBuf>,
    /// Steps of the engine-against-tract check (whole episodes from seed 0 until at
    /// least this many); 0 skips the check.
    #[arg(long, default_value_t = 1000)]
    steps: usize,
    /// Also write the check's rollout (observations and the engine's actions, per
    /// episode) as JSON, for another runtime to be compared against.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
}

pub fn run(args: &ExportArgs) -> anyhow::Result<()> {
    let exported = export_checkpoint(&args.checkpoint)?;
    let bytes = exported.to_bytes();
    let c = &exported.contract;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.checkpoint.join("policy.onnx"));
    if args.steps > 0 {
        let env_path = args
            .env
            .clone()
            .unwrap_or_else(|| omninav_lab::configs_dir().join("env/table6.ron"));
        let mut env = OmniWheelConfig::load(&env_path)?;
        // The check's episodes are the policy's inputs: its goal features and movers as trained.
        env.observation.goal = c.goal;
        env.observation.movers = c.movers;
        let obs_dim = ObservationLayout::of(&env).dim();
        let engine = AnyController::load(
            &omninav_agent::checkpoint::checkpoint_to_read(&args.checkpoint),
            obs_dim,
            ACTION_DIM,
            Backend::default().device(),
        )?;
        let shown = omninav_lab::shown(&env_path);
        let trace = Trace::record(engine, &env, &shown, &c.model_hash, 0, args.steps)?;
        let mut onnx = OnnxPolicy::from_bytes(&bytes).map_err(anyhow::Error::msg)?;
        let worst = trace.max_difference(&mut onnx);
        println!(
            "checked with tract: {} steps of {} episodes on {shown}, largest action difference {worst:.2e} (bound {TOLERANCE:.0e})",
            trace.steps(),
            trace.episodes.len()
        );
        anyhow::ensure!(
            worst <= TOLERANCE,
            "the exported graph differs from the engine by {worst:.2e}: not written"
        );
        if let Some(path) = &args.trace {
            std::fs::write(path, serde_json::to_vec(&trace)?)
                .with_context(|| format!("writing {}", path.display()))?;
            println!("trace:  {}", path.display());
        }
    }
    exported.write(&out)?;
    let ins: Vec<String> = c
        .state
        .iter()
        .map(|s| format!(", {} [B, {}]", s.input, s.size))
        .collect();
    let outs: Vec<String> = c.state.iter().map(|s| format!(", {}", s.output)).collect();
    println!(
        "{} ({}, {} steps): obs [B, {}]{}{} → actions, twist, log_std, value{}; dt {} s; limits {} m/s, {} rad/s; opset {}",
        c.label,
        c.kind,
        c.steps,
        c.obs_dim,
        ins.concat(),
        if c.normaliser_in_graph {
            " (normaliser in the graph)"
        } else {
            ""
        },
        outs.concat(),
        c.dt_s,
        c.action.linear_limit_mps,
        c.action.angular_limit_radps,
        c.opset
    );
    println!(
        "model:  {} ({:.1} MB)",
        out.display(),
        bytes.len() as f64 / 1e6
    );
    Ok(())
}
