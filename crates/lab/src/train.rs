//! A training run on disk: PPO, PPO-GRU or PPO-LSTM on an OmniWheel scenario, its
//! per-update metrics (`metrics.csv`), resolved configs, checkpoints and exact resume,
//! with progress reported as it goes. `cargo xtask train` and the experiments' policies
//! both train through [`train`].

use crate::planner::{Planner, PolicyRef, records_csv};
use crate::progress::Progress;
use anyhow::Context;
use omninav_agent::checkpoint;
use omninav_agent::{
    AnyTrainer, Backend, Demonstrations, ImitationConfig, TrainConfig, UpdateMetrics,
};
use omninav_env::{Env, EnvError, FrameStack, OmniWheel, OmniWheelConfig, Snapshot, StepInfo};
use std::io::Write;
use std::path::Path;

const CSV_HEADER: &str = "update,steps,episodes,mean_return,success_rate,steps_per_second,actor_lr,log_std_mean,policy_loss,value_loss,entropy,approx_kl,clip_fraction,grad_norm,explained_variance,epochs_run,demo_mse";

fn csv_row(m: &UpdateMetrics) -> String {
    let p = &m.ppo;
    format!(
        "{},{},{},{:.3},{:.4},{:.1},{:.3e},{:.4},{:.5},{:.5},{:.4},{:.6},{:.4},{:.4},{:.4},{},{}",
        m.update,
        m.steps,
        m.episodes,
        m.mean_return,
        m.success_rate,
        m.steps_per_second,
        m.actor_lr,
        m.log_std_mean,
        p.policy_loss,
        p.value_loss,
        p.entropy,
        p.approx_kl,
        p.clip_fraction,
        p.grad_norm,
        p.explained_variance,
        p.epochs_run,
        // Empty without demonstrations beside PPO's loss.
        if p.demo_mse.is_nan() {
            String::new()
        } else {
            format!("{:.6}", p.demo_mse)
        }
    )
}

/// Clones the teacher `im` names into a fresh trainer: its demonstrations recorded (or
/// reused from `out`), the cloning's epochs in `out/imitation.csv`.
fn clone_teacher<E>(
    trainer: &mut AnyTrainer<E>,
    im: &ImitationConfig,
    env_config: &OmniWheelConfig,
    out: &Path,
    backend: Backend,
    progress: &dyn Progress,
) -> anyhow::Result<()>
where
    E: Env<Info = StepInfo> + Snapshot + Send,
{
    let weigher = crate::imitation::Weigher::new(im, env_config)?;
    let mut demos = crate::imitation::demonstrations_for(im, env_config, out, backend, progress)?;
    weigher.weigh(&mut demos);
    anyhow::ensure!(
        !demos.episodes.is_empty(),
        "the teacher {:?} left no demonstrations to clone",
        im.teacher
    );
    let mut history = Vec::new();
    let mut pass = |trainer: &mut AnyTrainer<E>,
                    demos: &Demonstrations,
                    epochs: usize,
                    round: usize|
     -> anyhow::Result<()> {
        let bar = progress.updates(epochs as u64);
        progress.note(&format!(
            "cloning {} for {epochs} epochs on {} steps",
            im.teacher,
            demos.steps()
        ));
        for e in trainer.imitate(demos, epochs, |e| {
            bar.set_message(format!("mse {:.4}, replayed {:.4}", e.mse, e.replay_mse));
            bar.inc(1);
        })? {
            history.push((round, e));
        }
        bar.finish();
        Ok(())
    };
    pass(trainer, &demos, im.epochs, 0)?;
    // Not `checkpoint/`: a run killed in a round would otherwise resume from the clone so
    // far as if its cloning were done. Without `checkpoint/` it clones again, from the
    // demonstrations on disk.
    let student_dir = out.join("student");
    for round in 0..im.dagger_rounds {
        // The clone so far drives, as a policy on disk like any other.
        trainer.save(&student_dir)?;
        let student = Planner::Policy(PolicyRef::open(&student_dir, Some("clone"))?);
        let (mut more, records) = crate::imitation::dagger_round(
            im,
            env_config,
            &student,
            round,
            backend,
            crate::default_jobs(),
            progress,
        )?;
        let wins = records.iter().filter(|r| r.success).count();
        progress.note(&format!(
            "DAgger round {}: the clone finished {wins} of {} episodes",
            round + 1,
            records.len()
        ));
        std::fs::write(
            out.join(format!("dagger-{}.csv", round + 1)),
            records_csv(&records, &[]),
        )?;
        // Kept: a resumed run whose PPO loss holds the demonstrations reads them back.
        more.save(&dagger_file(out, round + 1))?;
        weigher.weigh(&mut more);
        demos.episodes.extend(more.episodes);
        pass(trainer, &demos, im.dagger_epochs, round + 1)?;
    }
    checkpoint::remove_checkpoint(&student_dir)?;
    let path = out.join("imitation.csv");
    let mut csv = std::fs::File::create(&path)?;
    writeln!(csv, "round,epoch,mse,replay_mse,grad_norm")?;
    for (round, e) in &history {
        writeln!(
            csv,
            "{round},{},{:.6},{:.6},{:.4}",
            e.epoch, e.mse, e.replay_mse, e.grad_norm
        )?;
    }
    progress.note(&format!("cloning:    {}", path.display()));
    Ok(())
}

/// Where DAgger round `round` (from 1) keeps the episodes the teacher labelled.
fn dagger_file(out: &Path, round: usize) -> std::path::PathBuf {
    out.join(format!("dagger-{round}.bin"))
}

/// Everything a run in `out` cloned, in the order it was cloned: the teacher's
/// demonstrations, then each DAgger round's.
fn cloned_demonstrations(
    im: &ImitationConfig,
    env_config: &OmniWheelConfig,
    out: &Path,
    backend: Backend,
    progress: &dyn Progress,
) -> anyhow::Result<Demonstrations> {
    let weigher = crate::imitation::Weigher::new(im, env_config)?;
    let mut demos = crate::imitation::demonstrations_for(im, env_config, out, backend, progress)?;
    for round in 1..=im.dagger_rounds {
        let path = dagger_file(out, round);
        let more = Demonstrations::load(&path).map_err(anyhow::Error::msg)?;
        demos.episodes.extend(more.episodes);
    }
    weigher.weigh(&mut demos);
    Ok(demos)
}

/// Trains `config` on `env_config` into `out` (metrics.csv, config.ron, env.ron,
/// checkpoint/), continuing from `out/checkpoint` when `resume` is set and one exists.
pub fn train(
    config: TrainConfig,
    env_config: OmniWheelConfig,
    out: &Path,
    backend: Backend,
    resume: bool,
    progress: &dyn Progress,
) -> anyhow::Result<()> {
    // A frame-stacked policy trains on environments that stack their observations; the
    // plain ones keep the bare environment (and its checkpoints' format).
    let k = config.policy.frame_stack;
    let plain = |c: &OmniWheelConfig| OmniWheel::new(c.clone());
    let stacked = |c: &OmniWheelConfig| OmniWheel::new(c.clone()).map(|e| FrameStack::new(e, k));
    if k > 1 {
        run_with(config, env_config, out, backend, resume, progress, stacked)
    } else {
        run_with(config, env_config, out, backend, resume, progress, plain)
    }
}

fn run_with<E>(
    config: TrainConfig,
    env_config: OmniWheelConfig,
    out: &Path,
    backend: Backend,
    resume: bool,
    progress: &dyn Progress,
    make: impl Fn(&OmniWheelConfig) -> Result<E, EnvError>,
) -> anyhow::Result<()>
where
    E: Env<Info = StepInfo> + Snapshot + Send,
{
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let checkpoint = out.join("checkpoint");
    let envs = || -> anyhow::Result<Vec<E>> {
        (0..config.ppo.num_envs)
            .map(|_| make(&env_config).map_err(Into::into))
            .collect()
    };
    let device = backend.device();
    let resuming = resume
        && checkpoint::checkpoint_to_read(&checkpoint)
            .join(checkpoint::STATE_FILE)
            .exists();
    // Before the trainer: a clone driving DAgger's episodes is opened from the checkpoint
    // with the env.ron beside it, as any policy.
    std::fs::write(
        out.join("env.ron"),
        ron::ser::to_string_pretty(&env_config, ron::ser::PrettyConfig::default())?,
    )?;
    let mut trainer = if resuming {
        let mut t = AnyTrainer::<E>::resume(&checkpoint, envs()?, device)?;
        t.config_mut().total_steps = config.total_steps;
        if t.demonstrations_needed().is_some() {
            let im = t
                .config()
                .imitation
                .clone()
                .expect("demonstrations come from it");
            let demos = cloned_demonstrations(&im, &env_config, out, backend, progress)?;
            t.attach_demonstrations(&demos)?;
        }
        t
    } else {
        let mut t = AnyTrainer::<E>::new(config.clone(), envs()?, device)?;
        if let Some(im) = &config.imitation {
            clone_teacher(&mut t, im, &env_config, out, backend, progress)?;
            t.save(&checkpoint)?;
        }
        t
    };
    let pretty = ron::ser::PrettyConfig::default();
    std::fs::write(
        out.join("config.ron"),
        ron::ser::to_string_pretty(trainer.config(), pretty)?,
    )?;

    let metrics_path = out.join("metrics.csv");
    // Rows written after the checkpoint a resumed run starts from are dropped: the
    // resumed run writes them again, identically.
    let kept: Vec<String> = if resuming {
        std::fs::read_to_string(&metrics_path)
            .unwrap_or_default()
            .lines()
            .skip(1)
            .filter(|l| {
                l.split(',')
                    .next()
                    .and_then(|u| u.parse::<usize>().ok())
                    .is_some_and(|u| u <= trainer.updates())
            })
            .map(str::to_string)
            .collect()
    } else {
        Vec::new()
    };
    let mut metrics = std::fs::File::create(&metrics_path)?;
    writeln!(metrics, "{CSV_HEADER}")?;
    for row in kept {
        writeln!(metrics, "{row}")?;
    }

    let total = trainer.total_updates() as u64;
    let bar = progress.updates(total);
    bar.set_position(trainer.updates() as u64);
    progress.note(&format!(
        "training {:?} policy for {} steps ({} updates of {} transitions) on {}",
        trainer.config().policy.kind,
        trainer.config().total_steps,
        total,
        trainer.config().ppo.rollout_len() * trainer.config().ppo.num_envs,
        out.display()
    ));
    let start = std::time::Instant::now();
    let first_step = trainer.steps();
    while !trainer.is_done() {
        let m = trainer.train_update()?;
        writeln!(metrics, "{}", csv_row(&m))?;
        let overall = (m.steps - first_step) as f64 / start.elapsed().as_secs_f64();
        bar.set_message(format!(
            "{:.0} steps/s  return {:.0}  success {:.0}%  kl {:.4}",
            overall,
            m.mean_return,
            100.0 * m.success_rate,
            m.ppo.approx_kl
        ));
        bar.inc(1);
        if trainer.updates() % trainer.config().checkpoint_every.max(1) == 0 {
            trainer.save(&checkpoint)?;
        }
    }
    trainer.save(&checkpoint)?;
    bar.finish();
    progress.note(&format!("metrics:    {}", metrics_path.display()));
    progress.note(&format!("checkpoint: {}", checkpoint.display()));
    Ok(())
}
