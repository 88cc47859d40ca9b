//! `cargo xtask dynamic-test`: PPO-GRU among moving obstacles (§4.4). E3: Table 7,
//! the velocity and heading-error curves of one episode (Fig. 17–18) and its
//! snapshots (Fig. 16).

use crate::ctx::Ctx;
use crate::episodes::{Episode, EpisodesCsv, Run, map_of};
use crate::markdown::{md_figure, md_table};
use crate::planner::Trained;
use crate::policies::Agent;
use crate::replays::Replays;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::stats::{FailureKinds, Row};
use omninav_env::OmniWheelConfig;
use omninav_env::harness::{EpisodeRecord, TrajectoryStep};
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::json;

pub const NAME: &str = "dynamic-test";

/// E3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicTest {
    pub env: String,
    pub episodes: u64,
}

/// The section replays of Table 7's episodes are filed under.
const TABLE7: &str = "Table 7";

/// Table 7: success rate, mean linear speed (m/s) and its share of v_max.
const PAPER_TABLE7: (f64, f64, f64) = (0.96, 2.75, 0.845);

/// Share of an episode's steps whose heading error lies in `[lo, hi]` rad.
pub fn share_in(e: &Episode, lo: f32, hi: f32) -> f64 {
    let n = e.steps.len().max(1) as f64;
    e.steps
        .iter()
        .filter(|s| (lo..=hi).contains(&s.heading_error.abs()))
        .count() as f64
        / n
}

pub fn run(ctx: &Ctx, sec: &DynamicTest) -> anyhow::Result<()> {
    let gru = ctx.policies(Agent::PpoGru)?;
    let used: Vec<&Trained> = gru.iter().collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, sec, &used)? else {
        return Ok(());
    };
    let env = ctx.env(&sec.env)?;
    let v_max = env.robot.limits.linear as f64;
    let mut replays = Replays::default();
    let (row, runs, classical) = table7(ctx, sec, &mut out, &gru, &env, &mut replays)?;
    let (shown, e) = shown_episode(ctx, &gru, &runs, &env)?;
    fig17_velocity(&mut out, &e, shown, &env)?;
    fig18_heading_error(&mut out, &e, shown, &env)?;
    fig16_snapshots(&mut out, &e, shown, &env)?;

    let share = row.mean_linear_speed.mean / v_max;
    let in_band = share_in(&e, 0.3, 0.8);
    let verdicts = verdicts(&row, share, in_band);
    let elapsed = out.elapsed_s();
    let mut s =
        crate::report::report_header(ctx, NAME, "PPO-GRU among moving obstacles (E3)", elapsed);
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&table7_report(sec, &row, share, shown, in_band));
    s.push_str(&classical_report(&row, &classical));
    s.push_str(&replays.markdown(TABLE7));
    let results = json!({
        "verdicts": verdicts,
        "e3": {
            "episodes": sec.episodes,
            "row": row,
            "classical": classical,
            "replays": replays.json(),
            "share_of_v_max": share,
            "v_max": v_max,
            "shown_episode": e.json(),
            "heading_error_share_0_3_to_0_8": in_band,
            "paper": { "success_rate": PAPER_TABLE7.0, "mean_linear_speed": PAPER_TABLE7.1, "share_of_v_max": PAPER_TABLE7.2 },
        }
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// Table 7: PPO-GRU's row on `env`, with the records of each training seed; then the
/// rows of DWA and the profile's rivals on the same episodes.
fn table7(
    ctx: &Ctx,
    sec: &DynamicTest,
    out: &mut Outputs,
    gru: &[Trained],
    env: &OmniWheelConfig,
    replays: &mut Replays,
) -> anyhow::Result<(Row, Vec<Vec<EpisodeRecord>>, Vec<Row>)> {
    let seeds = ctx.seeds(sec.episodes);
    let mut csv = EpisodesCsv::default();
    let policy_runs = Run::policies(gru, |s| format!("e3-ppo-gru-seed{s}"));
    let (row, runs) = ctx.row(&out.dir, "PPO-GRU", &policy_runs, env, &seeds, &mut csv)?;
    replays.row(
        ctx,
        out,
        TABLE7,
        "PPO-GRU",
        &policy_runs,
        env,
        &sec.env,
        &runs,
    )?;
    let mut classical = Vec::new();
    let planners = std::iter::once((ctx.dwa()?, "dwa")).chain(ctx.rivals()?);
    for (p, slug) in planners {
        let runs = Run::planner(&p, format!("e3-{slug}"));
        let (r, _) = ctx.row(&out.dir, &p.name(), &runs, env, &seeds, &mut csv)?;
        classical.push(r);
    }
    out.text("e3_episodes.csv", csv.text())?;
    Ok((row, runs, classical))
}

/// Table 7's episodes driven by the classical planners (not in the paper, which scores
/// only PPO-GRU here): each against PPO-GRU, apart when the pooled 95% intervals are.
fn classical_report(gru: &Row, classical: &[Row]) -> String {
    if classical.is_empty() {
        return String::new();
    }
    let mut rows = vec![vec![
        gru.planner.clone(),
        gru.success_text(),
        Row::pm(&gru.mean_linear_speed, &gru.pooled.mean_linear_speed, 2),
        Row::pm(&gru.collisions, &gru.pooled.collisions, 2),
        "—".into(),
    ]];
    rows.extend(classical.iter().map(|r| {
        let versus = match gru.apart(r) {
            Some(std::cmp::Ordering::Greater) => "PPO-GRU above",
            Some(_) => "PPO-GRU below",
            None => "inconclusive (not apart at the seed level)",
        };
        vec![
            r.planner.clone(),
            r.success_text(),
            Row::pm(&r.mean_linear_speed, &r.pooled.mean_linear_speed, 2),
            Row::pm(&r.collisions, &r.pooled.collisions, 2),
            versus.into(),
        ]
    }));
    let mut s = String::from(
        "### The same episodes, the classical planners\n\nNot in the paper: DWA and the \
         profile's rivals (issue 27) on Table 7's seeded episodes, one run each.\n\n",
    );
    s.push_str(&md_table(
        &[
            "planner",
            "success",
            "mean linear speed (m/s)",
            "collisions / episode",
            "against PPO-GRU",
        ],
        &rows,
    ));
    s
}

/// The episode of the figures, and its seed: the first success of training seed 0, as
/// the paper shows a successful run; the first episode if there is none.
fn shown_episode(
    ctx: &Ctx,
    gru: &[Trained],
    runs: &[Vec<EpisodeRecord>],
    env: &OmniWheelConfig,
) -> anyhow::Result<(u64, Episode)> {
    let shown = runs[0]
        .iter()
        .find(|r| r.success)
        .unwrap_or(&runs[0][0])
        .seed;
    Ok((shown, ctx.trajectory(&gru[0].planner(), env, shown)?))
}

/// `f` of each step of `e` against time.
fn series(e: &Episode, dt: f32, name: &str, f: &dyn Fn(&TrajectoryStep) -> f32) -> plot::Series {
    plot::Series {
        name: name.into(),
        points: e
            .steps
            .iter()
            .map(|s| ((s.step as f32 * dt) as f64, f(s) as f64))
            .collect(),
        band: vec![],
    }
}

/// Fig. 17: the episode's body velocity.
fn fig17_velocity(
    out: &mut Outputs,
    e: &Episode,
    shown: u64,
    env: &OmniWheelConfig,
) -> anyhow::Result<()> {
    let dt = env.episode.dt;
    let vel = plot::LineChart {
        title: format!("E3 (Fig. 17): body velocity, episode seed {shown}"),
        x_label: "time (s)".into(),
        y_label: "m/s, rad/s".into(),
        series: vec![
            series(e, dt, "v_x", &|s| s.velocity.vx),
            series(e, dt, "v_y", &|s| s.velocity.vy),
            series(e, dt, "omega", &|s| s.velocity.omega),
            series(e, dt, "|v|", &|s| s.velocity.linear().length()),
        ],
        y_range: None,
        hlines: vec![("v_max".into(), env.robot.limits.linear as f64)],
    };
    out.figure("fig17_velocity", |stem| plot::line_chart(stem, &vel))
}

/// Fig. 18: the episode's heading error.
fn fig18_heading_error(
    out: &mut Outputs,
    e: &Episode,
    shown: u64,
    env: &OmniWheelConfig,
) -> anyhow::Result<()> {
    let heading = plot::LineChart {
        title: format!("E3 (Fig. 18): heading error, episode seed {shown}"),
        x_label: "time (s)".into(),
        y_label: "|bearing of the current target| (rad)".into(),
        series: vec![series(e, env.episode.dt, "heading error", &|s| {
            s.heading_error.abs()
        })],
        y_range: None,
        hlines: vec![("0.3 rad".into(), 0.3), ("0.8 rad".into(), 0.8)],
    };
    out.figure("fig18_heading_error", |stem| {
        plot::line_chart(stem, &heading)
    })
}

/// Fig. 16: the episode's path, the movers at four times.
fn fig16_snapshots(
    out: &mut Outputs,
    e: &Episode,
    shown: u64,
    env: &OmniWheelConfig,
) -> anyhow::Result<()> {
    let dt = env.episode.dt;
    let n = e.steps.len();
    let snaps: Vec<(&Episode, usize)> = (1..=4)
        .map(|k| k * n / 5)
        .filter(|&i| i < n)
        .map(|i| (e, i))
        .collect();
    let map = map_of(
        &format!("E3 (Fig. 16): PPO-GRU among moving obstacles, episode seed {shown}"),
        &e.scenario,
        vec![plot::PathDraw {
            name: "PPO-GRU".into(),
            points: e.path(),
            marks: e.marks(dt, 5.0),
        }],
        &snaps,
        dt,
    );
    out.figure("fig16_snapshots", |stem| plot::map_chart(stem, &map))
}

/// The paper's claims of E3: `share` is the mean linear speed over v_max, `in_band` the
/// shown episode's share of steps with a heading error in 0.3–0.8 rad.
fn verdicts(row: &Row, share: f64, in_band: f64) -> Vec<Verdict> {
    let ci = row.seed_ci95;
    vec![
        Verdict::new(
            "E3",
            "PPO-GRU's success rate is the paper's (96% inside our seed-aware 95% interval)",
            "96.0%",
            format!(
                "{:.1}% [{:.1}–{:.1}]",
                100.0 * row.success_rate.mean,
                100.0 * ci.0,
                100.0 * ci.1
            ),
            (ci.0..=ci.1).contains(&PAPER_TABLE7.0),
        ),
        Verdict::new(
            "E3",
            "it drives near full speed (mean linear speed within 5 points of 84.5% of v_max)",
            "2.75 m/s, 84.5%",
            format!(
                "{:.2} m/s, {:.1}%",
                row.mean_linear_speed.mean,
                100.0 * share
            ),
            (share - PAPER_TABLE7.2).abs() <= 0.05,
        ),
        Verdict::new(
            "E3",
            "the heading error lies mostly in 0.3–0.8 rad",
            "mostly",
            format!("{:.1}% of the shown episode's steps", 100.0 * in_band),
            in_band > 0.5,
        ),
    ]
}

/// The report's Table 7 section, with the failures and the three figures.
fn table7_report(sec: &DynamicTest, row: &Row, share: f64, shown: u64, in_band: f64) -> String {
    let mut s = String::from("## Table 7\n\n");
    s.push_str(&md_table(
        &["", "ours", "paper"],
        &[
            vec![
                "success rate".into(),
                row.success_text(),
                format!("{:.1}%", 100.0 * PAPER_TABLE7.0),
            ],
            vec![
                "mean linear speed (m/s)".into(),
                Row::pm(&row.mean_linear_speed, &row.pooled.mean_linear_speed, 2),
                format!("{:.2}", PAPER_TABLE7.1),
            ],
            vec![
                "share of v_max".into(),
                format!("{:.1}%", 100.0 * share),
                format!("{:.1}%", 100.0 * PAPER_TABLE7.2),
            ],
            vec![
                "collisions / episode".into(),
                Row::pm(&row.collisions, &row.pooled.collisions, 2),
                "—".into(),
            ],
            vec![
                format!("heading error in 0.3–0.8 rad (episode {shown}, share of steps)"),
                format!("{:.1}%", 100.0 * in_band),
                "\"mostly\"".into(),
            ],
        ],
    ));
    s.push_str(&format!(
        "{} episodes of `{}` per training seed. Mean linear speed is the per-step mean of ‖(v_x, v_y)‖, \
         averaged over episodes.\n\n",
        sec.episodes, sec.env
    ));
    s.push_str(
        "The paper gives two speeds for this test: Table 7 and §4.4's statistics say 2.75 m/s, \
         84.5% of its 3.26 m/s maximum (2.75 / 3.26 = 84.4%, consistent); the text on Fig. 17 \
         and the conclusions say 2.57 m/s, the conclusions with the same 84.5% (2.57 / 3.26 \
         = 78.8%, not consistent). We compare with Table 7's 2.75 m/s and 84.5%; 2.57 m/s may \
         be the one episode of Fig. 17.\n\n",
    );
    s.push_str("How the failed episodes failed (pooled over training seeds):\n\n");
    s.push_str(&FailureKinds::table(std::slice::from_ref(row)));
    s.push_str(&md_figure(
        "fig16_snapshots",
        "The episode, movers at four times",
    ));
    s.push_str(&md_figure(
        "fig17_velocity",
        "Body velocity during the episode",
    ));
    s.push_str(&md_figure(
        "fig18_heading_error",
        "Heading error during the episode",
    ));
    s
}
