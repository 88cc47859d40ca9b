//! `cargo xtask sweep-friction-inertia`: PPO-GRU, trained on ideal kinematics, driven
//! through the realism filters (§4.5). E4a success over τ × μ (Fig. 19), E4b one
//! episode on a slippery floor with commanded against actual velocity (Fig. 20–23).

use crate::ctx::Ctx;
use crate::episodes::{Episode, EpisodesCsv, Run, map_of};
use crate::markdown::{md_figure, md_table};
use crate::planner::Trained;
use crate::policies::Agent;
use crate::report::{Outputs, Verdict, md_verdicts};
use crate::settings::Grid;
use omninav_env::OmniWheelConfig;
use omninav_env::harness::TrajectoryStep;
use omninav_plot as plot;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

pub const NAME: &str = "sweep-friction-inertia";

/// E4a–E4b.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFrictionInertia {
    pub env: String,
    /// τ for both the linear and the angular lag (s).
    pub taus: Grid,
    pub mus: Grid,
    pub episodes: u64,
    /// E4b's scene (μ 0.25, τ 0.4 in its realism file) and the seed of its episode.
    pub trajectory_env: String,
    pub trajectory_seed: u64,
}

fn rms(xs: impl Iterator<Item = f32>) -> f64 {
    let (mut s, mut n) = (0.0f64, 0usize);
    for x in xs {
        s += (x as f64).powi(2);
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}

pub fn run(ctx: &Ctx, sec: &SweepFrictionInertia) -> anyhow::Result<()> {
    let gru = ctx.policies(Agent::PpoGru)?;
    let used: Vec<&Trained> = gru.iter().collect();
    let Some((mut out, inputs)) = ctx.begin(NAME, sec, &used)? else {
        return Ok(());
    };
    let grid = e4a_grid(ctx, sec, &mut out, &gru)?;
    fig19_success_heatmap(&mut out, sec, &grid)?;
    let slippery = e4b_slippery_episode(ctx, sec, &gru)?;
    fig21_23_commanded_vs_actual(&mut out, &slippery)?;
    fig20_slippery_trajectory(&mut out, &slippery)?;

    let claims = grid.claims();
    let verdicts = verdicts(&grid, &claims, &slippery);
    let elapsed = out.elapsed_s();
    let mut s = crate::report::report_header(
        ctx,
        NAME,
        "Friction and inertia: PPO-GRU under the realism filters (E4a–E4b)",
        elapsed,
    );
    s.push_str(&md_verdicts(&verdicts));
    s.push_str(&e4a_report(sec, &grid, &claims));
    s.push_str(&e4b_report(&slippery));
    let (taus, mus, values, cells) = (&grid.taus, &grid.mus, &grid.values, &grid.cells);
    let (e, tenv, lag) = (&slippery.episode, &slippery.env, &slippery.lag);
    let results = json!({
        "verdicts": verdicts,
        "e4a": { "taus": taus, "mus": mus, "episodes_per_cell": sec.episodes,
                 "success_rate": values, "cells": cells,
                 "paper": { "good_region": [0.77, 0.84], "over_tau": [0.84, 0.75], "worst": { "success_rate": 0.63, "mu": 0.2, "tau": 0.45 } } },
        "e4b": { "episode": e.json(), "tracking_error": lag, "mu": tenv.realism.mu, "tau": tenv.realism.tau_linear },
    });
    out.finish(ctx, NAME, inputs, results, &s)
}

/// E4a's grid: PPO-GRU's success in every cell of τ × μ.
struct SuccessGrid {
    /// The environment before the filters are set.
    env: OmniWheelConfig,
    taus: Vec<f32>,
    mus: Vec<f32>,
    /// `values[iy][ix]`: the mean over training seeds at `mus[iy]`, `taus[ix]`.
    values: Vec<Vec<f64>>,
    cells: Vec<Value>,
}

/// The paper's three claims about the grid, read off ours.
struct Claims {
    /// The cells with μ ≥ 0.4 and τ ≤ 0.35, and the range of their success.
    good: Vec<f64>,
    good_lo: f64,
    good_hi: f64,
    /// The mean over μ at the first and at the last τ.
    first_tau: f64,
    last_tau: f64,
    worst_iy: usize,
    worst_ix: usize,
    worst: f64,
}

impl SuccessGrid {
    fn claims(&self) -> Claims {
        let (taus, mus, values) = (&self.taus, &self.mus, &self.values);
        let pick = |f: &dyn Fn(f32, f32) -> bool| -> Vec<f64> {
            mus.iter()
                .enumerate()
                .flat_map(|(iy, &mu)| {
                    taus.iter()
                        .enumerate()
                        .filter(move |(_, tau)| f(**tau, mu))
                        .map(move |(ix, _)| values[iy][ix])
                })
                .collect()
        };
        let range = |xs: &[f64]| {
            let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let good = pick(&|tau, mu| mu >= 0.4 - 1e-4 && tau <= 0.35 + 1e-4);
        let (good_lo, good_hi) = range(&good);
        let col_mean = |ix: usize| values.iter().map(|r| r[ix]).sum::<f64>() / mus.len() as f64;
        let (first_tau, last_tau) = (col_mean(0), col_mean(taus.len() - 1));
        let (worst_iy, worst_ix, worst) = values
            .iter()
            .enumerate()
            .flat_map(|(iy, r)| r.iter().enumerate().map(move |(ix, v)| (iy, ix, *v)))
            .fold((0, 0, f64::INFINITY), |a, b| if b.2 < a.2 { b } else { a });
        Claims {
            good,
            good_lo,
            good_hi,
            first_tau,
            last_tau,
            worst_iy,
            worst_ix,
            worst,
        }
    }
}

impl Claims {
    fn good_text(&self) -> String {
        if self.good.is_empty() {
            "no such cell in this grid".into()
        } else {
            format!("{}–{}", pct(self.good_lo), pct(self.good_hi))
        }
    }

    fn over_tau_text(&self) -> String {
        format!("{} → {}", pct(self.first_tau), pct(self.last_tau))
    }

    fn worst_text(&self, grid: &SuccessGrid) -> String {
        format!(
            "{} at μ = {}, τ = {}",
            pct(self.worst),
            grid.mus[self.worst_iy],
            grid.taus[self.worst_ix]
        )
    }
}

fn pct(v: f64) -> String {
    format!("{:.0}%", 100.0 * v)
}

/// E4a: PPO-GRU's success in every cell of τ × μ; writes the cells' episodes.
fn e4a_grid(
    ctx: &Ctx,
    sec: &SweepFrictionInertia,
    out: &mut Outputs,
    gru: &[Trained],
) -> anyhow::Result<SuccessGrid> {
    let env = ctx.env(&sec.env)?;
    let seeds = ctx.seeds(sec.episodes);
    let (taus, mus) = (sec.taus.values(), sec.mus.values());
    let mut values = vec![vec![f64::NAN; taus.len()]; mus.len()];
    let mut cells = Vec::new();
    let mut csv = EpisodesCsv::default();
    for (iy, &mu) in mus.iter().enumerate() {
        for (ix, &tau) in taus.iter().enumerate() {
            let cell_env = env.with_realism(tau, mu);
            csv.extra = vec![("tau", format!("{tau}")), ("mu", format!("{mu}"))];
            let runs = Run::policies(gru, |s| {
                format!("e4a-ppo-gru-seed{s}-tau{tau:.3}-mu{mu:.3}")
            });
            let row = ctx
                .row(&out.dir, "PPO-GRU", &runs, &cell_env, &seeds, &mut csv)?
                .0;
            values[iy][ix] = row.success_rate.mean;
            cells.push(json!({ "tau": tau, "mu": mu, "row": row }));
        }
    }
    out.text("e4a_episodes.csv", csv.text())?;
    Ok(SuccessGrid {
        env,
        taus,
        mus,
        values,
        cells,
    })
}

/// Fig. 19: the grid as a heatmap.
fn fig19_success_heatmap(
    out: &mut Outputs,
    sec: &SweepFrictionInertia,
    grid: &SuccessGrid,
) -> anyhow::Result<()> {
    let heat = plot::Heatmap {
        title: format!(
            "E4a (Fig. 19): PPO-GRU success, {} episodes per cell and seed",
            sec.episodes
        ),
        x_label: "inertia lag tau (s)".into(),
        y_label: "friction coefficient mu".into(),
        x_values: grid.taus.iter().map(|&v| v as f64).collect(),
        y_values: grid.mus.iter().map(|&v| v as f64).collect(),
        values: grid.values.clone(),
        value_range: (0.0, 1.0),
        cell_text: |v| format!("{:.0}%", 100.0 * v),
        colorbar_label: "success rate".into(),
    };
    out.figure("fig19_success_heatmap", |stem| plot::heatmap(stem, &heat))
}

/// E4b's episode on the slippery floor, and how far the actual velocity stayed from
/// the command.
struct Slippery {
    env: OmniWheelConfig,
    episode: Episode,
    /// RMS of command − actual: `rms_vx`, `rms_vy`, `rms_omega`.
    lag: Value,
}

/// E4b: training seed 0 of PPO-GRU on the slippery floor.
fn e4b_slippery_episode(
    ctx: &Ctx,
    sec: &SweepFrictionInertia,
    gru: &[Trained],
) -> anyhow::Result<Slippery> {
    let env = ctx.env(&sec.trajectory_env)?;
    let e = ctx.trajectory(&gru[0].planner(), &env, sec.trajectory_seed)?;
    let lag = json!({
        "rms_vx": rms(e.steps.iter().map(|s| s.command.vx - s.velocity.vx)),
        "rms_vy": rms(e.steps.iter().map(|s| s.command.vy - s.velocity.vy)),
        "rms_omega": rms(e.steps.iter().map(|s| s.command.omega - s.velocity.omega)),
    });
    Ok(Slippery {
        env,
        episode: e,
        lag,
    })
}

/// Fig. 21–23: commanded against actual v_x, v_y and ω during the E4b episode.
fn fig21_23_commanded_vs_actual(out: &mut Outputs, slippery: &Slippery) -> anyhow::Result<()> {
    let (e, tenv) = (&slippery.episode, &slippery.env);
    let dt = tenv.episode.dt;
    let time: Vec<f64> = e
        .steps
        .iter()
        .map(|s| (s.step as f32 * dt) as f64)
        .collect();
    let pair =
        |name: &str, cmd: &dyn Fn(&TrajectoryStep) -> f32, act: &dyn Fn(&TrajectoryStep) -> f32| {
            let line = |label: &str, f: &dyn Fn(&TrajectoryStep) -> f32| plot::Series {
                name: format!("{name} {label}"),
                points: time
                    .iter()
                    .zip(&e.steps)
                    .map(|(t, s)| (*t, f(s) as f64))
                    .collect(),
                band: vec![],
            };
            plot::LineChart {
                title: name.to_string(),
                x_label: "time (s)".into(),
                y_label: if name == "omega" { "rad/s" } else { "m/s" }.into(),
                series: vec![line("commanded", cmd), line("actual", act)],
                y_range: None,
                hlines: vec![],
            }
        };
    let panels = [
        pair("v_x", &|s| s.command.vx, &|s| s.velocity.vx),
        pair("v_y", &|s| s.command.vy, &|s| s.velocity.vy),
        pair("omega", &|s| s.command.omega, &|s| s.velocity.omega),
    ];
    out.figure("fig21_23_commanded_vs_actual", |stem| {
        plot::stacked_line_charts(
            stem,
            &format!(
                "E4b (Fig. 21-23): commanded vs actual velocity, mu {}, tau {} s",
                tenv.realism.mu, tenv.realism.tau_linear
            ),
            &panels,
        )
    })
}

/// Fig. 20: the E4b episode's path.
fn fig20_slippery_trajectory(out: &mut Outputs, slippery: &Slippery) -> anyhow::Result<()> {
    let (e, tenv) = (&slippery.episode, &slippery.env);
    let dt = tenv.episode.dt;
    let map = map_of(
        &format!(
            "E4b (Fig. 20): PPO-GRU on a slippery floor (mu {}, tau {} s)",
            tenv.realism.mu, tenv.realism.tau_linear
        ),
        &e.scenario,
        vec![plot::PathDraw {
            name: "PPO-GRU".into(),
            points: e.path(),
            marks: e.marks(dt, 5.0),
        }],
        &[],
        dt,
    );
    out.figure("fig20_slippery_trajectory", |stem| {
        plot::map_chart(stem, &map)
    })
}

/// The paper's claims of E4a–E4b.
fn verdicts(grid: &SuccessGrid, claims: &Claims, slippery: &Slippery) -> Vec<Verdict> {
    let (taus, e, lag) = (&grid.taus, &slippery.episode, &slippery.lag);
    let median_tau = taus[taus.len() / 2];
    let rms_total = ["rms_vx", "rms_vy", "rms_omega"]
        .iter()
        .map(|k| lag[*k].as_f64().unwrap_or(0.0))
        .sum::<f64>();
    let Claims {
        good,
        good_lo,
        good_hi,
        first_tau,
        last_tau,
        worst_iy,
        worst_ix,
        ..
    } = claims;
    vec![
        Verdict::new(
            "E4a",
            "success stays in 77–84% wherever μ ≥ 0.4 and τ ≤ 0.35",
            "77–84%",
            claims.good_text(),
            !good.is_empty() && *good_lo >= 0.77 - 1e-9 && *good_hi <= 0.84 + 1e-9,
        ),
        Verdict::new(
            "E4a",
            "success falls as the lag τ grows",
            "84% → 75%",
            claims.over_tau_text(),
            last_tau < first_tau,
        ),
        Verdict::new(
            "E4a",
            "the worst cell has the least friction and a long lag",
            "63% at μ = 0.2, τ = 0.45",
            claims.worst_text(grid),
            *worst_iy == 0 && taus[*worst_ix] >= median_tau,
        ),
        Verdict::new(
            "E4b",
            "on the slippery floor the actual velocity lags the command, and the run still succeeds",
            "smooth path, actual lags command",
            format!(
                "{}; RMS command − actual {:.2}",
                if e.record.success {
                    "succeeds"
                } else {
                    "fails"
                },
                rms_total
            ),
            e.record.success && rms_total > 0.0,
        ),
    ]
}

/// The report's E4a section: the claims, the grid, Fig. 19.
fn e4a_report(sec: &SweepFrictionInertia, grid: &SuccessGrid, claims: &Claims) -> String {
    let (taus, mus, values) = (&grid.taus, &grid.mus, &grid.values);
    let mut s = String::from("## E4a — success over τ × μ (Fig. 19)\n\n");
    s.push_str(&md_table(
        &["claim", "ours", "paper"],
        &[
            vec![
                "cells with μ ≥ 0.4, τ ≤ 0.35".into(),
                claims.good_text(),
                "77–84%".into(),
            ],
            vec![
                format!(
                    "mean over μ at τ = {} and at τ = {}",
                    taus[0],
                    taus[taus.len() - 1]
                ),
                claims.over_tau_text(),
                "84% → 75%".into(),
            ],
            vec![
                "worst cell".into(),
                claims.worst_text(grid),
                "63% at μ = 0.2, τ = 0.45".into(),
            ],
        ],
    ));
    let mut grid_rows = Vec::new();
    for (iy, mu) in mus.iter().enumerate().rev() {
        let mut r = vec![format!("μ = {mu}")];
        r.extend(values[iy].iter().map(|v| pct(*v)));
        grid_rows.push(r);
    }
    let header: Vec<String> = std::iter::once(String::new())
        .chain(taus.iter().map(|t| format!("τ = {t}")))
        .collect();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    s.push_str(&md_table(&header, &grid_rows));
    s.push_str(&format!(
        "{} episodes of `{}` per cell and training seed (mean over seeds shown); the policy never saw \
         the filters in training. Slip noise σ = {:?}.\n\n",
        sec.episodes, sec.env, grid.env.realism.slip_sigma
    ));
    s.push_str(&md_figure("fig19_success_heatmap", "Success over τ × μ"));
    s
}

/// The report's E4b section: the episode and its figures.
fn e4b_report(slippery: &Slippery) -> String {
    let (e, lag) = (&slippery.episode, &slippery.lag);
    let mut s = String::from("## E4b — a slippery floor (Fig. 20–23)\n\n");
    s.push_str(&md_table(
        &[
            "success",
            "collisions",
            "targets",
            "path (m)",
            "RMS cmd − actual v_x, v_y (m/s), ω (rad/s)",
        ],
        &[vec![
            if e.record.success { "yes" } else { "no" }.into(),
            e.record.collisions.to_string(),
            format!("{}/{}", e.record.targets_reached, e.record.targets),
            format!("{:.1}", e.record.path_length),
            format!(
                "{:.2}, {:.2}, {:.2}",
                lag["rms_vx"].as_f64().unwrap_or(f64::NAN),
                lag["rms_vy"].as_f64().unwrap_or(f64::NAN),
                lag["rms_omega"].as_f64().unwrap_or(f64::NAN)
            ),
        ]],
    ));
    s.push_str("Paper: a smooth path; the actual speed lags the command.\n\n");
    s.push_str(&md_figure(
        "fig20_slippery_trajectory",
        "The slippery-floor episode",
    ));
    s.push_str(&md_figure(
        "fig21_23_commanded_vs_actual",
        "Commanded against actual v_x, v_y and ω",
    ));
    s
}
