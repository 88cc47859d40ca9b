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
use crate::stats::{Count, first_order_tau, lag_at_peak, slope_interval};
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
                 "trend": { "slope_per_s": claims.slope, "slope_ci95": claims.slope_ci },
                 "near_worst": claims.near_worst.iter().map(|&(iy, ix)| json!({ "mu": mus[iy], "tau": taus[ix] })).collect::<Vec<_>>(),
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
    /// `counts[iy][ix]`: each training seed's successes in that cell.
    counts: Vec<Vec<Vec<Count>>>,
    seeds: usize,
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
    /// Least-squares slope of the mean over μ against τ (success per second of lag), and
    /// its seed-aware 95% interval.
    slope: f64,
    slope_ci: (f64, f64),
    worst_iy: usize,
    worst_ix: usize,
    worst: f64,
    /// The cells within one episode of the worst (its own included), as (iy, ix): a
    /// one-episode margin decides nothing.
    near_worst: Vec<(usize, usize)>,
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
        let hits =
            |iy: usize, ix: usize| -> u32 { self.counts[iy][ix].iter().map(|c| c.hits).sum() };
        let worst_hits = hits(worst_iy, worst_ix);
        let near_worst = (0..mus.len())
            .flat_map(|iy| (0..taus.len()).map(move |ix| (iy, ix)))
            .filter(|&(iy, ix)| hits(iy, ix) <= worst_hits + 1)
            .collect();
        let x: Vec<f64> = taus.iter().map(|&t| t as f64).collect();
        let columns: Vec<Vec<Vec<Count>>> = (0..taus.len())
            .map(|ix| {
                (0..mus.len())
                    .map(|iy| self.counts[iy][ix].clone())
                    .collect()
            })
            .collect();
        let (slope, slope_ci) = slope_interval(&x, &columns);
        Claims {
            good,
            good_lo,
            good_hi,
            first_tau,
            last_tau,
            slope,
            slope_ci,
            worst_iy,
            worst_ix,
            worst,
            near_worst,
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
        format!(
            "{} → {}; slope {:+.1} points/s [{:+.1}, {:+.1}]",
            pct(self.first_tau),
            pct(self.last_tau),
            100.0 * self.slope,
            100.0 * self.slope_ci.0,
            100.0 * self.slope_ci.1
        )
    }

    fn worst_text(&self, grid: &SuccessGrid) -> String {
        let ties: Vec<String> = self
            .near_worst
            .iter()
            .filter(|&&c| c != (self.worst_iy, self.worst_ix))
            .map(|&(iy, ix)| format!("μ = {}, τ = {}", grid.mus[iy], grid.taus[ix]))
            .collect();
        format!(
            "{:.1}% at μ = {}, τ = {}{}",
            100.0 * self.worst,
            grid.mus[self.worst_iy],
            grid.taus[self.worst_ix],
            if ties.is_empty() {
                String::new()
            } else {
                format!("; within one episode of it: {}", ties.join("; "))
            }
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
    let mut counts = vec![vec![Vec::new(); taus.len()]; mus.len()];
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
            counts[iy][ix] = row.runs.clone();
            cells.push(json!({ "tau": tau, "mu": mu, "row": row }));
        }
    }
    out.text("e4a_episodes.csv", csv.text())?;
    Ok(SuccessGrid {
        env,
        taus,
        mus,
        values,
        counts,
        seeds: gru.len(),
        cells,
    })
}

/// Fig. 19: the grid as a heatmap.
fn fig19_success_heatmap(
    out: &mut Outputs,
    sec: &SweepFrictionInertia,
    grid: &SuccessGrid,
) -> anyhow::Result<()> {
    // The colours span the data: a 90-96% grid on a 0-100% scale reads as flat.
    let (lo, hi) = grid
        .values
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let pad = ((hi - lo) * 0.05).max(0.005);
    let heat = plot::Heatmap {
        // The colour bar gives the range; the title says what a cell is.
        title: format!(
            "E4a (Fig. 19): PPO-GRU success, mean of {} seeds x {} episodes",
            grid.seeds, sec.episodes
        ),
        x_label: "inertia lag tau (s)".into(),
        y_label: "friction coefficient mu".into(),
        x_values: grid.taus.iter().map(|&v| v as f64).collect(),
        y_values: grid.mus.iter().map(|&v| v as f64).collect(),
        values: grid.values.clone(),
        value_range: ((lo - pad).max(0.0), (hi + pad).min(1.0)),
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
    let dt = env.episode.dt as f64;
    let series = |f: &dyn Fn(&TrajectoryStep) -> f32| -> Vec<f64> {
        e.steps.iter().map(|s| f(s) as f64).collect()
    };
    // The delay each quantity's actual value shows behind its command, read up to four
    // time constants back.
    let delay =
        |tau: f32, cmd: &dyn Fn(&TrajectoryStep) -> f32, act: &dyn Fn(&TrajectoryStep) -> f32| {
            let max_lag = ((4.0 * tau as f64 / dt).ceil() as usize).max(5);
            lag_at_peak(&series(cmd), &series(act), dt, max_lag)
        };
    let fit = |cmd: &dyn Fn(&TrajectoryStep) -> f32, act: &dyn Fn(&TrajectoryStep) -> f32| {
        first_order_tau(&series(cmd), &series(act), dt)
    };
    let (tl, ta) = (env.realism.tau_linear, env.realism.tau_angular);
    let lag = json!({
        "rms_vx": rms(e.steps.iter().map(|s| s.command.vx - s.velocity.vx)),
        "rms_vy": rms(e.steps.iter().map(|s| s.command.vy - s.velocity.vy)),
        "rms_omega": rms(e.steps.iter().map(|s| s.command.omega - s.velocity.omega)),
        "lag_vx_s": delay(tl, &|s| s.command.vx, &|s| s.velocity.vx),
        "lag_vy_s": delay(tl, &|s| s.command.vy, &|s| s.velocity.vy),
        "lag_omega_s": delay(ta, &|s| s.command.omega, &|s| s.velocity.omega),
        "tau_fit_vx_s": fit(&|s| s.command.vx, &|s| s.velocity.vx),
        "tau_fit_vy_s": fit(&|s| s.command.vy, &|s| s.velocity.vy),
        "tau_fit_omega_s": fit(&|s| s.command.omega, &|s| s.velocity.omega),
        "tau_linear_s": tl,
        "tau_angular_s": ta,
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
    let Claims {
        good,
        good_lo,
        good_hi,
        slope_ci,
        near_worst,
        ..
    } = claims;
    let (lags_hold, lags_text) = lags_verdict(lag);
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
            "success falls as the lag τ grows (least-squares slope over τ of the mean over μ, \
             its seed-aware 95% interval below 0)",
            "84% → 75%",
            claims.over_tau_text(),
            slope_ci.1 < 0.0,
        ),
        Verdict::new(
            "E4a",
            "the worst cell has the least friction and a long lag (so does every cell within \
             one episode of it: μ the grid's lowest, τ at least its median)",
            "63% at μ = 0.2, τ = 0.45",
            claims.worst_text(grid),
            near_worst
                .iter()
                .all(|&(iy, ix)| iy == 0 && taus[ix] >= median_tau),
        ),
        Verdict::new(
            "E4b",
            "on the slippery floor the actual velocity lags the command (the time constant of \
             the best first-order fit of actual to command at least τ/2, in each of v_x, v_y \
             and ω whose command varies), and the run still succeeds",
            "smooth path, actual lags command",
            format!(
                "{}; {lags_text}",
                if e.record.success {
                    "succeeds"
                } else {
                    "fails"
                }
            ),
            e.record.success && lags_hold,
        ),
    ]
}

/// Whether every quantity whose command varies lags it by at least half its filter's
/// time constant, read as the time constant of the best first-order fit; the lags as
/// text (the fit, and the cross-covariance peak beside it).
fn lags_verdict(lag: &Value) -> (bool, String) {
    let (tl, ta) = (
        lag["tau_linear_s"].as_f64().unwrap_or(f64::NAN),
        lag["tau_angular_s"].as_f64().unwrap_or(f64::NAN),
    );
    let read: Vec<(&str, Option<f64>, Option<f64>, f64)> =
        [("v_x", "vx", tl), ("v_y", "vy", tl), ("ω", "omega", ta)]
            .into_iter()
            .map(|(name, key, tau)| {
                (
                    name,
                    lag[format!("tau_fit_{key}_s")].as_f64(),
                    lag[format!("lag_{key}_s")].as_f64(),
                    tau,
                )
            })
            .collect();
    let measured: Vec<_> = read.iter().filter(|r| r.1.is_some()).collect();
    let holds = !measured.is_empty()
        && measured
            .iter()
            .all(|(_, fit, _, tau)| fit.is_some_and(|f| f >= tau / 2.0 - 1e-9));
    let text = read
        .iter()
        .map(|(name, fit, peak, tau)| match fit {
            Some(f) => format!(
                "{name} lags with a fitted τ of {f:.2} s (filter τ = {tau:.2} s; cross-covariance \
                 peak at {})",
                peak.map_or("—".into(), |p| format!("{p:.1} s"))
            ),
            None => format!("{name}: command constant or no lag fitted"),
        })
        .collect::<Vec<_>>()
        .join("; ");
    (holds, text)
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
            "fitted first-order τ v_x, v_y, ω (s)",
            "cross-covariance peak v_x, v_y, ω (s)",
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
            ["tau_fit_vx_s", "tau_fit_vy_s", "tau_fit_omega_s"]
                .map(|k| lag[k].as_f64().map_or("—".into(), |l| format!("{l:.2}")))
                .join(", "),
            ["lag_vx_s", "lag_vy_s", "lag_omega_s"]
                .map(|k| lag[k].as_f64().map_or("—".into(), |l| format!("{l:.1}")))
                .join(", "),
        ]],
    ));
    s.push_str(
        "Paper: a smooth path; the actual speed lags the command. The fitted τ is the time \
         constant of the first-order lag that best maps the command to the actual value \
         (least squares of each step's change against command − actual); the claim asks for at \
         least τ/2 in each quantity whose command varies. The cross-covariance peak (up to four \
         time constants) is shown beside it: it reads 0 for a command that changes every step, \
         since a first-order filter's impulse response peaks at lag 0.\n\n",
    );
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

#[cfg(test)]
mod tests {
    use super::lags_verdict;
    use serde_json::json;

    #[test]
    fn e4b_fails_when_the_actual_velocity_does_not_lag() {
        let lag = |vx: Option<f64>, vy: Option<f64>, w: Option<f64>| {
            json!({ "tau_fit_vx_s": vx, "tau_fit_vy_s": vy, "tau_fit_omega_s": w,
                    "lag_vx_s": 0.0, "tau_linear_s": 0.4, "tau_angular_s": 0.4 })
        };
        assert!(lags_verdict(&lag(Some(0.3), Some(0.2), Some(0.4))).0);
        // One step's worth in v_y: the filters did nothing there.
        let (holds, text) = lags_verdict(&lag(Some(0.3), Some(0.1), Some(0.4)));
        assert!(!holds, "{text}");
        // A constant command is not judged, but nothing measured is no evidence.
        assert!(lags_verdict(&lag(Some(0.3), None, Some(0.3))).0);
        assert!(!lags_verdict(&lag(None, None, None)).0);
    }
}
