//! `cargo xtask bench-training`: end-to-end training speed of the Table 4 configs, each
//! in a child process of its own (`xtask train`), with the CPU time and peak memory the
//! kernel accounts to that child; optionally the Python anchors beside them, in the same
//! run on the same machine.

use anyhow::{Context, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

#[derive(clap::Args)]
pub struct BenchTrainingArgs {
    /// Training configs to time (default: the paper's PPO-GRU and PPO, Table 4).
    #[arg(long, num_args = 1..)]
    configs: Vec<PathBuf>,
    /// PPO updates per config (each 4,100 transitions at Table 4's settings).
    #[arg(long, default_value_t = 4)]
    updates: u64,
    /// Also time the Python anchors: the folder holding `cleanrl_style_ppo_gru.py` and
    /// `sb3_ppo_mlp.py` (e.g. ../shared/anchors) ...
    #[arg(long)]
    anchors: Option<PathBuf>,
    /// ... run by this Python (a venv made by the anchors' setup.sh).
    #[arg(long, default_value = "python3")]
    python: PathBuf,
    /// Where the runs and summary.json go.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// What the kernel says of one finished child process.
struct Usage {
    wall_s: f64,
    cpu_s: f64,
    peak_rss_mb: f64,
    success: bool,
}

#[cfg(unix)]
fn run_measured(cmd: &mut Command) -> anyhow::Result<Usage> {
    let start = Instant::now();
    let child = cmd.spawn().context("starting the benchmark process")?;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 writes it for our own child.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is a child of this process that nothing else waits for.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    if r != pid {
        bail!("wait4 failed: {}", std::io::Error::last_os_error());
    }
    std::mem::forget(child); // already reaped
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Ok(Usage {
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: tv(ru.ru_utime) + tv(ru.ru_stime),
        // Linux reports ru_maxrss in KiB.
        peak_rss_mb: ru.ru_maxrss as f64 / 1024.0,
        success: libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
    })
}

#[cfg(not(unix))]
fn run_measured(cmd: &mut Command) -> anyhow::Result<Usage> {
    let start = Instant::now();
    let status = cmd.status().context("starting the benchmark process")?;
    Ok(Usage {
        wall_s: start.elapsed().as_secs_f64(),
        cpu_s: f64::NAN,
        peak_rss_mb: f64::NAN,
        success: status.success(),
    })
}

#[derive(Serialize)]
struct Row {
    name: String,
    command: String,
    /// Median of the per-update rates (rollout + update) in metrics.csv, or the figure
    /// the anchor prints.
    steps_per_second: f64,
    /// Steps ÷ wall time of the whole process (start-up and checkpoint saves included).
    steps_per_second_end_to_end: Option<f64>,
    cpu_percent: f64,
    peak_memory_mb: f64,
    wall_seconds: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Per-update rates and the final step count from a training run's metrics.csv.
fn read_metrics(path: &Path) -> anyhow::Result<(Vec<f64>, u64)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (sps, steps) = (col("steps_per_second"), col("steps"));
    let (Some(sps), Some(steps)) = (sps, steps) else {
        bail!("{}: no steps_per_second/steps columns", path.display());
    };
    let mut rates = Vec::new();
    let mut last = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        rates.push(f[sps].parse()?);
        last = f[steps].parse()?;
    }
    Ok((rates, last))
}

fn omninav_row(cfg: &Path, updates: u64, out: &Path) -> anyhow::Result<Row> {
    let config = omninav_agent::TrainConfig::load(cfg)?;
    let per = (config.ppo.rollout_len() * config.ppo.num_envs) as u64;
    let steps = per * updates;
    let name = cfg
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let run_dir = out.join(&name);
    if run_dir.exists() {
        std::fs::remove_dir_all(&run_dir)?;
    }
    let exe = std::env::current_exe()?;
    let mut cmd = Command::new(&exe);
    cmd.arg("train")
        .arg("--config")
        .arg(cfg)
        .arg("--steps")
        .arg(steps.to_string())
        .arg("--out")
        .arg(&run_dir)
        .stdout(Stdio::null());
    println!("timing {name}: {updates} updates of {per} transitions ...");
    let u = run_measured(&mut cmd)?;
    if !u.success {
        bail!("training {} failed", cfg.display());
    }
    let (rates, done) = read_metrics(&run_dir.join("metrics.csv"))?;
    // The first update pays for page faults and pool start-up; report the rest.
    let steady = if rates.len() > 1 {
        rates[1..].to_vec()
    } else {
        rates
    };
    Ok(Row {
        name: format!("omninav {name}"),
        command: format!(
            "cargo xtask train --config {} --steps {steps}",
            cfg.display()
        ),
        steps_per_second: median(steady),
        steps_per_second_end_to_end: Some(done as f64 / u.wall_s),
        cpu_percent: 100.0 * u.cpu_s / u.wall_s,
        peak_memory_mb: u.peak_rss_mb,
        wall_seconds: u.wall_s,
    })
}

fn anchor_row(
    python: &Path,
    dir: &Path,
    script: &str,
    steps: u64,
    out: &Path,
) -> anyhow::Result<Row> {
    let log = out.join(format!("{script}.log"));
    let file = std::fs::File::create(&log)?;
    let mut cmd = Command::new(python);
    cmd.arg(script)
        .arg("--steps")
        .arg(steps.to_string())
        .current_dir(dir)
        // Set on some machines for old OpenBLAS builds; they slow a current numpy.
        .env_remove("OPENBLAS_CORETYPE")
        .env_remove("OPENBLAS_L2_SIZE")
        .stdout(file);
    println!("timing anchor {script} ...");
    let u = run_measured(&mut cmd)?;
    let text = std::fs::read_to_string(&log)?;
    let rate = text
        .lines()
        .filter(|l| l.starts_with("RESULT"))
        .flat_map(|l| l.split_whitespace())
        .find_map(|w| w.strip_prefix("steps_per_s="))
        .and_then(|v| v.parse::<f64>().ok());
    let Some(rate) = rate.filter(|_| u.success) else {
        bail!("{script} gave no RESULT line (see {})", log.display());
    };
    Ok(Row {
        name: format!("anchor {script}"),
        command: format!("{} {script} --steps {steps}", python.display()),
        steps_per_second: rate,
        steps_per_second_end_to_end: None,
        cpu_percent: 100.0 * u.cpu_s / u.wall_s,
        peak_memory_mb: u.peak_rss_mb,
        wall_seconds: u.wall_s,
    })
}

pub fn run(args: &BenchTrainingArgs) -> anyhow::Result<()> {
    let configs = if args.configs.is_empty() {
        let dir = omninav_lab::configs_dir();
        vec![dir.join("train/ppo-gru.ron"), dir.join("train/ppo-mlp.ron")]
    } else {
        args.configs.clone()
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| omninav_lab::repo_root().join("results/bench-training"));
    std::fs::create_dir_all(&out)?;
    let mut rows = Vec::new();
    for c in &configs {
        rows.push(omninav_row(c, args.updates, &out)?);
    }
    if let Some(dir) = &args.anchors {
        // The anchors' own rollout length: 20 envs × 205 (GRU) and 20 × 204 (SB3).
        let steps = 4100 * args.updates.max(2);
        rows.push(anchor_row(
            &args.python,
            dir,
            "cleanrl_style_ppo_gru.py",
            steps,
            &out,
        )?);
        rows.push(anchor_row(
            &args.python,
            dir,
            "sb3_ppo_mlp.py",
            4080 * args.updates.max(2),
            &out,
        )?);
    }
    println!();
    println!(
        "{:<40} {:>10} {:>12} {:>7} {:>9}",
        "run", "steps/s", "end to end", "CPU %", "peak MB"
    );
    for r in &rows {
        let e2e = r
            .steps_per_second_end_to_end
            .map(|v| format!("{v:.0}"))
            .unwrap_or_else(|| "-".into());
        println!(
            "{:<40} {:>10.0} {:>12} {:>7.0} {:>9.0}",
            r.name, r.steps_per_second, e2e, r.cpu_percent, r.peak_memory_mb
        );
    }
    let summary = serde_json::json!({
        "threads": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "cpu": omninav_lab::planner::cpu_model(),
        "updates": args.updates,
        "rows": rows,
    });
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)?;
    println!("\nsummary: {}", path.display());
    Ok(())
}
