//! `cargo xtask ablation`: PPO against PPO-GRU (§4.2). E1a training curves (Fig. 10),
//! E1b the crossing-obstacle trajectories (Fig. 11), E1c Table 6.

use crate::ctx::Ctx;
use crate::curves::{CurvePoint, plateau, training_curve, training_seconds};
use crate::episodes::{Episode, EpisodesCsv, Run, map_of};
use crate::markdown::{md_figure, md_table};
use crate::planner::Planner;
use crate::planner::Trained;
use crate::policies::Agent;
use crate::replays::Replays;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::stats::{Count, FailureKinds, Row, Spread, difference_interval, success_bars};
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

pub const NAME: &str = "ablation";

/// E1a–E1c.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ablation {
    /// E1c's evaluation environment (Table 6).
    pub table_env: String,
    pub table_episodes: u64,
    /// E1b's crossing-obstacle scene.
    pub crossing_env: String,
}

/// The section replays of Table 6's episodes are filed under.
const TABLE6: &str = "Table 6";

/// Table 6 of the paper: (mean reward, success rate, mean collisions).
const PAPER_TABLE6: [(&str, f64, f64, f64); 2] =
    [("PPO", 1520.4, 0.68, 1.85), ("PPO-GRU", 2510.6, 0.96, 0.32)];
/// Fig. 10's plateaus of the mean episode reward.
const PAPER_PLATEAU: [(&str, f64); 2] = [("PPO", 1500.0), ("PPO-GRU", 2500.0)];

pub fn run(ctx: &Ctx, sec: &Ablation) -> anyhow::Result<()> {
    let ppo = ctx.policies(Agent::Ppo)?;
    let gru = ctx.policies(Agent::PpoGru)?;
    let all: Vec<&Trained> = ppo.iter().chain(&gru).collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, sec, &all)? else {
        return Ok(());
    };
    let groups: [(Agent, &[Trained]); 2] = [(Agent::Ppo, &ppo), (Agent::PpoGru, &gru)];

    let e1a = e1a_training_curves(&mut out, groups)?;
    fig10_reward_curves(&mut out, &e1a)?;
    e1a_success_curves(&mut out, &e1a)?;
    let (episodes, dt) = fig11_crossing_trajectories(ctx, sec, &mut out, [&ppo[0], &gru[0]])?;
    let mut replays = Replays::default();
    let rows = table6(ctx, sec, &mut out, groups, &mut replays)?;

    let verdicts = verdicts(&rows, &e1a.plateaus, &episodes);
    let elapsed = out.elapsed_s();
    let mut report =
        crate::report::report_header(ctx, NAME, "Ablation: PPO vs PPO-GRU (E1a–E1c)", elapsed);
    report.push_str(&md_verdicts(&verdicts));
    report.push_str(&table6_report(&rows));
    report.push_str(&replays.markdown(TABLE6));
    report.push_str(&e1a_report(&e1a));
    report.push_str(&e1b_report(&episodes, dt));
    let e1b: Vec<_> = episodes.iter().map(Episode::json).collect();
    let (plateaus, final_success, train_minutes) =
        (&e1a.plateaus, &e1a.final_success, &e1a.train_minutes);
    let results = json!({
        "verdicts": verdicts,
        "e1a": { "plateau_mean_reward": plateaus, "final_training_success": final_success,
                 "training_minutes": train_minutes,
                 "paper_plateau": PAPER_PLATEAU.iter().map(|(n, v)| json!({"policy": n, "reward": v})).collect::<Vec<_>>() },
        "e1b": e1b,
        "e1c": { "episodes": sec.table_episodes, "rows": rows, "replays": replays.json(),
                 "paper": PAPER_TABLE6.iter().map(|(n, r, s, c)| json!({"policy": n, "reward": r, "success_rate": s, "collisions": c})).collect::<Vec<_>>() },
    });
    out.finish(ctx, NAME, inputs, results, &report)
}

/// E1a: every policy's training log and, per policy, the spread over training seeds of
/// its reward plateau, final training success and training time.
struct TrainingCurves {
    /// The logs, PPO's seeds first.
    logs: Vec<(Agent, u64, Vec<CurvePoint>)>,
    plateaus: Map<String, Value>,
    final_success: Map<String, Value>,
    train_minutes: Map<String, Value>,
}

/// E1a: reads the training logs and writes them as one CSV.
fn e1a_training_curves(
    out: &mut Outputs,
    groups: [(Agent, &[Trained]); 2],
) -> anyhow::Result<TrainingCurves> {
    let mut csv =
        String::from("policy,train_seed,update,steps,episodes,mean_return,success_rate\n");
    let mut logs = Vec::new();
    let mut plateaus = Map::new();
    let mut final_success = Map::new();
    let mut train_minutes = Map::new();
    for (agent, trained) in groups {
        let mut tails = Vec::new();
        let mut finals = Vec::new();
        let mut minutes = Vec::new();
        for t in trained {
            let curve = training_curve(&t.dir)?;
            for c in &curve {
                csv.push_str(&format!(
                    "{},{},{},{},{},{:.3},{:.4}\n",
                    agent.label(),
                    t.train_seed,
                    c.update,
                    c.steps,
                    c.episodes,
                    c.mean_return,
                    c.success_rate
                ));
            }
            tails.push(plateau(&curve));
            minutes.push(training_seconds(&curve) / 60.0);
            finals.push(curve.last().map_or(f64::NAN, |c| c.success_rate));
            logs.push((agent, t.train_seed, curve));
        }
        plateaus.insert(agent.label().into(), json!(Spread::of(&tails)));
        final_success.insert(agent.label().into(), json!(Spread::of(&finals)));
        train_minutes.insert(agent.label().into(), json!(Spread::of(&minutes)));
    }
    out.text("e1a_training_curves.csv", &csv)?;
    Ok(TrainingCurves {
        logs,
        plateaus,
        final_success,
        train_minutes,
    })
}

/// One line per training log: `point` of each logged update.
fn curve_series(
    e1a: &TrainingCurves,
    point: impl Fn(&CurvePoint) -> (f64, f64),
) -> Vec<plot::Series> {
    e1a.logs
        .iter()
        .map(|(agent, seed, curve)| plot::Series {
            name: format!("{} seed {}", agent.label(), seed),
            points: curve.iter().map(&point).collect(),
            band: vec![],
        })
        .collect()
}

/// Fig. 10: the mean training reward against episodes, the paper's plateaus marked.
fn fig10_reward_curves(out: &mut Outputs, e1a: &TrainingCurves) -> anyhow::Result<()> {
    let reward_series = curve_series(e1a, |c| (c.episodes as f64, c.mean_return));
    out.figure("fig10_reward_curves", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "E1a (Fig. 10): mean episode reward during training".into(),
                x_label: "training episodes".into(),
                y_label: "mean reward of the last 50 episodes".into(),
                series: reward_series,
                y_range: None,
                hlines: PAPER_PLATEAU
                    .iter()
                    .map(|(n, v)| (format!("paper {n} plateau"), *v))
                    .collect(),
            },
        )
    })
}

/// E1a: the training success rate against steps.
fn e1a_success_curves(out: &mut Outputs, e1a: &TrainingCurves) -> anyhow::Result<()> {
    let success_series = curve_series(e1a, |c| (c.steps as f64, 100.0 * c.success_rate));
    out.figure("e1a_success_curves", |stem| {
        plot::line_chart(
            stem,
            &plot::LineChart {
                title: "E1a: training success rate".into(),
                x_label: "environment steps".into(),
                y_label: "success of the last 50 episodes (%)".into(),
                series: success_series,
                y_range: Some((0.0, 100.0)),
                hlines: vec![],
            },
        )
    })
}

/// E1b (Fig. 11): training seed 0 of PPO and of PPO-GRU past one crossing obstacle.
/// Also returns the environment's time step.
fn fig11_crossing_trajectories(
    ctx: &Ctx,
    sec: &Ablation,
    out: &mut Outputs,
    seed0: [&Trained; 2],
) -> anyhow::Result<(Vec<Episode>, f32)> {
    let crossing_env = ctx.env(&sec.crossing_env)?;
    let seed = ctx.settings.first_seed;
    let episodes: Vec<Episode> = seed0
        .iter()
        .map(|t| ctx.trajectory(&t.planner(), &crossing_env, seed))
        .collect::<anyhow::Result<_>>()?;
    let dt = crossing_env.episode.dt;
    let snaps: Vec<(&Episode, usize)> = {
        let e = &episodes[1];
        let n = e.steps.len();
        [n / 6, n / 3, n / 2]
            .into_iter()
            .filter(|&i| i < n)
            .map(|i| (e, i))
            .collect()
    };
    let map = map_of(
        "E1b (Fig. 11): one obstacle crossing the start-target line at 2 m/s",
        &episodes[0].scenario,
        episodes
            .iter()
            .map(|e| plot::PathDraw {
                name: e.planner.clone(),
                points: e.path(),
                marks: e.marks(dt, 2.0),
            })
            .collect(),
        &snaps,
        dt,
    );
    out.figure("fig11_crossing_trajectories", |stem| {
        plot::map_chart(stem, &map)
    })?;
    Ok((episodes, dt))
}

/// E1c (Table 6): the rows of PPO, PPO-GRU and the go-to-goal reference, their episodes
/// and success bars.
fn table6(
    ctx: &Ctx,
    sec: &Ablation,
    out: &mut Outputs,
    groups: [(Agent, &[Trained]); 2],
    replays: &mut Replays,
) -> anyhow::Result<Vec<Row>> {
    let env = ctx.env(&sec.table_env)?;
    let seeds = ctx.seeds(sec.table_episodes);
    let mut rows = Vec::new();
    let mut csv = EpisodesCsv::default();
    let mut batches: Vec<(String, Vec<Run>)> = groups
        .iter()
        .map(|(agent, trained)| {
            let runs = Run::policies(trained, |s| format!("e1c-{}-seed{s}", agent.slug()));
            (agent.label().to_string(), runs)
        })
        .collect();
    let reference = Planner::GoToGoal;
    batches.push((
        "go-to-goal (reference)".into(),
        Run::planner(&reference, "e1c-go-to-goal".into()),
    ));
    for (label, runs) in &batches {
        let (row, records) = ctx.row(&out.dir, label, runs, &env, &seeds, &mut csv)?;
        replays.row(
            ctx,
            out,
            TABLE6,
            label,
            runs,
            &env,
            &sec.table_env,
            &records,
        )?;
        rows.push(row);
    }
    out.text("e1c_episodes.csv", csv.text())?;
    let bars = success_bars(&rows, |name| {
        PAPER_TABLE6.iter().find(|p| p.0 == name).map(|p| p.2)
    });
    out.figure("table6_success", |stem| {
        plot::bar_chart(
            stem,
            &plot::BarChart {
                title: "E1c (Table 6): success rate, ours (bars, pooled 95% CI) and the paper's (markers)".into(),
                y_label: "success rate (%)".into(),
                bars,
                y_range: Some((0.0, 100.0)),
            },
        )
    })?;
    Ok(rows)
}

/// The paper's claims of E1a–E1c against `rows` (PPO, PPO-GRU, the reference).
/// Whether runs `a` have fewer episodes with a collision than runs `b` beyond chance:
/// the seed-aware 95% interval of the difference of the shares lies below 0. A
/// difference of a few episodes in hundreds is no claim. With the interval.
fn collides_less(a: &[Count], b: &[Count]) -> (bool, (f64, f64)) {
    let (lo, hi) = difference_interval(a, b);
    (hi < 0.0, (lo, hi))
}

fn pooled_share(runs: &[Count]) -> f64 {
    let (h, n) = runs
        .iter()
        .fold((0, 0), |(h, n), c| (h + c.hits, n + c.episodes));
    h as f64 / n.max(1) as f64
}

fn verdicts(rows: &[Row], plateaus: &Map<String, Value>, e1b: &[Episode]) -> Vec<Verdict> {
    let plateau = |k: &str| {
        plateaus
            .get(k)
            .and_then(|v| serde_json::from_value::<Spread>(v.clone()).ok())
            .map_or((f64::NAN, f64::NAN), |s| (s.mean, s.std))
    };
    let ((g, gs), (p, ps)) = (plateau("PPO-GRU"), plateau("PPO"));
    let (ppo, gru, reference) = (&rows[0], &rows[1], &rows[2]);
    let pct = |r: &Row| format!("{:.1}%", 100.0 * r.success_rate.mean);
    let ci = |r: &Row| {
        let c = r.seed_ci95;
        format!("{} [{:.1}–{:.1}]", pct(r), 100.0 * c.0, 100.0 * c.1)
    };
    let gru_ci = gru.seed_ci95;
    let (pb, gb) = (&e1b[0], &e1b[1]);
    let verb = |e: &Episode| {
        if e.record.success {
            "succeeds"
        } else {
            "fails"
        }
    };
    vec![
        Verdict::new(
            "E1a",
            "PPO-GRU's training reward plateaus above PPO's (by more than their spreads over seeds)",
            "≈2500 vs ≈1500",
            format!("{g:.0} ± {gs:.0} vs {p:.0} ± {ps:.0}"),
            g - gs > p + ps,
        ),
        Verdict::new(
            "E1b",
            "PPO-GRU passes the crossing obstacle and turns less than PPO",
            "PPO zig-zags, PPO-GRU arcs smoothly",
            format!(
                "PPO-GRU {} with {:.1} rad of turning, PPO {} with {:.1} rad",
                verb(gb),
                gb.total_turning(),
                verb(pb),
                pb.total_turning()
            ),
            gb.record.success && gb.total_turning() < pb.total_turning(),
        ),
        Verdict::new(
            "E1c",
            "PPO-GRU succeeds more often than PPO (apart at the seed level)",
            "96% vs 68%",
            format!("{} vs {}", ci(gru), ci(ppo)),
            gru.clearly_above(ppo),
        ),
        {
            let (less, (lo, hi)) = collides_less(&gru.collided, &ppo.collided);
            Verdict::new(
                "E1c",
                "PPO-GRU collides less often than PPO (the share of episodes with a collision, \
                 apart at the seed level)",
                "0.32 vs 1.85 per episode",
                format!(
                    "{:.2} vs {:.2} per episode; {:.1}% vs {:.1}% of episodes collide, \
                     difference [{:+.1}, {:+.1}] points",
                    gru.collisions.mean,
                    ppo.collisions.mean,
                    100.0 * pooled_share(&gru.collided),
                    100.0 * pooled_share(&ppo.collided),
                    100.0 * lo,
                    100.0 * hi
                ),
                less,
            )
        },
        Verdict::new(
            "E1c",
            "PPO-GRU's success rate is the paper's (96% inside our seed-aware 95% interval)",
            "96%",
            ci(gru),
            (gru_ci.0..=gru_ci.1).contains(&0.96),
        ),
        Verdict::new(
            "E1c",
            "both policies beat driving straight at the target (SPEC §9's reference; apart at \
             the seed level)",
            "—",
            format!(
                "PPO {}, PPO-GRU {}, go-to-goal {}",
                ci(ppo),
                ci(gru),
                ci(reference)
            ),
            ppo.clearly_above(reference) && gru.clearly_above(reference),
        ),
    ]
}

/// The report's Table 6 section, with how the failed episodes failed.
fn table6_report(rows: &[Row]) -> String {
    let mut s = String::from("## E1c — Table 6\n\n");
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let paper = PAPER_TABLE6.iter().find(|p| p.0 == r.planner);
            vec![
                r.planner.clone(),
                Row::pm(&r.reward, &r.pooled.reward, 1),
                paper.map_or("—".into(), |p| format!("{:.1}", p.1)),
                r.success_text(),
                paper.map_or("—".into(), |p| format!("{:.0}%", 100.0 * p.2)),
                Row::pm(&r.collisions, &r.pooled.collisions, 2),
                paper.map_or("—".into(), |p| format!("{:.2}", p.3)),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "policy",
            "mean reward (ours)",
            "paper",
            "success (ours)",
            "paper",
            "collisions / episode (ours)",
            "paper",
        ],
        &table,
    ));
    s.push_str(&format!(
        "{} episodes per policy and training seed, the same episode seeds for every row, scored with \
         the paper's reward (Table 5) in evaluation mode. Success: mean over training seeds ± their std, \
         the seed-aware 95% interval (a bootstrap that redraws the training seeds, then each seed's \
         episodes), then in brackets the Wilson 95% interval of all episodes pooled, which treats \
         every episode as independent. Rows are compared on the seed-aware interval.\n\n",
        rows.first().map_or(0, |r| r.episodes_per_seed)
    ));
    s.push_str(&per_seed_table(rows));
    s.push_str(&md_figure(
        "table6_success",
        "Success rate, ours and the paper's",
    ));
    s.push_str("How the failed episodes failed (episodes pooled over training seeds; an episode can count in several columns):\n\n");
    s.push_str(&FailureKinds::table(rows));
    s
}

/// Each row's success per training seed, the Student-t interval over the seed rates and
/// the IQM (rliable's interquartile mean) where there are enough seeds.
fn per_seed_table(rows: &[Row]) -> String {
    let body: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let rates: Vec<String> = r
                .runs
                .iter()
                .map(|c| format!("{:.0}%", 100.0 * c.rate()))
                .collect();
            vec![
                r.planner.clone(),
                rates.join(", "),
                if r.runs.len() > 1 {
                    format!(
                        "[{:.1}–{:.1}]",
                        100.0 * r.success_rate.ci95.0,
                        100.0 * r.success_rate.ci95.1
                    )
                } else {
                    "— (one run)".into()
                },
                r.iqm.map_or("— (fewer than 4 seeds)".into(), |q| {
                    format!("{:.1}%", 100.0 * q)
                }),
            ]
        })
        .collect();
    format!(
        "Per training seed:\n\n{}",
        md_table(
            &[
                "policy",
                "success by seed",
                "Student t 95% over seeds",
                "IQM over seeds"
            ],
            &body
        )
    )
}

/// The report's E1a section: the plateaus, final training success and training times.
fn e1a_report(e1a: &TrainingCurves) -> String {
    let (plateaus, final_success, minutes) =
        (&e1a.plateaus, &e1a.final_success, &e1a.train_minutes);
    let mut s = String::from("## E1a — training curves (Fig. 10)\n\n");
    let fmt = |m: &Map<String, Value>, k: &str, scale: f64| {
        m.get(k)
            .and_then(|v| serde_json::from_value::<Spread>(v.clone()).ok())
            .map_or("—".into(), |sp| {
                format!("{:.1} ± {:.1}", scale * sp.mean, scale * sp.std)
            })
    };
    let rows_a: Vec<Vec<String>> = PAPER_PLATEAU
        .iter()
        .map(|(n, p)| {
            vec![
                n.to_string(),
                fmt(plateaus, n, 1.0),
                format!("≈{p:.0}"),
                fmt(final_success, n, 100.0),
                fmt(minutes, n, 1.0),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "policy",
            "reward plateau (ours, last 10% of updates)",
            "paper",
            "training success at the end (%)",
            "training time (min)",
        ],
        &rows_a,
    ));
    s.push_str(
        "The plateau is in the units of the training reward: with the `fast` preset (quick and smoke \
         profiles) it is not comparable with the paper's numbers, which use Table 5.\n\n",
    );
    s.push_str(&md_figure(
        "fig10_reward_curves",
        "Mean training reward against episodes",
    ));
    s.push_str(&md_figure(
        "e1a_success_curves",
        "Training success rate against steps",
    ));
    s
}

/// The report's E1b section: the two episodes past the crossing obstacle.
fn e1b_report(e1b: &[Episode], dt: f32) -> String {
    let mut s = String::from("## E1b — a crossing obstacle (Fig. 11)\n\n");
    let rows_b: Vec<Vec<String>> = e1b
        .iter()
        .map(|e| {
            vec![
                e.planner.clone(),
                if e.record.success { "yes" } else { "no" }.into(),
                e.record.collisions.to_string(),
                format!("{:.1}", e.record.path_length),
                format!("{:.1}", e.steps.len() as f32 * dt),
                format!("{:.2}", e.total_turning()),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "policy (training seed 0)",
            "success",
            "collisions",
            "path (m)",
            "time (s)",
            "total turning (rad)",
        ],
        &rows_b,
    ));
    s.push_str(
        "Paper: PPO zig-zags and detours, PPO-GRU arcs smoothly. Total turning (the summed change of \
         the direction of travel) measures the zig-zag.\n\n",
    );
    s.push_str(&md_figure(
        "fig11_crossing_trajectories",
        "Trajectories with the crossing disc at three times (PPO-GRU's run)",
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs(hits: &[u32]) -> Vec<Count> {
        hits.iter()
            .map(|&h| Count {
                hits: h,
                episodes: 100,
            })
            .collect()
    }

    #[test]
    fn colliding_less_needs_a_difference_beyond_the_seeds_spread() {
        // The paper profile's five seeds, PPO-GRU against PPO: 33 against 25 episodes of
        // 500 with a collision. Not a claim either way.
        let (less, (lo, hi)) = collides_less(&runs(&[5, 6, 12, 6, 4]), &runs(&[2, 2, 5, 8, 8]));
        assert!(!less && lo < 0.0 && hi > 0.0, "[{lo}, {hi}]");
        // The paper's own gap (0.32 against 1.85 collisions per episode) is one.
        assert!(collides_less(&runs(&[10, 12, 9, 11, 13]), &runs(&[60, 55, 70, 62, 58])).0);
        // Older summaries have no counts: nothing is claimed.
        assert!(!collides_less(&[], &runs(&[50])).0);
    }
}
