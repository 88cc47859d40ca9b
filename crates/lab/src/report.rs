//! What an experiment leaves on disk: files listed as they are written, summary.json
//! last, the report's markdown (header, verdicts, tables,
//! figures), and the overview of every experiment's verdicts with its published copy.

use crate::ctx::Ctx;
use crate::files::write_atomic;
use crate::markdown::md_table;
use crate::options::{default_results, shown};
use crate::planner::Trained;
use anyhow::Context;
use omninav_agent::ActionMode;
use omninav_agent::checkpoint;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The files one experiment writes, collected as they are written.
pub struct Outputs {
    pub dir: PathBuf,
    pub files: Vec<String>,
    started: Instant,
}

impl Outputs {
    /// Starts an experiment's folder (and its count of evaluation seconds).
    pub fn new(ctx: &Ctx, dir: PathBuf) -> anyhow::Result<Self> {
        ctx.cache.restart_count();
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(Self {
            dir,
            files: Vec::new(),
            started: Instant::now(),
        })
    }

    pub fn text(&mut self, name: &str, content: &str) -> anyhow::Result<()> {
        write_atomic(&self.dir.join(name), content.as_bytes())?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// A figure: `draw` writes `<stem>.png` and `<stem>.svg`.
    pub fn figure(
        &mut self,
        stem: &str,
        draw: impl FnOnce(&Path) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        draw(&self.dir.join(stem))?;
        self.files.push(format!("{stem}.png"));
        self.files.push(format!("{stem}.svg"));
        Ok(())
    }

    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Writes report.md and then summary.json, which marks the folder complete.
    pub fn finish(
        mut self,
        ctx: &Ctx,
        experiment: &str,
        inputs: Value,
        results: Value,
        report: &str,
    ) -> anyhow::Result<()> {
        self.text("report.md", report)?;
        let summary = json!({
            "experiment": experiment,
            "profile": ctx.profile_name,
            "profile_file": shown(&ctx.profile_path),
            "profile_config": ctx.profile_config,
            "command": command_line(ctx, experiment),
            "elapsed_s": self.elapsed_s(),
            "evaluation_s": ctx.cache.work_s(),
            // Learned policies' numbers are bit-identical only across CPUs with the same
            // instruction set (docs/RELIABILITY.md), so a result names the one it ran on.
            "cpu": crate::planner::cpu_model(),
            "finished_unix_s": std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            "inputs": inputs,
            "files": self.files,
            "results": results,
        });
        write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        ctx.note(&format!("{experiment}: outputs in {}", self.dir.display()));
        Ok(())
    }
}

impl Ctx {
    /// Starts experiment `name`: its output folder and the inputs its results depend on,
    /// or `None` when the folder is already complete for those inputs.
    pub fn begin(
        &self,
        name: &str,
        section: &impl Serialize,
        policies: &[&Trained],
    ) -> anyhow::Result<Option<(Outputs, Value)>> {
        let dir = self.out_dir(name);
        let inputs = self.inputs(section, policies);
        if self.up_to_date(&dir, &inputs) {
            self.note(&format!(
                "{name}: up to date in {} (--force redoes it)",
                dir.display()
            ));
            return Ok(None);
        }
        Ok(Some((Outputs::new(self, dir)?, inputs)))
    }
}

/// The command that reproduces an experiment's folder.
pub fn command_line(ctx: &Ctx, experiment: &str) -> String {
    let mut s = format!("cargo xtask {experiment}");
    match &ctx.options.config {
        Some(p) => s.push_str(&format!(" --config {}", p.display())),
        None => s.push_str(&format!(" --profile {}", ctx.profile_name)),
    }
    if let Some(n) = ctx.options.seeds {
        s.push_str(&format!(" --seeds {n}"));
    }
    if let Some(a) = ctx.options.actions {
        s.push_str(&format!(" --actions {}", format!("{a:?}").to_lowercase()));
    }
    if ctx.options.no_pretrained {
        s.push_str(" --no-pretrained");
    }
    if ctx.options.out != default_results() {
        s.push_str(&format!(" --out {}", shown(&ctx.options.out)));
    }
    s
}

/// The header every report starts with: what ran, how, and for how long.
pub fn report_header(ctx: &Ctx, experiment: &str, title: &str, elapsed_s: f64) -> String {
    report_header_seeds(ctx, experiment, title, elapsed_s, ctx.settings.seeds)
}

/// [`report_header`] for a study whose profile section sets its own count of training
/// seeds.
pub fn report_header_seeds(
    ctx: &Ctx,
    experiment: &str,
    title: &str,
    elapsed_s: f64,
    seeds: usize,
) -> String {
    format!(
        "# {title}\n\n\
         Generated by `{}` (evaluations {:.0} s on this machine, this run {:.0} s; profile file `{}`, \
         {} training seed(s) per learned policy, episode seeds from {}). Learned policies are scored \
         with their **{}**{}. Do not edit: rerun the command.\n\n",
        command_line(ctx, experiment),
        ctx.cache.work_s(),
        elapsed_s,
        shown(&ctx.profile_path),
        seeds,
        ctx.settings.first_seed,
        ctx.settings.policy_actions.describe(),
        match ctx.settings.policy_actions {
            ActionMode::Mean => " (deterministic)",
            ActionMode::Sampled =>
                " (drawn from the policy's Gaussian, seeded by each episode's seed)",
        },
    )
}

/// One claim of the paper checked against our numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Verdict {
    pub id: String,
    pub claim: String,
    pub paper: String,
    pub ours: String,
    pub holds: bool,
}

impl Verdict {
    pub fn new(id: &str, claim: &str, paper: &str, ours: String, holds: bool) -> Self {
        Self {
            id: id.into(),
            claim: claim.into(),
            paper: paper.into(),
            ours,
            holds,
        }
    }
}

/// The "does it reproduce?" section of a report.
pub fn md_verdicts(verdicts: &[Verdict]) -> String {
    let rows: Vec<Vec<String>> = verdicts
        .iter()
        .map(|v| {
            vec![
                v.id.clone(),
                v.claim.clone(),
                v.paper.clone(),
                v.ours.clone(),
                if v.holds { "yes" } else { "**no**" }.into(),
            ]
        })
        .collect();
    format!(
        "## Does it reproduce?\n\nEach claim is checked by the code against this run's numbers.\n\n{}",
        md_table(&["", "claim", "paper", "ours", "holds here"], &rows)
    )
}

/// Collects the verdicts of every experiment's summary.json into one page at `path`,
/// linking each report through `link(experiment)`.
pub fn write_overview(
    ctx: &Ctx,
    experiments: &[&str],
    path: &Path,
    link: impl Fn(&str) -> String,
) -> anyhow::Result<()> {
    write_atomic(path, overview(ctx, experiments, link)?.as_bytes())
}

/// The overview page's text (see [`write_overview`]).
fn overview(
    ctx: &Ctx,
    experiments: &[&str],
    link: impl Fn(&str) -> String,
) -> anyhow::Result<String> {
    let mut s = format!(
        "# Reproduction overview: profile `{}`\n\nGenerated by `{}` from the \
         four experiments' summary.json files. Learned policies are scored with their **{}**. \
         Do not edit: rerun the command.\n\n",
        ctx.profile_name,
        command_line(ctx, "reproduce"),
        ctx.settings.policy_actions.describe()
    );
    let mut rows = Vec::new();
    for exp in experiments {
        let dir = ctx.out_dir(exp);
        let summary: Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json"))?)?;
        let verdicts: Vec<Verdict> =
            serde_json::from_value(summary["results"]["verdicts"].clone()).unwrap_or_default();
        s.push_str(&format!(
            "- [{exp}]({}): {} of {} claims hold (evaluations {:.0} s on {})\n",
            link(exp),
            verdicts.iter().filter(|v| v.holds).count(),
            verdicts.len(),
            summary["evaluation_s"].as_f64().unwrap_or(f64::NAN),
            summary["cpu"].as_str().unwrap_or("an unrecorded CPU")
        ));
        rows.extend(verdicts.into_iter().map(|v| {
            vec![
                v.id,
                v.claim,
                v.paper,
                v.ours,
                if v.holds { "yes" } else { "**no**" }.into(),
            ]
        }));
    }
    s.push_str("\n## Every claim\n\n");
    s.push_str(&md_table(
        &["", "claim", "paper", "ours", "holds here"],
        &rows,
    ));
    Ok(s)
}

/// CSVs larger than this are published gzipped, as `<name>.csv.gz`.
pub const GZIP_ABOVE_BYTES: usize = 1 << 20;

/// Copies each experiment's summary.json, report, figures and episode CSVs to
/// `<dest>/<experiment>/` and writes `<dest>/README.md`, the overview: what
/// `docs/results/<profile>/` holds. A CSV over [`GZIP_ABOVE_BYTES`] is published as
/// `<name>.gz` (gzip, no time stamp, so the bytes depend on the data only); the overview
/// lists every CSV with its size.
pub fn publish(ctx: &Ctx, experiments: &[&str], dest: &Path) -> anyhow::Result<()> {
    let mut data = Vec::new();
    for exp in experiments {
        data.extend(copy_outputs(ctx, exp, dest)?);
    }
    let mut s = overview(ctx, experiments, |e| format!("{e}/report.md"))?;
    if !data.is_empty() {
        s.push_str(
            "## Episode data

Every CSV a summary names, one line per episode (or per training \
             update); those over 1 MiB gzipped (`gunzip -k`, or `pandas.read_csv` reads them as \
             they are).

",
        );
        s.push_str(&md_table(&["file", "size", "published"], &data));
    }
    s.push_str(&also_section(dest, experiments)?);
    write_atomic(&dest.join("README.md"), s.as_bytes())
}

const ALSO_HEADING: &str = "## Also in this folder

";

/// The overview's last section: what `dest` holds besides `experiments`, or nothing.
fn also_section(dest: &Path, experiments: &[&str]) -> anyhow::Result<String> {
    let others = other_published(dest, experiments)?;
    Ok(if others.is_empty() {
        String::new()
    } else {
        format!("{ALSO_HEADING}{others}")
    })
}

/// Publishes one experiment that `reproduce` does not run (a study of its own) to
/// `<dest>/<experiment>/`, as [`publish`] copies each of the paper's, and refreshes the
/// list of what else `<dest>/README.md` holds; the overview's verdicts, which come from
/// the paper's experiments, are left as they are. `paper` names those experiments: they
/// are published together by `reproduce --publish`, whose overview they feed.
pub fn publish_study(ctx: &Ctx, exp: &str, paper: &[&str], dest: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        !paper.contains(&exp),
        "{exp} feeds the overview of the paper's claims: publish it with `cargo xtask reproduce --publish {}`",
        dest.display()
    );
    copy_outputs(ctx, exp, dest)?;
    let readme = dest.join("README.md");
    let Ok(text) = std::fs::read_to_string(&readme) else {
        // No overview yet: `reproduce --publish` writes it, listing this folder.
        return Ok(());
    };
    let head = text.split(ALSO_HEADING).next().unwrap_or(&text);
    let s = format!("{head}{}", also_section(dest, paper)?);
    write_atomic(&readme, s.as_bytes())
}

/// Copies the files experiment `exp`'s summary lists, and the summary, from its results
/// folder to `<dest>/<exp>/` (emptied first), CSVs through [`publish_csv`]; returns a row
/// (link, size, published size) per CSV.
fn copy_outputs(ctx: &Ctx, exp: &str, dest: &Path) -> anyhow::Result<Vec<Vec<String>>> {
    let src = ctx.out_dir(exp);
    let to = dest.join(exp);
    let summary: Value = serde_json::from_slice(
        &std::fs::read(src.join("summary.json"))
            .with_context(|| format!("reading {}", src.join("summary.json").display()))?,
    )?;
    if to.exists() {
        std::fs::remove_dir_all(&to).with_context(|| format!("removing {}", to.display()))?;
    }
    std::fs::create_dir_all(&to)?;
    let files = summary["files"].as_array().cloned().unwrap_or_default();
    let published = files
        .iter()
        .filter_map(Value::as_str)
        .chain(["summary.json"]);
    let mut data = Vec::new();
    for f in published {
        if let Some(parent) = to.join(f).parent() {
            std::fs::create_dir_all(parent)?;
        }
        let bytes = std::fs::read(src.join(f))
            .with_context(|| format!("reading {}", src.join(f).display()))?;
        if f.ends_with(".csv") {
            let (name, stored) = publish_csv(f, &bytes)?;
            write_atomic(&to.join(&name), &stored)?;
            data.push(vec![
                format!("[{exp}/{name}]({exp}/{name})"),
                size_text(bytes.len()),
                size_text(stored.len()),
            ]);
        } else {
            write_atomic(&to.join(f), &bytes)?;
        }
    }
    Ok(data)
}

fn size_text(bytes: usize) -> String {
    if bytes >= 1_000_000 {
        format!("{:.1} MB", bytes as f64 / 1e6)
    } else {
        format!("{:.0} kB", (bytes as f64 / 1e3).ceil())
    }
}

/// The name and bytes a CSV is published under: as it is, or gzipped above
/// [`GZIP_ABOVE_BYTES`].
pub fn publish_csv(name: &str, bytes: &[u8]) -> anyhow::Result<(String, Vec<u8>)> {
    use std::io::Write;
    if bytes.len() <= GZIP_ABOVE_BYTES {
        return Ok((name.to_string(), bytes.to_vec()));
    }
    let mut gz = flate2::GzBuilder::new()
        .mtime(0)
        .write(Vec::new(), flate2::Compression::best());
    gz.write_all(bytes)?;
    Ok((format!("{name}.gz"), gz.finish()?))
}

/// The published form of a file a summary lists: `name` itself, or `name.gz` for a CSV
/// published gzipped. `None` when neither exists.
pub fn published_file(dir: &Path, name: &str) -> Option<PathBuf> {
    let plain = dir.join(name);
    if plain.exists() {
        return Some(plain);
    }
    let gz = dir.join(format!("{name}.gz"));
    (name.ends_with(".csv") && gz.exists()).then_some(gz)
}

/// What else a publish folder holds (studies published by their own commands, shipped
/// policies): the overview links them, as publishing the four experiments leaves them be.
fn other_published(dest: &Path, experiments: &[&str]) -> anyhow::Result<String> {
    let mut dirs: Vec<_> = std::fs::read_dir(dest)?
        .filter_map(Result::ok)
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| !experiments.contains(&name.as_str()))
        .collect();
    dirs.sort();
    let mut s = String::new();
    for name in dirs {
        let dir = dest.join(&name);
        if dir.join("report.md").exists() {
            s.push_str(&format!("- [{name}]({name}/report.md)\n"));
        } else {
            let mut policies: Vec<_> = std::fs::read_dir(&dir)?
                .filter_map(Result::ok)
                .filter(|e| e.path().join(checkpoint::MODEL_FILE).exists())
                .map(|e| format!("`{}`", e.file_name().to_string_lossy()))
                .collect();
            if policies.is_empty() {
                continue;
            }
            policies.sort();
            s.push_str(&format!(
                "- [{name}]({name}/): trained policies, reused by this profile instead of \
                 training: {}\n",
                policies.join(", ")
            ));
        }
    }
    Ok(s)
}
