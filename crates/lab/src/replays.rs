//! Replays: recorded episodes as omninav-replay's HTML player, for `cargo xtask replay`
//! and for the reports, which link the first failing episode of each failure kind (and
//! the first success) of every table row, written under `<experiment>/replays/`.

use crate::ctx::Ctx;
use crate::episodes::{Episode, Run};
use crate::markdown::md_table;
use crate::options::shown;
use crate::report::Outputs;
use anyhow::Context;
use omninav_env::OmniWheelConfig;
use omninav_env::harness::{EpisodeRecord, FailureKind};
pub use omninav_replay::outcome;
use omninav_replay::{Scene, Track};
use serde::Serialize;
use serde_json::Value;

/// The player page of `episodes`, which ran the same seed of `env` (one track each).
pub fn page(
    title: &str,
    subtitle: &str,
    env: &OmniWheelConfig,
    episodes: &[Episode],
) -> anyhow::Result<String> {
    let first = episodes.first().context("a replay needs an episode")?;
    let scene = Scene {
        title: title.to_string(),
        subtitle: subtitle.to_string(),
        config: env,
        scenario: &first.scenario,
        seed: first.record.seed,
    };
    let tracks: Vec<Track> = episodes
        .iter()
        .map(|e| Track {
            name: &e.planner,
            record: &e.record,
            steps: &e.steps,
        })
        .collect();
    Ok(omninav_replay::html(&scene, &tracks)?)
}

/// What a replayed episode shows: a success, or one kind of failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Shows {
    Success,
    Failure(FailureKind),
}

impl Shows {
    pub fn label(self) -> &'static str {
        match self {
            Shows::Success => "success",
            Shows::Failure(k) => k.label(),
        }
    }
}

/// The episodes of a row worth watching, as (run index, record index, what it shows):
/// the first success and the first failure of each kind, searching the runs in order.
/// An episode that shows several kinds is picked once per kind.
pub fn picks(runs: &[Vec<EpisodeRecord>]) -> Vec<(usize, usize, Shows)> {
    let wanted = std::iter::once(Shows::Success).chain(FailureKind::ALL.map(Shows::Failure));
    wanted
        .filter_map(|want| {
            runs.iter().enumerate().find_map(|(k, recs)| {
                recs.iter()
                    .position(|r| match want {
                        Shows::Success => r.success,
                        Shows::Failure(kind) => r.failure_kinds().contains(&kind),
                    })
                    .map(|i| (k, i, want))
            })
        })
        .collect()
}

/// Timing aside, whether two records of one episode agree.
fn same_episode(a: &EpisodeRecord, b: &EpisodeRecord) -> bool {
    let strip = |r: &EpisodeRecord| EpisodeRecord {
        mean_plan_us: 0.0,
        max_plan_us: 0.0,
        ..r.clone()
    };
    strip(a) == strip(b)
}

/// One linked replay.
#[derive(Clone, Debug, Serialize)]
pub struct Link {
    pub section: String,
    pub row: String,
    pub train_seed: Option<u64>,
    pub seed: u64,
    pub shows: Vec<Shows>,
    /// Relative to the experiment's folder.
    pub file: String,
    pub steps: u32,
    pub bytes: usize,
}

/// The replays an experiment writes, gathered for its report.
#[derive(Default)]
pub struct Replays {
    pub links: Vec<Link>,
}

/// Lower-case letters, digits and single dashes: a file name from a label.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if c == '.' && out.chars().last().is_some_and(|p| p.is_ascii_digit()) {
            out.push('p');
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

impl Replays {
    /// Records and writes the picked episodes of one table row: `records[k]` are the
    /// scored records of `runs[k]` on `env` (read from `env_file`, named as in the
    /// profile).
    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &mut self,
        ctx: &Ctx,
        out: &mut Outputs,
        section: &str,
        row: &str,
        runs: &[Run],
        env: &OmniWheelConfig,
        env_file: &str,
        records: &[Vec<EpisodeRecord>],
    ) -> anyhow::Result<()> {
        if ctx.planning.is_some() {
            // Replays are recorded by the command that assembles the outputs.
            return Ok(());
        }
        let env_name = shown(&ctx.resolve(env_file));
        let mut written: Vec<(usize, usize, usize)> = Vec::new();
        for (k, i, shows) in picks(records) {
            if let Some(&(_, _, at)) = written.iter().find(|w| (w.0, w.1) == (k, i)) {
                self.links[at].shows.push(shows);
                continue;
            }
            let (run, scored) = (&runs[k], &records[k][i]);
            let episode = Episode::record(&run.planner, env, scored.seed, ctx.options.backend)?;
            if !same_episode(&episode.record, scored) {
                ctx.note(&format!(
                    "replay of {row} seed {} differs from its scored record (a cache from another build or CPU?)",
                    scored.seed
                ));
            }
            let who = match run.train_seed {
                Some(s) => format!("{row} (training seed {s})"),
                None => row.to_string(),
            };
            let file = format!(
                "replays/{}-{}{}-episode{}.html",
                slug(section),
                slug(row),
                run.train_seed
                    .map_or(String::new(), |s| format!("-seed{s}")),
                scored.seed
            );
            let title = format!("{section}: {who}, episode seed {}", scored.seed);
            let subtitle = format!(
                "{env_name}, profile {} · {}",
                ctx.profile_name,
                omninav_replay::outcome(&episode.record)
            );
            let html = page(&title, &subtitle, env, std::slice::from_ref(&episode))?;
            out.text(&file, &html)?;
            written.push((k, i, self.links.len()));
            self.links.push(Link {
                section: section.to_string(),
                row: row.to_string(),
                train_seed: run.train_seed,
                seed: scored.seed,
                shows: vec![shows],
                file,
                steps: episode.record.steps,
                bytes: html.len(),
            });
        }
        Ok(())
    }

    /// One page of several planners on the same episode (E2a's U-trap).
    pub fn together(
        &mut self,
        ctx: &Ctx,
        out: &mut Outputs,
        section: &str,
        env: &OmniWheelConfig,
        env_file: &str,
        episodes: &[Episode],
    ) -> anyhow::Result<()> {
        if ctx.planning.is_some() {
            return Ok(()); // see `row`
        }
        let env_name = shown(&ctx.resolve(env_file));
        let Some(first) = episodes.first() else {
            return Ok(());
        };
        let seed = first.record.seed;
        let file = format!("replays/{}-episode{seed}.html", slug(section));
        let title = format!("{section}: every planner on episode seed {seed}");
        let subtitle = format!("{env_name}, profile {}", ctx.profile_name);
        let html = page(&title, &subtitle, env, episodes)?;
        out.text(&file, &html)?;
        self.links.push(Link {
            section: section.to_string(),
            row: episodes
                .iter()
                .map(|e| e.planner.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            train_seed: None,
            seed,
            shows: Vec::new(),
            file,
            steps: episodes.iter().map(|e| e.record.steps).max().unwrap_or(0),
            bytes: html.len(),
        });
        Ok(())
    }

    /// The report's table of a section's replays (empty when it has none).
    pub fn markdown(&self, section: &str) -> String {
        let rows: Vec<Vec<String>> = self
            .links
            .iter()
            .filter(|l| l.section == section)
            .map(|l| {
                let shows = if l.shows.is_empty() {
                    "every planner, overlaid".to_string()
                } else {
                    l.shows
                        .iter()
                        .map(|s| s.label())
                        .collect::<Vec<_>>()
                        .join("; ")
                };
                vec![
                    l.row.clone(),
                    l.train_seed.map_or("—".into(), |s| s.to_string()),
                    shows,
                    format!("[episode {}]({})", l.seed, l.file),
                    l.steps.to_string(),
                    format!("{:.0} kB", l.bytes as f64 / 1000.0),
                ]
            })
            .collect();
        if rows.is_empty() {
            return String::new();
        }
        format!(
            "Replays (open in a browser; no network needed): the first success and the first failure of each kind per row.\n\n{}\n",
            md_table(
                &[
                    "planner",
                    "training seed",
                    "shows",
                    "replay",
                    "steps",
                    "size"
                ],
                &rows
            )
        )
    }

    pub fn json(&self) -> Value {
        serde_json::to_value(&self.links).expect("links serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(seed: u64, success: bool, mover: u32, timed_out: bool) -> EpisodeRecord {
        EpisodeRecord {
            seed,
            success,
            collisions: u32::from(mover > 0),
            targets_reached: usize::from(success),
            targets: 1,
            steps: 10,
            reward: 0.0,
            terms: Default::default(),
            path_length: 0.0,
            timed_out,
            contact_steps: mover,
            mover_contact_steps: mover,
            idle_steps: 0,
            turning: 0.0,
            mean_linear_speed: 0.0,
            mean_heading_error: 0.0,
            mean_plan_us: 0.0,
            max_plan_us: 0.0,
            error: None,
        }
    }

    #[test]
    fn picks_the_first_of_each_kind_across_runs() {
        let runs = vec![
            vec![rec(0, false, 0, true), rec(1, false, 2, false)],
            vec![rec(0, true, 0, false), rec(1, false, 1, true)],
        ];
        let p = picks(&runs);
        assert_eq!(
            p,
            vec![
                (1, 0, Shows::Success),
                (0, 1, Shows::Failure(FailureKind::TouchedMover)),
                (0, 0, Shows::Failure(FailureKind::TimedOut)),
            ]
        );
        assert!(picks(&[vec![rec(3, true, 0, false)]]).len() == 1);
    }

    #[test]
    fn slugs_are_file_names() {
        assert_eq!(slug("E2d at 0.5 m/s"), "e2d-at-0p5-m-s");
        assert_eq!(slug("go-to-goal (reference)"), "go-to-goal-reference");
        assert_eq!(slug("PPO-GRU"), "ppo-gru");
    }
}
