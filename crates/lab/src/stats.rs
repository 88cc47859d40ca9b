//! The figures of a table: the spread of a per-seed quantity over training seeds, a
//! planner's row (per-seed spreads beside the pooled episodes), how failed episodes
//! failed, and success bars for a row's figure.

use crate::markdown::md_table;
use omninav_env::harness::{EpisodeRecord, FailureKind, Stat, Summary};
use omninav_plot as plot;
use serde::{Deserialize, Serialize};

/// Spread of a per-seed quantity: mean, sample std and a Student-t 95% interval (few
/// seeds make the normal 1.96 far too narrow).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub ci95: (f64, f64),
    pub values: Vec<f64>,
}

impl Spread {
    pub fn of(values: &[f64]) -> Self {
        let s = Stat::of(values);
        let n = values.len();
        let half = if n > 1 {
            t_quantile_975(n - 1) * s.std / (n as f64).sqrt()
        } else {
            0.0
        };
        Self {
            mean: s.mean,
            std: s.std,
            ci95: (s.mean - half, s.mean + half),
            values: values.to_vec(),
        }
    }
}

/// The 97.5% quantile of Student's t with `df` degrees of freedom.
pub fn t_quantile_975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        _ => 1.96,
    }
}

/// One planner's row of a table: the episodes of each training seed summarised, the
/// spread of the per-seed figures, and every episode pooled.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub planner: String,
    pub seeds: usize,
    pub episodes_per_seed: usize,
    pub success_rate: Spread,
    pub reward: Spread,
    pub collisions: Spread,
    pub mean_linear_speed: Spread,
    pub path_length: Spread,
    pub pooled: Summary,
    /// How the failed episodes, pooled over training seeds, failed.
    #[serde(default)]
    pub failures: FailureKinds,
}

/// What a batch's failed episodes did, in the two forms the reports give: counts by
/// kind of failure (Tables 6 and 7; every [`Row`] keeps them) and shares and means of
/// how they drove (the protocol study). Both parts come from one choice of which
/// episodes failed.
#[derive(Clone, Copy, Debug)]
pub struct Failures {
    pub kinds: FailureKinds,
    pub shares: FailureShares,
}

/// How a batch's failed episodes failed. The kinds overlap: an episode can touch a mover
/// and later time out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FailureKinds {
    pub episodes: usize,
    pub failed: usize,
    /// Failed although every target was reached: a contact on the way.
    pub all_targets_reached: usize,
    /// Some step in contact with a mover.
    pub touched_mover: usize,
    /// Some step in contact with a wall or a static obstacle.
    pub touched_fixed: usize,
    /// Ran out of steps.
    pub timed_out: usize,
    /// The controller could not start.
    pub errors: usize,
}

/// How a batch's failed episodes drove; NaN where no episode failed.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FailureShares {
    pub episodes: usize,
    pub failed: usize,
    /// Shares of the failed episodes.
    pub timed_out: f64,
    pub collided: f64,
    /// Mean over failed episodes of: idle steps / steps, targets reached / targets,
    /// mean linear speed (m/s), turning per metre of path (rad/m).
    pub idle_share: f64,
    pub targets_share: f64,
    pub speed: f64,
    pub turning_per_m: f64,
}

impl Failures {
    pub fn of(records: &[EpisodeRecord]) -> Self {
        let failed: Vec<&EpisodeRecord> = records.iter().filter(|r| !r.success).collect();
        let count = |k: FailureKind| failed.iter().filter(|r| k.shown_by(r)).count();
        let n = failed.len().max(1) as f64;
        let mean = |g: &dyn Fn(&EpisodeRecord) -> f64| {
            if failed.is_empty() {
                f64::NAN
            } else {
                failed.iter().map(|r| g(r)).sum::<f64>() / n
            }
        };
        Self {
            kinds: FailureKinds {
                episodes: records.len(),
                failed: failed.len(),
                all_targets_reached: count(FailureKind::AllTargetsReached),
                touched_mover: count(FailureKind::TouchedMover),
                touched_fixed: count(FailureKind::TouchedFixed),
                timed_out: count(FailureKind::TimedOut),
                errors: count(FailureKind::Error),
            },
            shares: FailureShares {
                episodes: records.len(),
                failed: failed.len(),
                timed_out: mean(&|r| f64::from(u8::from(r.timed_out))),
                collided: mean(&|r| f64::from(u8::from(r.collisions > 0))),
                idle_share: mean(&|r| r.idle_steps as f64 / r.steps.max(1) as f64),
                targets_share: mean(&|r| r.targets_reached as f64 / r.targets.max(1) as f64),
                speed: mean(&|r| r.mean_linear_speed as f64),
                turning_per_m: mean(&|r| r.turning as f64 / r.path_length.max(0.1) as f64),
            },
        }
    }
}

impl FailureKinds {
    /// A markdown table of the rows' failure kinds, counts of pooled episodes.
    pub fn table(rows: &[Row]) -> String {
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let f = &r.failures;
                let mut cells = vec![r.planner.clone(), format!("{} of {}", f.failed, f.episodes)];
                cells.extend(
                    [
                        f.all_targets_reached,
                        f.touched_mover,
                        f.touched_fixed,
                        f.timed_out,
                    ]
                    .map(|n| n.to_string()),
                );
                cells
            })
            .collect();
        md_table(
            &[
                "planner",
                "failed",
                FailureKind::AllTargetsReached.label(),
                FailureKind::TouchedMover.label(),
                FailureKind::TouchedFixed.label(),
                FailureKind::TimedOut.label(),
            ],
            &body,
        )
    }
}

impl Row {
    /// `runs[k]` holds the records of training seed k (one run for a planner without
    /// training seeds).
    pub fn of(planner: &str, runs: &[Vec<EpisodeRecord>]) -> Self {
        let per: Vec<Summary> = runs.iter().map(|r| Summary::of(planner, r)).collect();
        let spread =
            |f: &dyn Fn(&Summary) -> f64| Spread::of(&per.iter().map(f).collect::<Vec<_>>());
        let all: Vec<EpisodeRecord> = runs.iter().flatten().cloned().collect();
        Self {
            planner: planner.to_string(),
            seeds: runs.len(),
            episodes_per_seed: runs.first().map_or(0, Vec::len),
            success_rate: spread(&|s| s.success_rate.mean),
            reward: spread(&|s| s.reward.mean),
            collisions: spread(&|s| s.collisions.mean),
            mean_linear_speed: spread(&|s| s.mean_linear_speed.mean),
            path_length: spread(&|s| s.path_length.mean),
            pooled: Summary::of(planner, &all),
            failures: Failures::of(&all).kinds,
        }
    }

    /// "96.0% ± 2.0 [91.2–98.4]": mean over seeds ± their std, then the pooled
    /// episodes' Wilson interval.
    pub fn success_text(&self) -> String {
        let ci = self.pooled.success_rate.ci95;
        if self.seeds > 1 {
            format!(
                "{:.1}% ± {:.1} [{:.1}–{:.1}]",
                100.0 * self.success_rate.mean,
                100.0 * self.success_rate.std,
                100.0 * ci.0,
                100.0 * ci.1
            )
        } else {
            format!(
                "{:.1}% [{:.1}–{:.1}]",
                100.0 * self.success_rate.mean,
                100.0 * ci.0,
                100.0 * ci.1
            )
        }
    }

    /// Whether this row's success rate is above `other`'s beyond chance: the pooled
    /// 95% intervals do not overlap.
    pub fn clearly_above(&self, other: &Row) -> bool {
        self.pooled.success_rate.ci95.0 > other.pooled.success_rate.ci95.1
    }

    /// This row against `other` beyond chance: `Greater` or `Less` when the pooled 95%
    /// intervals are apart, `None` when they overlap.
    pub fn apart(&self, other: &Row) -> Option<std::cmp::Ordering> {
        if self.clearly_above(other) {
            Some(std::cmp::Ordering::Greater)
        } else if other.clearly_above(self) {
            Some(std::cmp::Ordering::Less)
        } else {
            None
        }
    }

    pub fn pm(spread: &Spread, pooled: &Stat, digits: usize) -> String {
        if spread.values.len() > 1 {
            format!(
                "{:.*} ± {:.*} (seeds)",
                digits, spread.mean, digits, spread.std
            )
        } else {
            format!(
                "{:.*} ± {:.*} (episodes)",
                digits, spread.mean, digits, pooled.std
            )
        }
    }
}

/// Success-rate bars of table rows (percent, pooled 95% interval), with the paper's
/// rate from `paper(planner)` where it has one.
pub fn success_bars(rows: &[Row], paper: impl Fn(&str) -> Option<f64>) -> Vec<plot::Bar> {
    rows.iter()
        .map(|r| plot::Bar {
            label: r.planner.clone(),
            value: 100.0 * r.success_rate.mean,
            ci: Some((
                100.0 * r.pooled.success_rate.ci95.0,
                100.0 * r.pooled.success_rate.ci95.1,
            )),
            reference: paper(&r.planner).map(|p| 100.0 * p),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_interval_by_hand() {
        let s = Spread::of(&[0.9, 0.8]);
        assert!((s.mean - 0.85).abs() < 1e-12);
        let std = (0.005f64).sqrt();
        assert!((s.std - std).abs() < 1e-12);
        let half = 12.706 * std / 2f64.sqrt();
        assert!((s.ci95.1 - (0.85 + half)).abs() < 1e-9, "{s:?}");
        let one = Spread::of(&[0.5]);
        assert_eq!((one.std, one.ci95), (0.0, (0.5, 0.5)));
        assert_eq!(t_quantile_975(2), 4.303);
        assert_eq!(t_quantile_975(100), 1.96);
    }

    fn rec(seed: u64, success: bool) -> EpisodeRecord {
        EpisodeRecord {
            seed,
            success,
            collisions: u32::from(!success),
            targets_reached: 1,
            targets: 1,
            steps: 10,
            reward: if success { 100.0 } else { 0.0 },
            terms: Default::default(),
            path_length: 1.0,
            timed_out: !success,
            contact_steps: 0,
            mover_contact_steps: 0,
            idle_steps: 0,
            turning: 0.0,
            mean_linear_speed: 1.0,
            mean_heading_error: 0.0,
            mean_plan_us: 0.0,
            max_plan_us: 0.0,
            error: None,
        }
    }

    #[test]
    fn a_row_pools_episodes_and_spreads_over_seeds() {
        let runs = vec![
            vec![rec(0, true), rec(1, true), rec(2, false), rec(3, true)],
            vec![rec(0, true), rec(1, false), rec(2, false), rec(3, false)],
        ];
        let row = Row::of("X", &runs);
        assert_eq!(row.success_rate.values, vec![0.75, 0.25]);
        assert_eq!(row.pooled.episodes, 8);
        assert_eq!(row.pooled.success_rate.mean, 0.5);
        assert_eq!(row.reward.values, vec![75.0, 25.0]);
        assert!(
            row.success_text().starts_with("50.0% ± 35.4 ["),
            "{}",
            row.success_text()
        );
    }

    #[test]
    fn failures_by_hand_both_ways() {
        // Stuck: timed out short of the target, idle half the time, turning on the spot.
        let mut stuck = rec(1, false);
        stuck.targets_reached = 0;
        stuck.idle_steps = 5;
        stuck.turning = 2.0;
        // Reached the target but brushed a mover and a wall on the way.
        let mut brushed = rec(2, false);
        brushed.timed_out = false;
        brushed.contact_steps = 3;
        brushed.mover_contact_steps = 1;
        let f = Failures::of(&[rec(0, true), stuck, brushed]);
        assert_eq!(
            f.kinds,
            FailureKinds {
                episodes: 3,
                failed: 2,
                all_targets_reached: 1,
                touched_mover: 1,
                touched_fixed: 1,
                timed_out: 1,
                errors: 0,
            }
        );
        let s = f.shares;
        assert_eq!((s.episodes, s.failed), (3, 2));
        assert_eq!((s.timed_out, s.collided), (0.5, 1.0));
        assert_eq!((s.idle_share, s.targets_share), (0.25, 0.5));
        assert_eq!((s.speed, s.turning_per_m), (1.0, 1.0));
        // Nothing failed: no counts, and no mean over an empty set.
        let none = Failures::of(&[rec(0, true)]);
        assert_eq!(none.kinds.failed, 0);
        assert!(none.shares.timed_out.is_nan() && none.shares.speed.is_nan());
    }
}
