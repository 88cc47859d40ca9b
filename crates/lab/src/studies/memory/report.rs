//! The memory ablation's figures, verdicts and report sections, written from the
//! scores [`super::run`] collects.

use super::*;

/// Every policy's row at each obstacle speed of `speed_env` (full observation), with the
/// figure: one line per policy, pooled 95% bands.
pub(super) fn fig_success_vs_speed(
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
        let env_v = env.with_mover_speed(v);
        csv.extra = vec![("speed", format!("{v}"))];
        let mut rows = Vec::new();
        for ((p, trained), line) in sec.policies.iter().zip(main).zip(&mut series) {
            let runs = Run::policies(trained, |s| key(&format!("speed-{v:.2}"), &p.slug, s));
            let row = ctx
                .row(&out.dir, &p.name, &runs, &env_v, &seeds, &mut csv)?
                .0;
            let x = v as f64;
            let ci = row.seed_ci95;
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
                title: "Memory ablation: success against obstacle speed (bands: seed-aware 95% CI)"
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
pub(super) fn fig_success_per_condition(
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
                crate::stats::success_bars(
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
pub(super) fn verdicts(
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
                "PPO-GRU beats PPO on Table 6 (`{}`, {}): apart at the seed level",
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
        let vs_best = |i: usize| row[i].row.compare(&row[best].row, Some(EQUIVALENCE_MARGIN));
        let others = (0..row.len()).filter(|&i| i != best);
        let below: Vec<usize> = others
            .clone()
            .filter(|&i| vs_best(i) == Comparison::Below)
            .collect();
        let open: Vec<usize> = others
            .filter(|&i| vs_best(i) == Comparison::Inconclusive)
            .collect();
        v.push(Verdict::new(
            "M3",
            &format!(
                "on \"{}\" every policy is as good as the best one (equivalent: the seed-aware \
                 95% interval of the difference within ± {:.0} points)",
                cond.name,
                100.0 * EQUIVALENCE_MARGIN
            ),
            "—",
            format!(
                "best {} {}; clearly below it: {}; inconclusive: {}",
                sec.policies[best].name,
                pct(&row[best]),
                names(below.iter().copied(), &sec.policies),
                names(open.iter().copied(), &sec.policies)
            ),
            below.is_empty() && open.is_empty(),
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

pub(super) fn intro(sec: &MemoryAblation, memless: &[bool]) -> String {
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
         episodes per training seed of each condition. \"Clearly above\" means apart at the \
         seed level: the seed-aware 95% interval of the difference (a bootstrap over training \
         seeds, then episodes) excludes 0 and the pooled Wilson intervals do not overlap. \
         \"Equivalent\" means that interval lies within ± {:.0} points; anything else is \
         inconclusive.\n\n{}",
        sec.seeds,
        sec.episodes,
        100.0 * EQUIVALENCE_MARGIN,
        md_table(&["policy", "training config", "folder", "memory"], &rows)
    )
}

/// The report's answers, from the scores: for every pair of policies, where one is
/// clearly above the other; where the memoryless policy is enough; the largest gap.
pub(super) fn answers(
    sec: &MemoryAblation,
    memless: &[bool],
    scores: &Scores,
    a: &Analysis,
) -> String {
    let mut s = String::from("## Answers\n\n");
    let ps = &sec.policies;
    let cond = |c: usize| format!("\"{}\"", sec.conditions[c].name);
    for i in 0..ps.len() {
        for j in i + 1..ps.len() {
            let (mut above, mut below, mut same, mut open) = (vec![], vec![], vec![], vec![]);
            for (c, row) in scores.iter().enumerate() {
                match row[i].row.compare(&row[j].row, Some(EQUIVALENCE_MARGIN)) {
                    Comparison::Above => above.push(cond(c)),
                    Comparison::Below => below.push(cond(c)),
                    Comparison::Equivalent => same.push(cond(c)),
                    Comparison::Inconclusive => open.push(cond(c)),
                }
            }
            s.push_str(&format!(
                "- **{} against {}**: clearly above on {}; clearly below on {}; equivalent on {}; \
                 inconclusive on {}.\n",
                ps[i].name,
                ps[j].name,
                list(&above),
                list(&below),
                list(&same),
                list(&open)
            ));
        }
    }
    match a.baseline {
        None => s.push_str(
            "\nNo policy of the section is memoryless, so there is no MLP to compare with.\n\n",
        ),
        Some(b) => {
            let memory: Vec<usize> = (0..ps.len()).filter(|&i| !memless[i]).collect();
            // Enough: every policy with memory shown equivalent to the MLP, or below it.
            let enough: Vec<String> = (0..scores.len())
                .filter(|&c| {
                    memory.iter().all(|&m| {
                        matches!(
                            scores[c][m]
                                .row
                                .compare(&scores[c][b].row, Some(EQUIVALENCE_MARGIN)),
                            Comparison::Equivalent | Comparison::Below
                        )
                    })
                })
                .map(cond)
                .collect();
            let matters: Vec<String> = (0..scores.len())
                .filter(|c| a.best_memory[*c].is_some_and(|g| g.2))
                .map(cond)
                .collect();
            s.push_str(&format!(
                "\nThe memoryless {} is enough (every policy with memory equivalent to it within \
                 ± 5 points, or below it) on: {}. Memory matters (some policy with memory clearly \
                 above it) on: {}. Elsewhere the data decide neither.\n\n",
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
                        "apart at the seed level"
                    } else {
                        "not apart at the seed level"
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

pub(super) fn conditions_report(sec: &MemoryAblation, scores: &Scores) -> String {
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

pub(super) fn trained_under_report(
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

pub(super) fn speed_report(sec: &MemoryAblation, speeds: &[Value]) -> String {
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
