//! The figures of a table: the spread of a per-seed quantity over training seeds, a
//! planner's row (per-seed spreads beside the pooled episodes), the seed-aware interval
//! of a success rate and of a difference between two rows, how failed episodes failed,
//! and success bars for a row's figure.
//!
//! Verdicts compare rows at the seed level ([`Row::compare`]): a policy's training seeds
//! are the runs, and its episodes are nested in them. The interval is a two-stage
//! bootstrap (resample the seeds, then each drawn seed's episodes), which accounts for
//! both the spread between training seeds and the episodes' chance; a planner without
//! training seeds is one run, and its interval is the episodes' bootstrap. The pooled
//! Wilson interval, which treats every episode as independent, stays beside it in the
//! tables.

use crate::markdown::md_table;
use omninav_env::harness::{EpisodeRecord, FailureKind, Stat, Summary};
use omninav_plot as plot;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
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

/// How many of one run's episodes show an outcome (a success, or a collision): a run is
/// a training seed of a policy, or the one run of a planner without training seeds. For
/// a 0/1 outcome the count is all a bootstrap of the run's episodes needs, so a
/// published summary is enough to recompute every interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Count {
    pub hits: u32,
    pub episodes: u32,
}

impl Count {
    /// The episodes of `records` for which `outcome` holds.
    pub fn of(records: &[EpisodeRecord], outcome: impl Fn(&EpisodeRecord) -> bool) -> Self {
        Self {
            hits: records.iter().filter(|r| outcome(r)).count() as u32,
            episodes: records.len() as u32,
        }
    }

    pub fn rate(self) -> f64 {
        self.hits as f64 / self.episodes.max(1) as f64
    }
}

/// Resamples behind every bootstrap interval.
pub const RESAMPLES: usize = 4000;
/// The bootstrap's fixed seed: the same counts give the same interval on any machine
/// (integer draws only, no floating point in the sampling).
const BOOTSTRAP_SEED: u64 = 0x5eed_b007;

/// One run's rate after drawing its episodes with replacement (the hits counted first,
/// so a draw below `hits` is a hit).
fn resampled_rate(run: Count, rng: &mut ChaCha8Rng) -> f64 {
    let n = run.episodes.max(1);
    let hits = (0..run.episodes)
        .filter(|_| rng.random_range(0..n) < run.hits)
        .count();
    hits as f64 / n as f64
}

/// One two-stage draw of the mean success rate over runs: `runs.len()` runs drawn with
/// replacement, then each drawn run's episodes drawn with replacement.
fn draw(runs: &[Count], rng: &mut ChaCha8Rng) -> f64 {
    let k = runs.len();
    let mut total = 0.0;
    for _ in 0..k {
        let run = runs[rng.random_range(0..k)];
        total += resampled_rate(run, rng);
    }
    total / k as f64
}

/// The 2.5th and 97.5th percentiles of sorted draws.
fn percentiles(mut xs: Vec<f64>) -> (f64, f64) {
    xs.sort_by(f64::total_cmp);
    let at = |q: f64| xs[((q * (xs.len() - 1) as f64).round() as usize).min(xs.len() - 1)];
    (at(0.025), at(0.975))
}

/// Seed-aware 95% interval of the mean success rate over runs: a percentile interval
/// of [`RESAMPLES`] two-stage bootstrap draws (runs, then episodes within each run).
/// `(NaN, NaN)` without runs.
pub fn seed_interval(runs: &[Count]) -> (f64, f64) {
    if runs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED);
    percentiles((0..RESAMPLES).map(|_| draw(runs, &mut rng)).collect())
}

/// Seed-aware 95% interval of `rate(a) − rate(b)`, the two sides resampled
/// independently as in [`seed_interval`].
pub fn difference_interval(a: &[Count], b: &[Count]) -> (f64, f64) {
    if a.is_empty() || b.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED ^ 0xd1ff);
    percentiles(
        (0..RESAMPLES)
            .map(|_| draw(a, &mut rng) - draw(b, &mut rng))
            .collect(),
    )
}

/// Least-squares slope of `y` over `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// A grid's trend: the least-squares slope over `x` of the success rate averaged over the
/// grid's other axis and over training seeds, with its seed-aware 95% interval.
/// `cells[j][m]` holds the runs (the same training seeds, in the same order) of the cell
/// at `x[j]` and row `m`. A bootstrap draw resamples the training seeds once for the
/// whole grid (a seed is one policy everywhere), then every cell's episodes.
pub fn slope_interval(x: &[f64], cells: &[Vec<Vec<Count>>]) -> (f64, (f64, f64)) {
    let mean_at = |j: usize, seeds: &[usize], draw: &mut dyn FnMut(Count) -> f64| {
        let col = &cells[j];
        col.iter()
            .map(|runs| seeds.iter().map(|&k| draw(runs[k])).sum::<f64>() / seeds.len() as f64)
            .sum::<f64>()
            / col.len() as f64
    };
    let k = cells.first().and_then(|c| c.first()).map_or(0, Vec::len);
    if x.len() < 2 || k == 0 {
        return (f64::NAN, (f64::NAN, f64::NAN));
    }
    let all: Vec<usize> = (0..k).collect();
    let point: Vec<f64> = (0..x.len())
        .map(|j| mean_at(j, &all, &mut |c: Count| c.rate()))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED ^ 0x510e);
    let draws: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            let seeds: Vec<usize> = (0..k).map(|_| rng.random_range(0..k)).collect();
            let ys: Vec<f64> = (0..x.len())
                .map(|j| mean_at(j, &seeds, &mut |c: Count| resampled_rate(c, &mut rng)))
                .collect();
            slope(x, &ys)
        })
        .collect();
    (slope(x, &point), percentiles(draws))
}

/// Whether the first `n` values of a command vary by less than `1e-3` of their units
/// (standard deviation): too little for any lag to be read from them.
fn barely_varies(command: &[f64], n: usize) -> bool {
    let mean = command[..n].iter().sum::<f64>() / n as f64;
    let var = command[..n].iter().map(|c| (c - mean).powi(2)).sum::<f64>() / n as f64;
    var.sqrt() < 1e-3
}

/// The delay (s) at which `actual` best follows `command`: the lag in `0..=max_lag`
/// steps that maximises their cross-covariance, times `dt`. `None` when the command
/// barely varies (standard deviation under `1e-3` of its units): no lag can be read.
pub fn lag_at_peak(command: &[f64], actual: &[f64], dt: f64, max_lag: usize) -> Option<f64> {
    let n = command.len().min(actual.len());
    if n < 2 {
        return None;
    }
    if barely_varies(command, n) {
        return None;
    }
    let mean = |v: &[f64]| v[..n].iter().sum::<f64>() / n as f64;
    let (mc, ma) = (mean(command), mean(actual));
    (0..=max_lag.min(n - 1))
        .map(|lag| {
            let cov: f64 = (0..n - lag)
                .map(|t| (command[t] - mc) * (actual[t + lag] - ma))
                .sum::<f64>()
                / (n - lag) as f64;
            (lag, cov)
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(lag, _)| lag as f64 * dt)
}

/// The time constant (s) of the first-order lag that best maps `command` to `actual`:
/// the least-squares `k` of `actual[t] − actual[t−1] = k · (command[t] − actual[t−1])`,
/// as `dt / k`. Unlike the cross-covariance peak, it does not read 0 when the command
/// changes step to step (a first-order filter's impulse response peaks at lag 0). `None`
/// when the command barely varies or the fit finds no lag (`k ≤ 0`).
pub fn first_order_tau(command: &[f64], actual: &[f64], dt: f64) -> Option<f64> {
    let n = command.len().min(actual.len());
    if n < 3 {
        return None;
    }
    if barely_varies(command, n) {
        return None;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for t in 1..n {
        let gap = command[t] - actual[t - 1];
        num += (actual[t] - actual[t - 1]) * gap;
        den += gap * gap;
    }
    let k = num / den;
    (den > 0.0 && k > 0.0).then(|| dt / k)
}

/// Interquartile mean, rliable's IQM: the mean of what is left after dropping
/// ⌊n/4⌋ values at each end (scipy's `trim_mean(x, 0.25)`).
pub fn iqm(values: &[f64]) -> f64 {
    let mut xs = values.to_vec();
    xs.sort_by(f64::total_cmp);
    let cut = xs.len() / 4;
    let kept = &xs[cut..xs.len() - cut];
    kept.iter().sum::<f64>() / kept.len().max(1) as f64
}

/// Fewest runs for which a row reports an IQM: with fewer, nothing is trimmed and the
/// IQM is the mean.
pub const IQM_MIN_RUNS: usize = 4;

/// The equivalence margin of every "no difference" claim: two success rates are the
/// same when the seed-aware 95% interval of their difference lies within ± 5 points.
pub const EQUIVALENCE_MARGIN: f64 = 0.05;

/// Two rows' success rates compared at the seed level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    /// Above beyond chance: the seed-aware interval of the difference is above 0 and the
    /// pooled Wilson intervals are apart.
    Above,
    Below,
    /// The difference's interval lies within ± the claim's equivalence margin.
    Equivalent,
    /// Neither apart nor shown equivalent.
    Inconclusive,
}

impl Comparison {
    pub fn text(self) -> &'static str {
        match self {
            Comparison::Above => "clearly above",
            Comparison::Below => "clearly below",
            Comparison::Equivalent => "equivalent (within the margin)",
            Comparison::Inconclusive => "inconclusive",
        }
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
    /// Each run's success count, in training-seed order.
    #[serde(default)]
    pub runs: Vec<Count>,
    /// Each run's count of episodes with at least one collision.
    #[serde(default)]
    pub collided: Vec<Count>,
    /// Seed-aware 95% interval of the success rate ([`seed_interval`]).
    #[serde(default = "nan_pair")]
    pub seed_ci95: (f64, f64),
    /// IQM of the per-seed success rates, with at least [`IQM_MIN_RUNS`] runs.
    #[serde(default)]
    pub iqm: Option<f64>,
    /// One outcome per run: the scene, start and actions are fixed, so every episode of a
    /// run is the same episode and copies would make no interval.
    #[serde(default)]
    pub deterministic: bool,
}

fn nan_pair() -> (f64, f64) {
    (f64::NAN, f64::NAN)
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
            seed_ci95: nan_pair(),
            iqm: None,
            runs: runs.iter().map(|r| Count::of(r, |e| e.success)).collect(),
            collided: runs
                .iter()
                .map(|r| Count::of(r, |e| e.collisions > 0))
                .collect(),
            deterministic: false,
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
        .rejudged()
    }

    /// A row of a deterministic scene: the first episode of each run stands for the run
    /// (fixed scene, start and actions make every episode of a run the same one).
    pub fn one_outcome_per_run(planner: &str, runs: &[Vec<EpisodeRecord>]) -> Self {
        let firsts: Vec<Vec<EpisodeRecord>> = runs
            .iter()
            .map(|r| r.iter().take(1).cloned().collect())
            .collect();
        Self {
            deterministic: true,
            ..Self::of(planner, &firsts)
        }
    }

    /// "96.0% ± 2.0 [89.0–99.3] (pooled [91.2–98.4])": mean over seeds ± their std, the
    /// seed-aware interval, then the pooled episodes' Wilson interval. A deterministic
    /// row counts outcomes: "2 of 3 seeds".
    pub fn success_text(&self) -> String {
        let ci = self.pooled.success_rate.ci95;
        let (lo, hi) = self.seed_ci95;
        if self.deterministic {
            let won: u32 = self.runs.iter().map(|c| c.hits).sum();
            return match self.runs.len() {
                1 if won == 1 => "succeeds (one deterministic episode)".into(),
                1 => "fails (one deterministic episode)".into(),
                n => format!("{won} of {n} seeds (one deterministic episode each)"),
            };
        }
        let spread = if self.seeds > 1 {
            format!(" ± {:.1}", 100.0 * self.success_rate.std)
        } else {
            String::new()
        };
        format!(
            "{:.1}%{spread} [{:.1}–{:.1}] (pooled [{:.1}–{:.1}])",
            100.0 * self.success_rate.mean,
            100.0 * lo,
            100.0 * hi,
            100.0 * ci.0,
            100.0 * ci.1
        )
    }

    /// This row against `other` at the seed level: above or below when the seed-aware
    /// interval of the difference excludes 0 and the pooled Wilson intervals are apart
    /// too (a floor against the bootstrap's narrowness at rates of 0 or 100%);
    /// equivalent when the difference's interval lies within ± `margin`; else
    /// inconclusive. Without a margin nothing is ever called equivalent.
    pub fn compare(&self, other: &Row, margin: Option<f64>) -> Comparison {
        let (lo, hi) = self.difference(other);
        let (a, b) = (
            self.pooled.success_rate.ci95,
            other.pooled.success_rate.ci95,
        );
        if lo > 0.0 && a.0 > b.1 {
            Comparison::Above
        } else if hi < 0.0 && b.0 > a.1 {
            Comparison::Below
        } else if margin.is_some_and(|m| lo > -m && hi < m) {
            Comparison::Equivalent
        } else {
            Comparison::Inconclusive
        }
    }

    /// The seed-aware 95% interval of this row's success rate minus `other`'s.
    pub fn difference(&self, other: &Row) -> (f64, f64) {
        difference_interval(&self.counts(), &other.counts())
    }

    /// Each run's success count: `runs`, or for a row published before the counts were
    /// recorded, rebuilt from its per-seed rates and episodes per seed (exact: a rate is
    /// a count over the same number of episodes).
    pub fn counts(&self) -> Vec<Count> {
        if !self.runs.is_empty() {
            return self.runs.clone();
        }
        let n = self.episodes_per_seed as u32;
        self.success_rate
            .values
            .iter()
            .map(|r| Count {
                hits: (r * n as f64).round() as u32,
                episodes: n,
            })
            .collect()
    }

    /// The row with its seed-aware interval and IQM computed from its counts: how
    /// [`Row::of`] fills them, and how a row read from a summary published before they
    /// were recorded gets them.
    pub fn rejudged(mut self) -> Self {
        let counts = self.counts();
        let rates: Vec<f64> = counts.iter().map(|c| c.rate()).collect();
        self.seed_ci95 = seed_interval(&counts);
        self.iqm = (counts.len() >= IQM_MIN_RUNS).then(|| iqm(&rates));
        self.runs = counts;
        self
    }

    /// Whether this row's success rate is above `other`'s beyond chance, at the seed
    /// level ([`Row::compare`]).
    pub fn clearly_above(&self, other: &Row) -> bool {
        self.compare(other, None) == Comparison::Above
    }

    /// This row against `other` beyond chance: `Greater` or `Less` when
    /// [`Row::compare`] finds them apart, `None` otherwise.
    pub fn apart(&self, other: &Row) -> Option<std::cmp::Ordering> {
        match self.compare(other, None) {
            Comparison::Above => Some(std::cmp::Ordering::Greater),
            Comparison::Below => Some(std::cmp::Ordering::Less),
            _ => None,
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

/// Two rows of a published summary.json (at JSON pointers `a` and `b`) compared at the
/// seed level, as text: each row's success with its seed-aware interval, the difference's
/// interval and the verdict, with the equivalence margin `margin` (0–1) if given. What a
/// reader runs to recompute a published verdict (`cargo xtask compare-rows`).
pub fn compare_published(
    summary: &serde_json::Value,
    a: &str,
    b: &str,
    margin: Option<f64>,
) -> anyhow::Result<String> {
    let row = |p: &str| -> anyhow::Result<Row> {
        let v = summary
            .pointer(p)
            .ok_or_else(|| anyhow::anyhow!("no value at {p}"))?;
        let r: Row = serde_json::from_value(v.clone())
            .map_err(|e| anyhow::anyhow!("{p} is not a table row: {e}"))?;
        Ok(r.rejudged())
    };
    let (ra, rb) = (row(a)?, row(b)?);
    let (lo, hi) = ra.difference(&rb);
    let verdict = ra.compare(&rb, margin);
    Ok(format!(
        "{}: {}\n{}: {}\ndifference {:+.1} points, seed-aware 95% [{:+.1}, {:+.1}]{}\n{} {} {}\n",
        ra.planner,
        ra.success_text(),
        rb.planner,
        rb.success_text(),
        100.0 * (ra.success_rate.mean - rb.success_rate.mean),
        100.0 * lo,
        100.0 * hi,
        margin.map_or(String::new(), |m| format!(
            ", equivalence margin ± {:.1}",
            100.0 * m
        )),
        ra.planner,
        verdict.text(),
        rb.planner
    ))
}

/// Success-rate bars of table rows (percent, seed-aware 95% interval), with the paper's
/// rate from `paper(planner)` where it has one.
pub fn success_bars(rows: &[Row], paper: impl Fn(&str) -> Option<f64>) -> Vec<plot::Bar> {
    rows.iter()
        .map(|r| plot::Bar {
            label: r.planner.clone(),
            value: 100.0 * r.success_rate.mean,
            ci: (!r.deterministic).then_some((100.0 * r.seed_ci95.0, 100.0 * r.seed_ci95.1)),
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
    fn runs_of(counts: &[(u32, u32)]) -> Vec<Vec<EpisodeRecord>> {
        counts
            .iter()
            .map(|&(won, n)| (0..n).map(|k| rec(k as u64, k < won)).collect())
            .collect()
    }

    #[test]
    fn the_bootstrap_is_deterministic_and_near_wilson_for_one_run() {
        let one = [Count {
            hits: 50,
            episodes: 100,
        }];
        let (lo, hi) = seed_interval(&one);
        assert_eq!((lo, hi), seed_interval(&one));
        // Wilson for 50/100 is [40.4, 59.6]; the percentile bootstrap is close to it.
        assert!(
            (lo - 0.40).abs() < 0.02 && (hi - 0.60).abs() < 0.02,
            "{lo} {hi}"
        );
    }

    #[test]
    fn seeds_that_disagree_widen_the_interval_and_undo_a_pooled_verdict() {
        // Pooled, 300 of 300 against 270 of 300 are apart; but the 30 failures all come
        // from one training seed of three, so a redraw of the seeds often misses it.
        let a = Row::of("A", &runs_of(&[(100, 100), (100, 100), (100, 100)]));
        let b = Row::of("B", &runs_of(&[(100, 100), (70, 100), (100, 100)]));
        assert!(a.pooled.success_rate.ci95.0 > b.pooled.success_rate.ci95.1);
        let (lo, hi) = b.seed_ci95;
        let wilson = b.pooled.success_rate.ci95;
        assert!(
            lo < wilson.0 - 0.05 && hi > wilson.1,
            "{lo} {hi} {wilson:?}"
        );
        assert_eq!(a.compare(&b, None), Comparison::Inconclusive);
        assert!(!a.clearly_above(&b) && a.apart(&b).is_none());
        // The same failures spread over the three seeds are a difference.
        let spread = Row::of("C", &runs_of(&[(90, 100), (90, 100), (90, 100)]));
        assert_eq!(a.compare(&spread, None), Comparison::Above);
        assert_eq!(spread.compare(&a, None), Comparison::Below);
        assert!(a.clearly_above(&spread));
    }

    #[test]
    fn no_difference_needs_a_margin() {
        let a = Row::of("A", &runs_of(&[(490, 500), (492, 500), (491, 500)]));
        let b = Row::of("B", &runs_of(&[(491, 500), (490, 500), (492, 500)]));
        assert_eq!(a.compare(&b, None), Comparison::Inconclusive);
        assert_eq!(a.compare(&b, Some(0.05)), Comparison::Equivalent);
        // Few episodes: even a generous margin is not shown.
        let c = Row::of("C", &runs_of(&[(4, 5)]));
        let d = Row::of("D", &runs_of(&[(4, 5)]));
        assert_eq!(c.compare(&d, Some(0.05)), Comparison::Inconclusive);
    }

    #[test]
    fn iqm_trims_a_quarter_each_side() {
        assert_eq!(iqm(&[100.0, 2.0, 3.0, 4.0, 1.0]), 3.0);
        assert_eq!(iqm(&[1.0, 2.0, 3.0]), 2.0);
        let five = Row::of("A", &runs_of(&[(1, 2), (2, 2), (2, 2), (0, 2), (2, 2)]));
        assert!(
            (five.iqm.unwrap() - 2.5 / 3.0).abs() < 1e-12,
            "{:?}",
            five.iqm
        );
        let three = Row::of("B", &runs_of(&[(1, 2), (2, 2), (2, 2)]));
        assert_eq!(three.iqm, None);
    }

    #[test]
    fn a_deterministic_scene_counts_one_outcome_per_seed() {
        let row = Row::one_outcome_per_run("X", &runs_of(&[(100, 100), (0, 100), (0, 100)]));
        assert_eq!(row.pooled.episodes, 3);
        assert_eq!(
            row.success_text(),
            "1 of 3 seeds (one deterministic episode each)"
        );
        let one = Row::one_outcome_per_run("APF", &runs_of(&[(0, 100)]));
        assert_eq!(one.success_text(), "fails (one deterministic episode)");
        // No interval is drawn for it.
        assert!(success_bars(&[row], |_| None)[0].ci.is_none());
    }
    #[test]
    fn a_falling_grid_has_a_negative_slope_and_a_flat_one_does_not() {
        let x = [0.1, 0.2, 0.3, 0.4];
        let cell = |hits| {
            vec![
                Count {
                    hits,
                    episodes: 100
                };
                3
            ]
        };
        // Two rows of μ; success falls 95 → 65% over x.
        let falling: Vec<Vec<Vec<Count>>> = [95, 85, 75, 65]
            .iter()
            .map(|&h| vec![cell(h), cell(h)])
            .collect();
        let (b, (lo, hi)) = slope_interval(&x, &falling);
        assert!((b - -1.0).abs() < 1e-9, "{b}");
        assert!(lo < b && hi < 0.0, "{lo} {hi}");
        // 94.5% → 94.0%: a drop of one episode in two hundred is no trend.
        let flat: Vec<Vec<Vec<Count>>> = [95, 94, 95, 94]
            .iter()
            .map(|&h| vec![cell(h), cell(h)])
            .collect();
        let (_, (lo, hi)) = slope_interval(&x, &flat);
        assert!(lo < 0.0 && hi > 0.0, "{lo} {hi}");
    }

    #[test]
    fn the_lag_of_a_first_order_filter_is_found_and_none_is_not_invented() {
        let dt = 0.1;
        let tau = 0.4;
        let command: Vec<f64> = (0..400).map(|t| (t as f64 * dt * 0.8).sin()).collect();
        let mut actual = vec![0.0; command.len()];
        for t in 1..command.len() {
            actual[t] = actual[t - 1] + dt / tau * (command[t - 1] - actual[t - 1]);
        }
        let lag = lag_at_peak(&command, &actual, dt, 30).unwrap();
        assert!(lag >= tau / 2.0 && lag <= 2.0 * tau, "{lag}");
        // Actual equals command: no lag.
        assert_eq!(lag_at_peak(&command, &command, dt, 30), Some(0.0));
        // A constant command says nothing.
        assert_eq!(lag_at_peak(&[1.0; 50], &[1.0; 50], dt, 10), None);
        // The fitted time constant recovers τ, also under a command that changes every
        // step, where the peak reads 0; with no filter it is one step.
        let mut x = 0x2545_f491u64;
        let jumpy: Vec<f64> = (0..400)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x % 1000) as f64 / 500.0 - 1.0
            })
            .collect();
        let mut filtered = vec![0.0; jumpy.len()];
        for t in 1..jumpy.len() {
            filtered[t] = filtered[t - 1] + dt / tau * (jumpy[t] - filtered[t - 1]);
        }
        assert_eq!(lag_at_peak(&jumpy, &filtered, dt, 30), Some(0.0));
        let fit = first_order_tau(&jumpy, &filtered, dt).unwrap();
        assert!((fit - tau).abs() < 1e-9, "{fit}");
        let none = first_order_tau(&jumpy, &jumpy, dt).unwrap();
        assert!((none - dt).abs() < 1e-9, "{none}");
        assert_eq!(first_order_tau(&[1.0; 50], &[1.0; 50], dt), None);
    }
}
