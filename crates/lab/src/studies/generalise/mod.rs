//! `cargo xtask generalise`: one policy for traps, dead ends and unknown physics? (issue 15.)
//!
//! Not an experiment of the paper. A generalist PPO-GRU, trained on the mixture of worlds
//! with randomised physics, is scored beside the paper-style policy trained on open maps
//! only (the main experiments' PPO-GRU, same folders), an optional generalist trained
//! with some layouts left out (the "unseen" set), and APF, A* and DWA, on the same seeded
//! episodes of each family of layouts; then over the E4a friction × lag grid. The
//! issue's targets are checked by the code and, where missed, the report says by how much
//! and how the failing episodes failed.

use crate::ctx::Ctx;
use crate::episodes::{EpisodesCsv, Run, map_of, path_draws};
use crate::markdown::{md_figure, md_table};
use crate::planner::Planner;
use crate::planner::Trained;
use crate::policies::Policy;
use crate::replays::Replays;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::settings::{Grid, PolicyFiles};
use crate::stats::{Comparison, EQUIVALENCE_MARGIN, FailureKinds, Row};
use omninav_env::config::ConfigError;
use omninav_env::harness::EpisodeRecord;
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::Path;

mod analysis;
mod navigator;
mod report;

pub use navigator::{FamilyTarget, NavigatorPart};

use analysis::{
    Grid2, Trajectories, Versus, e4a_grids, fig_success_per_family, fig_trajectories, versus_astar,
};
use report::{
    e4a_report, families_report, intro, summary_report, trajectories_report, unseen_report,
    verdicts, versus_report,
};

pub const NAME: &str = "generalise";

/// What a family of layouts counts toward in the targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FamilyKind {
    /// Generated traps: pooled for the U-trap target and the generalist-against-open-map claim.
    Trap,
    /// Dead-end corridors: pooled for the corridor target.
    Corridor,
    /// Walls with doorways and rooms joined by doors, with movers (issue 27): pooled for
    /// the classical rivals' target. None of the learned policies' mixtures holds them,
    /// so for those they are held out.
    Structured,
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
    /// Held out from the navigator's training (issue 31): a layout kind, a parameter range
    /// or physics its mixture never showed. Held-out families count toward no pool of the
    /// generalist's targets (issue 15's are on the families it trained on).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub held_out: bool,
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
    /// Issue 31's navigator and its rival, when the profile has trained one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub navigator: Option<NavigatorPart>,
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
        if let Some(n) = &self.navigator {
            policies.push(("navigator.policy", &n.policy));
            policies.extend(n.also.iter().map(|p| ("navigator.also", p)));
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
        if let Some(n) = &self.navigator {
            n.validate(self).or_else(|why| bad("navigator", &why))?;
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

pub fn run(ctx: &Ctx, sec: &Generalise) -> anyhow::Result<()> {
    let mut sec = sec.clone();
    if let Some(s) = ctx.options.seeds {
        sec.seeds = s;
    }
    let train = |p: &Policy| ctx.trained_seeds(&p.name, &p.slug, &p.config, sec.seeds);
    let general = train(&sec.generalist)?;
    let open = train(&sec.open_map)?;
    let unseen = match &sec.unseen {
        Some(u) => Some(ctx.trained_seeds(&u.name, &u.slug, &u.config, sec.seeds)?),
        None => None,
    };
    let mut nav_trained = Vec::new();
    if let Some(n) = &sec.navigator {
        for p in n.policies() {
            nav_trained.push((p.clone(), train(p)?));
        }
    }
    let used: Vec<&Trained> = general
        .iter()
        .chain(&open)
        .chain(unseen.iter().flatten())
        .chain(nav_trained.iter().flat_map(|(_, t)| t))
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
    let nav = who.len();
    for (p, t) in nav_trained {
        who.push(learned(&p, t));
    }
    let classical = [
        (ctx.apf()?, "apf"),
        (ctx.astar()?, "astar"),
        (ctx.dwa()?, "dwa"),
    ];
    for (p, slug) in classical.into_iter().chain(ctx.rivals()?) {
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

    let mut replays = Replays::default();
    let scores = score_families(ctx, &mut out, &sec, &who, &mut replays)?;
    fig_success_per_family(&mut out, &sec, &who, &scores)?;
    let mut gridded: Vec<&Contestant> = who[..2].iter().collect();
    // The navigator's grid third (N6 and the docs read it there), then the policies beside
    // it: the E4a target is one of the issue's, so every candidate navigator is judged on it.
    let nav_grid = sec.navigator.is_some().then_some(gridded.len());
    if sec.navigator.is_some() {
        gridded.extend(who[nav..].iter().filter(|c| c.trained.is_some()));
    }
    let grids = e4a_grids(ctx, &mut out, &sec, &gridded)?;
    let movers = sec
        .families
        .iter()
        .map(|f| navigator::has_movers(&ctx.env(&f.env)?))
        .collect::<anyhow::Result<Vec<bool>>>()?;
    let navigated = match &sec.navigator {
        Some(part) => {
            let rival = who
                .iter()
                .position(|c| c.slug == part.rival)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "generalise.navigator.rival: no planner `{}` in this profile's baselines",
                        part.rival
                    )
                })?;
            let dwa = who
                .iter()
                .position(|c| c.slug == "dwa")
                .expect("DWA is a contestant");
            // The navigator first and the rival last, as the speed verdicts read them.
            let mut swept: Vec<&Contestant> = vec![&who[nav], &who[OPEN_MAP]];
            swept.extend(who[nav + 1..].iter().filter(|c| c.trained.is_some()));
            swept.extend([&who[dwa], &who[rival]]);
            let speeds = navigator::speed_sweep(ctx, &mut out, part, &swept)?;
            Some((part, speeds, rival))
        }
        None => None,
    };
    let traj = [
        fig_trajectories(ctx, &mut out, &sec, &who, FamilyKind::Trap, "u_trap")?,
        fig_trajectories(ctx, &mut out, &sec, &who, FamilyKind::Corridor, "corridor")?,
        fig_trajectories(
            ctx,
            &mut out,
            &sec,
            &who,
            FamilyKind::Structured,
            "structured",
        )?,
    ];
    let versus = versus_astar(&sec, &who, &scores, astar);
    let mut verdicts = verdicts(&sec, &who, &scores, &grids);
    if let Some((part, speeds, rival)) = &navigated {
        verdicts.extend(navigator::verdicts(
            &sec,
            part,
            &who,
            &scores,
            &movers,
            speeds,
            nav_grid.map(|i| &grids[i]),
            nav,
            *rival,
        ));
    }

    let elapsed = out.elapsed_s();
    let mut s = crate::report::report_header_seeds(
        ctx,
        NAME,
        "Generalisation: traps, dead ends, unknown physics (issue 15)",
        elapsed,
        sec.seeds,
    );
    s.push_str(&intro(&sec, &who));
    s.push_str(&md_verdicts(&verdicts));
    if let Some((part, speeds, rival)) = &navigated {
        s.push_str(&navigator::report(
            &sec, part, &who, &scores, &movers, speeds, nav, *rival,
        ));
    }
    s.push_str(&summary_report(&sec, &who, &scores));
    s.push_str(&versus_report(&versus));
    if let Some(u) = &sec.unseen {
        s.push_str(&unseen_report(&sec, u, &who, &scores));
    }
    s.push_str(&e4a_report(&sec, &grids));
    s.push_str(&trajectories_report(&traj));
    s.push_str(&families_report(&sec, &scores));
    s.push_str(&replays_report(&sec, &replays));
    // Pools of the navigator's claims: families with movers only.
    let moved = navigator::with_movers(&sec, &movers);
    let results = json!({
        "verdicts": verdicts,
        "replays": replays.json(),
        "seeds": sec.seeds,
        "families": sec.families.iter().zip(&scores).map(|(f, sc)| json!({
            "name": f.name, "env": f.env, "kind": f.kind,
            "episodes_per_seed": sec.episodes, "rows": sc.rows,
        })).collect::<Vec<_>>(),
        "pooled": {
            "trap": pooled_rows(&sec, &who, &scores, |f| f.kind == FamilyKind::Trap && !f.held_out),
            "corridor": pooled_rows(&sec, &who, &scores, |f| f.kind == FamilyKind::Corridor && !f.held_out),
            "structured": pooled_rows(&sec, &who, &scores, |f| f.kind == FamilyKind::Structured && !f.held_out),
        },
        "versus_astar": versus,
        "navigator": navigated.as_ref().map(|(part, speeds, rival)| json!({
            "policy": part.policy.name,
            "rival": who[*rival].name,
            "held_out": sec.families.iter().filter(|f| f.held_out).map(|f| &f.name).collect::<Vec<_>>(),
            "families_with_movers": sec.families.iter().zip(&movers).filter(|(_, m)| **m).map(|(f, _)| &f.name).collect::<Vec<_>>(),
            "pooled_held_out": pooled_rows(&sec, &who, &scores, |f| f.held_out && moved(f)),
            "pooled_in_distribution": pooled_rows(&sec, &who, &scores, |f| !f.held_out && moved(f)),
            "e2d": {
                "env": part.speed_env,
                "speeds": speeds.speeds,
                "episodes_per_seed": part.speed_episodes,
                "rows": speeds.names.iter().zip(&speeds.rows).map(|(n, r)| json!({"planner": n, "rows": r})).collect::<Vec<_>>(),
            },
        })),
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

/// The replays of the learned policies' episodes, family by family.
fn replays_report(sec: &Generalise, replays: &Replays) -> String {
    let mut s = String::from("## Replays\n\n");
    for f in &sec.families {
        let table = replays.markdown(&f.name);
        if !table.is_empty() {
            s.push_str(&format!("### {}\n\n{table}", f.name));
        }
    }
    s
}

/// Every contestant on every family's seeded episodes, into one episodes.csv.
fn score_families(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &Generalise,
    who: &[Contestant],
    replays: &mut Replays,
) -> anyhow::Result<Vec<FamilyScores>> {
    let seeds = ctx.seeds(sec.episodes);
    let mut csv = EpisodesCsv::default();
    let mut all = Vec::new();
    for (f, fam) in sec.families.iter().enumerate() {
        let env = ctx.env(&fam.env)?;
        csv.extra = vec![("family", fam.name.clone())];
        // A fixed map driven by mean actions without slip noise is the same episode for
        // every episode seed: one seed, one outcome per run, no interval from copies.
        let fixed = fam.kind == FamilyKind::Fixed && ctx.deterministic(&env);
        let seeds = if fixed { &seeds[..1] } else { &seeds[..] };
        let (mut rows, mut records) = (Vec::new(), Vec::new());
        for c in who {
            // Families by index, so two of the same environment are still two entries.
            let runs = c.runs(&format!("f{f}"));
            let (row, recs) = ctx.row(&out.dir, &c.name, &runs, &env, seeds, &mut csv)?;
            let row = if fixed {
                Row::one_outcome_per_run(&c.name, &recs)
            } else {
                row
            };
            // The learned policies' episodes are the ones to watch; the planners' would
            // multiply the pages by two without a new question.
            if c.trained.is_some() {
                replays.row(ctx, out, &fam.name, &c.name, &runs, &env, &fam.env, &recs)?;
            }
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
