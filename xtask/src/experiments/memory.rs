//! `cargo xtask memory-ablation`: when does a policy's memory matter? (issue 16.)
//!
//! Not an experiment of the paper. Every policy of the profile's `memory_ablation`
//! section (a training config each: the MLP, the GRU, the frame-stack MLP, any other) is
//! trained for the section's seeds, then scored on the same seeded episodes of each
//! observation condition (Table 6 with the full observation, then degraded ones), against
//! obstacle speed, and — the `trained_under` part — as trained under one of the conditions (one entry each),
//! scored on it and on the first (full) condition. Which policies beat which, where, is
//! decided by the pooled 95% intervals ([`Row::clearly_above`]) and written from the data.

use super::compare::with_mover_speed;
use super::profile::{Grid, PolicyFiles};
use super::{
    Ctx, EpisodesCsv, Outputs, Row, Run, Spread, Trained, Verdict, md_figure, md_table,
    md_verdicts, shown,
};
use crate::plot;
use anyhow::Context;
use omninav_agent::TrainConfig;
use omninav_agent::config::PolicyKind;
use omninav_env::config::ConfigError;
use omninav_env::harness::{EpisodeRecord, Stat};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::Path;

pub const NAME: &str = "memory-ablation";

/// One policy of the study: a training config, named in tables, its folders
/// `<out>/policies/<profile>/<slug>-seed<k>` (a slug of the main experiments' policies,
/// `ppo` or `ppo-gru`, shares their folders and must name the same config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    pub name: String,
    pub slug: String,
    /// Training config, relative to the profile file.
    pub config: String,
}

impl Policy {
    /// Why this policy may not use its slug: `ppo` and `ppo-gru` are the folders of the
    /// profile's own policies, and another config there would retrain them.
    pub fn folder_conflict(&self, main: &PolicyFiles) -> Option<String> {
        let own = match self.slug.as_str() {
            "ppo" => &main.ppo,
            "ppo-gru" => &main.ppo_gru,
            _ => return None,
        };
        (*own != self.config).then(|| {
            format!(
                "slug `{}` is the folder of the profile's own policy (config `{own}`): \
                 name that config or choose another slug",
                self.slug
            )
        })
    }
}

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
    Ok(matches!(c.policy.kind, PolicyKind::Mlp) && c.policy.frame_stack <= 1)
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

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    let mut sec = ctx.profile.memory_ablation.clone().with_context(|| {
        format!(
            "{} has no memory_ablation section",
            shown(&ctx.profile_path)
        )
    })?;
    if let Some(s) = ctx.args.seeds {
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
    let mut s = super::report_header_seeds(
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

/// Every policy's row at each obstacle speed of `speed_env` (full observation), with the
/// figure: one line per policy, pooled 95% bands.
fn fig_success_vs_speed(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &MemoryAblation,
    main: &[Vec<Trained>],
) -> anyhow::Result<Vec<Value>> {
    let env = ctx.env(&sec.speed_env)?;
    let seeds = ctx.seeds(sec.speed_episodes);
    let mut csv = EpisodesCsv::default();
    let mut series: Vec<plot::Series> = sec
        .policies
        .iter()
        .map(|p| plot::Series {
            name: p.name.clone(),
            points: vec![],
            band: vec![],
        })
        .collect();
    let mut points = Vec::new();
    for v in sec.speeds.values() {
        let env_v = with_mover_speed(&env, v);
        csv.extra = vec![("speed", format!("{v}"))];
        let mut rows = Vec::new();
        for ((p, trained), line) in sec.policies.iter().zip(main).zip(&mut series) {
            let runs = Run::policies(trained, |s| key(&format!("speed-{v:.2}"), &p.slug, s));
            let row = ctx
                .row(&out.dir, &p.name, &runs, &env_v, &seeds, &mut csv)?
                .0;
            let x = v as f64;
            let ci = row.pooled.success_rate.ci95;
            line.points.push((x, 100.0 * row.success_rate.mean));
            line.band.push((x, 100.0 * ci.0, 100.0 * ci.1));
            rows.push(row);
        }
        points.push(json!({ "speed": v, "rows": rows }));
    }
    out.text("speed_episodes.csv", csv.text())?;
    out.figure("fig_success_vs_speed", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "Memory ablation: success against obstacle speed (bands: pooled 95% CI)"
                    .into(),
                x_label: "obstacle speed (m/s)".into(),
                y_label: "success rate (%)".into(),
                series,
                y_range: Some((0.0, 100.0)),
                hlines: vec![],
            },
        )
    })?;
    Ok(points)
}

/// Grouped bars: one group per condition, one bar per policy, pooled 95% whiskers.
fn fig_success_per_condition(
    out: &mut Outputs,
    sec: &MemoryAblation,
    scores: &Scores,
) -> anyhow::Result<()> {
    let chart = plot::GroupedBarChart {
        title: "Memory ablation: success per observation condition (whiskers: pooled 95% CI)"
            .into(),
        y_label: "success rate (%)".into(),
        groups: sec.conditions.iter().map(|c| c.name.clone()).collect(),
        series: sec.policies.iter().map(|p| p.name.clone()).collect(),
        bars: scores
            .iter()
            .map(|row| {
                super::success_bars(
                    &row.iter().map(|s| s.row.clone()).collect::<Vec<_>>(),
                    |_| None,
                )
            })
            .collect(),
        y_range: Some((0.0, 105.0)),
    };
    out.figure("fig_success_per_condition", |stem| {
        plot::grouped_bar_chart(stem, &chart)
    })
}

fn names(idx: impl IntoIterator<Item = usize>, policies: &[Policy]) -> String {
    let v: Vec<String> = idx.into_iter().map(|i| policies[i].name.clone()).collect();
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

fn pct(s: &Scored) -> String {
    format!("{:.1}%", 100.0 * s.success())
}

/// The checked claims: PPO-GRU against PPO on the first condition (the paper's Table 6);
/// per condition, whether memory matters and which policies are clearly below the best;
/// and for the trained-under policies, memory under training and training under the
/// condition.
fn verdicts(
    sec: &MemoryAblation,
    scores: &Scores,
    a: &Analysis,
    under: &[UnderScores],
) -> Vec<Verdict> {
    let by_name = |n: &str| sec.policies.iter().position(|p| p.name == n);
    let mut v = Vec::new();
    if let (Some(g), Some(m)) = (by_name("PPO-GRU"), by_name("PPO")) {
        let (gs, ms) = (&scores[0][g], &scores[0][m]);
        v.push(Verdict::new(
            "M1",
            &format!(
                "PPO-GRU beats PPO on Table 6 (`{}`, {}): pooled 95% intervals apart",
                sec.conditions[0].name, sec.conditions[0].env
            ),
            "96% vs 68%",
            format!("{} vs {}", gs.row.success_text(), ms.row.success_text()),
            gs.row.clearly_above(&ms.row),
        ));
    }
    for (c, cond) in sec.conditions.iter().enumerate() {
        let row = &scores[c];
        if let (Some(b), Some((m, pts, holds))) = (a.baseline, a.best_memory[c]) {
            v.push(Verdict::new(
                "M2",
                &format!(
                    "memory matters on \"{}\": the best policy with memory is clearly above {}",
                    cond.name, sec.policies[b].name
                ),
                "— (issue 16)",
                format!(
                    "{} {} vs {}, {:+.1} points",
                    sec.policies[m].name,
                    pct(&row[m]),
                    pct(&row[b]),
                    pts
                ),
                holds,
            ));
        }
        let best = first_max(0..row.len(), |i| row[i].success()).unwrap_or(0);
        let below: Vec<usize> = (0..row.len())
            .filter(|&i| row[best].row.clearly_above(&row[i].row))
            .collect();
        v.push(Verdict::new(
            "M3",
            &format!(
                "on \"{}\" every policy is within chance of the best one",
                cond.name
            ),
            "—",
            format!(
                "best {} {}; clearly below it: {}",
                sec.policies[best].name,
                pct(&row[best]),
                names(below.iter().copied(), &sec.policies)
            ),
            below.is_empty(),
        ));
    }
    for (u, t) in under.iter().zip(&sec.trained_under) {
        let um = &u.memoryless;
        let on = &u.on_condition;
        let base = um.iter().position(|&m| m);
        let best = first_max((0..on.len()).filter(|&i| !um[i]), |i| on[i].success());
        if let (Some(b), Some(m)) = (base, best) {
            v.push(Verdict::new(
                "M4",
                &format!(
                    "trained under \"{}\", the best policy with memory is clearly above {} on it",
                    t.condition, t.policies[b].name
                ),
                "— (issue 16)",
                format!(
                    "{} {} vs {}",
                    t.policies[m].name,
                    on[m].row.success_text(),
                    on[b].row.success_text()
                ),
                on[m].row.clearly_above(&on[b].row),
            ));
        }
        for (i, p) in t.policies.iter().enumerate() {
            let Some(j) = sec.policies.iter().position(|q| q.name == p.name) else {
                continue;
            };
            let full_trained = &scores[u.index][j];
            v.push(Verdict::new(
                "M5",
                &format!(
                    "{} trained under \"{}\" is clearly above {} trained as in `policies`, on \"{}\"",
                    p.name, t.condition, p.name, t.condition
                ),
                "—",
                format!("{} vs {}", pct(&on[i]), pct(full_trained)),
                on[i].row.clearly_above(&full_trained.row),
            ));
        }
    }
    v
}

fn intro(sec: &MemoryAblation, memless: &[bool]) -> String {
    let rows: Vec<Vec<String>> = sec
        .policies
        .iter()
        .zip(memless)
        .map(|(p, &m)| {
            vec![
                p.name.clone(),
                format!("`{}`", p.config),
                format!("`{}-seed<k>`", p.slug),
                if m { "none (memoryless MLP)" } else { "yes" }.into(),
            ]
        })
        .collect();
    format!(
        "Not an experiment of the paper: issue 16's question, when a policy's memory matters. \
         Each policy is trained with {} seed(s); every one is scored on the same {} seeded \
         episodes per training seed of each condition. \"Clearly above\" means the pooled 95% \
         (Wilson) intervals do not overlap; anything else is within chance.\n\n{}",
        sec.seeds,
        sec.episodes,
        md_table(&["policy", "training config", "folder", "memory"], &rows)
    )
}

/// The report's answers, from the scores: for every pair of policies, where one is
/// clearly above the other; where the memoryless policy is enough; the largest gap.
fn answers(sec: &MemoryAblation, memless: &[bool], scores: &Scores, a: &Analysis) -> String {
    let mut s = String::from("## Answers\n\n");
    let ps = &sec.policies;
    let cond = |c: usize| format!("\"{}\"", sec.conditions[c].name);
    for i in 0..ps.len() {
        for j in i + 1..ps.len() {
            let (mut above, mut below, mut level) = (vec![], vec![], vec![]);
            for (c, row) in scores.iter().enumerate() {
                if row[i].row.clearly_above(&row[j].row) {
                    above.push(cond(c));
                } else if row[j].row.clearly_above(&row[i].row) {
                    below.push(cond(c));
                } else {
                    level.push(cond(c));
                }
            }
            s.push_str(&format!(
                "- **{} against {}**: clearly above on {}; clearly below on {}; within chance on {}.\n",
                ps[i].name,
                ps[j].name,
                list(&above),
                list(&below),
                list(&level)
            ));
        }
    }
    match a.baseline {
        None => s.push_str(
            "\nNo policy of the section is memoryless, so there is no MLP to compare with.\n\n",
        ),
        Some(b) => {
            let memory: Vec<usize> = (0..ps.len()).filter(|&i| !memless[i]).collect();
            let enough: Vec<String> = (0..scores.len())
                .filter(|&c| {
                    !memory
                        .iter()
                        .any(|&m| scores[c][m].row.clearly_above(&scores[c][b].row))
                })
                .map(cond)
                .collect();
            let matters: Vec<String> = (0..scores.len())
                .filter(|c| a.best_memory[*c].is_some_and(|g| g.2))
                .map(cond)
                .collect();
            s.push_str(&format!(
                "\nThe memoryless {} is enough (no policy with memory clearly above it) on: {}. \
                 Memory matters (some policy with memory clearly above it) on: {}.\n\n",
                ps[b].name,
                list(&enough),
                list(&matters)
            ));
            if let Some(c) = a.largest_gap {
                let (m, pts, clear) = a.best_memory[c].expect("a gap");
                s.push_str(&format!(
                    "The largest gap between the best policy with memory and {} is on {}: {} \
                     {} vs {}, {:+.1} points ({}).",
                    ps[b].name,
                    cond(c),
                    ps[m].name,
                    pct(&scores[c][m]),
                    pct(&scores[c][b]),
                    pts,
                    if clear {
                        "beyond chance"
                    } else {
                        "within chance"
                    }
                ));
                if pts <= 0.0 {
                    s.push_str(&format!(
                        " No policy with memory is ahead of {} on any condition.",
                        ps[b].name
                    ));
                }
                let under: Vec<String> = sec
                    .trained_under
                    .iter()
                    .map(|t| format!("\"{}\"", t.condition))
                    .collect();
                if !under.is_empty() {
                    let is = sec
                        .trained_under
                        .iter()
                        .any(|t| t.condition == sec.conditions[c].name);
                    s.push_str(&format!(
                        " Trained under: {}; {}.",
                        list(&under),
                        if is {
                            "the largest-gap condition is among them"
                        } else {
                            "the largest-gap condition is not among them"
                        }
                    ));
                }
                s.push_str("\n\n");
            }
        }
    }
    s
}

fn condition_table(rows: &[Scored]) -> String {
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.row.planner.clone(),
                r.row.success_text(),
                r.collision_text(),
                Row::pm(&r.row.collisions, &r.row.pooled.collisions, 2),
                Row::pm(&r.row.reward, &r.row.pooled.reward, 1),
            ]
        })
        .collect();
    md_table(
        &[
            "policy",
            "success (mean ± seeds [pooled 95%])",
            "episodes with a collision",
            "collisions / episode",
            "mean episode reward",
        ],
        &body,
    )
}

fn conditions_report(sec: &MemoryAblation, scores: &Scores) -> String {
    let mut s = String::from("## Success per condition\n\n");
    let mut header = vec!["condition"];
    header.extend(sec.policies.iter().map(|p| p.name.as_str()));
    let body: Vec<Vec<String>> = sec
        .conditions
        .iter()
        .zip(scores)
        .map(|(c, row)| {
            std::iter::once(format!("{} (`{}`)", c.name, c.env))
                .chain(row.iter().map(|r| r.row.success_text()))
                .collect()
        })
        .collect();
    s.push_str(&md_table(&header, &body));
    s.push_str(&md_figure(
        "fig_success_per_condition",
        "Success per observation condition",
    ));
    for (c, row) in sec.conditions.iter().zip(scores) {
        s.push_str(&format!("### {} (`{}`)\n\n", c.name, c.env));
        s.push_str(&condition_table(row));
    }
    s.push_str("Every episode is in episodes.csv (columns `condition`, `trained_under`).\n\n");
    s
}

fn trained_under_report(
    sec: &MemoryAblation,
    scores: &Scores,
    t: &TrainedUnder,
    u: &UnderScores,
) -> String {
    let full = &sec.conditions[0].name;
    let mut s = format!(
        "## Trained under \"{}\"\n\nEach policy trained under the condition, scored on it and on \
         \"{full}\", beside the same-named policy of `policies` on the same episodes.\n\n",
        u.condition
    );
    let body: Vec<Vec<String>> = t
        .policies
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let j = sec.policies.iter().position(|q| q.name == p.name);
            let other = |c: usize| j.map_or("—".into(), |j| scores[c][j].row.success_text());
            vec![
                format!("{} (`{}`)", p.name, p.config),
                u.on_condition[i].row.success_text(),
                other(u.index),
                u.on_full[i].row.success_text(),
                other(0),
            ]
        })
        .collect();
    let h1 = format!("on \"{}\", trained under it", u.condition);
    let h2 = format!("on \"{}\", trained as in `policies`", u.condition);
    let h3 = format!("on \"{full}\", trained under \"{}\"", u.condition);
    let h4 = format!("on \"{full}\", trained as in `policies`");
    s.push_str(&md_table(&["policy", &h1, &h2, &h3, &h4], &body));
    s.push_str("On the condition itself:\n\n");
    s.push_str(&condition_table(&u.on_condition));
    s
}

fn speed_report(sec: &MemoryAblation, speeds: &[Value]) -> String {
    let mut s = String::from("## Success against obstacle speed\n\n");
    let mut header = vec!["speed (m/s)"];
    header.extend(sec.policies.iter().map(|p| p.name.as_str()));
    let body: Vec<Vec<String>> = speeds
        .iter()
        .map(|p| {
            let rows: Vec<Row> = serde_json::from_value(p["rows"].clone()).unwrap_or_default();
            std::iter::once(format!("{:.2}", p["speed"].as_f64().unwrap_or(f64::NAN)))
                .chain(rows.iter().map(Row::success_text))
                .collect()
        })
        .collect();
    s.push_str(&md_table(&header, &body));
    s.push_str(&format!(
        "{} episodes per training seed and speed of `{}`, every mover at the speed (full \
         observation). Every episode is in speed_episodes.csv.\n\n",
        sec.speed_episodes, sec.speed_env
    ));
    s.push_str(&md_figure(
        "fig_success_vs_speed",
        "Success against obstacle speed",
    ));
    s
}
