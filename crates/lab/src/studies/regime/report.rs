//! The regime study's report: verdicts, the fingerprint tables, the ranking of every
//! reading and rule, the predictions scored, and Table 6 under each reading.

use super::{
    EpisodeCount, Fingerprint, PolicyScores, ReadingScores, RegimeStudy, RewardSum, paper,
    welch_difference, within,
};
use crate::markdown::{md_figure, md_table};
use crate::report::Verdict;
use crate::stats::Spread;
use serde_json::{Value, json};

/// One line per policy and training seed: the training fingerprints.
pub fn training_csv(scores: &[ReadingScores]) -> String {
    let mut s = String::from(
        "reading,policy,train_seed_index,episodes_per_2m_steps,mean_episode_steps,plateau,num_envs\n",
    );
    for r in scores {
        for p in &r.policies {
            for k in 0..p.plateau.len() {
                s.push_str(&format!(
                    "{},{},{k},{:.1},{:.2},{:.3},{}\n",
                    crate::planner::csv_field(&r.name),
                    p.policy,
                    p.episodes_2m[k],
                    p.episode_steps[k],
                    p.plateau[k],
                    p.num_envs
                ));
            }
        }
    }
    s
}

fn base(r: &ReadingScores, tolerance: f64) -> Fingerprint {
    Fingerprint::of(r, EpisodeCount::AllEnvs, RewardSum::Recorded, tolerance)
}

fn rule_name(f: &Fingerprint) -> String {
    let count = match f.count {
        EpisodeCount::AllEnvs => "episodes of all envs",
        EpisodeCount::OneEnv => "(c) episodes of one env",
    };
    let sum = match f.sum {
        RewardSum::Recorded => "reward as recorded",
        RewardSum::PenaltyPerCollision => "(d1) −1500 per collision",
        RewardSum::PerLeg => "(d2) reward per target leg",
    };
    format!("{count}, {sum}")
}

fn pct(x: f64) -> String {
    format!("{:.1}%", 100.0 * x)
}

/// A value in the units of its fingerprint.
fn show(id: &str, x: f64) -> String {
    if id.starts_with('C') {
        pct(x)
    } else if id == "F4" || id.starts_with("F5") {
        format!("{x:.2}")
    } else {
        format!("{x:.0}")
    }
}

fn welch_text(d: (f64, f64, f64)) -> String {
    if d.1.is_nan() {
        // A reading trained for one seed has no spread to test against: say so rather
        // than print an interval of NaNs under a "does not hold".
        return format!(
            "{:+.1} points, no interval (one training seed): undecided",
            100.0 * d.0
        );
    }
    format!(
        "{:+.1} points [{:+.1}, {:+.1}]",
        100.0 * d.0,
        100.0 * d.1,
        100.0 * d.2
    )
}

pub fn verdicts(
    sec: &RegimeStudy,
    scores: &[ReadingScores],
    ranking: &[Fingerprint],
) -> Vec<Verdict> {
    let best = &ranking[0];
    let default = base(&scores[0], sec.tolerance);
    let n = Fingerprint::SCORED.len();
    let best_scores = scores
        .iter()
        .find(|r| r.name == best.reading)
        .expect("the best is a reading");
    let [ppo, gru] = &best_scores.policies;
    let strict = welch_difference(&gru.success, &ppo.success);
    let targets = welch_difference(&gru.success_targets, &ppo.success_targets);
    let preds = prediction_rows(sec, scores);
    let held = preds.iter().filter(|p| p["held"] == json!(true)).count();
    let tol = format!("±{:.0}%", 100.0 * sec.tolerance);
    vec![
        Verdict::new(
            "R1",
            &format!("Some reading reproduces the paper's fingerprints: all {n} within {tol}"),
            "its own numbers",
            format!(
                "best: {} ({}), {} of {n}",
                best.reading,
                rule_name(best),
                best.matched
            ),
            best.matched == n,
        ),
        Verdict::new(
            "R2",
            "A reading matches clearly better than today's default (pre-registered: at least 2 more of the 8)",
            "—",
            format!(
                "best {} of {n}; default {} of {n} (episodes of all envs, reward as recorded)",
                best.matched, default.matched
            ),
            best.matched >= default.matched + 2,
        ),
        Verdict::new(
            "R3",
            "Under the best-matching reading PPO-GRU beats PPO on Table 6 (every target, no collision; Welch 95% interval of the per-seed difference above 0)",
            "96% vs 68%",
            format!(
                "{} vs {}: {}",
                pct(super::mean(&gru.success)),
                pct(super::mean(&ppo.success)),
                welch_text(strict)
            ),
            strict.1 > 0.0,
        ),
        Verdict::new(
            "R4",
            "The same under success rule (b), every target within the step limit with collisions apart",
            "96% vs 68%",
            format!(
                "{} vs {}: {}",
                pct(super::mean(&gru.success_targets)),
                pct(super::mean(&ppo.success_targets)),
                welch_text(targets)
            ),
            targets.1 > 0.0,
        ),
        Verdict::new(
            "R5",
            "The pre-registered predictions held (PREREGISTRATION.md; a range per fingerprint and reading)",
            "—",
            format!("{held} of {} within their predicted range", preds.len()),
            held == preds.len(),
        ),
    ]
}

pub fn intro(sec: &RegimeStudy) -> String {
    let mut s = String::from(
        "The paper's training and Table 6 fingerprints are far from ours at its own setting. Each \
         reading below is configuration; the rules (b)–(d) need no training and are applied to every \
         trained reading. The rule for \"matches\" and the predictions were written before any new \
         reading was trained, and are committed beside the paper profile's results \
         (`docs/results/paper/regime-study/PREREGISTRATION.md`); the profile's `predicted` ranges are \
         those.\n\n",
    );
    let rows: Vec<Vec<String>> = sec
        .readings
        .iter()
        .map(|r| {
            vec![
                r.name.clone(),
                format!("`{}`, `{}`", r.ppo.config, r.ppo_gru.config),
                format!("`{}`", r.table_env),
                r.seeds(sec.seeds).to_string(),
                r.rests_on.clone(),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "reading",
            "training configs",
            "Table 6 env",
            "training seeds",
            "rests on",
        ],
        &rows,
    ));
    s.push_str(
        "\nRules applied to every trained reading: **(b)** success counts the targets reached within \
         the step limit, collisions apart; **(c)** Fig. 10's episodes are those of one env of the 20 \
         (F1 divided by the env count); **(d1)** Table 6's reward pays −1500 on every collision (our \
         evaluation pays none); **(d2)** Table 6's reward per target leg (reward / targets).\n\n",
    );
    s
}

pub fn fingerprints_report(sec: &RegimeStudy, scores: &[ReadingScores]) -> String {
    let mut s = format!(
        "## Fingerprints\n\nSeed means (episodes of all envs, reward as recorded); ✓ within ±{:.0}% of the \
         paper. F1 is both networks' seeds together, F2 = steps / episodes; the plateau is the mean \
         logged training return over the last tenth of the updates.\n\n",
        100.0 * sec.tolerance
    );
    let fps: Vec<Fingerprint> = scores.iter().map(|r| base(r, sec.tolerance)).collect();
    let rows: Vec<Vec<String>> = Fingerprint::ID
        .iter()
        .map(|id| {
            let paper_value = fps[0]
                .values
                .iter()
                .find(|v| v.0 == *id)
                .map_or(f64::NAN, |v| v.2);
            let mut row = vec![id.to_string(), describe(id).into(), show(id, paper_value)];
            for (f, r) in fps.iter().zip(scores) {
                let v = f.value(id);
                let spread =
                    seed_spread(r, id).map_or(String::new(), |sd| format!(" ± {}", show(id, sd)));
                let mark = if within(v, paper_value, sec.tolerance) {
                    " ✓"
                } else {
                    ""
                };
                row.push(format!("{}{spread}{mark}", show(id, v)));
            }
            row
        })
        .collect();
    let mut header = vec!["", "fingerprint", "paper"];
    header.extend(scores.iter().map(|r| r.name.as_str()));
    s.push_str(&md_table(&header, &rows));
    s.push('\n');
    s
}

fn describe(id: &str) -> &'static str {
    match id {
        "F1" => "training episodes in 2M steps",
        "F1c" => "(c) the same per env",
        "F2" => "mean training episode length (steps)",
        "F3-ppo" => "PPO reward plateau",
        "F3-gru" => "PPO-GRU reward plateau",
        "F4" => "plateau ratio PPO-GRU / PPO",
        "F5-ppo" => "Table 6 collisions / episode, PPO",
        "F5-gru" => "Table 6 collisions / episode, PPO-GRU",
        "F6-ppo" => "Table 6 reward, PPO",
        "F6-gru" => "Table 6 reward, PPO-GRU",
        "C-ppo" => "Table 6 success, PPO",
        "C-gru" => "Table 6 success, PPO-GRU",
        "Cb-ppo" => "(b) success counting targets, PPO",
        "Cb-gru" => "(b) success counting targets, PPO-GRU",
        _ => "",
    }
}

/// The std over training seeds of a per-seed fingerprint.
fn seed_spread(r: &ReadingScores, id: &str) -> Option<f64> {
    let [ppo, gru] = &r.policies;
    let pick = |p: &PolicyScores| -> Option<Vec<f64>> {
        Some(match id.split_once('-').map_or(id, |x| x.0) {
            "F3" => p.plateau.clone(),
            "F5" => p.collisions.clone(),
            "F6" => p.reward.clone(),
            "C" => p.success.clone(),
            "Cb" => p.success_targets.clone(),
            _ => return None,
        })
    };
    let values = if id.ends_with("-ppo") {
        pick(ppo)?
    } else if id.ends_with("-gru") {
        pick(gru)?
    } else if id == "F2" {
        ppo.episode_steps
            .iter()
            .chain(&gru.episode_steps)
            .copied()
            .collect()
    } else if id == "F1" {
        ppo.episodes_2m
            .iter()
            .chain(&gru.episodes_2m)
            .copied()
            .collect()
    } else {
        return None;
    };
    (values.len() > 1).then(|| Spread::of(&values).std)
}

pub fn ranking_report(ranking: &[Fingerprint], tolerance: f64) -> String {
    let mut s = format!(
        "## Every reading under every rule\n\nRanked by the pre-registered rule: the count of the eight scored \
         fingerprints ({}) within ±{:.0}% of the paper, then the mean |ln(ours / paper)| over them.\n\n",
        Fingerprint::SCORED.join(", "),
        100.0 * tolerance
    );
    let rows: Vec<Vec<String>> = ranking
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let misses: Vec<&str> = f
                .values
                .iter()
                .filter(|v| {
                    Fingerprint::SCORED.contains(&v.0.as_str()) && !within(v.1, v.2, tolerance)
                })
                .map(|v| v.0.as_str())
                .collect();
            vec![
                (i + 1).to_string(),
                f.reading.clone(),
                rule_name(f),
                format!("{} of {}", f.matched, Fingerprint::SCORED.len()),
                format!("{:.2}", f.distance),
                show("F1", f.value("F1")),
                show("F6-ppo", f.value("F6-ppo")),
                show("F6-gru", f.value("F6-gru")),
                misses.join(", "),
            ]
        })
        .collect();
    s.push_str(&md_table(
        &[
            "rank",
            "reading",
            "rules",
            "matched",
            "mean |ln ratio|",
            "F1",
            "F6 PPO",
            "F6 PPO-GRU",
            "missed",
        ],
        &rows,
    ));
    s.push('\n');
    s
}

/// Every prediction with its measured value (episodes of all envs, reward as recorded).
pub fn prediction_rows(sec: &RegimeStudy, scores: &[ReadingScores]) -> Vec<Value> {
    sec.readings
        .iter()
        .zip(scores)
        .flat_map(|(r, sc)| {
            let f = base(sc, sec.tolerance);
            r.predicted.iter().map(move |p| {
                let v = f.value(&p.id);
                json!({
                    "reading": r.name, "id": p.id, "low": p.low, "high": p.high,
                    "measured": v, "held": v >= p.low && v <= p.high,
                })
            })
        })
        .collect()
}

pub fn predictions_report(sec: &RegimeStudy, scores: &[ReadingScores]) -> String {
    let rows: Vec<Vec<String>> = prediction_rows(sec, scores)
        .iter()
        .map(|p| {
            let id = p["id"].as_str().unwrap_or_default();
            let f = |k: &str| p[k].as_f64().unwrap_or(f64::NAN);
            vec![
                p["reading"].as_str().unwrap_or_default().to_string(),
                id.to_string(),
                format!("{}–{}", show(id, f("low")), show(id, f("high"))),
                show(id, f("measured")),
                if p["held"] == json!(true) {
                    "yes"
                } else {
                    "**no**"
                }
                .into(),
            ]
        })
        .collect();
    if rows.is_empty() {
        return "## Predictions\n\nThis profile registers none.\n\n".into();
    }
    format!(
        "## Predictions, written before training\n\n{}\n",
        md_table(
            &["reading", "fingerprint", "predicted", "measured", "held"],
            &rows
        )
    )
}

pub fn table6_report(sec: &RegimeStudy, scores: &[ReadingScores]) -> String {
    let mut s = format!(
        "## Table 6 under each reading\n\n{} episodes per training seed, episode seeds as in Table 6, every \
         reading on its own Table 6 environment. Success: mean over training seeds ± std, then the pooled \
         Wilson interval.\n\n",
        sec.episodes
    );
    let sd = |v: &[f64], scale: f64, digits: usize| {
        let sp = Spread::of(v);
        format!(
            "{:.*} ± {:.*}",
            digits,
            scale * sp.mean,
            digits,
            scale * sp.std
        )
    };
    let rows: Vec<Vec<String>> = scores
        .iter()
        .flat_map(|r| {
            r.policies.iter().enumerate().map(move |(i, p)| {
                vec![
                    r.name.clone(),
                    p.policy.clone(),
                    p.row.success_text(),
                    format!("{}%", sd(&p.success_targets, 100.0, 1)),
                    pct(paper::SUCCESS[i]),
                    sd(&p.collisions, 1.0, 2),
                    format!("{:.2}", paper::COLLISIONS[i]),
                    sd(&p.reward, 1.0, 0),
                    sd(&p.reward_penalised, 1.0, 0),
                    sd(&p.reward_per_leg, 1.0, 0),
                    format!("{:.1}", paper::REWARD[i]),
                ]
            })
        })
        .collect();
    s.push_str(&md_table(
        &[
            "reading",
            "policy",
            "success (every target, no collision)",
            "(b) every target",
            "paper",
            "collisions / episode",
            "paper",
            "reward",
            "(d1) −1500 per collision",
            "(d2) per leg",
            "paper",
        ],
        &rows,
    ));
    s.push('\n');
    s
}

pub fn curves_report() -> String {
    md_figure(
        "fig10_readings",
        "Mean training reward against training episodes under each reading, every seed; the paper's plateaus as lines",
    )
}
