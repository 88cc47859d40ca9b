//! `cargo xtask train`: one training run (`omninav_lab::train`) of a config, with a
//! progress bar, into `results/train/<config>/` or `--out`.

use omninav_agent::{Backend, TrainConfig};
use omninav_env::OmniWheelConfig;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Training config (RON), e.g. configs/train/ppo-gru.ron.
    #[arg(long)]
    config: PathBuf,
    /// Output folder [default: <workspace>/results/train/<config name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// CPU backend: flex (default) or ndarray (needs `--features ndarray`).
    #[arg(long, default_value = "flex")]
    backend: Backend,
    /// Continue from <out>/checkpoint if it exists.
    #[arg(long)]
    resume: bool,
    /// Override the config's total steps.
    #[arg(long)]
    steps: Option<u64>,
    /// Override the config's seed.
    #[arg(long)]
    seed: Option<u64>,
}

pub fn run(args: &TrainArgs) -> anyhow::Result<()> {
    let mut config = TrainConfig::load(&args.config)?;
    if let Some(s) = args.steps {
        config.total_steps = s;
    }
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if !args.backend.available() {
        anyhow::bail!(
            "backend {:?} is not compiled in: run with `cargo xtask --features {} ...` or `cargo run --release -p xtask --features {} -- train ...`",
            args.backend,
            args.backend.feature(),
            args.backend.feature()
        );
    }
    let env_path = config.env_path(&args.config);
    let env_config = OmniWheelConfig::load(&env_path)?;
    let name = args
        .config
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| omninav_lab::repo_root().join("results/train").join(name));
    omninav_lab::train::train(
        config,
        env_config,
        &out,
        args.backend,
        args.resume,
        &crate::term::Terminal,
    )
}
