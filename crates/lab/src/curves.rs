//! Training logs read back: a policy's `metrics.csv` as a curve, the time its training
//! took and the plateau it reached. The ablation draws them (Fig. 10), the protocol
//! study follows its snapshots along them.

use anyhow::Context;
use std::path::Path;

/// One row of a training log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CurvePoint {
    pub update: usize,
    pub steps: u64,
    pub episodes: u64,
    pub mean_return: f64,
    pub success_rate: f64,
    pub steps_per_second: f64,
    /// Mean of the policy's log σ after the update (NaN in logs that lack the column).
    pub log_std_mean: f64,
}

/// Reads the `metrics.csv` a training run wrote.
pub fn training_curve(dir: &Path) -> anyhow::Result<Vec<CurvePoint>> {
    let path = dir.join("metrics.csv");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
    };
    let (u, s, e, r, k, v) = (
        col("update")?,
        col("steps")?,
        col("episodes")?,
        col("mean_return")?,
        col("success_rate")?,
        col("steps_per_second")?,
    );
    let sigma = header.iter().position(|h| *h == "log_std_mean");
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let get = |i: usize| f.get(i).copied().unwrap_or_default();
            Ok(CurvePoint {
                update: get(u).parse()?,
                steps: get(s).parse()?,
                episodes: get(e).parse()?,
                mean_return: get(r).parse()?,
                success_rate: get(k).parse()?,
                steps_per_second: get(v).parse()?,
                log_std_mean: match sigma {
                    Some(i) => get(i).parse()?,
                    None => f64::NAN,
                },
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()
        .with_context(|| format!("parsing {}", path.display()))
}

/// Wall-clock seconds the training took: each update's steps over its logged rate.
pub fn training_seconds(curve: &[CurvePoint]) -> f64 {
    let mut prev = 0u64;
    curve
        .iter()
        .map(|c| {
            let n = c.steps.saturating_sub(prev) as f64;
            prev = c.steps;
            if c.steps_per_second > 0.0 {
                n / c.steps_per_second
            } else {
                0.0
            }
        })
        .sum()
}

/// The mean logged return over the last tenth of training: the plateau of Fig. 10.
pub fn plateau(curve: &[CurvePoint]) -> f64 {
    let n = (curve.len() / 10).max(1).min(curve.len());
    let tail = &curve[curve.len() - n..];
    let finite: Vec<f64> = tail
        .iter()
        .map(|c| c.mean_return)
        .filter(|x| x.is_finite())
        .collect();
    finite.iter().sum::<f64>() / finite.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(update: usize, steps: u64, mean_return: f64, sps: f64) -> CurvePoint {
        CurvePoint {
            update,
            steps,
            episodes: update as u64,
            mean_return,
            success_rate: 0.0,
            steps_per_second: sps,
            log_std_mean: 0.0,
        }
    }

    #[test]
    fn plateau_and_training_time_by_hand() {
        let curve: Vec<CurvePoint> = (1..=20)
            .map(|u| {
                point(
                    u,
                    100 * u as u64,
                    u as f64,
                    if u <= 10 { 100.0 } else { 50.0 },
                )
            })
            .collect();
        // The last tenth is updates 19 and 20.
        assert_eq!(plateau(&curve), 19.5);
        // 10 updates of 100 steps at 100/s, 10 at 50/s.
        assert!((training_seconds(&curve) - 30.0).abs() < 1e-9);
        let nan = vec![point(1, 100, f64::NAN, 10.0)];
        assert_eq!(
            plateau(&nan),
            0.0,
            "no finished episode yet: no NaN in the report"
        );
    }

    #[test]
    fn a_training_log_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("metrics.csv"),
            "update,steps,episodes,mean_return,success_rate,steps_per_second,actor_lr,log_std_mean\n1,4100,3,-12.5,0.25,2000.0,1e-4,-0.5\n",
        )
        .unwrap();
        assert_eq!(
            training_curve(dir.path()).unwrap(),
            vec![CurvePoint {
                update: 1,
                steps: 4100,
                episodes: 3,
                mean_return: -12.5,
                success_rate: 0.25,
                steps_per_second: 2000.0,
                log_std_mean: -0.5,
            }]
        );
        std::fs::write(dir.path().join("metrics.csv"), "update,steps\n1,2\n").unwrap();
        let err = training_curve(dir.path()).unwrap_err().to_string();
        assert!(err.contains("no column episodes"), "{err}");
    }
}
