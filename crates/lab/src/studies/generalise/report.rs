//! The generalisation study's verdicts on issue 15's targets and its report sections,
//! written from the scores [`super::run`] collects.

use super::*;

pub(super) fn pct(v: f64) -> String {
    format!("{:.1}%", 100.0 * v)
}

/// How a row's failed episodes failed, in words.
pub(super) fn failing(row: &Row) -> String {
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

pub(super) fn verdicts(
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
            .filter(|f| f.kind == kind && !f.held_out)
            .map(|f| format!("\"{}\"", f.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let trap = pooled_rows(sec, who, scores, |f| {
        f.kind == FamilyKind::Trap && !f.held_out
    });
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
    if let Some(rows) = pooled_rows(sec, who, scores, |f| {
        f.kind == FamilyKind::Corridor && !f.held_out
    }) {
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
        .find(|(f, _)| f.kind == FamilyKind::Open && !f.held_out)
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
                "{g} beats {} on the trap families (apart at the seed level)",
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
                "trained without {}, {} is as good as {g} on them (equivalent within ± {:.0} \
                 points at the seed level, or above)",
                u.left_out.join(", "),
                u.name,
                100.0 * EQUIVALENCE_MARGIN
            ),
            "— (issue 15)",
            format!(
                "{} vs {}: {}",
                a.success_text(),
                b.success_text(),
                a.compare(b, Some(EQUIVALENCE_MARGIN)).text()
            ),
            matches!(
                a.compare(b, Some(EQUIVALENCE_MARGIN)),
                Comparison::Equivalent | Comparison::Above
            ),
        ));
    }
    if let Some(rows) = pooled_rows(sec, who, scores, |f| {
        f.kind == FamilyKind::Structured && !f.held_out
    }) {
        // The best of the planners (not the learned policies) on the pooled families.
        let best = who
            .iter()
            .zip(&rows)
            .filter(|(c, _)| c.trained.is_none())
            .map(|(_, r)| r)
            .max_by(|a, b| a.success_rate.mean.total_cmp(&b.success_rate.mean));
        if let Some(best) = best {
            let (ours, holds) = against(best, 0.95);
            v.push(Verdict::new(
                "G7",
                &format!(
                    "the best classical planner succeeds on the doorway and room families ({} \
                     pooled, with movers) at least 95% of the time",
                    names(FamilyKind::Structured)
                ),
                "≥ 95% (issue 27)",
                format!("{}: {ours}", best.planner),
                holds,
            ));
            let a = &rows[GENERALIST];
            v.push(Verdict::new(
                "G8",
                &format!(
                    "{g}, which never saw doors in training, is clearly above {} there (apart at \
                     the seed level)",
                    best.planner
                ),
                "— (issues 27 and 31; held out for the learned policies)",
                format!("{} vs {}", a.success_text(), best.success_text()),
                a.clearly_above(best),
            ));
        }
    }
    v
}

pub(super) fn intro(sec: &Generalise, who: &[Contestant]) -> String {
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
    if let Some(n) = &sec.navigator {
        for (k, p) in n.policies().into_iter().enumerate() {
            rows.push(vec![
                p.name.clone(),
                format!("`{}`", p.config),
                format!("`{}-seed<k>`", p.slug),
                if k == 0 {
                    "issue 31's navigator: the navigator mixture, physics randomised, goal \
                     features on a waypoint of the global path"
                        .into()
                } else {
                    "scored beside the navigator".into()
                },
            ]);
        }
    }
    let fams: Vec<Vec<String>> = sec
        .families
        .iter()
        .map(|f| {
            vec![
                f.name.clone(),
                format!("`{}`", f.env),
                format!("{:?}", f.kind),
                if f.held_out { "held out" } else { "" }.into(),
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
         per training seed of each family (a fixed map driven without noise, one episode per \
         training seed: its episodes would be copies). \"Clearly above\" means apart at the \
         seed level: the seed-aware 95% interval of the difference (a bootstrap over training \
         seeds, then episodes) excludes 0 and the pooled Wilson intervals do not overlap; \
         \"equivalent\" that it lies within ± {:.0} points. A target is met by the mean over \
         training seeds.\n\n{}\n{}",
        sec.seeds,
        planners.join(", "),
        sec.episodes,
        100.0 * EQUIVALENCE_MARGIN,
        md_table(
            &["policy", "training config", "folder", "trained on"],
            &rows
        ),
        md_table(&["family", "environment", "kind", "navigator"], &fams),
    )
}

pub(super) fn summary_report(
    sec: &Generalise,
    who: &[Contestant],
    scores: &[FamilyScores],
) -> String {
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
        ("doorways and rooms, pooled", FamilyKind::Structured),
    ] {
        if let Some(rows) = pooled_rows(sec, who, scores, |f| f.kind == kind && !f.held_out) {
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

pub(super) fn versus_report(versus: &[Versus]) -> String {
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

pub(super) fn unseen_report(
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
    let word = |a: &Row, b: &Row| a.compare(b, Some(EQUIVALENCE_MARGIN)).text();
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

pub(super) fn e4a_report(sec: &Generalise, grids: &[Grid2]) -> String {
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

pub(super) fn trajectories_report(traj: &[Option<Trajectories>]) -> String {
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

pub(super) fn families_report(sec: &Generalise, scores: &[FamilyScores]) -> String {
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
