//! `cargo xtask memory-ablation`: when does a policy's memory matter? (issue 16.)
//!
//! Not an experiment of the paper. Every policy of the profile's `memory_ablation`
//! section (a training config each: the MLP, the GRU, the frame-stack MLP, any other) is
//! trained for the section's seeds, then scored on the same seeded episodes of each
//! observation condition (Table 6 with the full observation, then degraded ones), against
//! obstacle speed, and — the `trained_under` part — as trained under one of the conditions (one entry each),
//! scored on it and on the first (full) condition. Which policies beat which, where, is
//! decided at the seed level ([`Row::compare`]) and written from the data.

use crate::ctx::Ctx;
use crate::episodes::{EpisodesCsv, Run};
use crate::markdown::{md_figure, md_table};
use crate::planner::Trained;
use crate::policies::Policy;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::settings::{Grid, PolicyFiles};
use crate::stats::{Comparison, EQUIVALENCE_MARGIN, Row, Spread};
use anyhow::Context;
use omninav_agent::TrainConfig;
use omninav_env::config::ConfigError;
use omninav_env::harness::{EpisodeRecord, Stat};
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::Path;

mod report;

use report::{
    answers, conditions_report, fig_success_per_condition, fig_success_vs_speed, intro,
    speed_report, trained_under_report, verdicts,
};

pub const NAME: &str = "memory-ablation";

/// One observation condition: an evaluation environment, named in tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Condition {
    pub name: String,
    /// Environment file, relative to the profile file.
    pub env: String,
}

/// Policies trained under one of the conditions (their configs train on it), scored on
/// it and on the first condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainedUnder {
    /// The name of one of `conditions`.
    pub condition: String,
    pub policies: Vec<Policy>,
}

/// The study's part of a profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryAblation {
    /// Training seeds per policy (the section's own; `--seeds` overrides it too).
    pub seeds: usize,
    pub policies: Vec<Policy>,
    /// The first is the reference ("full"): the trained-under policies are also scored on it.
    pub conditions: Vec<Condition>,
    /// Episodes per training seed on each condition.
    pub episodes: u64,
    pub speed_env: String,
    pub speeds: Grid,
    pub speed_episodes: u64,
    /// Each entry: the policies trained under one condition (issue 16, item 4).
    #[serde(default)]
    pub trained_under: Vec<TrainedUnder>,
}

impl MemoryAblation {
    pub fn validate(&self, file: &Path, main: &PolicyFiles) -> Result<(), ConfigError> {
        let bad = |field: &str, why: &str| {
            Err(ConfigError::invalid(
                file,
                format!("memory_ablation.{field}"),
                why,
            ))
        };
        if self.seeds == 0 {
            return bad("seeds", "must be at least 1");
        }
        if self.episodes == 0 {
            return bad("episodes", "must be at least 1");
        }
        if self.speed_episodes == 0 {
            return bad("speed_episodes", "must be at least 1");
        }
        self.speeds.validate(file, "memory_ablation.speeds")?;
        if self.speeds.from < 0.0 {
            return bad("speeds", "speeds must not be negative");
        }
        let unique = |names: Vec<&str>| {
            let mut n = names.clone();
            n.sort_unstable();
            !n.windows(2).any(|w| w[0] == w[1]) && !n.iter().any(|s| s.is_empty())
        };
        let check = |field: &str, ps: &[Policy]| {
            if ps.is_empty() {
                return bad(field, "needs at least one policy");
            }
            if !unique(ps.iter().map(|p| p.name.as_str()).collect())
                || !unique(ps.iter().map(|p| p.slug.as_str()).collect())
            {
                return bad(field, "every policy needs its own non-empty name and slug");
            }
            if let Some(why) = ps.iter().find_map(|p| p.folder_conflict(main)) {
                return bad(field, &why);
            }
            Ok(())
        };
        check("policies", &self.policies)?;
        if self.conditions.is_empty() {
            return bad("conditions", "needs at least one condition");
        }
        if !unique(self.conditions.iter().map(|c| c.name.as_str()).collect()) {
            return bad("conditions", "every condition needs its own non-empty name");
        }
        let mut slugs: Vec<&str> = self.policies.iter().map(|p| p.slug.as_str()).collect();
        for (k, t) in self.trained_under.iter().enumerate() {
            if !self.conditions.iter().any(|c| c.name == t.condition) {
                return bad(
                    &format!("trained_under[{k}].condition"),
                    &format!("`{}` is not the name of a condition", t.condition),
                );
            }
            let field = format!("trained_under[{k}].policies");
            check(&field, &t.policies)?;
            if t.policies.iter().any(|p| slugs.contains(&p.slug.as_str())) {
                return bad(
                    &field,
                    "slugs must differ from those of `policies` and of the other \
                     `trained_under` entries (they are other policies)",
                );
            }
            slugs.extend(t.policies.iter().map(|p| p.slug.as_str()));
        }
        Ok(())
    }
}

/// One policy scored on one condition: its row and its collision rate (the share of
/// episodes with at least one collision), per training seed and pooled with a Wilson
/// interval.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Scored {
    row: Row,
    collision_rate: Spread,
    collision_rate_pooled: Stat,
}

impl Scored {
    fn of(row: Row, runs: &[Vec<EpisodeRecord>]) -> Self {
        let collided = |rs: &[EpisodeRecord]| rs.iter().filter(|r| r.collisions > 0).count();
        let per: Vec<f64> = runs
            .iter()
            .map(|rs| collided(rs) as f64 / rs.len().max(1) as f64)
            .collect();
        let all: usize = runs.iter().map(|rs| collided(rs)).sum();
        let n: usize = runs.iter().map(Vec::len).sum();
        Self {
            row,
            collision_rate: Spread::of(&per),
            collision_rate_pooled: Stat::proportion(all, n),
        }
    }

    fn collision_text(&self) -> String {
        let ci = self.collision_rate_pooled.ci95;
        let spread = if self.collision_rate.values.len() > 1 {
            format!(" ± {:.1}", 100.0 * self.collision_rate.std)
        } else {
            String::new()
        };
        format!(
            "{:.1}%{spread} [{:.1}–{:.1}]",
            100.0 * self.collision_rate.mean,
            100.0 * ci.0,
            100.0 * ci.1
        )
    }

    fn success(&self) -> f64 {
        self.row.pooled.success_rate.mean
    }
}

/// Whether a policy has no memory: an MLP on the current observation only.
fn memoryless(ctx: &Ctx, p: &Policy) -> anyhow::Result<bool> {
    let c = TrainConfig::load(&ctx.resolve(&p.config))?;
    Ok(c.policy.is_memoryless())
}

/// The first of `idx` with the highest `f` (ties go to the earlier, so an all-equal
/// table names the first policy, not the last).
fn first_max(idx: impl Iterator<Item = usize>, f: impl Fn(usize) -> f64) -> Option<usize> {
    idx.fold(None, |best, i| match best {
        Some(b) if f(b) >= f(i) => Some(b),
        _ => Some(i),
    })
}

/// Every policy scored on each condition: `[condition][policy]`.
type Scores = Vec<Vec<Scored>>;

/// What the report says about the main policies, worked out once from the scores.
struct Analysis {
    /// The memoryless reference (the first memoryless policy), if any.
    baseline: Option<usize>,
    /// Per condition: the best policy with memory and its lead over the baseline (points).
    best_memory: Vec<Option<(usize, f64, bool)>>,
    /// The condition with the largest lead of a memory policy over the baseline.
    largest_gap: Option<usize>,
}

fn analyse(policies: &[Policy], memless: &[bool], scores: &Scores) -> Analysis {
    let baseline = memless.iter().position(|&m| m);
    let best_memory: Vec<Option<(usize, f64, bool)>> = scores
        .iter()
        .map(|row| {
            let b = &row[baseline?];
            first_max((0..policies.len()).filter(|&i| !memless[i]), |i| {
                row[i].success()
            })
            .map(|i| {
                (
                    i,
                    100.0 * (row[i].success() - b.success()),
                    row[i].row.clearly_above(&b.row),
                )
            })
        })
        .collect();
    let largest_gap = first_max(
        (0..best_memory.len()).filter(|&c| best_memory[c].is_some()),
        |c| best_memory[c].map_or(f64::NEG_INFINITY, |g| g.1),
    );
    Analysis {
        baseline,
        best_memory,
        largest_gap,
    }
}

pub fn run(ctx: &Ctx, sec: &MemoryAblation) -> anyhow::Result<()> {
    let mut sec = sec.clone();
    if let Some(s) = ctx.options.seeds {
        sec.seeds = s;
    }
    let train = |ps: &[Policy]| -> anyhow::Result<Vec<Vec<Trained>>> {
        ps.iter()
            .map(|p| ctx.trained_seeds(&p.name, &p.slug, &p.config, sec.seeds))
            .collect()
    };
    let main = train(&sec.policies)?;
    let under = sec
        .trained_under
        .iter()
        .map(|t| train(&t.policies))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let used: Vec<&Trained> = main
        .iter()
        .chain(under.iter().flatten())
        .flatten()
        .collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, &sec, &used)? else {
        return Ok(());
    };
    let memless = sec
        .policies
        .iter()
        .map(|p| memoryless(ctx, p))
        .collect::<anyhow::Result<Vec<_>>>()?;

    let mut csv = EpisodesCsv::default();
    let scores = score_conditions(ctx, &out, &sec, &main, &mut csv)?;
    let trained_under = sec
        .trained_under
        .iter()
        .zip(&under)
        .map(|(t, u)| score_trained_under(ctx, &out, &sec, t, u, &mut csv))
        .collect::<anyhow::Result<Vec<_>>>()?;
    out.text("episodes.csv", csv.text())?;
    let speeds = fig_success_vs_speed(ctx, &mut out, &sec, &main)?;
    fig_success_per_condition(&mut out, &sec, &scores)?;

    let a = analyse(&sec.policies, &memless, &scores);
    let verdicts = verdicts(&sec, &scores, &a, &trained_under);
    let elapsed = out.elapsed_s();
    let mut s = crate::report::report_header_seeds(
        ctx,
        NAME,
        "Study: when does memory matter? (issue 16)",
        elapsed,
        sec.seeds,
    );
    s.push_str(&intro(&sec, &memless));
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&answers(&sec, &memless, &scores, &a));
    s.push_str(&conditions_report(&sec, &scores));
    for (t, u) in sec.trained_under.iter().zip(&trained_under) {
        s.push_str(&trained_under_report(&sec, &scores, t, u));
    }
    s.push_str(&speed_report(&sec, &speeds));
    let results = json!({
        "verdicts": verdicts,
        "seeds": sec.seeds,
        "memoryless": sec.policies.iter().zip(&memless).map(|(p, m)| json!({"policy": p.name, "memoryless": m})).collect::<Vec<_>>(),
        "conditions": sec.conditions.iter().zip(&scores).map(|(c, rows)| json!({
            "name": c.name, "env": c.env, "episodes_per_seed": sec.episodes, "rows": rows,
        })).collect::<Vec<_>>(),
        "largest_gap": a.largest_gap.map(|c| json!({
            "condition": sec.conditions[c].name,
            "policy": a.best_memory[c].map(|g| sec.policies[g.0].name.clone()),
            "points": a.best_memory[c].map(|g| g.1),
        })),
        "speeds": { "env": sec.speed_env, "episodes_per_seed": sec.speed_episodes, "points": speeds },
        "trained_under": trained_under.iter().map(|t| json!({
            "condition": t.condition,
            "on_condition": t.on_condition,
            "on_full": t.on_full,
        })).collect::<Vec<_>>(),
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// Cache keys: one per condition, policy and seed (conditions by index, so two of the
/// same environment are still two entries).
fn key(tag: &str, slug: &str, seed: u64) -> String {
    format!("{tag}-{slug}-seed{seed}")
}

fn score(
    ctx: &Ctx,
    out: &Outputs,
    label: &str,
    runs: &[Run],
    env: &omninav_env::OmniWheelConfig,
    seeds: &[u64],
    csv: &mut EpisodesCsv,
) -> anyhow::Result<Scored> {
    let (row, records) = ctx.row(&out.dir, label, runs, env, seeds, csv)?;
    Ok(Scored::of(row, &records))
}

fn score_conditions(
    ctx: &Ctx,
    out: &Outputs,
    sec: &MemoryAblation,
    main: &[Vec<Trained>],
    csv: &mut EpisodesCsv,
) -> anyhow::Result<Scores> {
    let seeds = ctx.seeds(sec.episodes);
    sec.conditions
        .iter()
        .enumerate()
        .map(|(c, cond)| {
            let env = ctx.env(&cond.env)?;
            csv.extra = vec![
                ("condition", cond.name.clone()),
                ("trained_under", String::new()),
            ];
            sec.policies
                .iter()
                .zip(main)
                .map(|(p, trained)| {
                    let runs = Run::policies(trained, |s| key(&format!("c{c}"), &p.slug, s));
                    score(ctx, out, &p.name, &runs, &env, &seeds, csv)
                })
                .collect()
        })
        .collect()
}

/// The trained-under policies' scores: on their condition and on the first one.
#[derive(Serialize)]
struct UnderScores {
    condition: String,
    /// Index of the condition in `conditions`.
    #[serde(skip)]
    index: usize,
    /// Per policy: whether it is memoryless.
    memoryless: Vec<bool>,
    on_condition: Vec<Scored>,
    on_full: Vec<Scored>,
}

fn under_label(p: &Policy, condition: &str) -> String {
    format!("{} (trained under {condition})", p.name)
}

fn score_trained_under(
    ctx: &Ctx,
    out: &Outputs,
    sec: &MemoryAblation,
    t: &TrainedUnder,
    under: &[Vec<Trained>],
    csv: &mut EpisodesCsv,
) -> anyhow::Result<UnderScores> {
    let index = sec
        .conditions
        .iter()
        .position(|c| c.name == t.condition)
        .context("trained_under.condition names no condition")?;
    let seeds = ctx.seeds(sec.episodes);
    let mut on = |c: usize| -> anyhow::Result<Vec<Scored>> {
        let cond = &sec.conditions[c];
        let env = ctx.env(&cond.env)?;
        csv.extra = vec![
            ("condition", cond.name.clone()),
            ("trained_under", t.condition.clone()),
        ];
        t.policies
            .iter()
            .zip(under)
            .map(|(p, trained)| {
                let runs = Run::policies(trained, |s| key(&format!("under-c{c}"), &p.slug, s));
                let label = under_label(p, &t.condition);
                score(ctx, out, &label, &runs, &env, &seeds, csv)
            })
            .collect()
    };
    let on_condition = on(index)?;
    let on_full = on(0)?;
    let memoryless = t
        .policies
        .iter()
        .map(|p| memoryless(ctx, p))
        .collect::<anyhow::Result<_>>()?;
    Ok(UnderScores {
        condition: t.condition.clone(),
        index,
        memoryless,
        on_condition,
        on_full,
    })
}
