//! Every experiment as independent work units (issue 32): what `cargo xtask plan` lists
//! and `cargo xtask run-unit` runs, so that a cluster (Slurm, Ray) can spread a study
//! over many machines and the command itself then assembles the outputs from the cache.
//!
//! A unit is one training run to its step count (a policy folder) or one evaluation
//! cell (the records of one planner on one environment for a list of episode seeds,
//! kept in the experiment's `work/`). Its id is the hash of everything its output
//! depends on, so the same work named by two experiments is one unit, and a changed
//! config is a new one.
//!
//! The plan is found by running the command itself in a planning mode, not by a second
//! description of each study that could drift from it: the study runs on a scratch
//! output folder, each policy it asks for that is not trained yet stands in as a
//! placeholder (its `model_hash` is `pending:<unit id>`), each evaluation not in the
//! cache is recorded and answered with placeholder records, and figures, replays and
//! reports are drawn from those and thrown away. A cell of a pending policy names the
//! training unit it needs; `run-unit` opens the trained policy in its place, so the
//! records it stores are exactly those the command looks up.
//!
//! This module owns the units, the plan file and the generated Slurm script; it does
//! not schedule anything: Slurm's job arrays and Ray's tasks do (`scripts/ray-units.py`).

use crate::cache::canonical;
use crate::planner::{Planner, PolicyRef};
use omninav_agent::checkpoint::fnv1a;
use omninav_agent::{ActionMode, Backend, PolicyKind};
use omninav_env::harness::EpisodeRecord;
use omninav_env::{ObservationConfig, OmniWheelConfig};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The prefix of a placeholder policy's `model_hash`: the id of the unit that trains it
/// follows.
pub const PENDING: &str = "pending:";

/// What one unit does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Work {
    /// Trains (or resumes) seed `k` of the policy of `config` (relative to the profile)
    /// into `<out>/policies/<profile>/<slug>-seed<seed>`, as [`crate::Ctx::trained`].
    Train {
        label: String,
        slug: String,
        config: String,
        k: usize,
        steps: u64,
    },
    /// Trains seed `k` of the protocol study's arm `arm` (its slug) with its snapshots.
    Snapshots { arm: String, k: usize, steps: u64 },
    /// The records of `planner` on `env` for `seeds`, stored as `<dir>/work/<key>.json`
    /// (`dir` relative to the output folder).
    Cell {
        dir: PathBuf,
        key: String,
        planner: Planner,
        env: Box<OmniWheelConfig>,
        seeds: Vec<u64>,
    },
}

impl Work {
    pub fn kind(&self) -> &'static str {
        match self {
            Work::Train { .. } | Work::Snapshots { .. } => "train",
            Work::Cell { .. } => "cell",
        }
    }

    /// Training steps, or episodes: what the unit's time scales with.
    pub fn size(&self) -> u64 {
        match self {
            Work::Train { steps, .. } | Work::Snapshots { steps, .. } => *steps,
            Work::Cell { seeds, .. } => seeds.len() as u64,
        }
    }
}

/// How a unit's process opens the profile again: what [`crate::Lab::open`] needs
/// besides the output folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// The profile file, absolute.
    pub profile: PathBuf,
    pub seeds: Option<usize>,
    pub actions: Option<ActionMode>,
    pub backend: Backend,
    /// Shipped pretrained policies are not reused (`--no-pretrained`).
    #[serde(default)]
    pub no_pretrained: bool,
}

/// One unit as its file `<out>/units/<id>.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitFile {
    pub id: String,
    pub label: String,
    /// Ids of the training units whose policies it scores.
    pub needs: Vec<String>,
    pub origin: Origin,
    pub work: Work,
}

/// One unit as the plan lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedUnit {
    pub id: String,
    pub kind: String,
    pub label: String,
    pub needs: Vec<String>,
    /// Its output exists already (a complete policy, a cached cell).
    pub done: bool,
    /// Training steps, or episodes.
    pub size: u64,
    /// What it writes, relative to the output folder: a policy folder, or a cell's
    /// cached records.
    pub output: PathBuf,
}

/// The units of one command, training first, in the order the command meets them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The command as `cargo xtask <command>` names it.
    pub command: String,
    pub profile: String,
    pub out: PathBuf,
    pub units: Vec<PlannedUnit>,
}

impl Plan {
    pub fn pending(&self) -> impl Iterator<Item = &PlannedUnit> {
        self.units.iter().filter(|u| !u.done)
    }
}

pub use crate::cache::ASSEMBLE_HINT;

/// The training unit a placeholder policy stands for; `None` for a trained policy.
pub fn pending_unit(p: &PolicyRef) -> Option<&str> {
    p.model_hash.strip_prefix(PENDING)
}

/// A unit id: its kind and the hash of what its output depends on.
pub fn unit_id(kind: &str, content: &Value) -> String {
    let text = serde_json::to_string(&canonical(content)).unwrap_or_default();
    format!("{kind}-{:016x}", fnv1a(text.as_bytes()))
}

/// The training units a planner's placeholder policies are trained by.
pub fn needs(planner: &Planner) -> Vec<String> {
    match planner {
        Planner::Policy(p) => pending_unit(p)
            .map(|id| vec![id.to_string()])
            .unwrap_or_default(),
        _ => vec![],
    }
}

/// `planner` with a placeholder policy replaced by the trained one it stands for.
pub fn resolve(planner: &Planner) -> anyhow::Result<Planner> {
    if let Planner::Policy(p) = planner
        && let Some(id) = pending_unit(p)
    {
        let open = PolicyRef::open(&p.checkpoint, Some(&p.name)).map_err(|e| {
            anyhow::anyhow!(
                "the policy in {} is not trained yet: its unit {id} runs first ({e})",
                p.checkpoint.display()
            )
        })?;
        return Ok(Planner::Policy(open.with_actions(p.actions)));
    }
    Ok(planner.clone())
}

/// A policy that a pending training unit will write to `checkpoint`.
pub fn placeholder_policy(
    id: &str,
    name: &str,
    kind: PolicyKind,
    checkpoint: &Path,
    steps: u64,
    actions: ActionMode,
    observation: &ObservationConfig,
) -> PolicyRef {
    PolicyRef {
        name: name.to_string(),
        kind,
        checkpoint: checkpoint.to_path_buf(),
        steps,
        model_hash: format!("{PENDING}{id}"),
        actions,
        goal: observation.goal,
        movers: observation.movers,
    }
}

/// Records the planning run answers an evaluation with before it is run: time-outs
/// without contact, so that every table, verdict and figure can be drawn from them.
pub fn placeholder_records(seeds: &[u64]) -> Vec<EpisodeRecord> {
    seeds.iter().map(|&s| placeholder_record(s)).collect()
}

pub fn placeholder_record(seed: u64) -> EpisodeRecord {
    EpisodeRecord {
        timed_out: true,
        ..EpisodeRecord::unstarted(seed, 1)
    }
}

/// A planning run's state: the scratch folder its outputs go to and the units found.
pub struct Planning {
    scratch: tempfile::TempDir,
    origin: Origin,
    units: RefCell<Vec<(PlannedUnit, Option<UnitFile>)>>,
    at: RefCell<HashMap<String, usize>>,
}

impl Planning {
    pub fn new(origin: Origin) -> anyhow::Result<Self> {
        Ok(Self {
            scratch: tempfile::tempdir()?,
            origin,
            units: RefCell::new(Vec::new()),
            at: RefCell::new(HashMap::new()),
        })
    }

    /// Where the study's outputs go while planning.
    pub fn scratch(&self) -> &Path {
        self.scratch.path()
    }

    /// `dir` of the scratch folder as the real output folder `out` has it.
    pub fn real(&self, dir: &Path, out: &Path) -> PathBuf {
        match dir.strip_prefix(self.scratch()) {
            Ok(rest) => out.join(rest),
            Err(_) => dir.to_path_buf(),
        }
    }

    /// Records a unit once (the same work met again is the same unit); `done` units are
    /// listed but get no file to run.
    pub fn add(
        &self,
        id: &str,
        label: String,
        needs: Vec<String>,
        (work, output): (Work, &Path),
        done: bool,
    ) {
        if self.at.borrow().contains_key(id) {
            return;
        }
        let planned = PlannedUnit {
            id: id.to_string(),
            kind: work.kind().to_string(),
            label: label.clone(),
            needs: needs.clone(),
            done,
            size: work.size(),
            output: output.to_path_buf(),
        };
        let file = (!done).then(|| UnitFile {
            id: id.to_string(),
            label,
            needs,
            origin: self.origin.clone(),
            work,
        });
        let mut units = self.units.borrow_mut();
        self.at.borrow_mut().insert(id.to_string(), units.len());
        units.push((planned, file));
    }

    /// A folder standing in for a pending policy's run folder: a training log of one
    /// row, so that curves and training times can be drawn while planning.
    pub fn run_folder(&self, id: &str, steps: u64) -> anyhow::Result<PathBuf> {
        let dir = self.scratch().join(".pending").join(id);
        std::fs::create_dir_all(&dir)?;
        std::fs::write(
            dir.join("metrics.csv"),
            format!(
                "update,steps,episodes,mean_return,success_rate,steps_per_second,log_std_mean\n\
                 1,{steps},1,0,0,1,0\n"
            ),
        )?;
        Ok(dir)
    }

    /// The plan, training units first, and each pending unit's file.
    pub fn finish(self, command: &str, profile: &str, out: &Path) -> (Plan, Vec<UnitFile>) {
        let mut units = self.units.into_inner();
        units.sort_by_key(|(u, _)| u.kind != "train");
        let files = units.iter().filter_map(|(_, f)| f.clone()).collect();
        let plan = Plan {
            command: command.to_string(),
            profile: profile.to_string(),
            out: out.to_path_buf(),
            units: units.into_iter().map(|(u, _)| u).collect(),
        };
        (plan, files)
    }
}

/// Where the units of the output folder `out` are kept.
pub fn units_dir(out: &Path) -> PathBuf {
    out.join("units")
}

/// Reads the unit `id` that `cargo xtask plan` wrote under `out`.
pub fn read_unit(out: &Path, id: &str) -> anyhow::Result<UnitFile> {
    anyhow::ensure!(
        !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-'),
        "`{id}` is not a unit id"
    );
    let path = units_dir(out).join(format!("{id}.json"));
    let text = std::fs::read_to_string(&path).map_err(|e| {
        anyhow::anyhow!(
            "no unit {id} in {}: `cargo xtask plan` writes it ({e})",
            units_dir(out).display()
        )
    })?;
    let unit: UnitFile =
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    anyhow::ensure!(unit.id == id, "{} holds unit {}", path.display(), unit.id);
    Ok(unit)
}

/// The Slurm submission script of `plan`: one job array of the training units, one of
/// the cells that need no training (both start at once), one of the cells that score
/// trained policies (`--dependency=afterok` on the training array), and the command
/// itself with `--assemble` once every cell is done. At most `cap` tasks of an array
/// run at a time; a task runs up to `batch` units, so that no array exceeds Slurm's
/// default `MaxArraySize` (1001) and a cell of seconds is not a job of its own.
pub fn slurm_script(plan: &Plan, xtask: &Path, assemble: &str, cap: usize) -> String {
    let pending: Vec<&PlannedUnit> = plan.pending().collect();
    let train: Vec<&str> = pending
        .iter()
        .filter(|u| u.kind == "train")
        .map(|u| u.id.as_str())
        .collect();
    let training: std::collections::HashSet<&str> = train.iter().copied().collect();
    let (after, free): (Vec<&PlannedUnit>, Vec<&PlannedUnit>) = pending
        .iter()
        .filter(|u| u.kind == "cell")
        .partition(|u| u.needs.iter().any(|n| training.contains(n.as_str())));
    fn ids<'a>(us: &[&'a PlannedUnit]) -> Vec<&'a str> {
        us.iter().map(|u| u.id.as_str()).collect()
    }
    let layers = [
        ("train", train.clone()),
        ("cells", ids(&free)),
        ("scored", ids(&after)),
    ];
    let units = units_dir(&plan.out);
    let mut s = format!(
        "#!/usr/bin/env bash\n\
         # Generated by `cargo xtask plan {cmd} --profile {profile}`: runs its {n} pending units on\n\
         # Slurm ({t} training, {f} cells needing no training, {a} cells of trained policies),\n\
         # then assembles the outputs with `{assemble}`.\n\
         # Submit from a login node whose filesystem the compute nodes share:\n\
         #     bash {script}\n\
         # Environment: SBATCH_EXTRA (e.g. \"--partition=cpu --account=me\"), CAP (tasks of an\n\
         # array at a time, default {cap}), TRAIN_CPUS / CELL_CPUS (cores per task), TRAIN_TIME /\n\
         # CELL_TIME (time limit per task), XTASK (the omninav xtask binary).\n\
         # A unit's log is {units}/logs/<id>.log. A failed unit fails its task; afterok then\n\
         # holds the later arrays, and resubmitting this script reruns only what is missing\n\
         # (finished units return at once, killed ones resume or restart cleanly).\n\
         set -euo pipefail\n\
         XTASK=\"${{XTASK:-{xtask}}}\"\n\
         UNITS=\"{units}\"\n\
         CAP=\"${{CAP:-{cap}}}\"\n\
         TRAIN_CPUS=\"${{TRAIN_CPUS:-2}}\"\n\
         CELL_CPUS=\"${{CELL_CPUS:-2}}\"\n\
         TRAIN_TIME=\"${{TRAIN_TIME:-12:00:00}}\"\n\
         CELL_TIME=\"${{CELL_TIME:-2:00:00}}\"\n\
         # Arrays expand as ${{a[@]+\"${{a[@]}}\"}}: empty ones are then safe under set -u in bash < 4.4.\n\
         read -r -a EXTRA <<< \"${{SBATCH_EXTRA:-}}\"\n\
         mkdir -p \"$UNITS/logs\"\n",
        cmd = plan.command,
        profile = plan.profile,
        n = pending.len(),
        t = train.len(),
        f = free.len(),
        a = after.len(),
        script = units
            .join(format!("slurm-{}-{}.sh", plan.command, plan.profile))
            .display(),
        xtask = xtask.display(),
        units = units.display(),
    );
    s.push_str(
        "# One array task: the units on line SLURM_ARRAY_TASK_ID + 1 of the list, each logged,\n\
         # all attempted; the task fails if any did.\n\
         worker=\"$UNITS/slurm-task.sh\"\n\
         cat > \"$worker\" <<'WORKER'\n\
         #!/usr/bin/env bash\n\
         list=\"$1\"; status=0\n\
         for id in $(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" \"$list\"); do\n\
         \x20   if \"$XTASK\" run-unit \"$id\" --out \"$OUT\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\" \\\n\
         \x20       > \"$UNITS/logs/$id.log\" 2>&1; then\n\
         \x20       echo \"unit $id: done\"\n\
         \x20   else\n\
         \x20       echo \"unit $id: FAILED, log $UNITS/logs/$id.log\" >&2; status=1\n\
         \x20   fi\n\
         done\n\
         exit $status\n\
         WORKER\n\
         chmod +x \"$worker\"\n",
    );
    s.push_str(&format!(
        "export XTASK UNITS OUT=\"{}\"\n\
         submit() {{ # name, list file, cpus, time, extra sbatch flags...\n\
         \x20   local name=$1 list=$2 cpus=$3 time=$4; shift 4\n\
         \x20   local n; n=$(wc -l < \"$list\")\n\
         \x20   if [ \"$n\" -eq 0 ]; then return 0; fi\n\
         \x20   sbatch --parsable --job-name=\"omninav-$name\" --array=\"0-$((n - 1))%$CAP\" \\\n\
         \x20       --cpus-per-task=\"$cpus\" --time=\"$time\" --export=ALL \\\n\
         \x20       --output=\"$UNITS/logs/slurm-$name-%A_%a.out\" ${{EXTRA[@]+\"${{EXTRA[@]}}\"}} \"$@\" \\\n\
         \x20       \"$worker\" \"$list\" | cut -d';' -f1\n\
         }}\n",
        plan.out.display()
    ));
    for (name, list) in &layers {
        let batch = list.len().div_ceil(1000).max(1);
        s.push_str(&format!(
            "cat > \"$UNITS/slurm-{name}.txt\" <<'LIST'\n{}LIST\n",
            list.chunks(batch)
                .map(|c| format!("{}\n", c.join(" ")))
                .collect::<String>()
        ));
        // An empty heredoc still writes one empty line; an empty list has none.
        if list.is_empty() {
            s.push_str(&format!(": > \"$UNITS/slurm-{name}.txt\"\n"));
        }
    }
    s.push_str(
        "train=$(submit train \"$UNITS/slurm-train.txt\" \"$TRAIN_CPUS\" \"$TRAIN_TIME\")\n\
         cells=$(submit cells \"$UNITS/slurm-cells.txt\" \"$CELL_CPUS\" \"$CELL_TIME\")\n\
         after=()\n\
         if [ -n \"$train\" ]; then after=(--dependency=\"afterok:$train\"); fi\n\
         scored=$(submit scored \"$UNITS/slurm-scored.txt\" \"$CELL_CPUS\" \"$CELL_TIME\" ${after[@]+\"${after[@]}\"})\n\
         deps=\"\"\n\
         for j in $train $cells $scored; do deps=\"$deps:$j\"; done\n\
         wait_all=()\n\
         if [ -n \"$deps\" ]; then wait_all=(--dependency=\"afterok$deps\"); fi\n",
    );
    s.push_str(&format!(
        "sbatch --parsable --job-name=omninav-assemble --cpus-per-task=\"$CELL_CPUS\" --time=\"$CELL_TIME\" \\\n\
         \x20   --output=\"$UNITS/logs/slurm-assemble-%j.out\" ${{EXTRA[@]+\"${{EXTRA[@]}}\"}} \\\n\
         \x20   ${{wait_all[@]+\"${{wait_all[@]}}\"}} \\\n\
         \x20   --wrap \"cd {root} && $XTASK {assemble}\"\n\
         echo \"submitted: training $train, cells $cells, scored cells $scored; logs in $UNITS/logs\"\n",
        root = crate::options::repo_root().display(),
    ));
    s
}

/// The JSON the plan prints with `--json`.
pub fn plan_json(plan: &Plan) -> Value {
    let pending = plan.pending().count();
    json!({
        "command": plan.command,
        "profile": plan.profile,
        "out": plan.out,
        "pending": pending,
        "units": plan.units,
    })
}
