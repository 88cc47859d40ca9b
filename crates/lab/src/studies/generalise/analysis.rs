//! The generalisation study's scenes beyond the family tables: success over the E4a
//! lag × friction grid, one recorded episode per family, and path length and time
//! against A* on the episodes both finish.

use super::*;

pub(super) fn fig_success_per_family(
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
            .map(|s| crate::stats::success_bars(&s.rows, |_| None))
            .collect(),
        y_range: Some((0.0, 105.0)),
    };
    out.figure("fig_success_per_family", |stem| {
        plot::grouped_bar_chart(stem, &chart)
    })
}

/// One policy's success over the τ × μ grid.
pub(super) struct Grid2 {
    pub(super) policy: String,
    pub(super) slug: String,
    pub(super) taus: Vec<f32>,
    pub(super) mus: Vec<f32>,
    /// `values[iy][ix]`: mean over training seeds at `mus[iy]`, `taus[ix]`.
    pub(super) values: Vec<Vec<f64>>,
    pub(super) rows: Vec<Vec<Row>>,
    pub(super) cells: Vec<Value>,
}

impl Grid2 {
    /// (iy, ix, success) of the worst cell; the first of equals.
    pub(super) fn worst(&self) -> (usize, usize, f64) {
        self.values
            .iter()
            .enumerate()
            .flat_map(|(iy, r)| r.iter().enumerate().map(move |(ix, v)| (iy, ix, *v)))
            .fold((0, 0, f64::INFINITY), |a, b| if b.2 < a.2 { b } else { a })
    }

    pub(super) fn mean(&self) -> f64 {
        let n = (self.taus.len() * self.mus.len()).max(1) as f64;
        self.values.iter().flatten().sum::<f64>() / n
    }
}

/// The E4a grid for each of `who`, in that order.
pub(super) fn e4a_grids(
    ctx: &Ctx,
    out: &mut Outputs,
    sec: &Generalise,
    who: &[&Contestant],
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
                let cell = env.with_realism(tau, mu);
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
pub(super) struct Trajectories {
    pub(super) family: String,
    pub(super) stem: String,
    pub(super) episodes: Vec<crate::episodes::Episode>,
}

pub(super) fn fig_trajectories(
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
    let seed = ctx.settings.first_seed;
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
        path_draws(&episodes, dt),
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
pub(super) struct Versus {
    pub(super) family: String,
    pub(super) policy: String,
    /// Pairs (training seed, episode) where both succeeded.
    pub(super) pairs: usize,
    pub(super) path_m: (f64, f64),
    pub(super) time_s: (f64, f64),
    /// Policy mean over A* mean; NaN without pairs.
    pub(super) path_ratio: f64,
    pub(super) time_ratio: f64,
}

pub(super) fn versus_astar(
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
