//! `plan` and `run-unit` (issue 32): an experiment command's work units, listed for a
//! cluster, and one unit run; the library's [`omninav_lab::units`] does the work.

use crate::args::ExperimentArgs;
use crate::term::Terminal;
use omninav_lab::units::{Plan, plan_json, slurm_script, units_dir};
use omninav_lab::{Experiment, Lab, default_results};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// A command whose units `plan` lists: an experiment (`Some`), or `reproduce`'s four.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanCommand(Option<Experiment>);

impl PlanCommand {
    fn experiments(self) -> Vec<Experiment> {
        match self.0 {
            Some(e) => vec![e],
            None => Experiment::PAPER.to_vec(),
        }
    }

    fn name(self) -> &'static str {
        self.0.map_or("reproduce", Experiment::name)
    }
}

impl clap::ValueEnum for PlanCommand {
    fn value_variants<'a>() -> &'a [Self] {
        static ALL: std::sync::LazyLock<Vec<PlanCommand>> = std::sync::LazyLock::new(|| {
            Experiment::ALL
                .into_iter()
                .map(|e| PlanCommand(Some(e)))
                .chain([PlanCommand(None)])
                .collect()
        });
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

#[derive(clap::Args)]
pub struct PlanArgs {
    /// The command whose units to list.
    #[arg(value_enum)]
    command: PlanCommand,
    #[command(flatten)]
    common: ExperimentArgs,
    /// Print the plan as JSON (ids, kinds, dependencies, done or not) instead of a summary.
    #[arg(long)]
    json: bool,
    /// At most this many tasks of one Slurm array run at a time (the `%` of `--array`).
    #[arg(long, default_value_t = 64)]
    slurm_cap: usize,
}

#[derive(clap::Args)]
pub struct RunUnitArgs {
    /// A unit id from `cargo xtask plan`.
    id: String,
    /// The results root the plan was made for.
    #[arg(long, default_value_os_t = default_results())]
    out: PathBuf,
    /// Worker threads for a cell's episodes (default: every core).
    #[arg(long)]
    jobs: Option<usize>,
}

/// The flags that name the same run as `args`, for the command that assembles it.
fn same_run(args: &ExperimentArgs, out: &std::path::Path) -> Vec<String> {
    let lower = |x: &dyn std::fmt::Debug| format!("{x:?}").to_lowercase();
    let mut s: Vec<String> = match &args.config {
        Some(c) => vec![
            "--config".into(),
            std::path::absolute(c)
                .unwrap_or(c.clone())
                .display()
                .to_string(),
        ],
        None => vec!["--profile".into(), lower(&args.profile)],
    };
    if let Some(n) = args.seeds {
        s.extend(["--seeds".into(), n.to_string()]);
    }
    if let Some(a) = args.actions {
        s.extend(["--actions".into(), lower(&a)]);
    }
    if args.no_pretrained {
        s.push("--no-pretrained".into());
    }
    s.extend([
        "--backend".into(),
        lower(&args.backend),
        "--out".into(),
        out.display().to_string(),
    ]);
    s
}

pub fn plan(args: &PlanArgs) -> anyhow::Result<()> {
    let command = args.command.name();
    // The planning run's notes name its scratch folder, and would mix with the JSON.
    let lab = Lab::open(&args.common.options(), Arc::new(omninav_lab::Quiet))?;
    let plan: Plan = lab.plan(&args.command.experiments(), command)?;
    let mut assemble = vec![command.to_string()];
    assemble.extend(same_run(&args.common, &plan.out));
    assemble.push("--assemble".into());
    let assemble_line = assemble.join(" ");
    let script = units_dir(&plan.out).join(format!("slurm-{command}-{}.sh", plan.profile));
    let xtask = std::env::current_exe()?;
    omninav_lab::files::write_atomic(
        &script,
        slurm_script(&plan, &xtask, &assemble_line, args.slurm_cap).as_bytes(),
    )?;
    if args.json {
        let mut v = plan_json(&plan);
        v["assemble"] = assemble.into();
        v["slurm"] = script.display().to_string().into();
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let count = |kind: &str, done: bool| {
        plan.units
            .iter()
            .filter(|u| u.kind == kind && u.done == done)
            .count()
    };
    println!(
        "{command} ({}): {} units: {} training runs ({} done), {} evaluation cells ({} done)",
        plan.profile,
        plan.units.len(),
        count("train", false) + count("train", true),
        count("train", true),
        count("cell", false) + count("cell", true),
        count("cell", true),
    );
    println!(
        "unit files: {}\nrun one:    cargo xtask run-unit <id> --out {}\nSlurm:      bash {}\nRay:        python3 scripts/ray-units.py -- {command} {}\nthen:       cargo xtask {assemble_line}",
        units_dir(&plan.out).display(),
        plan.out.display(),
        script.display(),
        same_run(&args.common, &plan.out).join(" "),
    );
    Ok(())
}

pub fn run_unit(args: &RunUnitArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let unit = Lab::run_unit(&args.out, &args.id, args.jobs, Arc::new(Terminal))?;
    println!(
        "unit {} ({}): done in {:.1} s; outputs under {}",
        unit.id,
        unit.label,
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
