//! `cargo xtask protocol-study`: how the learned policies are trained and scored.
//!
//! Not an experiment of the paper but the study behind two of our decisions
//! (docs/AGENT.md): whether observations are normalised, and whether a policy is scored
//! with its mean action or with actions sampled from its Gaussian, which the paper does
//! not say. Each arm (a training config) is trained for every seed in chunks of
//! `snapshot_steps`; after each chunk the policy is kept as `snap-<steps>/` (model and
//! state, no optimiser), so the mean and the sampled action can be scored along the run.
//! Chunks resume exactly, so the last snapshot is the policy of one uninterrupted run.

use crate::ctx::Ctx;
use crate::curves::training_curve;
use crate::episodes::EpisodesCsv;
use crate::markdown::{md_figure, md_table};
use crate::options::shown;
use crate::planner::Trained;
use crate::planner::{self, Planner, PolicyRef};
use crate::policies::claim_folder;
use crate::report::Outputs;
use crate::stats::{Failures, Row, Spread};
use crate::units::{self, Planning, Work};
use anyhow::Context;
use omninav_agent::checkpoint::{self, CheckpointState};
use omninav_agent::{ActionMode, TrainConfig};
use omninav_env::harness::EpisodeRecord;
use omninav_env::{ObservationLayout, OmniWheelConfig};
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

pub const NAME: &str = "protocol-study";

/// One arm: a training config with the study's overrides, named in tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    pub name: String,
    /// Its policies' folders: `<slug>-seed<k>`.
    pub slug: String,
    /// Training config, relative to the profile file.
    pub config: String,
    /// Overrides the config's `ppo.normalize_observations`.
    #[serde(default)]
    pub normalize_observations: Option<bool>,
}

/// The study's part of a profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolStudy {
    pub arms: Vec<Arm>,
    /// Steps per chunk: a snapshot is kept after each.
    pub snapshot_steps: u64,
    pub snapshots: usize,
    /// Where the snapshots are scored along the run, and with how many episodes.
    pub curve_env: String,
    pub curve_episodes: u64,
    /// Where the last snapshot is scored, and with how many episodes.
    pub final_envs: Vec<String>,
    pub final_episodes: u64,
}

impl ProtocolStudy {
    pub fn validate(&self, file: &Path) -> Result<(), omninav_env::config::ConfigError> {
        let bad = |field: &str, why: &str| {
            Err(omninav_env::config::ConfigError::invalid(
                file,
                format!("protocol_study.{field}"),
                why,
            ))
        };
        if self.arms.is_empty() {
            return bad("arms", "needs at least one arm");
        }
        let mut slugs: Vec<&str> = self.arms.iter().map(|a| a.slug.as_str()).collect();
        slugs.sort_unstable();
        if slugs.windows(2).any(|w| w[0] == w[1]) || slugs.iter().any(|s| s.is_empty()) {
            return bad("arms", "every arm needs its own non-empty slug");
        }
        if self.snapshot_steps == 0 || self.snapshots == 0 {
            return bad(
                "snapshots",
                "snapshot_steps and snapshots must be at least 1",
            );
        }
        if self.curve_episodes == 0 || self.final_episodes == 0 {
            return bad("final_episodes", "episode counts must be at least 1");
        }
        if self.final_envs.is_empty() {
            return bad("final_envs", "needs at least one environment");
        }
        Ok(())
    }
}

const MODES: [ActionMode; 2] = [ActionMode::Mean, ActionMode::Sampled];

fn mode_slug(m: ActionMode) -> &'static str {
    match m {
        ActionMode::Mean => "mean",
        ActionMode::Sampled => "sampled",
    }
}

/// One snapshot of one seed along training: its steps, the training rate, the scored
/// success of both protocols, and the mean log σ.
#[derive(Clone, Copy)]
struct Point {
    steps: f64,
    training: f64,
    mean: f64,
    sampled: f64,
    log_std: f64,
}

/// One snapshot of one training seed of one arm.
struct Snapshot {
    steps: u64,
    policy: PolicyRef,
    dir: PathBuf,
}

/// One training seed of one arm: its folder and its snapshots, oldest first.
struct SeedRun {
    train_seed: u64,
    dir: PathBuf,
    snapshots: Vec<Snapshot>,
}

fn file_stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "arm".into())
}

/// Trains (or reuses) every chunk of seed `k` of `arm`.
fn train_seed(ctx: &Ctx, sec: &ProtocolStudy, arm: &Arm, k: usize) -> anyhow::Result<SeedRun> {
    let cfg_path = ctx.resolve(&arm.config);
    let mut config = TrainConfig::load(&cfg_path)?;
    config.seed += k as u64;
    if let Some(n) = arm.normalize_observations {
        config.ppo.normalize_observations = n;
    }
    let env_config = OmniWheelConfig::load(&config.env_path(&cfg_path))?;
    let dir = ctx
        .options
        .out
        .join("policies")
        .join(&ctx.profile_name)
        .join(NAME)
        .join(format!("{}-seed{}", arm.slug, config.seed));
    if let Some(plan) = &ctx.planning {
        return plan_seed(ctx, plan, sec, arm, k, config, env_config, dir);
    }
    let _claim = claim_folder(&dir, || {
        ctx.note(&format!(
            "{} seed {}: waiting for another process training {}",
            arm.name,
            config.seed,
            dir.display()
        ))
    })?;
    if ctx.options.retrain && ctx.mark_retrained(&dir) && dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    let mut snapshots = Vec::new();
    for (target, snap) in snapshot_folders(sec, &dir) {
        let mut chunk = config.clone();
        chunk.total_steps = target;
        if !snap.join(checkpoint::MODEL_FILE).exists() {
            anyhow::ensure!(
                !ctx.options.assemble,
                "{} seed {} has no snapshot at {target} steps in {} ({})",
                arm.name,
                config.seed,
                dir.display(),
                units::ASSEMBLE_HINT
            );
            ctx.note(&format!(
                "{} seed {}: training {} to {target} steps",
                arm.name,
                config.seed,
                shown(&cfg_path)
            ));
            crate::train::train(
                chunk.clone(),
                env_config.clone(),
                &dir,
                ctx.options.backend,
                true,
                ctx.progress.as_ref(),
            )?;
            let from = checkpoint::checkpoint_to_read(&dir.join("checkpoint"));
            let tmp = dir.join(format!(".snap-{target}.partial"));
            std::fs::create_dir_all(&tmp)?;
            for f in [checkpoint::MODEL_FILE, checkpoint::STATE_FILE] {
                std::fs::copy(from.join(f), tmp.join(f))
                    .with_context(|| format!("copying {}", from.join(f).display()))?;
            }
            std::fs::rename(&tmp, &snap)?;
        }
        let state = checkpoint::read_state(&snap)?;
        anyhow::ensure!(
            state.config == chunk,
            "{} was trained with another config than {} (seed {}, {target} steps): remove the \
             folder or pass --retrain",
            snap.display(),
            shown(&cfg_path),
            config.seed
        );
        snapshots.push(Snapshot {
            steps: state.steps,
            policy: PolicyRef::open(&snap, Some(&arm.name))?,
            dir: snap,
        });
    }
    Ok(SeedRun {
        train_seed: config.seed,
        dir,
        snapshots,
    })
}

/// The arm's snapshots in `dir`, its run folder: the steps of each and its folder.
fn snapshot_folders(sec: &ProtocolStudy, dir: &Path) -> Vec<(u64, PathBuf)> {
    (1..=sec.snapshots)
        .map(|j| {
            let t = sec.snapshot_steps * j as u64;
            (t, dir.join(format!("snap-{t}")))
        })
        .collect()
}

/// Planning (see [`crate::units`]): seed `k` of `arm` as a training unit, its snapshots
/// placeholders unless all of them exist.
#[allow(clippy::too_many_arguments)]
fn plan_seed(
    ctx: &Ctx,
    plan: &Planning,
    sec: &ProtocolStudy,
    arm: &Arm,
    k: usize,
    config: TrainConfig,
    env_config: OmniWheelConfig,
    dir: PathBuf,
) -> anyhow::Result<SeedRun> {
    let folders = snapshot_folders(sec, &dir);
    let targets: Vec<u64> = folders.iter().map(|(t, _)| *t).collect();
    let done = folders
        .iter()
        .all(|(_, snap)| snap.join(checkpoint::MODEL_FILE).exists());
    let rel = ctx.out_relative(&dir);
    let id = units::unit_id(
        "train",
        &json!({ "config": &config, "env": &env_config, "dir": rel, "snapshots": &targets }),
    );
    let last = targets.last().copied().unwrap_or(0);
    plan.add(
        &id,
        format!(
            "{} seed {} ({} snapshots to {last} steps)",
            arm.name,
            config.seed,
            targets.len()
        ),
        vec![],
        (
            Work::Snapshots {
                arm: arm.slug.clone(),
                k,
                steps: last,
            },
            &rel,
        ),
        done,
    );
    let snapshots = folders
        .into_iter()
        .map(|(t, snap)| {
            Ok(Snapshot {
                steps: t,
                policy: if done {
                    PolicyRef::open(&snap, Some(&arm.name))?
                } else {
                    units::placeholder_policy(
                        &id,
                        &arm.name,
                        config.policy.kind,
                        &snap,
                        t,
                        ActionMode::Mean,
                        &env_config.observation,
                    )
                },
                dir: snap,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(SeedRun {
        train_seed: config.seed,
        dir: if done {
            dir
        } else {
            plan.run_folder(&id, last)?
        },
        snapshots,
    })
}

/// Runs the training unit of seed `k` of the arm `slug` (see [`crate::units`]).
pub fn train_unit(ctx: &Ctx, sec: &ProtocolStudy, slug: &str, k: usize) -> anyhow::Result<()> {
    let arm = sec
        .arms
        .iter()
        .find(|a| a.slug == slug)
        .with_context(|| format!("the protocol study has no arm `{slug}`"))?;
    train_seed(ctx, sec, arm, k).map(|_| ())
}

/// The observation normaliser's running mean and std, summarised by observation group
/// (Eq. 3's order: goal distance, goal bearing, the LiDAR sectors, v_x, v_y, ω).
fn normaliser_groups(state: &CheckpointState, sectors: usize) -> Option<Value> {
    let stats = &state.obs_norm.stats;
    let (mean, var) = (&stats.mean, &stats.var);
    let layout = ObservationLayout::paper(sectors);
    if mean.len() != layout.dim() {
        return None;
    }
    let group = |lo: usize, hi: usize| {
        let n = (hi - lo) as f64;
        let m = mean[lo..hi].iter().sum::<f64>() / n;
        let s = var[lo..hi].iter().map(|v| v.sqrt()).sum::<f64>() / n;
        json!({ "mean": m, "std": s })
    };
    let (d, b, s0, l) = (
        ObservationLayout::GOAL_DISTANCE,
        ObservationLayout::GOAL_BEARING,
        ObservationLayout::SCAN_START,
        layout.velocity_start(),
    );
    let lidar_min_std = var[s0..l]
        .iter()
        .map(|v| v.sqrt())
        .fold(f64::INFINITY, f64::min);
    Some(json!({
        "lidar_min_std": lidar_min_std,
        "enabled": state.obs_norm.enabled,
        "count": stats.count,
        "goal_distance": group(d, d + 1),
        "goal_bearing": group(b, b + 1),
        "lidar_sectors": group(s0, l),
        "vx": group(l, l + 1),
        "vy": group(l + 1, l + 2),
        "omega": group(l + 2, l + 3),
    }))
}

pub fn run(ctx: &Ctx, sec: &ProtocolStudy) -> anyhow::Result<()> {
    let sec = sec.clone();
    let runs: Vec<Vec<SeedRun>> = sec
        .arms
        .iter()
        .map(|arm| {
            (0..ctx.settings.seeds)
                .map(|k| train_seed(ctx, &sec, arm, k))
                .collect::<anyhow::Result<Vec<_>>>()
        })
        .collect::<anyhow::Result<_>>()?;
    let used: Vec<Trained> = runs
        .iter()
        .flatten()
        .flat_map(|r| {
            r.snapshots.iter().map(|s| Trained {
                train_seed: r.train_seed,
                dir: s.dir.clone(),
                policy: s.policy.clone(),
            })
        })
        .collect();
    let used_refs: Vec<&Trained> = used.iter().collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, &sec, &used_refs)? else {
        return Ok(());
    };
    let curve_env = ctx.env(&sec.curve_env)?;
    let curves = score_along_training(ctx, &mut out, &sec, &runs, &curve_env)?;
    fig_success_along_training(&mut out, &sec, &curves)?;
    fig_sigma(&mut out, &sec, &curves)?;
    let finals = score_last_snapshots(ctx, &mut out, &sec, &runs)?;
    fig_final_success(&mut out, &finals.bars)?;
    let sectors = curve_env.lidar.sectors;
    let (norm_rows, norm_json) = normaliser_table(&sec, &runs, sectors)?;

    let mut report = crate::report::report_header(
        ctx,
        NAME,
        "Study: observation normalisation, action noise and the evaluation protocol",
        out.elapsed_s(),
    );
    report.push_str(&format!(
        "Each arm is trained with {} seed(s) in {} chunks of {} steps; a snapshot of the policy is kept \
         after each chunk. Every table here scores **both** protocols, whatever the profile's \
         `policy_actions`: the *mean action* (deterministic) and *sampled actions* (one draw of \
         the policy's Gaussian per step, seeded by the episode's seed, as in training). \
         docs/AGENT.md gives the decision taken from these numbers.\n\n",
        ctx.settings.seeds, sec.snapshots, sec.snapshot_steps
    ));
    report.push_str(&curves_report());
    report.push_str(&finals_report(&sec, &finals));
    if !norm_rows.is_empty() {
        report.push_str(&normaliser_report(
            &norm_rows,
            runs[0][0].train_seed,
            sectors,
        ));
    }
    let results = json!({
        "curves": curves_json(&sec, &curves),
        "finals": finals.json,
        "normaliser": norm_json,
    });
    out.finish(ctx, NAME, inputs, results, &report)
}

fn scored(s: &Snapshot, m: ActionMode) -> Planner {
    Planner::Policy(s.policy.clone().with_actions(m))
}

/// One arm's snapshots scored along training: `[snapshot][training seed]`.
type Curve = Vec<Vec<Point>>;

/// Along the run: the training rate (sampled actions, on-policy, the last 50 training
/// episodes) beside the scored mean and sampled action on the curve environment, one
/// [`Curve`] per arm; writes them as curves.csv.
fn score_along_training(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &ProtocolStudy,
    runs: &[Vec<SeedRun>],
    curve_env: &OmniWheelConfig,
) -> anyhow::Result<Vec<Curve>> {
    let curve_seeds = ctx.seeds(sec.curve_episodes);
    let mut curve_csv = String::from(
        "arm,train_seed,steps,training_success,log_std_mean,mean_success,sampled_success,mean_reward,sampled_reward\n",
    );
    let mut curves = Vec::new();
    for (arm, seeds) in sec.arms.iter().zip(runs) {
        let slug = &arm.slug;
        let mut table: Curve = vec![Vec::new(); sec.snapshots];
        for r in seeds {
            let curve = training_curve(&r.dir)?;
            for (j, s) in r.snapshots.iter().enumerate() {
                let at = curve.iter().rev().find(|c| c.steps <= s.steps);
                let training = at.map_or(f64::NAN, |c| c.success_rate);
                let log_std = at.map_or(f64::NAN, |c| c.log_std_mean);
                let mut rates = [0.0; 2];
                let mut rewards = [0.0; 2];
                for (i, m) in MODES.into_iter().enumerate() {
                    let key = format!(
                        "curve-{slug}-seed{}-{}-{}",
                        r.train_seed,
                        s.steps,
                        mode_slug(m)
                    );
                    let recs =
                        ctx.episodes(&out.dir, &key, &scored(s, m), curve_env, &curve_seeds)?;
                    let sum = omninav_env::harness::Summary::of(&arm.name, &recs);
                    rates[i] = sum.success_rate.mean;
                    rewards[i] = sum.reward.mean;
                }
                curve_csv.push_str(&format!(
                    "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.2},{:.2}\n",
                    planner::csv_field(&arm.name),
                    r.train_seed,
                    s.steps,
                    training,
                    log_std,
                    rates[0],
                    rates[1],
                    rewards[0],
                    rewards[1]
                ));
                table[j].push(Point {
                    steps: s.steps as f64,
                    training,
                    mean: rates[0],
                    sampled: rates[1],
                    log_std,
                });
            }
        }
        curves.push(table);
    }
    out.text("curves.csv", &curve_csv)?;
    Ok(curves)
}

/// `f` (times `scale`) along an arm's curve: the mean over seeds, banded min to max.
fn line(table: &Curve, name: &str, f: &dyn Fn(&Point) -> f64, scale: f64) -> plot::Series {
    let mut points = Vec::new();
    let mut band = Vec::new();
    for row in table {
        let x = row.iter().map(|p| p.steps).sum::<f64>() / row.len().max(1) as f64;
        let ys: Vec<f64> = row.iter().map(|p| scale * f(p)).collect();
        let sp = Spread::of(&ys);
        points.push((x, sp.mean));
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        band.push((x, lo, hi));
    }
    plot::Series {
        name: name.into(),
        points,
        band,
    }
}

/// Each arm's training rate and scored success of both protocols along training.
fn fig_success_along_training(
    out: &mut Outputs,
    sec: &ProtocolStudy,
    curves: &[Curve],
) -> anyhow::Result<()> {
    let success_panels: Vec<plot::LineChart> = sec
        .arms
        .iter()
        .zip(curves)
        .map(|(arm, table)| plot::LineChart {
            title: arm.name.clone(),
            x_label: "environment steps".into(),
            y_label: "success (%)".into(),
            series: vec![
                line(table, "training (sampled, last 50)", &|p| p.training, 100.0),
                line(table, "scored: mean action", &|p| p.mean, 100.0),
                line(table, "scored: sampled actions", &|p| p.sampled, 100.0),
            ],
            y_range: Some((0.0, 100.0)),
            hlines: vec![],
        })
        .collect();
    let curve_title = format!(
        "Success along training: lines are the mean over seeds, bands min to max ({} episodes per point on {})",
        sec.curve_episodes,
        sec.curve_env.trim_start_matches("../")
    );
    out.figure("fig_success_along_training", |stem| {
        plot::stacked_line_charts(stem, &curve_title, &success_panels)
    })
}

/// Each arm's action σ along training.
fn fig_sigma(out: &mut Outputs, sec: &ProtocolStudy, curves: &[Curve]) -> anyhow::Result<()> {
    let sigma_series: Vec<plot::Series> = sec
        .arms
        .iter()
        .zip(curves)
        .map(|(arm, table)| line(table, &arm.name, &|p| p.log_std.exp(), 1.0))
        .collect();
    out.figure("fig_sigma", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "Action σ along training (exp of the mean log σ; normalised action units)"
                    .into(),
                x_label: "environment steps".into(),
                y_label: "σ".into(),
                series: sigma_series,
                y_range: None,
                hlines: vec![],
            },
        )
    })
}

/// The curves as summary.json records them: per arm and snapshot, spreads over seeds.
fn curves_json(sec: &ProtocolStudy, curves: &[Curve]) -> Vec<Value> {
    sec.arms
        .iter()
        .zip(curves)
        .map(|(arm, table)| {
            let spreads = |f: &dyn Fn(&Point) -> f64| {
                table
                    .iter()
                    .map(|row| Spread::of(&row.iter().map(f).collect::<Vec<_>>()))
                    .collect::<Vec<_>>()
            };
            json!({
                "arm": arm.name,
                "steps": table.iter().map(|row| row.first().map_or(0.0, |p| p.steps)).collect::<Vec<_>>(),
                "training_success": spreads(&|p| p.training),
                "mean_success": spreads(&|p| p.mean),
                "sampled_success": spreads(&|p| p.sampled),
                "sigma": spreads(&|p| p.log_std.exp()),
            })
        })
        .collect()
}

/// The last snapshots scored both ways on every final environment: the report's two
/// tables, the bars of their figure and summary.json's records.
struct Finals {
    rows: Vec<Vec<String>>,
    failure_rows: Vec<Vec<String>>,
    bars: Vec<plot::Bar>,
    json: Vec<Value>,
}

/// Scores the last snapshot of every arm and seed both ways on every final environment;
/// writes their episodes as final_episodes.csv.
fn score_last_snapshots(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &ProtocolStudy,
    runs: &[Vec<SeedRun>],
) -> anyhow::Result<Finals> {
    let final_seeds = ctx.seeds(sec.final_episodes);
    let mut csv = EpisodesCsv::default();
    let mut final_rows = Vec::new();
    let mut bars = Vec::new();
    let mut failure_rows = Vec::new();
    let mut finals_json = Vec::new();
    for env_rel in &sec.final_envs {
        let env = ctx.env(env_rel)?;
        let env_name = file_stem(Path::new(env_rel));
        for (arm, seeds) in sec.arms.iter().zip(runs) {
            let slug = &arm.slug;
            let mut rows = Vec::new();
            for m in MODES {
                csv.extra = vec![("env", env_name.clone()), ("actions", mode_slug(m).into())];
                let mut per_seed = Vec::new();
                for r in seeds {
                    let last = r.snapshots.last().expect("at least one snapshot");
                    let key = format!(
                        "final-{env_name}-{slug}-seed{}-{}",
                        r.train_seed,
                        mode_slug(m)
                    );
                    let recs =
                        ctx.episodes(&out.dir, &key, &scored(last, m), &env, &final_seeds)?;
                    csv.push(&arm.name, Some(r.train_seed), &recs);
                    per_seed.push(recs);
                }
                let row = Row::of(&arm.name, &per_seed);
                let all: Vec<EpisodeRecord> = per_seed.iter().flatten().cloned().collect();
                let fails = Failures::of(&all).shares;
                failure_rows.push(vec![
                    env_name.clone(),
                    arm.name.clone(),
                    m.describe().into(),
                    format!("{} of {}", fails.failed, fails.episodes),
                    pct(fails.timed_out),
                    pct(fails.collided),
                    pct(fails.idle_share),
                    pct(fails.targets_share),
                    format!("{:.2}", fails.speed),
                    format!("{:.2}", fails.turning_per_m),
                ]);
                bars.push(plot::Bar {
                    label: format!("{} {} {}", short(&arm.name), env_name, mode_slug(m)),
                    value: 100.0 * row.success_rate.mean,
                    ci: Some((
                        100.0 * row.pooled.success_rate.ci95.0,
                        100.0 * row.pooled.success_rate.ci95.1,
                    )),
                    reference: None,
                });
                finals_json.push(json!({
                    "env": env_name, "arm": arm.name, "actions": m, "row": row, "failures": fails,
                }));
                rows.push(row);
            }
            final_rows.push(vec![
                env_name.clone(),
                arm.name.clone(),
                rows[0].success_text(),
                rows[1].success_text(),
                format!("{:.0} / {:.0}", rows[0].reward.mean, rows[1].reward.mean),
                format!(
                    "{:.2} / {:.2}",
                    rows[0].collisions.mean, rows[1].collisions.mean
                ),
            ]);
        }
    }
    out.text("final_episodes.csv", csv.text())?;
    Ok(Finals {
        rows: final_rows,
        failure_rows,
        bars,
        json: finals_json,
    })
}

/// The last snapshots' success, both protocols.
fn fig_final_success(out: &mut Outputs, bars: &[plot::Bar]) -> anyhow::Result<()> {
    out.figure("fig_final_success", |stem| {
        plot::bar_chart(
            stem,
            &plot::BarChart {
                title: "Success of the last snapshot: mean over seeds, pooled 95% interval".into(),
                y_label: "success (%)".into(),
                bars: bars.to_vec(),
                y_range: Some((0.0, 100.0)),
            },
        )
    })
}

/// What the running statistics do: the normaliser's state early and late, for training
/// seed 0 of every arm that normalises; the report's rows and summary.json's records.
fn normaliser_table(
    sec: &ProtocolStudy,
    runs: &[Vec<SeedRun>],
    sectors: usize,
) -> anyhow::Result<(Vec<Vec<String>>, Vec<Value>)> {
    let mut norm_rows = Vec::new();
    let mut norm_json = Vec::new();
    for (arm, seeds) in sec.arms.iter().zip(runs) {
        for s in [seeds[0].snapshots.first(), seeds[0].snapshots.last()]
            .into_iter()
            .flatten()
        {
            if units::pending_unit(&s.policy).is_some() {
                continue; // planning: not trained yet
            }
            let state = checkpoint::read_state(&s.dir)?;
            let Some(g) = normaliser_groups(&state, sectors) else {
                continue;
            };
            if g["enabled"] != json!(true) {
                continue;
            }
            let ms = |k: &str| {
                format!(
                    "{:.2} ± {:.2}",
                    g[k]["mean"].as_f64().unwrap_or(f64::NAN),
                    g[k]["std"].as_f64().unwrap_or(f64::NAN)
                )
            };
            norm_rows.push(vec![
                arm.name.clone(),
                format!("{}", s.steps),
                ms("goal_distance"),
                ms("goal_bearing"),
                ms("lidar_sectors"),
                format!("{:.3}", g["lidar_min_std"].as_f64().unwrap_or(f64::NAN)),
                ms("vx"),
                ms("vy"),
                ms("omega"),
            ]);
            norm_json.push(json!({ "arm": arm.name, "train_seed": seeds[0].train_seed, "steps": s.steps, "groups": g }));
        }
    }
    Ok((norm_rows, norm_json))
}

fn curves_report() -> String {
    let mut s = String::from("## Success along training\n\n");
    s.push_str(&md_figure(
        "fig_success_along_training",
        "training rate (sampled actions, the last 50 training episodes) and scored success of each snapshot, both protocols",
    ));
    s.push_str(&md_figure("fig_sigma", "action σ along training"));
    s
}

fn finals_report(sec: &ProtocolStudy, finals: &Finals) -> String {
    let mut s = format!(
        "\n## The last snapshot\n\n{} episodes per seed; success is the mean over seeds ± their std, \
         then the pooled episodes' 95% interval.\n\n",
        sec.final_episodes
    );
    s.push_str(&md_table(
        &[
            "env",
            "arm",
            "mean action",
            "sampled actions",
            "reward (mean / sampled)",
            "collisions (mean / sampled)",
        ],
        &finals.rows,
    ));
    s.push_str(&md_figure(
        "fig_final_success",
        "success of the last snapshot",
    ));
    s.push_str(
        "\n## What the failing episodes did\n\nOver the failed episodes of all seeds: the share that ran out \
         of steps, that had a collision; the mean share of idle steps (linear speed under 0.05 m/s and \
         yaw rate under 0.05 rad/s), of targets reached; mean speed; turning per metre of path.\n\n",
    );
    s.push_str(&md_table(
        &[
            "env",
            "arm",
            "scored with",
            "failed",
            "timed out",
            "collided",
            "idle steps",
            "targets reached",
            "speed (m/s)",
            "turning (rad/m)",
        ],
        &finals.failure_rows,
    ));
    s
}

fn normaliser_report(norm_rows: &[Vec<String>], train_seed: u64, sectors: usize) -> String {
    let mut s = format!(
        "\n## The running statistics\n\nThe observation normaliser of training seed {} at its first and last \
         snapshot: mean ± std of each group (the LiDAR's averaged over its {sectors} sectors, and its \
         smallest std), in the environment's own units (Eq. 3: distance over the map's diagonal, \
         bearing over π, ranges over the LiDAR range, velocities over their limits). An input is \
         fed to the network as (x − mean)/std, clipped to ±10; the raw-obs arms get x itself.\n\n",
        train_seed
    );
    s.push_str(&md_table(
        &[
            "arm",
            "steps",
            "goal distance",
            "bearing",
            "LiDAR",
            "LiDAR's smallest std",
            "v_x",
            "v_y",
            "ω",
        ],
        norm_rows,
    ));
    s
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0}%", 100.0 * x)
    } else {
        "–".into()
    }
}

/// A bar label's short arm name: the words before the first comma.
fn short(name: &str) -> &str {
    name.split(',').next().unwrap_or(name)
}
