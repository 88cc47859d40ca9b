//! `cargo xtask generalise`: one policy for traps, dead ends and unknown physics? (issue 15.)
//!
//! Not an experiment of the paper. A generalist PPO-GRU, trained on the mixture of worlds
//! with randomised physics, is scored beside the paper-style policy trained on open maps
//! only (the main experiments' PPO-GRU, same folders), an optional generalist trained
//! with some layouts left out (the "unseen" set), and APF, A* and DWA, on the same seeded
//! episodes of each family of layouts; then over the E4a friction × lag grid. The
//! issue's targets are checked by the code and, where missed, the report says by how much
//! and how the failing episodes failed.

use super::compare::paths;
use super::memory::Policy;
use super::profile::{Grid, PolicyFiles};
use super::sweep::with_realism;
use super::{
    Ctx, EpisodesCsv, FailureKinds, Outputs, Row, Run, Trained, Verdict, map_of, md_figure,
    md_table, md_verdicts, shown,
};
use crate::plot;
use crate::runner::Planner;
use anyhow::Context;
use omninav_env::config::ConfigError;
use omninav_env::harness::EpisodeRecord;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::Path;

pub const NAME: &str = "generalise";

/// What a family of layouts counts toward in the targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FamilyKind {
    /// Generated traps: pooled for the U-trap target and the generalist-against-open-map claim.
    Trap,
    /// Dead-end corridors: pooled for the corridor target.
    Corridor,
    /// Open maps (Table 6): the first one is the "no worse than the open-map policy" check.
    Open,
    /// One fixed map (E2a): its own target, pooled with nothing, since a deterministic
    /// planner drives every one of its episodes alike and would swamp a pool.
    Fixed,
}

/// One family of evaluation layouts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Family {
    pub name: String,
    /// Environment file, relative to the profile file.
    pub env: String,
    pub kind: FamilyKind,
}

/// A generalist trained with some families' layouts left out of its mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unseen {
    pub name: String,
    pub slug: String,
    pub config: String,
    /// Names of `families` whose kind of layout its training never showed.
    pub left_out: Vec<String>,
}

/// The E4a grid the generalist and the open-map policy are driven through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneraliseSweep {
    pub env: String,
    pub taus: Grid,
    pub mus: Grid,
    /// Episodes per training seed and cell.
    pub episodes: u64,
}

/// The study's part of a profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Generalise {
    /// Training seeds per learned policy (the section's own; `--seeds` overrides it too).
    pub seeds: usize,
    pub generalist: Policy,
    /// The paper-style policy trained on open maps: the profile's PPO-GRU.
    pub open_map: Policy,
    #[serde(default)]
    pub unseen: Option<Unseen>,
    pub families: Vec<Family>,
    /// Episodes per training seed on each family.
    pub episodes: u64,
    pub sweep: GeneraliseSweep,
}

impl Generalise {
    pub fn validate(&self, file: &Path, main: &PolicyFiles) -> Result<(), ConfigError> {
        let bad = |field: &str, why: &str| {
            Err(ConfigError::invalid(
                file,
                format!("generalise.{field}"),
                why,
            ))
        };
        if self.seeds == 0 {
            return bad("seeds", "must be at least 1");
        }
        if self.episodes == 0 {
            return bad("episodes", "must be at least 1");
        }
        if self.sweep.episodes == 0 {
            return bad("sweep.episodes", "must be at least 1");
        }
        self.sweep.taus.validate(file, "generalise.sweep.taus")?;
        self.sweep.mus.validate(file, "generalise.sweep.mus")?;
        if self.sweep.taus.from <= 0.0 || self.sweep.mus.from <= 0.0 {
            return bad("sweep", "tau and mu must be positive");
        }
        let mut policies = vec![
            ("generalist", &self.generalist),
            ("open_map", &self.open_map),
        ];
        let unseen = self.unseen.as_ref().map(|u| Policy {
            name: u.name.clone(),
            slug: u.slug.clone(),
            config: u.config.clone(),
        });
        if let Some(u) = &unseen {
            policies.push(("unseen", u));
        }
        for (k, (field, p)) in policies.iter().enumerate() {
            if p.name.is_empty() || p.slug.is_empty() {
                return bad(field, "needs a non-empty name and slug");
            }
            if policies[..k]
                .iter()
                .any(|(_, q)| q.name == p.name || q.slug == p.slug)
            {
                return bad(
                    field,
                    "every policy needs its own name and slug (a slug is its folder)",
                );
            }
            if let Some(why) = p.folder_conflict(main) {
                return bad(field, &why);
            }
        }
        if self.open_map.config != main.ppo_gru {
            return bad(
                "open_map",
                &format!(
                    "the open-map policy is the profile's PPO-GRU: config must be `{}`",
                    main.ppo_gru
                ),
            );
        }
        if self.families.is_empty() {
            return bad("families", "needs at least one family");
        }
        let mut names: Vec<&str> = self.families.iter().map(|f| f.name.as_str()).collect();
        names.sort_unstable();
        if names.iter().any(|n| n.is_empty()) || names.windows(2).any(|w| w[0] == w[1]) {
            return bad("families", "every family needs its own non-empty name");
        }
        if let Some(u) = &self.unseen {
            if u.left_out.is_empty() {
                return bad("unseen.left_out", "needs at least one family");
            }
            if let Some(n) = u.left_out.iter().find(|n| !names.contains(&n.as_str())) {
                return bad(
                    "unseen.left_out",
                    &format!("`{n}` is not the name of a family"),
                );
            }
        }
        Ok(())
    }
}

/// Who is scored: the learned policies (one run per training seed), then the planners.
struct Contestant {
    name: String,
    slug: String,
    trained: Option<Vec<Trained>>,
    planner: Option<Planner>,
}

impl Contestant {
    fn runs(&self, tag: &str) -> Vec<Run> {
        match (&self.trained, &self.planner) {
            (Some(t), _) => Run::policies(t, |s| format!("{tag}-{}-seed{s}", self.slug)),
            (None, Some(p)) => Run::planner(p, format!("{tag}-{}", self.slug)),
            (None, None) => unreachable!("a contestant is a policy or a planner"),
        }
    }

    /// Training seed 0 (or the planner) for the trajectory figures.
    fn first(&self) -> Planner {
        match (&self.trained, &self.planner) {
            (Some(t), _) => t[0].planner(),
            (None, Some(p)) => p.clone(),
            (None, None) => unreachable!("a contestant is a policy or a planner"),
        }
    }
}

/// Indices into the contestants of the policies the targets speak of.
const GENERALIST: usize = 0;
const OPEN_MAP: usize = 1;
const UNSEEN: usize = 2;

/// Every contestant on one family: rows and records, `[contestant][training seed]`.
struct FamilyScores {
    dt: f32,
    rows: Vec<Row>,
    records: Vec<Vec<Vec<EpisodeRecord>>>,
}

pub fn run(ctx: &Ctx) -> anyhow::Result<()> {
    let mut sec = ctx
        .profile
        .generalise
        .clone()
        .with_context(|| format!("{} has no generalise section", shown(&ctx.profile_path)))?;
    if let Some(s) = ctx.args.seeds {
        sec.seeds = s;
    }
    let train = |p: &Policy| ctx.trained_seeds(&p.name, &p.slug, &p.config, sec.seeds);
    let general = train(&sec.generalist)?;
    let open = train(&sec.open_map)?;
    let unseen = match &sec.unseen {
        Some(u) => Some(ctx.trained_seeds(&u.name, &u.slug, &u.config, sec.seeds)?),
        None => None,
    };
    let used: Vec<&Trained> = general
        .iter()
        .chain(&open)
        .chain(unseen.iter().flatten())
        .collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, &sec, &used)? else {
        return Ok(());
    };
    let learned = |p: &Policy, t: Vec<Trained>| Contestant {
        name: p.name.clone(),
        slug: p.slug.clone(),
        trained: Some(t),
        planner: None,
    };
    let mut who = vec![
        learned(&sec.generalist, general),
        learned(&sec.open_map, open),
    ];
    if let (Some(u), Some(t)) = (&sec.unseen, unseen) {
        who.push(Contestant {
            name: u.name.clone(),
            slug: u.slug.clone(),
            trained: Some(t),
            planner: None,
        });
    }
    for (p, slug) in [
        (ctx.apf()?, "apf"),
        (ctx.astar()?, "astar"),
        (ctx.dwa()?, "dwa"),
    ] {
        who.push(Contestant {
            name: p.name(),
            slug: slug.into(),
            trained: None,
            planner: Some(p),
        });
    }
    let astar = who
        .iter()
        .position(|c| c.slug == "astar")
        .expect("A* is a contestant");

    let scores = score_families(ctx, &mut out, &sec, &who)?;
    fig_success_per_family(&mut out, &sec, &who, &scores)?;
    let grids = e4a_grids(ctx, &mut out, &sec, &who[..2])?;
    let traj = [
        fig_trajectories(ctx, &mut out, &sec, &who, FamilyKind::Trap, "u_trap")?,
        fig_trajectories(ctx, &mut out, &sec, &who, FamilyKind::Corridor, "corridor")?,
    ];
    let versus = versus_astar(&sec, &who, &scores, astar);
    let verdicts = verdicts(&sec, &who, &scores, &grids);

    let elapsed = out.elapsed_s();
    let mut s = super::report_header_seeds(
        ctx,
        NAME,
        "Generalisation: traps, dead ends, unknown physics (issue 15)",
        elapsed,
        sec.seeds,
    );
    s.push_str(&intro(&sec, &who));
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&summary_report(&sec, &who, &scores));
    s.push_str(&versus_report(&versus));
    if let Some(u) = &sec.unseen {
        s.push_str(&unseen_report(&sec, u, &who, &scores));
    }
    s.push_str(&e4a_report(&sec, &grids));
    s.push_str(&trajectories_report(&traj));
    s.push_str(&families_report(&sec, &scores));
    let results = json!({
        "verdicts": verdicts,
        "seeds": sec.seeds,
        "families": sec.families.iter().zip(&scores).map(|(f, sc)| json!({
            "name": f.name, "env": f.env, "kind": f.kind,
            "episodes_per_seed": sec.episodes, "rows": sc.rows,
        })).collect::<Vec<_>>(),
        "pooled": {
            "trap": pooled_rows(&sec, &who, &scores, |f| f.kind == FamilyKind::Trap),
            "corridor": pooled_rows(&sec, &who, &scores, |f| f.kind == FamilyKind::Corridor),
        },
        "versus_astar": versus,
        "e4a": grids.iter().map(|g| json!({
            "policy": g.policy, "taus": g.taus, "mus": g.mus,
            "episodes_per_cell": sec.sweep.episodes, "success_rate": g.values,
            "worst": { "success_rate": g.worst().2, "mu": g.mus[g.worst().0], "tau": g.taus[g.worst().1] },
            "mean": g.mean(), "cells": g.cells,
        })).collect::<Vec<_>>(),
        "trajectories": traj.iter().flatten().map(|t| json!({
            "family": t.family, "figure": t.stem,
            "episodes": t.episodes.iter().map(|e| e.json()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// Every contestant on every family's seeded episodes, into one episodes.csv.
fn score_families(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &Generalise,
    who: &[Contestant],
) -> anyhow::Result<Vec<FamilyScores>> {
    let seeds = ctx.seeds(sec.episodes);
    let mut csv = EpisodesCsv::default();
    let mut all = Vec::new();
    for (f, fam) in sec.families.iter().enumerate() {
        let env = ctx.env(&fam.env)?;
        csv.extra = vec![("family", fam.name.clone())];
        let (mut rows, mut records) = (Vec::new(), Vec::new());
        for c in who {
            // Families by index, so two of the same environment are still two entries.
            let runs = c.runs(&format!("f{f}"));
            let (row, recs) = ctx.row(&out.dir, &c.name, &runs, &env, &seeds, &mut csv)?;
            rows.push(row);
            records.push(recs);
        }
        all.push(FamilyScores {
            dt: env.episode.dt,
            rows,
            records,
        });
    }
    out.text("episodes.csv", csv.text())?;
    Ok(all)
}

/// Each contestant's row over the families `pick` selects, training seed by training
/// seed (so the spread is still over seeds), or `None` when it selects none.
fn pooled_rows(
    sec: &Generalise,
    who: &[Contestant],
    scores: &[FamilyScores],
    pick: impl Fn(&Family) -> bool,
) -> Option<Vec<Row>> {
    let chosen: Vec<&FamilyScores> = sec
        .families
        .iter()
        .zip(scores)
        .filter(|(f, _)| pick(f))
        .map(|(_, s)| s)
        .collect();
    if chosen.is_empty() {
        return None;
    }
    Some(
        who.iter()
            .enumerate()
            .map(|(c, con)| {
                let n = chosen[0].records[c].len();
                let runs: Vec<Vec<EpisodeRecord>> = (0..n)
                    .map(|k| {
                        chosen
                            .iter()
                            .flat_map(|s| s.records[c][k].iter().cloned())
                            .collect()
                    })
                    .collect();
                Row::of(&con.name, &runs)
            })
            .collect(),
    )
}

fn fig_success_per_family(
    out: &mut Outputs,
    sec: &Generalise,
    who: &[Contestant],
    scores: &[FamilyScores],
) -> anyhow::Result<()> {
    let chart = plot::GroupedBarChart {
        title: "Generalisation: success per family (whiskers: pooled 95% CI)".into(),
        y_label: "success rate (%)".into(),
        groups: sec.families.iter().map(|f| f.name.clone()).collect(),
        series: who.iter().map(|c| c.name.clone()).collect(),
        bars: scores
            .iter()
            .map(|s| super::success_bars(&s.rows, |_| None))
            .collect(),
        y_range: Some((0.0, 105.0)),
    };
    out.figure("fig_success_per_family", |stem| {
        plot::grouped_bar_chart(stem, &chart)
    })
}

/// One policy's success over the τ × μ grid.
struct Grid2 {
    policy: String,
    slug: String,
    taus: Vec<f32>,
    mus: Vec<f32>,
    /// `values[iy][ix]`: mean over training seeds at `mus[iy]`, `taus[ix]`.
    values: Vec<Vec<f64>>,
    rows: Vec<Vec<Row>>,
    cells: Vec<Value>,
}

impl Grid2 {
    /// (iy, ix, success) of the worst cell; the first of equals.
    fn worst(&self) -> (usize, usize, f64) {
        self.values
            .iter()
            .enumerate()
            .flat_map(|(iy, r)| r.iter().enumerate().map(move |(ix, v)| (iy, ix, *v)))
            .fold((0, 0, f64::INFINITY), |a, b| if b.2 < a.2 { b } else { a })
    }

    fn mean(&self) -> f64 {
        let n = (self.taus.len() * self.mus.len()).max(1) as f64;
        self.values.iter().flatten().sum::<f64>() / n
    }
}

/// The E4a grid for the generalist and the open-map policy.
fn e4a_grids(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &Generalise,
    who: &[Contestant],
) -> anyhow::Result<Vec<Grid2>> {
    let env = ctx.env(&sec.sweep.env)?;
    let seeds = ctx.seeds(sec.sweep.episodes);
    let (taus, mus) = (sec.sweep.taus.values(), sec.sweep.mus.values());
    let mut csv = EpisodesCsv::default();
    let mut grids = Vec::new();
    for c in who {
        let mut values = vec![vec![f64::NAN; taus.len()]; mus.len()];
        let mut rows = vec![Vec::new(); mus.len()];
        let mut cells = Vec::new();
        for (iy, &mu) in mus.iter().enumerate() {
            for (ix, &tau) in taus.iter().enumerate() {
                let cell = with_realism(&env, tau, mu);
                csv.extra = vec![("tau", format!("{tau}")), ("mu", format!("{mu}"))];
                let runs = c.runs(&format!("e4a-tau{tau:.3}-mu{mu:.3}"));
                let row = ctx
                    .row(&out.dir, &c.name, &runs, &cell, &seeds, &mut csv)?
                    .0;
                values[iy][ix] = row.success_rate.mean;
                cells.push(json!({ "tau": tau, "mu": mu, "row": row }));
                rows[iy].push(row);
            }
        }
        grids.push(Grid2 {
            policy: c.name.clone(),
            slug: c.slug.clone(),
            taus: taus.clone(),
            mus: mus.clone(),
            values,
            rows,
            cells,
        });
    }
    out.text("e4a_episodes.csv", csv.text())?;
    for g in &grids {
        let heat = plot::Heatmap {
            title: format!(
                "E4a grid: {} success, {} episodes per cell and seed",
                g.policy, sec.sweep.episodes
            ),
            x_label: "inertia lag tau (s)".into(),
            y_label: "friction coefficient mu".into(),
            x_values: g.taus.iter().map(|&v| v as f64).collect(),
            y_values: g.mus.iter().map(|&v| v as f64).collect(),
            values: g.values.clone(),
            value_range: (0.0, 1.0),
            cell_text: |v| format!("{:.0}%", 100.0 * v),
            colorbar_label: "success rate".into(),
        };
        out.figure(&format!("fig_e4a_{}", g.slug), |stem| {
            plot::heatmap(stem, &heat)
        })?;
    }
    Ok(grids)
}

/// One episode of every contestant on the first family of `kind`.
struct Trajectories {
    family: String,
    stem: String,
    episodes: Vec<super::Episode>,
}

fn fig_trajectories(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &Generalise,
    who: &[Contestant],
    kind: FamilyKind,
    tag: &str,
) -> anyhow::Result<Option<Trajectories>> {
    let Some(fam) = sec.families.iter().find(|f| f.kind == kind) else {
        return Ok(None);
    };
    let env = ctx.env(&fam.env)?;
    let dt = env.episode.dt;
    let seed = ctx.profile.first_seed;
    let episodes = who
        .iter()
        .map(|c| {
            let mut e = ctx.trajectory(&c.first(), &env, seed)?;
            e.planner = c.name.clone();
            Ok(e)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let stem = format!("fig_trajectories_{tag}");
    let map = map_of(
        &format!(
            "{}: episode seed {seed}, every planner (learned: training seed 0)",
            fam.name
        ),
        &episodes[0].scenario,
        paths(&episodes, dt),
        &[],
        dt,
    );
    out.figure(&stem, |s| plot::map_chart(s, &map))?;
    Ok(Some(Trajectories {
        family: fam.name.clone(),
        stem,
        episodes,
    }))
}

/// A learned policy against A* on one family's episodes that both finished.
#[derive(Serialize)]
struct Versus {
    family: String,
    policy: String,
    /// Pairs (training seed, episode) where both succeeded.
    pairs: usize,
    path_m: (f64, f64),
    time_s: (f64, f64),
    /// Policy mean over A* mean; NaN without pairs.
    path_ratio: f64,
    time_ratio: f64,
}

fn versus_astar(
    sec: &Generalise,
    who: &[Contestant],
    scores: &[FamilyScores],
    astar: usize,
) -> Vec<Versus> {
    let mut v = Vec::new();
    for (fam, sc) in sec.families.iter().zip(scores) {
        let a = &sc.records[astar][0];
        for c in [GENERALIST, OPEN_MAP] {
            let mut sums = [0.0f64; 4];
            let mut pairs = 0;
            for run in &sc.records[c] {
                // Every run holds the same episode seeds in the same order.
                for (p, q) in run.iter().zip(a) {
                    if p.success && q.success && p.seed == q.seed {
                        pairs += 1;
                        sums[0] += p.path_length as f64;
                        sums[1] += q.path_length as f64;
                        sums[2] += p.steps as f64 * sc.dt as f64;
                        sums[3] += q.steps as f64 * sc.dt as f64;
                    }
                }
            }
            let m = |x: f64| {
                if pairs > 0 {
                    x / pairs as f64
                } else {
                    f64::NAN
                }
            };
            v.push(Versus {
                family: fam.name.clone(),
                policy: who[c].name.clone(),
                pairs,
                path_m: (m(sums[0]), m(sums[1])),
                time_s: (m(sums[2]), m(sums[3])),
                path_ratio: sums[0] / sums[1],
                time_ratio: sums[2] / sums[3],
            });
        }
    }
    v
}

fn pct(v: f64) -> String {
    format!("{:.1}%", 100.0 * v)
}

/// How a row's failed episodes failed, in words.
fn failing(row: &Row) -> String {
    let f = &row.failures;
    if f.failed == 0 {
        return "no episode failed".into();
    }
    let mut s = format!(
        "{} of {} failed: {} timed out, {} touched a wall or static obstacle, {} touched a \
         mover, {} reached every target but with a contact",
        f.failed, f.episodes, f.timed_out, f.touched_fixed, f.touched_mover, f.all_targets_reached
    );
    if f.errors > 0 {
        s.push_str(&format!(", {} could not start (planner error)", f.errors));
    }
    s
}

/// "ours" for a target: the figure and, when missed, by how much and how it failed.
fn against(row: &Row, target: f64) -> (String, bool) {
    let got = row.success_rate.mean;
    let holds = got >= target - 1e-9;
    let mut s = row.success_text();
    if !holds {
        s.push_str(&format!(
            "; short by {:.1} points; {}",
            100.0 * (target - got),
            failing(row)
        ));
    }
    (s, holds)
}

fn verdicts(
    sec: &Generalise,
    who: &[Contestant],
    scores: &[FamilyScores],
    grids: &[Grid2],
) -> Vec<Verdict> {
    let g = &sec.generalist.name;
    let mut v = Vec::new();
    let names = |kind: FamilyKind| {
        sec.families
            .iter()
            .filter(|f| f.kind == kind)
            .map(|f| format!("\"{}\"", f.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let trap = pooled_rows(sec, who, scores, |f| f.kind == FamilyKind::Trap);
    if let Some(rows) = &trap {
        let (ours, holds) = against(&rows[GENERALIST], 0.90);
        v.push(Verdict::new(
            "G1",
            &format!(
                "{g} succeeds on the U-trap families ({} pooled) at least 90% of the time",
                names(FamilyKind::Trap)
            ),
            "≥ 90% (issue 15)",
            ours,
            holds,
        ));
    }
    for (fam, sc) in sec.families.iter().zip(scores) {
        if fam.kind == FamilyKind::Fixed {
            let (ours, holds) = against(&sc.rows[GENERALIST], 0.90);
            v.push(Verdict::new(
                "G1a",
                &format!("{g} gets round \"{}\" ({})", fam.name, fam.env),
                "≥ 90% (issue 15)",
                ours,
                holds,
            ));
        }
    }
    if let Some(rows) = pooled_rows(sec, who, scores, |f| f.kind == FamilyKind::Corridor) {
        let (ours, holds) = against(&rows[GENERALIST], 0.85);
        v.push(Verdict::new(
            "G2",
            &format!(
                "{g} succeeds on the dead-end corridors ({} pooled) at least 85% of the time",
                names(FamilyKind::Corridor)
            ),
            "≥ 85% (issue 15)",
            ours,
            holds,
        ));
    }
    if let Some(grid) = grids.first() {
        let (iy, ix, worst) = grid.worst();
        let holds = worst >= 0.95 - 1e-9;
        let mut ours = format!(
            "worst {} at μ = {}, τ = {}; mean {}",
            pct(worst),
            grid.mus[iy],
            grid.taus[ix],
            pct(grid.mean())
        );
        if !holds {
            ours.push_str(&format!(
                "; short by {:.1} points; in that cell {}",
                100.0 * (0.95 - worst),
                failing(&grid.rows[iy][ix])
            ));
        }
        v.push(Verdict::new(
            "G3",
            &format!("{g}'s worst cell of the E4a friction × lag grid is at least 95%"),
            "≥ 95% (issue 15; the paper's worst: 63%)",
            ours,
            holds,
        ));
    }
    if let Some((fam, sc)) = sec
        .families
        .iter()
        .zip(scores)
        .find(|(f, _)| f.kind == FamilyKind::Open)
    {
        let (a, b) = (&sc.rows[GENERALIST], &sc.rows[OPEN_MAP]);
        let gap = 100.0 * (a.success_rate.mean - b.success_rate.mean);
        let holds = gap >= -2.0 - 1e-9;
        let mut ours = format!(
            "{} vs {}, {gap:+.1} points",
            a.success_text(),
            b.success_text()
        );
        if !holds {
            ours.push_str(&format!(
                "; short by {:.1} points; {g}: {}",
                -2.0 - gap,
                failing(a)
            ));
        }
        v.push(Verdict::new(
            "G4",
            &format!(
                "on \"{}\" {g} is no more than 2 points below {}",
                fam.name, sec.open_map.name
            ),
            "≥ −2 points (issue 15)",
            ours,
            holds,
        ));
    }
    if let Some(rows) = &trap {
        let (a, b) = (&rows[GENERALIST], &rows[OPEN_MAP]);
        v.push(Verdict::new(
            "G5",
            &format!(
                "{g} beats {} on the trap families (pooled 95% intervals apart)",
                sec.open_map.name
            ),
            "— (issue 15)",
            format!("{} vs {}", a.success_text(), b.success_text()),
            a.clearly_above(b),
        ));
    }
    if let Some(u) = &sec.unseen
        && let Some(rows) = pooled_rows(sec, who, scores, |f| u.left_out.contains(&f.name))
    {
        let (a, b) = (&rows[UNSEEN], &rows[GENERALIST]);
        v.push(Verdict::new(
            "G6",
            &format!(
                "trained without {}, {} is not clearly below {g} on them (pooled)",
                u.left_out.join(", "),
                u.name
            ),
            "— (issue 15)",
            format!("{} vs {}", a.success_text(), b.success_text()),
            !b.clearly_above(a),
        ));
    }
    v
}

fn intro(sec: &Generalise, who: &[Contestant]) -> String {
    let mut rows: Vec<Vec<String>> = vec![
        (
            &sec.generalist,
            "the generalist: the mixture of worlds, physics randomised",
        ),
        (
            &sec.open_map,
            "open maps only (the main experiments' PPO-GRU)",
        ),
    ]
    .into_iter()
    .map(|(p, what)| {
        vec![
            p.name.clone(),
            format!("`{}`", p.config),
            format!("`{}-seed<k>`", p.slug),
            what.into(),
        ]
    })
    .collect();
    if let Some(u) = &sec.unseen {
        rows.push(vec![
            u.name.clone(),
            format!("`{}`", u.config),
            format!("`{}-seed<k>`", u.slug),
            format!("the mixture without: {}", u.left_out.join(", ")),
        ]);
    }
    let fams: Vec<Vec<String>> = sec
        .families
        .iter()
        .map(|f| {
            vec![
                f.name.clone(),
                format!("`{}`", f.env),
                format!("{:?}", f.kind),
            ]
        })
        .collect();
    let planners: Vec<&str> = who
        .iter()
        .filter(|c| c.trained.is_none())
        .map(|c| c.name.as_str())
        .collect();
    format!(
        "Not an experiment of the paper: issue 15's question, whether one policy gets round \
         traps and dead ends and holds up on any floor. Each learned policy is trained with {} \
         seed(s); every planner ({}, one run each) is scored on the same {} seeded episodes \
         per training seed of each family. \"Clearly above\" means the pooled 95% (Wilson) \
         intervals do not overlap. A target is met by the mean over training seeds.\n\n{}\n{}",
        sec.seeds,
        planners.join(", "),
        sec.episodes,
        md_table(
            &["policy", "training config", "folder", "trained on"],
            &rows
        ),
        md_table(&["family", "environment", "kind"], &fams),
    )
}

fn summary_report(sec: &Generalise, who: &[Contestant], scores: &[FamilyScores]) -> String {
    let mut s = String::from("## Success per family\n\n");
    let mut header = vec!["family"];
    header.extend(who.iter().map(|c| c.name.as_str()));
    let mut body: Vec<Vec<String>> = sec
        .families
        .iter()
        .zip(scores)
        .map(|(f, sc)| {
            std::iter::once(f.name.clone())
                .chain(sc.rows.iter().map(Row::success_text))
                .collect()
        })
        .collect();
    for (label, kind) in [
        ("U-trap families, pooled", FamilyKind::Trap),
        ("corridors, pooled", FamilyKind::Corridor),
    ] {
        if let Some(rows) = pooled_rows(sec, who, scores, |f| f.kind == kind) {
            body.push(
                std::iter::once(format!("**{label}**"))
                    .chain(rows.iter().map(Row::success_text))
                    .collect(),
            );
        }
    }
    s.push_str(&md_table(&header, &body));
    s.push_str(&md_figure("fig_success_per_family", "Success per family"));
    s.push_str(&format!(
        "How {}'s failed episodes failed, per family:\n\n",
        sec.generalist.name
    ));
    let fails: Vec<Row> = sec
        .families
        .iter()
        .zip(scores)
        .map(|(f, sc)| {
            let mut r = sc.rows[GENERALIST].clone();
            r.planner = format!("on {}", f.name);
            r
        })
        .collect();
    s.push_str(&FailureKinds::table(&fails));
    s
}

fn versus_report(versus: &[Versus]) -> String {
    let mut s = String::from(
        "## Path length and time against A*\n\nA* plans on the static map, so it \"sees\" the \
         trap. On the episodes both finished (pairs: training seed × episode), the mean path \
         length and episode time of each learned policy beside A*'s, and their ratio.\n\n",
    );
    let f = |x: f64, d: usize| {
        if x.is_finite() {
            format!("{x:.d$}")
        } else {
            "—".into()
        }
    };
    let body: Vec<Vec<String>> = versus
        .iter()
        .map(|v| {
            vec![
                v.family.clone(),
                v.policy.clone(),
                v.pairs.to_string(),
                format!("{} vs {}", f(v.path_m.0, 1), f(v.path_m.1, 1)),
                f(v.path_ratio, 2),
                format!("{} vs {}", f(v.time_s.0, 1), f(v.time_s.1, 1)),
                f(v.time_ratio, 2),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "family",
            "policy",
            "both finished",
            "path (m): policy vs A*",
            "path ratio",
            "time (s): policy vs A*",
            "time ratio",
        ],
        &body,
    ));
    s
}

fn unseen_report(
    sec: &Generalise,
    u: &Unseen,
    who: &[Contestant],
    scores: &[FamilyScores],
) -> String {
    let g = &sec.generalist.name;
    let mut s = format!(
        "## Unseen layouts\n\n{} is trained on the mixture without {}; beside {g}, which saw \
         them, on every family (left-out ones marked).\n\n",
        u.name,
        u.left_out.join(", ")
    );
    let word = |a: &Row, b: &Row| {
        if a.clearly_above(b) {
            "clearly above"
        } else if b.clearly_above(a) {
            "clearly below"
        } else {
            "within chance"
        }
    };
    let body: Vec<Vec<String>> = sec
        .families
        .iter()
        .zip(scores)
        .map(|(f, sc)| {
            let (a, b) = (&sc.rows[UNSEEN], &sc.rows[GENERALIST]);
            vec![
                if u.left_out.contains(&f.name) {
                    format!("**{}** (left out)", f.name)
                } else {
                    f.name.clone()
                },
                a.success_text(),
                b.success_text(),
                word(a, b).into(),
            ]
        })
        .collect();
    let h1 = format!("{} (without them)", u.name);
    s.push_str(&md_table(
        &["family", &h1, g, "unseen-set policy against the generalist"],
        &body,
    ));
    if let Some(rows) = pooled_rows(sec, who, scores, |f| u.left_out.contains(&f.name)) {
        let (a, b) = (&rows[UNSEEN], &rows[GENERALIST]);
        s.push_str(&format!(
            "Pooled over the left-out families: {} vs {} ({}); its failures: {}.\n\n",
            a.success_text(),
            b.success_text(),
            word(a, b),
            failing(a)
        ));
    }
    s
}

fn e4a_report(sec: &Generalise, grids: &[Grid2]) -> String {
    let mut s = format!(
        "## The E4a friction × lag grid\n\n`{}` with the realism filters at each τ × μ \
         ({} episodes per training seed and cell); every episode is in e4a_episodes.csv.\n\n",
        sec.sweep.env, sec.sweep.episodes
    );
    let body: Vec<Vec<String>> = grids
        .iter()
        .map(|g| {
            let (iy, ix, w) = g.worst();
            vec![
                g.policy.clone(),
                format!("{} at μ = {}, τ = {}", pct(w), g.mus[iy], g.taus[ix]),
                pct(g.mean()),
                g.rows[iy][ix].success_text(),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "policy",
            "worst cell",
            "mean over cells",
            "worst cell's row",
        ],
        &body,
    ));
    for g in grids {
        let mut header = vec!["μ \\ τ".to_string()];
        header.extend(g.taus.iter().map(|t| format!("{t}")));
        let h: Vec<&str> = header.iter().map(String::as_str).collect();
        let body: Vec<Vec<String>> = g
            .mus
            .iter()
            .zip(&g.values)
            .map(|(mu, r)| {
                std::iter::once(format!("{mu}"))
                    .chain(r.iter().map(|v| format!("{:.0}%", 100.0 * v)))
                    .collect()
            })
            .collect();
        s.push_str(&format!("### {}\n\n", g.policy));
        s.push_str(&md_table(&h, &body));
        s.push_str(&md_figure(
            &format!("fig_e4a_{}", g.slug),
            &format!("{} over the E4a grid", g.policy),
        ));
    }
    s
}

fn trajectories_report(traj: &[Option<Trajectories>]) -> String {
    let mut s = String::from("## Trajectories\n\n");
    for t in traj.iter().flatten() {
        let body: Vec<Vec<String>> = t
            .episodes
            .iter()
            .map(|e| {
                let r = &e.record;
                vec![
                    e.planner.clone(),
                    if r.success { "yes" } else { "no" }.into(),
                    r.steps.to_string(),
                    format!("{:.1}", r.path_length),
                    r.collisions.to_string(),
                ]
            })
            .collect();
        s.push_str(&format!("### {}\n\n", t.family));
        s.push_str(&md_table(
            &["planner", "success", "steps", "path (m)", "collisions"],
            &body,
        ));
        s.push_str(&md_figure(&t.stem, &format!("One episode of {}", t.family)));
    }
    s
}

fn families_report(sec: &Generalise, scores: &[FamilyScores]) -> String {
    let mut s = String::from("## Every family\n\n");
    for (f, sc) in sec.families.iter().zip(scores) {
        let body: Vec<Vec<String>> = sc
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.planner.clone(),
                    r.success_text(),
                    Row::pm(&r.collisions, &r.pooled.collisions, 2),
                    format!("{:.1}", r.pooled.steps.mean * sc.dt as f64),
                    format!("{:.0}", r.pooled.steps.mean),
                    format!("{:.1}", r.pooled.path_length.mean),
                ]
            })
            .collect();
        s.push_str(&format!("### {} (`{}`, {:?})\n\n", f.name, f.env, f.kind));
        s.push_str(&md_table(
            &[
                "planner",
                "success (mean ± seeds [pooled 95%])",
                "collisions / episode",
                "mean episode time (s)",
                "mean steps",
                "mean path (m)",
            ],
            &body,
        ));
        s.push_str(&FailureKinds::table(&sc.rows));
        // The table has no column for these: an episode the planner could not even start
        // (A* finding no path on its grid) would otherwise read as a plain failure.
        for (r, recs) in sc.rows.iter().zip(&sc.records) {
            if let Some(e) = recs.iter().flatten().find_map(|x| x.error.as_ref()) {
                s.push_str(&format!(
                    "{}: {} of {} episodes ended with a planner error (first: \"{e}\").\n\n",
                    r.planner, r.failures.errors, r.failures.episodes
                ));
            }
        }
    }
    s.push_str("Every episode is in episodes.csv (column `family`).\n\n");
    s
}
