//! Issue 31's navigator in the generalisation study: a policy whose goal features point at
//! a waypoint of the global path, scored beside every other contestant, then judged
//! against MPPI with predicted movers (the best classical rival) family by family and
//! speed by speed, with the held-out families kept apart from the in-distribution ones.

use super::report::{failing, pct};
use super::*;

/// A success target on one family (a fraction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyTarget {
    /// A family's name.
    pub family: String,
    pub at_least: f64,
}

/// The navigator's part of the study (issue 31).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavigatorPart {
    pub policy: Policy,
    /// Further learned policies scored beside it on every family and speed (the paper's
    /// open-map PPO): with the generalist and the open-map PPO-GRU, every learned policy
    /// the navigator is set against.
    #[serde(default)]
    pub also: Vec<Policy>,
    /// The E2d speed sweep: every mover of `speed_env` at each speed.
    pub speed_env: String,
    pub speeds: Grid,
    /// Episodes per speed and training seed.
    pub speed_episodes: u64,
    /// Success targets on named families.
    #[serde(default)]
    pub targets: Vec<FamilyTarget>,
    /// The E4a grid's worst cell must reach this (a fraction).
    pub e4a_worst: f64,
    /// The planner it must not fall below, by slug ("mppi").
    pub rival: String,
}

impl NavigatorPart {
    pub fn validate(&self, sec: &Generalise) -> Result<(), String> {
        if self.speed_episodes == 0 {
            return Err("speed_episodes must be at least 1".into());
        }
        if let Some(t) = self
            .targets
            .iter()
            .find(|t| !sec.families.iter().any(|f| f.name == t.family))
        {
            return Err(format!("target family `{}` is not a family", t.family));
        }
        if !sec.families.iter().any(|f| f.held_out) {
            return Err("the navigator's claims rest on held-out families: mark at least one family `held_out: true`".into());
        }
        Ok(())
    }

    /// Every learned policy of the part: the navigator first.
    pub fn policies(&self) -> Vec<&Policy> {
        std::iter::once(&self.policy).chain(&self.also).collect()
    }
}

/// The navigator's scores over the E2d speeds: `rows[contestant][speed]`.
pub(super) struct Speeds {
    pub(super) speeds: Vec<f32>,
    pub(super) names: Vec<String>,
    pub(super) rows: Vec<Vec<Row>>,
}

/// Whether a family's episodes have movers (the navigator's families must).
pub(super) fn has_movers(env: &omninav_env::OmniWheelConfig) -> anyhow::Result<bool> {
    Ok(!env.scenario.scenario(0)?.moving_obstacles.is_empty())
}

/// The E2d sweep for `who` (the navigator, the open-map policies, DWA and the rival).
pub(super) fn speed_sweep(
    ctx: &Ctx,
    out: &mut Outputs,
    part: &NavigatorPart,
    who: &[&Contestant],
) -> anyhow::Result<Speeds> {
    let env = ctx.env(&part.speed_env)?;
    let seeds = ctx.seeds(part.speed_episodes);
    let speeds = part.speeds.values();
    let mut csv = EpisodesCsv::default();
    let mut rows = Vec::new();
    for c in who {
        let mut per = Vec::new();
        for &v in &speeds {
            csv.extra = vec![("speed", format!("{v}"))];
            let runs = c.runs(&format!("e2d-{v:.2}"));
            let cell = env.with_mover_speed(v);
            per.push(
                ctx.row(&out.dir, &c.name, &runs, &cell, &seeds, &mut csv)?
                    .0,
            );
        }
        rows.push(per);
    }
    out.text("e2d_episodes.csv", csv.text())?;
    let chart = plot::LineChart {
        title: format!(
            "E2d: success against mover speed ({} episodes per speed and training seed)",
            part.speed_episodes
        ),
        x_label: "mover speed (m/s)".into(),
        y_label: "success rate (%)".into(),
        series: who
            .iter()
            .zip(&rows)
            .map(|(c, per)| plot::Series {
                name: c.name.clone(),
                points: speeds
                    .iter()
                    .zip(per)
                    .map(|(&v, r)| (v as f64, 100.0 * r.success_rate.mean))
                    .collect(),
                band: speeds
                    .iter()
                    .zip(per)
                    .map(|(&v, r)| (v as f64, 100.0 * r.seed_ci95.0, 100.0 * r.seed_ci95.1))
                    .collect(),
            })
            .collect(),
        y_range: Some((0.0, 105.0)),
        ..Default::default()
    };
    out.figure("fig_e2d_navigator", |stem| plot::line_chart(stem, &chart))?;
    Ok(Speeds {
        speeds,
        names: who.iter().map(|c| c.name.clone()).collect(),
        rows,
    })
}

/// Whether a family of `sec` has movers, by name: the test of every pool and verdict of
/// the navigator's claims (`movers` holds one flag per family, in order).
pub(super) fn with_movers<'a>(
    sec: &'a Generalise,
    movers: &'a [bool],
) -> impl Fn(&Family) -> bool + 'a {
    move |f| {
        sec.families
            .iter()
            .position(|g| g.name == f.name)
            .is_some_and(|i| movers[i])
    }
}

/// The families' names where `nav` against `rival` is `cmp`, with both rates.
fn where_(
    sec: &Generalise,
    scores: &[FamilyScores],
    nav: usize,
    rival: usize,
    pick: impl Fn(&Family) -> bool,
    cmp: Comparison,
) -> Vec<String> {
    sec.families
        .iter()
        .zip(scores)
        .filter(|(f, _)| pick(f))
        .filter(|(_, s)| s.rows[nav].compare(&s.rows[rival], None) == cmp)
        .map(|(f, s)| {
            format!(
                "{} ({} vs {})",
                f.name,
                pct(s.rows[nav].success_rate.mean),
                pct(s.rows[rival].success_rate.mean)
            )
        })
        .collect()
}

fn listed(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join("; ")
    }
}

/// The navigator's verdicts (N1–N7).
#[allow(clippy::too_many_arguments)]
pub(super) fn verdicts(
    sec: &Generalise,
    part: &NavigatorPart,
    who: &[Contestant],
    scores: &[FamilyScores],
    movers: &[bool],
    speeds: &Speeds,
    grid: Option<&Grid2>,
    nav: usize,
    rival: usize,
) -> Vec<Verdict> {
    let n = &part.policy.name;
    let r = &who[rival].name;
    let mut v = Vec::new();
    let with_movers = with_movers(sec, movers);
    let below = where_(sec, scores, nav, rival, &with_movers, Comparison::Below);
    v.push(Verdict::new(
        "N1",
        &format!("{n} is not clearly below {r} on any family with movers"),
        "none below (issue 31)",
        format!("below on: {}", listed(&below)),
        below.is_empty(),
    ));
    let (sn, sr) = (0, speeds.names.len() - 1);
    let slow: Vec<String> = speeds
        .speeds
        .iter()
        .enumerate()
        .filter(|(k, _)| {
            speeds.rows[sn][*k].compare(&speeds.rows[sr][*k], None) == Comparison::Below
        })
        .map(|(k, s)| {
            format!(
                "{s} m/s ({} vs {})",
                pct(speeds.rows[sn][k].success_rate.mean),
                pct(speeds.rows[sr][k].success_rate.mean)
            )
        })
        .collect();
    v.push(Verdict::new(
        "N2",
        &format!("{n} is not clearly below {r} at any E2d speed"),
        "none below (issue 31)",
        format!("below at: {}", listed(&slow)),
        slow.is_empty(),
    ));
    let held = |f: &Family| f.held_out && with_movers(f);
    let above_held = where_(sec, scores, nav, rival, held, Comparison::Above);
    let above_in = where_(
        sec,
        scores,
        nav,
        rival,
        |f| !f.held_out && with_movers(f),
        Comparison::Above,
    );
    let above_speed: Vec<String> = speeds
        .speeds
        .iter()
        .enumerate()
        .filter(|(k, _)| speeds.rows[sn][*k].clearly_above(&speeds.rows[sr][*k]))
        .map(|(_, s)| format!("{s} m/s"))
        .collect();
    v.push(Verdict::new(
        "N3",
        &format!("{n} is clearly above {r} on at least one held-out family"),
        "somewhere, held-out families included (issue 31)",
        format!(
            "above on held-out: {}; in distribution: {}; at speeds: {}",
            listed(&above_held),
            listed(&above_in),
            listed(&above_speed)
        ),
        !above_held.is_empty(),
    ));
    if let Some(rows) = pooled_rows(sec, who, scores, held) {
        let (a, b) = (&rows[nav], &rows[rival]);
        let c = a.compare(b, Some(EQUIVALENCE_MARGIN));
        v.push(Verdict::new(
            "N4",
            &format!("on the held-out families pooled, {n} is not clearly below {r}"),
            "the claims rest on the held-out families (issue 31)",
            format!("{} vs {}: {}", a.success_text(), b.success_text(), c.text()),
            c != Comparison::Below,
        ));
    }
    for (k, t) in part.targets.iter().enumerate() {
        let Some((f, s)) = sec
            .families
            .iter()
            .zip(scores)
            .find(|(f, _)| f.name == t.family)
        else {
            continue;
        };
        let row = &s.rows[nav];
        let got = row.success_rate.mean;
        let holds = got >= t.at_least - 1e-9;
        let mut ours = row.success_text();
        if !holds {
            ours.push_str(&format!(
                "; short by {:.1} points; {}",
                100.0 * (t.at_least - got),
                failing(row)
            ));
        }
        let letter = char::from(b'a' + (k % 26) as u8);
        v.push(Verdict::new(
            &format!("N5{letter}"),
            &format!(
                "{n} succeeds on \"{}\"{} at least {:.0}% of the time",
                f.name,
                if f.held_out { " (held out)" } else { "" },
                100.0 * t.at_least
            ),
            &format!("≥ {:.0}% (issue 31)", 100.0 * t.at_least),
            ours,
            holds,
        ));
    }
    if let Some(g) = grid {
        let (iy, ix, worst) = g.worst();
        let holds = worst >= part.e4a_worst - 1e-9;
        let mut ours = format!(
            "worst {} at μ = {}, τ = {}; mean {}",
            pct(worst),
            g.mus[iy],
            g.taus[ix],
            pct(g.mean())
        );
        if !holds {
            ours.push_str(&format!(
                "; short by {:.1} points; in that cell {}",
                100.0 * (part.e4a_worst - worst),
                failing(&g.rows[iy][ix])
            ));
        }
        v.push(Verdict::new(
            "N6",
            &format!(
                "{n}'s worst cell of the E4a friction × lag grid is at least {:.0}%",
                100.0 * part.e4a_worst
            ),
            &format!("≥ {:.0}% (issue 31)", 100.0 * part.e4a_worst),
            ours,
            holds,
        ));
    }
    v
}

/// The navigator's section of the report.
#[allow(clippy::too_many_arguments)]
pub(super) fn report(
    sec: &Generalise,
    part: &NavigatorPart,
    who: &[Contestant],
    scores: &[FamilyScores],
    movers: &[bool],
    speeds: &Speeds,
    nav: usize,
    rival: usize,
) -> String {
    let n = &part.policy.name;
    let r = &who[rival].name;
    let mut s = format!(
        "## The navigator against {r}\n\n{n} (`{}`) follows a waypoint of the global path \
         (its goal features point at the path point a few metres ahead; \
         crates/env/src/guidance.rs). Families are **held out** when their layout kind, a \
         parameter range or the physics lie outside its training mixture \
         (`configs/scenarios/navigator.ron`); the claims rest on those. \"Clearly\" is at the \
         seed level, as everywhere.\n\n",
        part.policy.config
    );
    let mut body = Vec::new();
    for (split, held) in [("in distribution", false), ("held out", true)] {
        for ((f, sc), &m) in sec.families.iter().zip(scores).zip(movers) {
            if f.held_out != held {
                continue;
            }
            let (a, b) = (&sc.rows[nav], &sc.rows[rival]);
            body.push(vec![
                f.name.clone(),
                split.into(),
                if m { "yes" } else { "**no**" }.into(),
                a.success_text(),
                b.success_text(),
                if m {
                    a.compare(b, Some(EQUIVALENCE_MARGIN)).text().into()
                } else {
                    "— (no movers: not judged)".into()
                },
            ]);
        }
        let moved = with_movers(sec, movers);
        if let Some(rows) = pooled_rows(sec, who, scores, |f| f.held_out == held && moved(f)) {
            body.push(vec![
                format!("**{split}, pooled (families with movers)**"),
                split.into(),
                String::new(),
                rows[nav].success_text(),
                rows[rival].success_text(),
                rows[nav]
                    .compare(&rows[rival], Some(EQUIVALENCE_MARGIN))
                    .text()
                    .into(),
            ]);
        }
    }
    let (hn, hr) = (n.as_str(), r.as_str());
    s.push_str(&md_table(
        &[
            "family",
            "split",
            "movers",
            hn,
            hr,
            "navigator against the rival",
        ],
        &body,
    ));
    s.push_str(&format!(
        "### E2d: every mover at each speed\n\n`{}`, {} episodes per speed and training seed; \
         every episode is in e2d_episodes.csv.\n\n",
        part.speed_env, part.speed_episodes
    ));
    let mut header = vec!["speed (m/s)".to_string()];
    header.extend(speeds.names.iter().cloned());
    header.push(format!("{n} against {r}"));
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    let last = speeds.names.len() - 1;
    let body: Vec<Vec<String>> = speeds
        .speeds
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let mut cells = vec![format!("{v}")];
            cells.extend(speeds.rows.iter().map(|per| per[k].success_text()));
            cells.push(
                speeds.rows[0][k]
                    .compare(&speeds.rows[last][k], Some(EQUIVALENCE_MARGIN))
                    .text()
                    .into(),
            );
            cells
        })
        .collect();
    s.push_str(&md_table(&h, &body));
    s.push_str(&md_figure(
        "fig_e2d_navigator",
        "E2d: success against mover speed",
    ));
    s.push_str(&format!("### How {n}'s failed episodes failed\n\n"));
    let fails: Vec<Row> = sec
        .families
        .iter()
        .zip(scores)
        .map(|(f, sc)| {
            let mut r = sc.rows[nav].clone();
            r.planner = format!(
                "on {}{}",
                f.name,
                if f.held_out { " (held out)" } else { "" }
            );
            r
        })
        .collect();
    s.push_str(&FailureKinds::table(&fails));
    s
}
