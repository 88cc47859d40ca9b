//! `cargo xtask compare-baselines`: PPO-GRU against the classical planners (§4.3).
//! E2a the U-trap (Fig. 12), E2b maps of non-convex obstacles, E2c the 50 × 50 m
//! three-target scene (Fig. 13), E2d success against obstacle speed (Fig. 15).

use crate::ctx::Ctx;
use crate::episodes::{Episode, EpisodesCsv, Run, map_of, path_draws};
use crate::markdown::{md_figure, md_table};
use crate::planner::Planner;
use crate::planner::Trained;
use crate::policies::Agent;
use crate::replays::Replays;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::settings::Grid;
use crate::stats::{Comparison, Row, seed_interval, success_bars};
use omninav_baselines::{MoverModel, MppiConfig};
use omninav_env::OmniWheelConfig;
use omninav_plot as plot;
use omninav_world::Part;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::cmp::Ordering;

pub const NAME: &str = "compare-baselines";

/// E2a–E2d.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareBaselines {
    pub u_trap_env: String,
    pub nonconvex_env: String,
    pub nonconvex_episodes: u64,
    pub map_env: String,
    /// The E2c scene's seed (the paper's figure: 1008).
    pub map_seed: u64,
    /// E2c's verdicts are judged over this many scenes of the same generator, seeds
    /// `map_seed ..`: one scene is an anecdote. Fewer than [`E2C_MIN_SCENES`] judge
    /// nothing.
    pub map_episodes: u64,
    pub speed_env: String,
    pub speeds: Grid,
    pub speed_episodes: u64,
    /// The obstacle speeds (m/s) whose episodes the report links replays of (each row's
    /// first success and first failure of each kind).
    #[serde(default)]
    pub replay_speeds: Vec<f32>,
    /// The obstacle speeds the rivals (MPPI, ORCA and MPPI's snapshot ablation) are
    /// scored at, when not every speed of `speeds`: MPPI's 10 ms step over 41 speeds of
    /// 200 episodes would be about seven hours on 2 cores.
    #[serde(default)]
    pub rival_speeds: Option<Grid>,
    /// Episodes per speed for the rivals (the first of the same seeded episodes), when not
    /// `speed_episodes`.
    #[serde(default)]
    pub rival_episodes: Option<u64>,
}

const E2A: &str = "E2a";

/// Fewest E2c scenes a verdict is judged on.
pub const E2C_MIN_SCENES: u64 = 20;

/// The section E2d's replays at obstacle speed `v` are filed under.
fn e2d_section(v: f32) -> String {
    format!("E2d at {v} m/s")
}

/// E2b (Conclusion 4): success on maps with non-convex obstacles.
const PAPER_E2B: [(&str, f64); 2] = [("APF", 0.42), ("PPO-GRU", 0.96)];

fn episode_rows(episodes: &[Episode], dt: f32) -> Vec<Vec<String>> {
    episodes
        .iter()
        .map(|e| {
            let end = e
                .steps
                .last()
                .map(|s| s.pose.position())
                .unwrap_or_default();
            vec![
                e.planner.clone(),
                if e.record.success { "yes" } else { "no" }.into(),
                e.record.collisions.to_string(),
                format!("{}/{}", e.record.targets_reached, e.record.targets),
                format!("{:.1}", e.record.path_length),
                format!("{:.1}", e.steps.len() as f32 * dt),
                format!("({:.1}, {:.1})", end.x, end.y),
                format!("{:.2}", e.total_turning()),
                e.record.error.clone().unwrap_or_default(),
            ]
        })
        .collect()
}

const EPISODE_HEADER: [&str; 9] = [
    "planner",
    "success",
    "collisions",
    "targets",
    "path (m)",
    "time (s)",
    "final position",
    "total turning (rad)",
    "error",
];

pub fn run(ctx: &Ctx, sec: &CompareBaselines) -> anyhow::Result<()> {
    let gru = ctx.policies(Agent::PpoGru)?;
    let used: Vec<&Trained> = gru.iter().collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, sec, &used)? else {
        return Ok(());
    };
    let (apf, astar, dwa) = (ctx.apf()?, ctx.astar()?, ctx.dwa()?);
    let rivals = ctx.rivals()?;
    let policy = gru[0].planner();

    let mut replays = Replays::default();
    let (e2a, dt) = fig12_u_trap(ctx, sec, &mut out, &gru, [&apf, &astar, &dwa], &rivals)?;
    let u_trap = ctx.env(&sec.u_trap_env)?;
    replays.together(ctx, &mut out, E2A, &u_trap, &sec.u_trap_env, &e2a)?;
    let e2b_rows = e2b_nonconvex(ctx, sec, &mut out, &gru, [&apf, &astar, &dwa], &rivals)?;
    e2b_example_map(ctx, sec, &mut out, &policy, dt)?;
    let mut e2c_planners = vec![&astar, &dwa, &policy];
    e2c_planners.extend(rivals.iter().map(|(p, _)| p));
    let e2c = fig13_map50(ctx, sec, &mut out, &e2c_planners, dt)?;
    let e2c_rows = e2c_scenes(ctx, sec, &mut out, [&astar, &dwa], &gru, &rivals)?;
    // Issue 27's ablation rides on E2d: the same MPPI with the movers held where the scan
    // shows them now, against the constant-velocity prediction.
    let mut e2d_rivals = rivals.clone();
    e2d_rivals.extend(snapshot_of(&rivals));
    let per_speed =
        fig15_success_vs_speed(ctx, sec, &mut out, &dwa, &gru, &e2d_rivals, &mut replays)?;

    let verdicts = verdicts(&e2a, &e2b_rows, &e2c_rows, &speed_rows(&per_speed));
    let elapsed = out.elapsed_s();
    let mut s = crate::report::report_header(
        ctx,
        NAME,
        if rivals.is_empty() {
            "PPO-GRU against APF, A* and DWA (E2a–E2d)"
        } else {
            "PPO-GRU against APF, A*, DWA and the rivals MPPI and ORCA (E2a–E2d)"
        },
        elapsed,
    );
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&e2a_report(&e2a, dt));
    s.push_str(&replays.markdown(E2A));
    s.push_str(&e2b_report(sec, &e2b_rows));
    s.push_str(&e2c_report(sec, &e2c, &e2c_rows, dt));
    s.push_str(&e2d_report(sec, &per_speed));
    s.push_str(&e2d_ablation_report(&per_speed));
    for &v in &sec.replay_speeds {
        let section = e2d_section(v);
        let table = replays.markdown(&section);
        if !table.is_empty() {
            s.push_str(&format!("### {section}\n\n{table}"));
        }
    }
    let results = json!({
        "verdicts": verdicts,
        "e2a": e2a.iter().map(Episode::json).collect::<Vec<_>>(),
        "e2b": { "episodes": sec.nonconvex_episodes, "rows": e2b_rows,
                 "paper": PAPER_E2B.iter().map(|(n, v)| json!({"planner": n, "success_rate": v})).collect::<Vec<_>>() },
        "e2c": { "seed": sec.map_seed, "episodes": e2c.iter().map(Episode::json).collect::<Vec<_>>(),
                 "scenes": { "seeds": [sec.map_seed, sec.map_seed + sec.map_episodes], "rows": e2c_rows } },
        "e2d": { "episodes_per_speed": sec.speed_episodes, "speeds": per_speed },
        "replays": replays.json(),
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// E2a (Fig. 12): APF, every training seed of PPO-GRU, A* and DWA in the U-trap. Also
/// returns the U-trap's time step, which every map and episode table of E2 is drawn
/// with (E2's environment files share it).
fn fig12_u_trap(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    gru: &[Trained],
    [apf, astar, dwa]: [&Planner; 3],
    rivals: &[(Planner, &str)],
) -> anyhow::Result<(Vec<Episode>, f32)> {
    let env = ctx.env(&sec.u_trap_env)?;
    let dt = env.episode.dt;
    let seed = ctx.settings.first_seed;
    // Every training seed drives the U-trap: one seed's single episode is no verdict on
    // the policy.
    let mut e2a = vec![ctx.trajectory(apf, &env, seed)?];
    for t in gru {
        let mut e = ctx.trajectory(&t.planner(), &env, seed)?;
        if gru.len() > 1 {
            e.planner = format!("{} seed {}", e.planner, t.train_seed);
        }
        e2a.push(e);
    }
    for p in [astar, dwa]
        .into_iter()
        .chain(rivals.iter().map(|(p, _)| p))
    {
        e2a.push(ctx.trajectory(p, &env, seed)?);
    }
    let map = map_of(
        "E2a (Fig. 12): U-trap, start (2, 10), target (18, 10)",
        &e2a[0].scenario,
        path_draws(&e2a, dt),
        &[],
        dt,
    );
    out.figure("fig12_u_trap", |stem| plot::map_chart(stem, &map))?;
    Ok((e2a, dt))
}

/// E2b: the rows of APF, A*, DWA and PPO-GRU on the non-convex maps, their episodes
/// and success bars.
fn e2b_nonconvex(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    gru: &[Trained],
    [apf, astar, dwa]: [&Planner; 3],
    rivals: &[(Planner, &str)],
) -> anyhow::Result<Vec<Row>> {
    let env = ctx.env(&sec.nonconvex_env)?;
    let seeds = ctx.seeds(sec.nonconvex_episodes);
    let mut csv = EpisodesCsv::default();
    let classical = [(apf, "apf"), (astar, "astar"), (dwa, "dwa")]
        .into_iter()
        .chain(rivals.iter().map(|(p, k)| (p, *k)));
    let e2b_rows = rows_of(ctx, out, "e2b", classical, gru, &env, &seeds, &mut csv)?;
    out.text("e2b_episodes.csv", csv.text())?;
    let bars = success_bars(&e2b_rows, |name| {
        PAPER_E2B.iter().find(|p| p.0 == name).map(|p| p.1)
    });
    out.figure("e2b_nonconvex_success", |stem| {
        plot::bar_chart(
            stem,
            &plot::BarChart {
                title: "E2b: success on maps of non-convex obstacles (markers: paper)".into(),
                y_label: "success rate (%)".into(),
                bars,
                y_range: Some((0.0, 100.0)),
            },
        )
    })?;
    Ok(e2b_rows)
}

/// E2b: PPO-GRU's path on the first non-convex map.
fn e2b_example_map(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    policy: &Planner,
    dt: f32,
) -> anyhow::Result<()> {
    let env = ctx.env(&sec.nonconvex_env)?;
    let seeds = ctx.seeds(sec.nonconvex_episodes);
    let e2b_map = ctx.trajectory(policy, &env, seeds[0])?;
    let map = map_of(
        "E2b: one of the non-convex maps (PPO-GRU)",
        &e2b_map.scenario,
        path_draws(std::slice::from_ref(&e2b_map), dt),
        &[],
        dt,
    );
    out.figure("e2b_example_map", |stem| plot::map_chart(stem, &map))
}

/// E2c (Fig. 13): A*, DWA and PPO-GRU in the 50 × 50 m three-target scene, the movers
/// drawn at three times of PPO-GRU's run.
fn fig13_map50(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    planners: &[&Planner],
    dt: f32,
) -> anyhow::Result<Vec<Episode>> {
    let env = ctx.env(&sec.map_env)?;
    let e2c: Vec<Episode> = planners
        .iter()
        .map(|p| ctx.trajectory(p, &env, sec.map_seed))
        .collect::<anyhow::Result<_>>()?;
    let snaps: Vec<(&Episode, usize)> = {
        let e = &e2c[2];
        let n = e.steps.len();
        [n / 4, n / 2, 3 * n / 4]
            .into_iter()
            .filter(|&i| i < n)
            .map(|i| (e, i))
            .collect()
    };
    let map = map_of(
        &format!(
            "E2c (Fig. 13): 50 x 50 m, 3 targets, 5 movers at 1.4 m/s, seed {}",
            sec.map_seed
        ),
        &e2c[0].scenario,
        path_draws(&e2c, dt),
        &snaps,
        dt,
    );
    out.figure("fig13_map50", |stem| plot::map_chart(stem, &map))?;
    Ok(e2c)
}

/// The rows of the classical planners (each with the slug its records are cached under),
/// then PPO-GRU's, on `env`'s `seeds`; every record into `csv`. Cache keys
/// `<prefix>-<slug>` and `<prefix>-ppo-gru-seed<k>`.
#[allow(clippy::too_many_arguments)]
fn rows_of<'a>(
    ctx: &Ctx,
    out: &Outputs,
    prefix: &str,
    classical: impl Iterator<Item = (&'a Planner, &'a str)>,
    gru: &[Trained],
    env: &OmniWheelConfig,
    seeds: &[u64],
    csv: &mut EpisodesCsv,
) -> anyhow::Result<Vec<Row>> {
    let mut rows = Vec::new();
    for (p, key) in classical {
        let runs = Run::planner(p, format!("{prefix}-{key}"));
        rows.push(ctx.row(&out.dir, &p.name(), &runs, env, seeds, csv)?.0);
    }
    let runs = Run::policies(gru, |s| format!("{prefix}-ppo-gru-seed{s}"));
    rows.push(ctx.row(&out.dir, "PPO-GRU", &runs, env, seeds, csv)?.0);
    Ok(rows)
}

/// E2c over `map_episodes` scenes of the map's generator: the rows of A*, DWA, the
/// rivals and PPO-GRU.
fn e2c_scenes(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    [astar, dwa]: [&Planner; 2],
    gru: &[Trained],
    rivals: &[(Planner, &str)],
) -> anyhow::Result<Vec<Row>> {
    let env = ctx.env(&sec.map_env)?;
    let seeds: Vec<u64> = (0..sec.map_episodes).map(|k| sec.map_seed + k).collect();
    let mut csv = EpisodesCsv::default();
    let classical = [(astar, "astar"), (dwa, "dwa")]
        .into_iter()
        .chain(rivals.iter().map(|(p, k)| (p, *k)));
    let rows = rows_of(ctx, out, "e2c", classical, gru, &env, &seeds, &mut csv)?;
    out.text("e2c_episodes.csv", csv.text())?;
    Ok(rows)
}

/// E2d (Fig. 15): DWA's, PPO-GRU's and the rivals' rows at each obstacle speed, as
/// `{ "speed", "rows": [DWA, PPO-GRU, rivals…] }`.
fn fig15_success_vs_speed(
    ctx: &Ctx,
    sec: &CompareBaselines,
    out: &mut Outputs,
    dwa: &Planner,
    gru: &[Trained],
    rivals: &[(Planner, &str)],
    replays: &mut Replays,
) -> anyhow::Result<Vec<Value>> {
    let env = ctx.env(&sec.speed_env)?;
    let seeds = ctx.seeds(sec.speed_episodes);
    let rival_seeds = ctx.seeds(sec.rival_episodes.unwrap_or(sec.speed_episodes));
    let speeds = sec.speeds.values();
    let mut csv = EpisodesCsv::default();
    let mut per_speed = Vec::new();
    // DWA, PPO-GRU, then the rivals: (name, points, band) of each curve.
    let mut curves: Vec<plot::Series> = ["DWA", "PPO-GRU"]
        .into_iter()
        .map(String::from)
        .chain(rivals.iter().map(|(p, _)| p.name()))
        .map(|name| plot::Series {
            name,
            points: vec![],
            band: vec![],
        })
        .collect();
    for &v in &speeds {
        let env_v = env.with_mover_speed(v);
        csv.extra = vec![("speed", format!("{v}"))];
        let replayed = sec.replay_speeds.iter().any(|r| (r - v).abs() < 1e-4);
        let mut runs = vec![
            Run::planner(dwa, format!("e2d-dwa-{v:.2}")),
            Run::policies(gru, |s| format!("e2d-ppo-gru-seed{s}-{v:.2}")),
        ];
        let rivals_here = sec.rival_speeds.as_ref().is_none_or(|g| g.contains(v));
        if rivals_here {
            runs.extend(
                rivals
                    .iter()
                    .map(|(p, k)| Run::planner(p, format!("e2d-{k}-{v:.2}"))),
            );
        }
        let mut rows = Vec::new();
        for (k, (runs, curve)) in runs.iter().zip(&curves).enumerate() {
            let label = curve.name.as_str();
            let seeds = if k >= 2 { &rival_seeds } else { &seeds };
            let (row, records) = ctx.row(&out.dir, label, runs, &env_v, seeds, &mut csv)?;
            if replayed {
                let section = e2d_section(v);
                replays.row(
                    ctx,
                    out,
                    &section,
                    label,
                    runs,
                    &env_v,
                    &sec.speed_env,
                    &records,
                )?;
            }
            rows.push(row);
        }
        let x = v as f64;
        // By position: DWA, PPO-GRU, then the rivals where they were scored.
        for (row, curve) in rows.iter().zip(&mut curves) {
            curve.points.push((x, 100.0 * row.success_rate.mean));
            let ci = row.seed_ci95;
            curve.band.push((x, 100.0 * ci.0, 100.0 * ci.1));
        }
        per_speed.push(json!({ "speed": v, "rows": rows }));
    }
    out.text("e2d_episodes.csv", csv.text())?;
    curves.extend(paper_fig15());
    out.figure("fig15_success_vs_speed", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "E2d (Fig. 15): success against obstacle speed (bands: seed-aware 95% CI; \
                        paper: its text's numbers)"
                    .into(),
                x_label: "obstacle speed (m/s)".into(),
                y_label: "success rate (%)".into(),
                series: curves,
                y_range: Some((0.0, 100.0)),
                hlines: vec![("paper: DWA's lowest, ≈65% (after 2.0 m/s)".into(), 65.0)],
            },
        )
    })?;
    Ok(per_speed)
}

/// What the paper's text gives of Fig. 15 (its curves are not tabulated): both planners
/// at 100% from 0.0 to 0.5 m/s, PPO-GRU within 80–90% at 4.0 m/s; DWA's lowest (≈65%
/// after 2.0 m/s) is a horizontal line.
fn paper_fig15() -> Vec<plot::Series> {
    vec![
        plot::Series {
            name: "paper: both 100% up to 0.5 m/s".into(),
            points: vec![(0.0, 100.0), (0.5, 100.0)],
            band: vec![],
        },
        plot::Series {
            name: "paper: PPO-GRU 80-90% at 4.0 m/s".into(),
            points: vec![(3.8, 85.0), (4.0, 85.0)],
            band: vec![(3.8, 80.0, 90.0), (4.0, 80.0, 90.0)],
        },
    ]
}

/// MPPI's snapshot variant when the rivals hold an MPPI that predicts the movers.
fn snapshot_of(rivals: &[(Planner, &'static str)]) -> Option<(Planner, &'static str)> {
    rivals.iter().find_map(|(p, _)| match p {
        Planner::Mppi(c) if c.movers == MoverModel::Predicted => Some((
            Planner::Mppi(MppiConfig {
                movers: MoverModel::Snapshot,
                ..*c
            }),
            "mppi-snapshot",
        )),
        _ => None,
    })
}

/// The ablation's table: MPPI with predicted movers against the snapshot, speed by speed.
fn e2d_ablation_report(per_speed: &[Value]) -> String {
    let speeds = speed_rows(per_speed);
    let pick = |rows: &[Row], name: &str| rows.iter().find(|r| r.planner == name).cloned();
    let (predicted, snapshot) = (
        Planner::Mppi(MppiConfig::default()).name(),
        Planner::Mppi(MppiConfig {
            movers: MoverModel::Snapshot,
            ..MppiConfig::default()
        })
        .name(),
    );
    let rows: Vec<Vec<String>> = speeds
        .iter()
        .filter_map(|(v, rows)| {
            let (a, b) = (pick(rows, &predicted)?, pick(rows, &snapshot)?);
            let verdict = match a.apart(&b) {
                Some(Ordering::Greater) => "predicted above",
                Some(_) => "snapshot above",
                None => "inconclusive (not apart at the seed level)",
            };
            Some(vec![
                format!("{v:.2}"),
                a.success_text(),
                b.success_text(),
                format!(
                    "{:+.1}",
                    100.0 * (a.success_rate.mean - b.success_rate.mean)
                ),
                verdict.into(),
            ])
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "### MPPI: predicted movers against the snapshot (issue 27's ablation)\n\n\
         The same MPPI file with the tracked movers predicted at constant velocity \
         (`movers: Predicted`) and held where the scan shows them now (`movers: Snapshot`), on \
         E2d's episodes.\n\n",
    );
    s.push_str(&md_table(
        &[
            "speed (m/s)",
            "predicted",
            "snapshot",
            "difference (points)",
            "seed-aware verdict",
        ],
        &rows,
    ));
    s
}

/// Each speed with its rows (DWA, PPO-GRU), read back from E2d's records: the verdicts
/// judge the numbers summary.json publishes.
fn speed_rows(per_speed: &[Value]) -> Vec<(f32, Vec<Row>)> {
    per_speed
        .iter()
        .map(|p| {
            (
                p["speed"].as_f64().unwrap_or(f64::NAN) as f32,
                serde_json::from_value(p["rows"].clone()).unwrap_or_default(),
            )
        })
        .collect()
}

fn e2a_report(e2a: &[Episode], dt: f32) -> String {
    let mut s = String::from("## E2a — U-trap (Fig. 12)\n\n");
    s.push_str(&md_table(&EPISODE_HEADER, &episode_rows(e2a, dt)));
    s.push_str(
        "Paper: APF is caught in the trap near x ≈ 6 (its attraction and the back wall's repulsion \
         cancel); PPO-GRU goes round. Each training seed of PPO-GRU drives the trap once (a policy's \
         mean action is deterministic); A* and DWA are shown for completeness.\n\n",
    );
    s.push_str(&md_figure("fig12_u_trap", "U-trap trajectories"));
    s
}

fn e2b_report(sec: &CompareBaselines, e2b_rows: &[Row]) -> String {
    let mut s = String::from("## E2b — non-convex obstacles\n\n");
    let rows: Vec<Vec<String>> = e2b_rows
        .iter()
        .map(|r| {
            vec![
                r.planner.clone(),
                r.success_text(),
                PAPER_E2B
                    .iter()
                    .find(|p| p.0 == r.planner)
                    .map_or("—".into(), |p| format!("{:.0}%", 100.0 * p.1)),
                Row::pm(&r.collisions, &r.pooled.collisions, 2),
                Row::pm(&r.path_length, &r.pooled.path_length, 1),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "planner",
            "success (ours)",
            "paper",
            "collisions / episode",
            "path (m)",
        ],
        &rows,
    ));
    s.push_str(&format!(
        "{} maps from `{}`, the same for every planner. Each holds four traps across the \
         start–target line with their mouths toward the robot, the situation that catches APF \
         in E2a; the paper does not describe its maps.\n\n",
        sec.nonconvex_episodes, sec.nonconvex_env
    ));
    s.push_str(&md_figure(
        "e2b_nonconvex_success",
        "Success on non-convex maps",
    ));
    s.push_str(&md_figure(
        "e2b_example_map",
        "The first map, PPO-GRU's path",
    ));
    s
}

fn e2c_report(sec: &CompareBaselines, e2c: &[Episode], rows: &[Row], dt: f32) -> String {
    let mut s = String::from("## E2c — the 50 × 50 m scene (Fig. 13)\n\n");
    s.push_str(&format!(
        "The verdicts are judged over {} scenes of the figure's generator (seeds {}–{}), each \
         planner on the same ones:\n\n",
        sec.map_episodes,
        sec.map_seed,
        sec.map_seed + sec.map_episodes.max(1) - 1
    ));
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let (mean, lo, hi) = collision_share(r);
            vec![
                r.planner.clone(),
                r.success_text(),
                format!("{:.0}% [{:.0}–{:.0}]", 100.0 * mean, 100.0 * lo, 100.0 * hi),
                Row::pm(&r.path_length, &r.pooled.path_length, 1),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "planner",
            "success",
            "episodes with a collision (seed-aware 95%)",
            "path (m)",
        ],
        &body,
    ));
    s.push_str(&format!("The figure's scene, seed {}:\n\n", sec.map_seed));
    s.push_str(&md_table(&EPISODE_HEADER, &episode_rows(e2c, dt)));
    s.push_str(&format!(
        "Paper: A* collides (it plans once on the static map and cannot see the movers); DWA succeeds \
         with a Z-shaped swerve; PPO-GRU succeeds smoothly. Our seed {} is our generator's scene, not \
         the paper's.\n\n",
        sec.map_seed
    ));
    s.push_str(&md_figure(
        "fig13_map50",
        "Trajectories; movers drawn at three times of PPO-GRU's run",
    ));
    s
}

fn e2d_report(sec: &CompareBaselines, per_speed: &[Value]) -> String {
    let mut s = String::from("## E2d — success against obstacle speed (Fig. 15)\n\n");
    let speeds = speed_rows(per_speed);
    // Every planner scored at some speed, in the order first seen; a speed where the
    // rivals were not scored shows "—" for them.
    let mut names: Vec<String> = Vec::new();
    for (_, rows) in &speeds {
        for r in rows {
            if !names.contains(&r.planner) {
                names.push(r.planner.clone());
            }
        }
    }
    let mut header: Vec<String> = vec!["speed (m/s)".into()];
    header.extend(names.iter().cloned());
    let versus = names.len() > 2;
    if versus {
        header.push("PPO-GRU against the best classical planner".into());
    }
    let rows: Vec<Vec<String>> = speeds
        .iter()
        .map(|(v, rows)| {
            let mut r = vec![format!("{v:.2}")];
            r.extend(names.iter().map(|n| {
                rows.iter()
                    .find(|row| &row.planner == n)
                    .map_or("—".into(), Row::success_text)
            }));
            if versus {
                r.push(against_best(rows));
            }
            r
        })
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    s.push_str(&md_table(&header, &rows));
    if versus {
        s.push_str(
            "The last column compares PPO-GRU (row 2) with the classical planner of the highest \
             success at that speed: above or below when they are apart at the seed level \
             (the seed-aware interval of the difference excludes 0 and the pooled Wilson \
             intervals are apart), level otherwise.\n\n",
        );
    }
    s.push_str(&format!(
        "{} episodes per speed from `{}`. Paper: both 100% up to 0.5 m/s; DWA drops after 0.8 m/s to \
         about 65%; PPO-GRU keeps 80–90% at 4.0 m/s.\n\n",
        sec.speed_episodes, sec.speed_env
    ));
    if sec.rival_speeds.is_some() || sec.rival_episodes.is_some() {
        s.push_str(&format!(
            "The rivals are scored at {} with the first {} of those episodes (their step costs \
             up to 10 ms).\n\n",
            sec.rival_speeds
                .as_ref()
                .map_or("every speed".into(), |g| format!(
                    "{}–{} m/s every {} m/s",
                    g.from, g.to, g.step
                )),
            sec.rival_episodes.unwrap_or(sec.speed_episodes)
        ));
    }
    s.push_str(&md_figure(
        "fig15_success_vs_speed",
        "Success against obstacle speed",
    ));
    s
}

/// PPO-GRU (`rows[1]`) against the classical row of the highest success.
fn against_best(rows: &[Row]) -> String {
    let Some(gru) = rows.get(1) else {
        return "—".into();
    };
    let best = rows
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != 1)
        .map(|(_, r)| r)
        .max_by(|a, b| a.success_rate.mean.total_cmp(&b.success_rate.mean));
    match best.map(|b| (b, gru.apart(b))) {
        Some((b, Some(Ordering::Greater))) => format!("above {}", b.planner),
        Some((b, Some(_))) => format!("below {}", b.planner),
        Some((b, None)) => format!("not apart from {}", b.planner),
        None => "—".into(),
    }
}

/// The share of a row's episodes with a collision: the mean over runs and its
/// seed-aware interval.
fn collision_share(r: &Row) -> (f64, f64, f64) {
    let mean = r.collided.iter().map(|c| c.rate()).sum::<f64>() / r.collided.len().max(1) as f64;
    let (lo, hi) = seed_interval(&r.collided);
    (mean, lo, hi)
}

/// Whether APF's episode ended inside the U: within the bounding box of a static
/// obstacle of the scene (the U is E2a's only one).
fn ends_in_trap(e: &Episode) -> bool {
    let Some(end) = e.steps.last().map(|s| s.pose.position()) else {
        return false;
    };
    e.scenario
        .static_obstacles
        .iter()
        .flat_map(|o| o.parts().unwrap_or_default())
        .flat_map(|part| match part {
            Part::Disc { center, radius } => {
                vec![
                    center - glam::Vec2::splat(radius),
                    center + glam::Vec2::splat(radius),
                ]
            }
            Part::Convex(c) => c.vertices().to_vec(),
        })
        .fold(None::<(glam::Vec2, glam::Vec2)>, |b, v| {
            Some(b.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
        })
        .is_some_and(|(lo, hi)| end.cmpge(lo).all() && end.cmple(hi).all())
}

/// The paper's claims of E2a–E2d. `e2a` is APF, PPO-GRU (one per training seed), A*,
/// DWA; `e2c` the rows over E2c's scenes (A*, DWA and PPO-GRU found by name); each
/// speed's rows are DWA then PPO-GRU.
fn verdicts(e2a: &[Episode], e2b: &[Row], e2c: &[Row], speeds: &[(f32, Vec<Row>)]) -> Vec<Verdict> {
    let outcome = |e: &Episode| {
        let c = e.record.collisions;
        let verb = if e.record.success {
            "succeeds"
        } else {
            "fails"
        };
        format!("{verb}, {c} collision{}", if c == 1 { "" } else { "s" })
    };
    let apf_end = e2a[0].steps.last().map(|s| s.pose.position());
    let apf_caught = !e2a[0].record.success && ends_in_trap(&e2a[0]);
    let gru_a: Vec<&Episode> = e2a
        .iter()
        .filter(|e| e.planner.starts_with("PPO-GRU"))
        .collect();
    let find = |name: &str| e2b.iter().find(|r| r.planner == name);
    let rate = |r: Option<&Row>| r.map_or(f64::NAN, |r| r.success_rate.mean);
    let (apf_b, gru_b) = (rate(find("APF")), rate(find("PPO-GRU")));
    let gru_beats_apf = matches!(
        (find("PPO-GRU"), find("APF")),
        (Some(g), Some(a)) if g.clearly_above(a)
    );
    let slow: Vec<&(f32, Vec<Row>)> = speeds.iter().filter(|(v, _)| *v <= 0.5 + 1e-4).collect();
    let slow_min = slow
        .iter()
        .flat_map(|(_, rows)| rows.iter().take(2).map(|r| r.success_rate.mean))
        .fold(f64::INFINITY, f64::min);
    let fastest = speeds.last();
    let at_top = |i: usize| fastest.map_or(f64::NAN, |(_, rows)| rows[i].success_rate.mean);
    let gru_beats_dwa = fastest.is_some_and(|(_, rows)| rows[1].clearly_above(&rows[0]));
    // DWA's best row up to 0.5 m/s, against its row at the top speed.
    let dwa_best_slow = slow
        .iter()
        .map(|(_, rows)| &rows[0])
        .max_by(|a, b| a.success_rate.mean.total_cmp(&b.success_rate.mean));
    let dwa_slow = dwa_best_slow.map_or(f64::NAN, |r| r.success_rate.mean);
    let dwa_falls = match (dwa_best_slow, fastest) {
        (Some(best), Some((_, rows))) => {
            rows[0].success_rate.mean <= best.success_rate.mean - E2D_DROP
                && rows[0].compare(best, None) == Comparison::Below
        }
        _ => false,
    };
    let top = fastest.map_or(f32::NAN, |(v, _)| *v);
    let scenes = e2c.first().map_or(0, |r| r.episodes_per_seed) as u64;
    let enough = scenes >= E2C_MIN_SCENES;
    // "Most scenes" beyond chance: the seed-aware interval's lower end above one half.
    let most = |lo: f64| enough && lo > 0.5;
    let e2c_text = |r: Option<&Row>, what: &str, (mean, lo, hi): (f64, f64, f64)| {
        r.map_or("not scored".into(), |_| {
            format!(
                "{what} in {:.0}% of {scenes} scenes [{:.0}–{:.0}]{}",
                100.0 * mean,
                100.0 * lo,
                100.0 * hi,
                if enough {
                    ""
                } else {
                    " (too few scenes to judge)"
                }
            )
        })
    };
    let success = |r: &Row| (r.success_rate.mean, r.seed_ci95.0, r.seed_ci95.1);
    let named = |name: &str| e2c.iter().find(|r| r.planner == name);
    let (astar_c, dwa_c, gru_c) = (named("A*"), named("DWA"), named("PPO-GRU"));
    let astar_collides = astar_c.map_or((f64::NAN, 0.0, 0.0), collision_share);
    let dwa_s = dwa_c.map_or((f64::NAN, 0.0, 0.0), success);
    let gru_s = gru_c.map_or((f64::NAN, 0.0, 0.0), success);
    vec![
        Verdict::new(
            "E2a",
            "APF is caught in the U-trap: it fails and its episode ends inside the U's \
             bounding box (our U: mouth at x = 4.5, back wall at x = 9.0–9.5)",
            "stuck near x ≈ 6",
            format!(
                "{}, ends at {}",
                outcome(&e2a[0]),
                apf_end.map_or("—".into(), |p| format!("({:.1}, {:.1})", p.x, p.y))
            ),
            apf_caught,
        ),
        Verdict::new(
            "E2a",
            "PPO-GRU gets round the U-trap (more than half of its training seeds; one \
             deterministic episode each)",
            "succeeds",
            gru_a
                .iter()
                .map(|e| format!("{}: {}", e.planner, outcome(e)))
                .collect::<Vec<_>>()
                .join("; "),
            2 * gru_a.iter().filter(|e| e.record.success).count() > gru_a.len(),
        ),
        Verdict::new(
            "E2b",
            "PPO-GRU succeeds more often than APF among non-convex obstacles (apart at the \
             seed level)",
            "96% vs 42%",
            format!("{:.1}% vs {:.1}%", 100.0 * gru_b, 100.0 * apf_b),
            gru_beats_apf,
        ),
        Verdict::new(
            "E2c",
            "A* collides with a mover: in most of E2c's scenes (seed-aware 95% interval of the \
             share with a collision above 50%, at least 20 scenes)",
            "collides",
            e2c_text(astar_c, "collides", astar_collides),
            most(astar_collides.1),
        ),
        Verdict::new(
            "E2c",
            "DWA reaches every target: in most of E2c's scenes (seed-aware 95% interval of \
             success above 50%, at least 20 scenes)",
            "succeeds (Z-shaped swerve)",
            e2c_text(dwa_c, "succeeds", dwa_s),
            most(dwa_s.1),
        ),
        Verdict::new(
            "E2c",
            "PPO-GRU reaches every target: in most of E2c's scenes (seed-aware 95% interval \
             of success above 50%, at least 20 scenes)",
            "succeeds smoothly",
            e2c_text(gru_c, "succeeds", gru_s),
            most(gru_s.1),
        ),
        Verdict::new(
            "E2d",
            "both succeed always at obstacle speeds up to 0.5 m/s (every rate of DWA and \
             PPO-GRU there at least 95%)",
            "100%",
            if slow.is_empty() {
                "no speed ≤ 0.5 m/s in this grid".into()
            } else {
                format!("lowest {:.1}%", 100.0 * slow_min)
            },
            !slow.is_empty() && slow_min >= 0.95,
        ),
        Verdict::new(
            "E2d",
            "DWA's success falls as obstacles speed up (at the top speed at least 20 points \
             below its best up to 0.5 m/s, and apart from it at the seed level)",
            "100% → ≈65% beyond 0.8 m/s",
            format!(
                "{:.1}% → {:.1}% at {top} m/s",
                100.0 * dwa_slow,
                100.0 * at_top(0)
            ),
            dwa_falls,
        ),
        Verdict::new(
            "E2d",
            "PPO-GRU beats DWA at the highest speed (apart at the seed level)",
            "80–90% vs ≈65% at 4.0 m/s",
            format!(
                "{:.1}% vs {:.1}% at {top} m/s",
                100.0 * at_top(1),
                100.0 * at_top(0)
            ),
            gru_beats_dwa,
        ),
    ]
}

/// How far DWA must fall (success, 0–1) for "falls as obstacles speed up".
const E2D_DROP: f64 = 0.2;

#[cfg(test)]
mod tests {
    use omninav_env::{Env, OmniWheel, OmniWheelConfig, ScenarioSource};

    fn env(name: &str) -> OmniWheelConfig {
        OmniWheelConfig::load(&crate::options::configs_dir().join(format!("env/{name}.ron")))
            .unwrap()
    }

    #[test]
    fn the_speed_override_reaches_every_mover() {
        for v in [0.0, 2.5] {
            let mut e = OmniWheel::new(env("speed-sweep").with_mover_speed(v)).unwrap();
            for seed in 0..5 {
                e.reset(Some(seed)).unwrap();
                let movers = &e.scenario().moving_obstacles;
                assert_eq!(movers.len(), 6);
                assert!(movers.iter().all(|m| m.speed == v));
            }
        }
    }

    #[test]
    fn the_speed_sweep_puts_movers_near_the_route() {
        let mut e = OmniWheel::new(env("speed-sweep")).unwrap();
        e.reset(Some(3)).unwrap();
        let s = e.scenario();
        let (a, b) = (s.start.position(), s.targets[0]);
        for m in &s.moving_obstacles {
            let c = (m.start + m.end) / 2.0;
            let t = ((c - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            let off = (a + (b - a) * t - c).length();
            assert!(off <= 3.0 + 1e-3, "segment centre {off} m from the route");
        }
    }

    #[test]
    fn nonconvex_maps_hold_traps_and_no_movers() {
        let mut e = OmniWheel::new(env("nonconvex")).unwrap();
        for seed in 0..5 {
            e.reset(Some(seed)).unwrap();
            let s = e.scenario();
            assert_eq!(s.static_obstacles.len(), 4);
            assert!(s.moving_obstacles.is_empty());
            assert!(
                s.static_obstacles
                    .iter()
                    .all(|o| o.parts().unwrap().len() >= 2)
            );
        }
    }

    #[test]
    fn the_crossing_disc_meets_the_straight_line_route() {
        let e = OmniWheel::new(env("crossing")).unwrap();
        let ScenarioSource::Fixed(s) = &e.config().scenario else {
            panic!("crossing is a fixed scene")
        };
        let m = &s.moving_obstacles[0];
        // A robot driving straight at 3.26 m/s is at x = 10 after about 3.1 s.
        let (p, _) = m.state_at(10.0 / 3.26);
        assert!(
            p.y.abs() < m.radius + 1.0,
            "disc at {p} when the robot arrives"
        );
    }

    #[test]
    fn apf_is_caught_inside_the_u_and_a_planner_that_gets_round_is_not() {
        use crate::episodes::Episode;
        use crate::planner::Planner;
        let u = env("u-trap");
        let record = |p: Planner| Episode::record(&p, &u, 0, Default::default()).unwrap();
        let apf = record(Planner::Apf(Default::default()));
        assert!(!apf.record.success && super::ends_in_trap(&apf));
        let astar = record(Planner::AStar(Default::default()));
        assert!(astar.record.success && !super::ends_in_trap(&astar));
    }
}
