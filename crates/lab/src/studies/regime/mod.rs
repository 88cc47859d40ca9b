//! `cargo xtask regime-study`: which reading of the paper gives its numbers? (issue 28.)
//!
//! Not an experiment of the paper. Each reading of the profile's `regime_study` section
//! is a pair of training configs (PPO and PPO-GRU) and Table 6's environment under that
//! reading; the first is today's default. Every reading's policies are trained (or
//! reused) for the section's seeds, their training logs give the training fingerprints
//! (episodes in 2M steps, episode length, the reward plateaus) and their Table 6 episodes
//! the evaluation ones (collisions and reward per episode, success). The readings that
//! need no training — (b) a success rule, (c) an episode count, (d) reward accountings —
//! are rules applied here to every trained reading. Each combination is scored against
//! the paper's fingerprints by the pre-registered rule (within the section's tolerance),
//! and the profile's predictions, written before training, are scored as they stand.

use crate::ctx::Ctx;
use crate::curves::{plateau, training_curve};
use crate::episodes::{EpisodesCsv, Run};
use crate::planner::Trained;
use crate::policies::Policy;
use crate::replays::Replays;
use crate::report::md_verdicts;
use crate::settings::PolicyFiles;
use crate::stats::{Row, Spread, t_quantile_975};
use omninav_agent::TrainConfig;
use omninav_env::config::ConfigError;
use omninav_env::harness::EpisodeRecord;
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::Path;

mod report;

pub const NAME: &str = "regime-study";

/// The section replays of the best reading's Table 6 episodes are filed under.
const REPLAYS: &str = "Table 6 under the best-matching reading";

/// A range the pre-registration predicted for one fingerprint of a reading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prediction {
    /// One of [`Fingerprint::ID`].
    pub id: String,
    pub low: f64,
    pub high: f64,
}

/// One reading of the paper: how its policies are trained and Table 6 is run under it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reading {
    pub name: String,
    /// The paper's lines it rests on, and those against it (for the report).
    pub rests_on: String,
    pub ppo: Policy,
    pub ppo_gru: Policy,
    /// Table 6's environment under this reading, relative to the profile file.
    pub table_env: String,
    /// Written before the reading was trained; scored, never tuned.
    #[serde(default)]
    pub predicted: Vec<Prediction>,
    /// Fewer training seeds than the section's (a reading trained last, on what budget
    /// was left); the report says so.
    #[serde(default)]
    pub seeds: Option<usize>,
}

impl Reading {
    pub fn seeds(&self, section: usize) -> usize {
        self.seeds.map_or(section, |s| s.min(section))
    }
}

/// The study's part of a profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegimeStudy {
    /// Training seeds per policy (the section's own; `--seeds` overrides it too).
    pub seeds: usize,
    /// Table 6 episodes per training seed.
    pub episodes: u64,
    /// "Matches the paper": |ours / paper − 1| at most this (0.2 pre-registered).
    pub tolerance: f64,
    /// The first is today's default.
    pub readings: Vec<Reading>,
}

impl RegimeStudy {
    pub fn validate(&self, file: &Path, main: &PolicyFiles) -> Result<(), ConfigError> {
        let bad = |field: &str, why: String| {
            Err(ConfigError::invalid(
                file,
                format!("regime_study.{field}"),
                why,
            ))
        };
        if self.seeds == 0 {
            return bad("seeds", "must be at least 1".into());
        }
        if self.episodes == 0 {
            return bad("episodes", "must be at least 1".into());
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad("tolerance", format!("{} is not in (0, 1)", self.tolerance));
        }
        if self.readings.is_empty() {
            return bad(
                "readings",
                "needs at least one reading (the default first)".into(),
            );
        }
        let mut names = Vec::new();
        let mut slugs = Vec::new();
        for (i, r) in self.readings.iter().enumerate() {
            let field = format!("readings[{i}]");
            if r.name.is_empty() || names.contains(&r.name.as_str()) {
                return bad(&field, format!("name `{}` is empty or repeated", r.name));
            }
            names.push(&r.name);
            if r.seeds == Some(0) {
                return bad(&field, "seeds must be at least 1".into());
            }
            for p in [&r.ppo, &r.ppo_gru] {
                if p.slug.is_empty() || slugs.contains(&p.slug.as_str()) {
                    return bad(&field, format!("slug `{}` is empty or repeated", p.slug));
                }
                slugs.push(&p.slug);
                if let Some(why) = p.folder_conflict(main) {
                    return bad(&field, why);
                }
            }
            for p in &r.predicted {
                if !Fingerprint::ID.contains(&p.id.as_str()) {
                    return bad(
                        &format!("{field}.predicted"),
                        format!("`{}` is none of {}", p.id, Fingerprint::ID.join(", ")),
                    );
                }
                if p.low.partial_cmp(&p.high).is_none_or(|o| o.is_gt()) {
                    return bad(
                        &format!("{field}.predicted"),
                        format!("`{}`: low {} above high {}", p.id, p.low, p.high),
                    );
                }
            }
        }
        Ok(())
    }
}

/// The paper's values (§4.2.1, Fig. 10, Table 6).
pub mod paper {
    /// "1750 episodes (approximately 2 million time steps)".
    pub const EPISODES_2M: f64 = 1750.0;
    pub const EPISODE_STEPS: f64 = 2.0e6 / EPISODES_2M;
    pub const PLATEAU: [f64; 2] = [1500.0, 2500.0];
    /// "increased the average reward ceiling by approximately 66%".
    pub const PLATEAU_RATIO: f64 = 1.66;
    pub const COLLISIONS: [f64; 2] = [1.85, 0.32];
    pub const REWARD: [f64; 2] = [1520.4, 2510.6];
    pub const SUCCESS: [f64; 2] = [0.68, 0.96];
    /// Fig. 10 trains on 20 environments (Table 3).
    pub const ENVS: f64 = 20.0;
}

/// How Fig. 10's episode axis is counted: reading (c) counts one env of the 20.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum EpisodeCount {
    AllEnvs,
    OneEnv,
}

/// How Table 6's reward is summed: (d1) the failure penalty on every collision (our
/// evaluation pays none), (d2) per target leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum RewardSum {
    Recorded,
    PenaltyPerCollision,
    PerLeg,
}

/// One policy's (PPO or PPO-GRU) numbers under one reading, per training seed.
#[derive(Clone, Debug, Serialize)]
pub struct PolicyScores {
    pub policy: String,
    pub slug: String,
    /// Training episodes per 2M steps (the whole run's rate), per seed.
    pub episodes_2m: Vec<f64>,
    pub episode_steps: Vec<f64>,
    pub plateau: Vec<f64>,
    pub num_envs: usize,
    pub collisions: Vec<f64>,
    pub reward: Vec<f64>,
    pub reward_penalised: Vec<f64>,
    pub reward_per_leg: Vec<f64>,
    /// Every target, no collision (the project's rule).
    pub success: Vec<f64>,
    /// (b): every target within the step limit, collisions apart.
    pub success_targets: Vec<f64>,
    pub row: Row,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

impl PolicyScores {
    /// `penalty`: what a collision would have cost had the evaluation paid it (0 when it
    /// did).
    fn of(
        p: &Policy,
        trained: &[Trained],
        runs: &[Vec<EpisodeRecord>],
        row: Row,
        penalty: f64,
    ) -> anyhow::Result<Self> {
        let mut s = Self {
            policy: p.name.clone(),
            slug: p.slug.clone(),
            episodes_2m: vec![],
            episode_steps: vec![],
            plateau: vec![],
            num_envs: 0,
            collisions: vec![],
            reward: vec![],
            reward_penalised: vec![],
            reward_per_leg: vec![],
            success: vec![],
            success_targets: vec![],
            row,
        };
        for t in trained {
            let curve = training_curve(&t.dir)?;
            let last = curve
                .last()
                .ok_or_else(|| anyhow::anyhow!("{}: empty training log", t.dir.display()))?;
            s.episodes_2m
                .push(last.episodes as f64 / last.steps.max(1) as f64 * 2.0e6);
            // No episode ended (a tiny smoke run): no length to report.
            s.episode_steps.push(if last.episodes == 0 {
                f64::NAN
            } else {
                last.steps as f64 / last.episodes as f64
            });
            s.plateau.push(plateau(&curve));
        }
        for recs in runs {
            let per =
                |f: &dyn Fn(&EpisodeRecord) -> f64| mean(&recs.iter().map(f).collect::<Vec<_>>());
            s.collisions.push(per(&|r| r.collisions as f64));
            s.reward.push(per(&|r| r.reward as f64));
            s.reward_penalised
                .push(per(&|r| r.reward as f64 - penalty * r.collisions as f64));
            s.reward_per_leg
                .push(per(&|r| r.reward as f64 / r.targets.max(1) as f64));
            s.success.push(per(&|r| r.success as u8 as f64));
            s.success_targets
                .push(per(&|r| (r.targets_reached == r.targets) as u8 as f64));
        }
        Ok(s)
    }
}

/// Both policies under one trained reading.
#[derive(Clone, Debug, Serialize)]
pub struct ReadingScores {
    pub name: String,
    /// [PPO, PPO-GRU].
    pub policies: [PolicyScores; 2],
}

/// The fingerprints of one reading under one episode count and reward sum: seed means.
#[derive(Clone, Debug, Serialize)]
pub struct Fingerprint {
    pub reading: String,
    pub count: EpisodeCount,
    pub sum: RewardSum,
    /// (id, ours, paper) in [`Fingerprint::ID`] order.
    pub values: Vec<(String, f64, f64)>,
    /// Of the eight scored values, how many lie within the tolerance.
    pub matched: usize,
    /// Mean |ln(ours / paper)| over the eight (ours floored at a thousandth of the
    /// paper's, so a negative value counts as far off).
    pub distance: f64,
}

impl Fingerprint {
    /// Every fingerprint, in report order: F1 episodes in 2M steps (both networks'
    /// seeds), F1c the same per env, F2 episode length, F3 the plateaus, F4 their ratio,
    /// F5 Table 6 collisions per episode, F6 its reward, C and Cb the success rates.
    pub const ID: [&str; 14] = [
        "F1", "F1c", "F2", "F3-ppo", "F3-gru", "F4", "F5-ppo", "F5-gru", "F6-ppo", "F6-gru",
        "C-ppo", "C-gru", "Cb-ppo", "Cb-gru",
    ];
    /// The pre-registered eight: F1 (as the count rule says), F3 ×2, F4, F5 ×2, F6 ×2 (as
    /// the sum rule says).
    pub const SCORED: [&str; 8] = [
        "F1", "F3-ppo", "F3-gru", "F4", "F5-ppo", "F5-gru", "F6-ppo", "F6-gru",
    ];

    pub fn of(r: &ReadingScores, count: EpisodeCount, sum: RewardSum, tolerance: f64) -> Self {
        let [ppo, gru] = &r.policies;
        let both = |f: &dyn Fn(&PolicyScores) -> &Vec<f64>| {
            mean(&f(ppo).iter().chain(f(gru)).copied().collect::<Vec<_>>())
        };
        let per_env = mean(&[ppo.num_envs as f64, gru.num_envs as f64]);
        let episodes = both(&|p| &p.episodes_2m);
        let reward = |p: &PolicyScores| {
            mean(match sum {
                RewardSum::Recorded => &p.reward,
                RewardSum::PenaltyPerCollision => &p.reward_penalised,
                RewardSum::PerLeg => &p.reward_per_leg,
            })
        };
        let f1 = match count {
            EpisodeCount::AllEnvs => episodes,
            EpisodeCount::OneEnv => episodes / per_env,
        };
        let values: Vec<(String, f64, f64)> = [
            ("F1", f1, paper::EPISODES_2M),
            ("F1c", episodes / per_env, paper::EPISODES_2M),
            ("F2", both(&|p| &p.episode_steps), paper::EPISODE_STEPS),
            ("F3-ppo", mean(&ppo.plateau), paper::PLATEAU[0]),
            ("F3-gru", mean(&gru.plateau), paper::PLATEAU[1]),
            (
                "F4",
                mean(&gru.plateau) / mean(&ppo.plateau),
                paper::PLATEAU_RATIO,
            ),
            ("F5-ppo", mean(&ppo.collisions), paper::COLLISIONS[0]),
            ("F5-gru", mean(&gru.collisions), paper::COLLISIONS[1]),
            ("F6-ppo", reward(ppo), paper::REWARD[0]),
            ("F6-gru", reward(gru), paper::REWARD[1]),
            ("C-ppo", mean(&ppo.success), paper::SUCCESS[0]),
            ("C-gru", mean(&gru.success), paper::SUCCESS[1]),
            ("Cb-ppo", mean(&ppo.success_targets), paper::SUCCESS[0]),
            ("Cb-gru", mean(&gru.success_targets), paper::SUCCESS[1]),
        ]
        .into_iter()
        .map(|(id, o, p)| (id.to_string(), o, p))
        .collect();
        let scored: Vec<&(String, f64, f64)> = values
            .iter()
            .filter(|v| Self::SCORED.contains(&v.0.as_str()))
            .collect();
        let matched = scored
            .iter()
            .filter(|(_, o, p)| within(*o, *p, tolerance))
            .count();
        let distance = mean(
            &scored
                .iter()
                .map(|(_, o, p)| (o.max(p * 1e-3) / p).ln().abs())
                .collect::<Vec<_>>(),
        );
        Self {
            reading: r.name.clone(),
            count,
            sum,
            values,
            matched,
            distance,
        }
    }

    pub fn value(&self, id: &str) -> f64 {
        self.values
            .iter()
            .find(|v| v.0 == id)
            .map_or(f64::NAN, |v| v.1)
    }

    /// Better than `other` by the pre-registered rule: more matches, then nearer.
    pub fn better_than(&self, other: &Fingerprint) -> bool {
        self.matched > other.matched
            || (self.matched == other.matched && self.distance < other.distance)
    }
}

/// Whether `ours` lies within `tolerance` (relative) of the paper's value.
pub fn within(ours: f64, paper: f64, tolerance: f64) -> bool {
    ours.is_finite() && ((ours / paper) - 1.0).abs() <= tolerance
}

/// Welch's 95% interval of mean(a) − mean(b) over per-seed values (degrees of freedom
/// by Welch–Satterthwaite, rounded down: the wider interval). NaN bounds with fewer than
/// two seeds on a side.
pub fn welch_difference(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let (sa, sb) = (Spread::of(a), Spread::of(b));
    let d = sa.mean - sb.mean;
    if a.len() < 2 || b.len() < 2 {
        return (d, f64::NAN, f64::NAN);
    }
    let (va, vb) = (
        sa.std * sa.std / a.len() as f64,
        sb.std * sb.std / b.len() as f64,
    );
    let se = (va + vb).sqrt();
    if se == 0.0 {
        return (d, d, d);
    }
    let df = (va + vb).powi(2) / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    let half = t_quantile_975((df.floor() as usize).max(1)) * se;
    (d, d - half, d + half)
}

/// Every trained reading under every count and sum rule, best first.
pub fn ranked(readings: &[ReadingScores], tolerance: f64) -> Vec<Fingerprint> {
    let mut all = Vec::new();
    for r in readings {
        for count in [EpisodeCount::AllEnvs, EpisodeCount::OneEnv] {
            for sum in [
                RewardSum::Recorded,
                RewardSum::PenaltyPerCollision,
                RewardSum::PerLeg,
            ] {
                all.push(Fingerprint::of(r, count, sum, tolerance));
            }
        }
    }
    all.sort_by(|a, b| {
        b.matched
            .cmp(&a.matched)
            .then(a.distance.total_cmp(&b.distance))
    });
    all
}

pub fn run(ctx: &Ctx, sec: &RegimeStudy) -> anyhow::Result<()> {
    let mut sec = sec.clone();
    if let Some(s) = ctx.options.seeds {
        sec.seeds = s;
    }
    let trained = sec
        .readings
        .iter()
        .map(|r| {
            let n = r.seeds(sec.seeds);
            Ok([
                ctx.trained_seeds(&r.ppo.name, &r.ppo.slug, &r.ppo.config, n)?,
                ctx.trained_seeds(&r.ppo_gru.name, &r.ppo_gru.slug, &r.ppo_gru.config, n)?,
            ])
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let used: Vec<&Trained> = trained.iter().flatten().flatten().collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, &sec, &used)? else {
        return Ok(());
    };
    let seeds = ctx.seeds(sec.episodes);
    let mut csv = EpisodesCsv::default();
    let mut scores = Vec::new();
    let mut records = Vec::new();
    for (r, pair) in sec.readings.iter().zip(&trained) {
        let env = ctx.env(&r.table_env)?;
        let penalty = if env.reward.collision_penalty_in_evaluation {
            0.0
        } else {
            env.reward.failure as f64
        };
        csv.extra = vec![("reading", r.name.clone())];
        let mut both = Vec::new();
        let mut recs = Vec::new();
        for (p, t) in [&r.ppo, &r.ppo_gru].into_iter().zip(pair) {
            let runs = Run::policies(t, |s| format!("table6-{}-seed{s}", p.slug));
            let (row, runs_records) = ctx.row(&out.dir, &p.name, &runs, &env, &seeds, &mut csv)?;
            let mut s = PolicyScores::of(p, t, &runs_records, row, penalty)?;
            s.num_envs = num_envs(ctx, &p.config)?;
            both.push(s);
            recs.push((runs, runs_records));
        }
        let [ppo, gru]: [PolicyScores; 2] = both.try_into().expect("two policies");
        scores.push(ReadingScores {
            name: r.name.clone(),
            policies: [ppo, gru],
        });
        records.push(recs);
    }
    out.text("episodes.csv", csv.text())?;
    out.text("training_fingerprints.csv", &report::training_csv(&scores))?;

    let ranking = ranked(&scores, sec.tolerance);
    let best = ranking[0].clone();
    let best_index = sec
        .readings
        .iter()
        .position(|r| r.name == best.reading)
        .expect("a ranked reading is a reading");
    let mut replays = Replays::default();
    let best_reading = &sec.readings[best_index];
    let env = ctx.env(&best_reading.table_env)?;
    for (p, (runs, recs)) in [&best_reading.ppo, &best_reading.ppo_gru]
        .into_iter()
        .zip(&records[best_index])
    {
        replays.row(
            ctx,
            &mut out,
            REPLAYS,
            &format!("{}: {}", best_reading.name, p.name),
            runs,
            &env,
            &best_reading.table_env,
            recs,
        )?;
    }
    fig_reward_curves(&mut out, &sec, &trained)?;

    let verdicts = report::verdicts(&sec, &scores, &ranking);
    let mut s = crate::report::report_header_seeds(
        ctx,
        NAME,
        "Study: which reading of the paper gives its numbers? (issue 28)",
        out.elapsed_s(),
        sec.seeds,
    );
    s.push_str(&report::intro(&sec));
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&report::fingerprints_report(&sec, &scores));
    s.push_str(&report::ranking_report(&ranking, sec.tolerance));
    s.push_str(&report::predictions_report(&sec, &scores));
    s.push_str(&report::table6_report(&sec, &scores));
    s.push_str(&replays.markdown(REPLAYS));
    s.push_str(&report::curves_report());
    let results = json!({
        "verdicts": verdicts,
        "seeds": sec.seeds,
        "episodes_per_seed": sec.episodes,
        "tolerance": sec.tolerance,
        "readings": scores,
        "fingerprints": ranking.iter().filter(|f| f.count == EpisodeCount::AllEnvs && f.sum == RewardSum::Recorded).collect::<Vec<_>>(),
        "ranking": ranking,
        "predictions": report::prediction_rows(&sec, &scores),
        "replays": replays.json(),
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// Parallel environments of a training config (the per-env episode count divides by it).
fn num_envs(ctx: &Ctx, config_rel: &str) -> anyhow::Result<usize> {
    Ok(TrainConfig::load(&ctx.resolve(config_rel))?.ppo.num_envs)
}

/// Fig. 10 under every reading: the mean training reward against training episodes.
fn fig_reward_curves(
    out: &mut crate::report::Outputs,
    sec: &RegimeStudy,
    trained: &[[Vec<Trained>; 2]],
) -> anyhow::Result<()> {
    let mut series = Vec::new();
    for (r, pair) in sec.readings.iter().zip(trained) {
        for (p, ts) in [&r.ppo, &r.ppo_gru].into_iter().zip(pair) {
            for t in ts {
                let curve = training_curve(&t.dir)?;
                series.push(plot::Series {
                    name: format!("{}: {} seed {}", r.name, p.name, t.train_seed),
                    points: curve
                        .iter()
                        .map(|c| (c.episodes as f64, c.mean_return))
                        .collect(),
                    band: vec![],
                });
            }
        }
    }
    out.figure("fig10_readings", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "Fig. 10 under each reading: mean training reward against episodes (all 20 envs)".into(),
                x_label: "training episodes".into(),
                y_label: "mean reward of the last 50 episodes".into(),
                series,
                y_range: None,
                hlines: vec![
                    ("paper PPO plateau".into(), paper::PLATEAU[0]),
                    ("paper PPO-GRU plateau".into(), paper::PLATEAU[1]),
                ],
            },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welch_interval_by_hand() {
        // a = [0.9, 1.0, 0.95] (mean 0.95, s 0.05), b = [0.7, 0.8, 0.75] (mean 0.75, s 0.05):
        // se = sqrt(2 · 0.0025 / 3) = 0.040825, df = 4, t = 2.776.
        let (d, lo, hi) = welch_difference(&[0.9, 1.0, 0.95], &[0.7, 0.8, 0.75]);
        assert!((d - 0.2).abs() < 1e-12);
        assert!((lo - (0.2 - 2.776 * 0.040825)).abs() < 1e-4, "{lo}");
        assert!((hi - (0.2 + 2.776 * 0.040825)).abs() < 1e-4, "{hi}");
        // Overlapping seeds: the interval straddles zero.
        let (_, lo, hi) = welch_difference(&[0.9, 0.97, 0.92], &[0.97, 0.95, 0.99]);
        assert!(lo < 0.0 && hi > 0.0);
        assert!(welch_difference(&[1.0], &[0.5]).1.is_nan());
    }

    #[test]
    fn within_is_relative_and_rejects_nan() {
        assert!(within(1200.0, 1000.0, 0.2));
        assert!(!within(1201.0, 1000.0, 0.2));
        assert!(within(0.26, 0.32, 0.2));
        assert!(!within(f64::NAN, 1.0, 0.2));
        assert!(!within(-1520.4, 1520.4, 0.2));
    }
}
