//! Issue 32's work units end to end: `plan` lists exactly the work a local run does, the
//! generated Slurm script (run by a stand-in `sbatch` that executes each array task)
//! trains, evaluates and assembles outputs identical to the local run's, and units are
//! safe when two workers get the same one, when one is killed, and when one fails.

mod common;

use common::xtask;
use serde_json::Value;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn plan(out: &Path) -> Value {
    let o = xtask(&["plan", "reproduce", "--profile", "smoke", "--json"], out);
    serde_json::from_slice(&o.stdout).unwrap()
}

fn units<'a>(plan: &'a Value, kind: &str) -> Vec<&'a Value> {
    plan["units"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|u| u["kind"] == kind)
        .collect()
}

fn id(u: &Value) -> &str {
    u["id"].as_str().unwrap()
}

/// `xtask run-unit ID --out OUT`, not waited for.
fn spawn_unit(id: &str, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(root())
        .args(["run-unit", id, "--jobs", "1", "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Runs unit `id` while this process holds the claim `lock` (as another worker would):
/// the worker must wait, with `output` not yet written, then succeed once the claim is let
/// go. Returns its output.
fn while_claimed(lock: &Path, id: &str, out: &Path, output: &Path) -> Output {
    std::fs::create_dir_all(lock.parent().unwrap()).unwrap();
    let held = File::create(lock).unwrap();
    held.lock().unwrap();
    let mut waiting = spawn_unit(id, out);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        waiting.try_wait().unwrap().is_none(),
        "it waits for the claim"
    );
    assert!(!output.exists());
    held.unlock().unwrap();
    let done = waiting.wait_with_output().unwrap();
    assert!(done.status.success(), "{}", text(&done));
    done
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn files_under(dir: &Path, keep: &dyn Fn(&Path) -> bool) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files_under(&p, keep));
        } else if keep(&p) {
            out.push(p);
        }
    }
    out
}

/// A stand-in for Slurm's `sbatch`: logs its arguments and runs the job at once, each
/// task of an `--array` in turn with its SLURM_ARRAY_TASK_ID, printing a job id as
/// `--parsable` does. Running in submission order honours every dependency. With
/// SBATCH_DRY set it only logs.
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
echo "$*" >> "$SBATCH_LOG"
array=""; wrap=""; cpus=1; rest=()
while [ $# -gt 0 ]; do
    case "$1" in
        --array=*) array="${1#--array=}" ;;
        --cpus-per-task=*) cpus="${1#--cpus-per-task=}" ;;
        --wrap) wrap="$2"; shift ;;
        --*) ;;
        *) rest+=("$1") ;;
    esac
    shift
done
if [ -n "${SBATCH_DRY:-}" ]; then
    :
elif [ -n "$wrap" ]; then
    bash -c "$wrap" >> "$SBATCH_LOG.out" 2>&1 || exit 1
else
    range="${array%%\%*}"
    for i in $(seq "${range%-*}" "${range#*-}"); do
        SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=$cpus "${rest[@]}" >> "$SBATCH_LOG.out" 2>&1 || exit 1
    done
fi
echo "$RANDOM$RANDOM"
"#;

/// Runs the generated script `script` with the stand-in `sbatch` (logging to
/// `<tmp>/sbatch.log`) and CAP=3.
fn submit(script: &Path, tmp: &Path, dry: bool) -> Output {
    let bin = tmp.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(&sbatch, FAKE_SBATCH).unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(&sbatch)
        .status()
        .unwrap();
    let mut c = Command::new("bash");
    c.arg(script)
        .env(
            "PATH",
            format!("{}:{}", bin.display(), std::env::var("PATH").unwrap()),
        )
        .env("SBATCH_LOG", tmp.join("sbatch.log"))
        .env("CAP", "3");
    if dry {
        c.env("SBATCH_DRY", "1");
    }
    c.output().unwrap()
}

#[test]
fn the_paper_profiles_slurm_script_submits_arrays_slurm_accepts() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = xtask(
        &[
            "plan",
            "reproduce",
            "--profile",
            "paper",
            "--no-pretrained",
            "--json",
        ],
        &out,
    );
    let p: Value = serde_json::from_slice(&o.stdout).unwrap();
    let (train, cells) = (units(&p, "train"), units(&p, "cell"));
    assert!(!train.is_empty() && cells.len() > 100, "{}", cells.len());
    let run = submit(Path::new(p["slurm"].as_str().unwrap()), tmp.path(), true);
    assert!(run.status.success(), "{}", text(&run));
    let units_dir = out.join("units");
    let lines = |name: &str| -> Vec<String> {
        std::fs::read_to_string(units_dir.join(format!("slurm-{name}.txt")))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let listed = |ls: &[String]| ls.iter().map(|l| l.split(' ').count()).sum::<usize>();
    let (t, c, s) = (lines("train"), lines("cells"), lines("scored"));
    assert_eq!(listed(&t), train.len());
    assert_eq!(listed(&c) + listed(&s), cells.len());
    // No array passes Slurm's default MaxArraySize (1,001).
    for ls in [&t, &c, &s] {
        assert!(!ls.is_empty() && ls.len() <= 1000, "{}", ls.len());
    }
    let submitted = std::fs::read_to_string(tmp.path().join("sbatch.log")).unwrap();
    let lines: Vec<&str> = submitted.lines().collect();
    assert_eq!(lines.len(), 4, "{submitted}");
    assert!(lines[0].contains(&format!("--array=0-{}%3", t.len() - 1)));
    assert!(lines[2].contains(&format!("--array=0-{}%3", s.len() - 1)));
    assert!(lines[2].contains("--dependency=afterok:"));
    assert!(lines[3].contains("--no-pretrained") && lines[3].contains("--assemble"));
}

#[test]
fn the_slurm_script_runs_every_unit_and_the_assembled_outputs_equal_a_local_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (local, cluster) = (tmp.path().join("local"), tmp.path().join("cluster"));
    xtask(&["reproduce", "--profile", "smoke", "--jobs", "2"], &local);

    let p = plan(&cluster);
    let (train, cells) = (units(&p, "train"), units(&p, "cell"));
    // The plan is exactly the work the local run did: one unit per policy folder and one
    // per cached evaluation.
    let policies = std::fs::read_dir(local.join("policies/smoke"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().is_dir())
        .count();
    let cached = files_under(&local, &|f| {
        f.extension().is_some_and(|e| e == "json")
            && f.parent().is_some_and(|d| d.ends_with("work"))
    });
    assert_eq!(train.len(), policies);
    assert_eq!(cells.len(), cached.len());
    let train_ids: Vec<&str> = train.iter().map(|u| id(u)).collect();
    let mut all: Vec<&str> = p["units"].as_array().unwrap().iter().map(id).collect();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), train.len() + cells.len(), "ids are unique");
    assert!(
        cells
            .iter()
            .any(|c| c["needs"].as_array().unwrap().is_empty())
    );
    for c in &cells {
        for n in c["needs"].as_array().unwrap() {
            assert!(train_ids.contains(&n.as_str().unwrap()), "{c}");
        }
    }
    for u in p["units"].as_array().unwrap() {
        assert_eq!(u["done"], false);
        assert!(
            cluster
                .join("units")
                .join(format!("{}.json", id(u)))
                .exists()
        );
    }
    // Content-addressed: planning again gives the same ids.
    assert_eq!(plan(&cluster)["units"], p["units"]);

    // Assembling before the units ran computes nothing: it fails, naming what is missing.
    let early = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(root())
        .args(
            p["assemble"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap()),
        )
        .output()
        .unwrap();
    assert!(!early.status.success());
    assert!(
        train_ids.iter().any(|t| text(&early).contains(t)),
        "{}",
        text(&early)
    );
    assert!(!cluster.join("ablation/smoke/summary.json").exists());

    let script = PathBuf::from(p["slurm"].as_str().unwrap());
    let s = std::fs::read_to_string(&script).unwrap();
    assert!(s.contains("--dependency=\"afterok:$train\""), "{s}");
    assert!(s.contains("--array=\"0-$((n - 1))%$CAP\""), "{s}");
    let log = tmp.path().join("sbatch.log");
    let run = submit(&script, tmp.path(), false);
    let submitted = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        run.status.success(),
        "{}\n{submitted}\n{}",
        text(&run),
        std::fs::read_to_string(log.with_extension("log.out")).unwrap_or_default()
    );
    // Training, then the scored cells after it, then the assembly after everything.
    let lines: Vec<&str> = submitted.lines().collect();
    assert_eq!(lines.len(), 4, "{submitted}");
    assert!(lines[0].contains("--job-name=omninav-train") && lines[0].contains("%3"));
    assert!(!lines[1].contains("--dependency"), "{}", lines[1]);
    assert!(lines[2].contains("--dependency=afterok:"), "{}", lines[2]);
    assert!(lines[3].contains("--assemble"), "{}", lines[3]);
    for u in p["units"].as_array().unwrap() {
        let log = cluster.join("units/logs").join(format!("{}.log", id(u)));
        assert!(std::fs::read_to_string(&log).unwrap().contains("done in"));
    }

    let compare = Command::new("python3")
        .arg(root().join("scripts/compare-results.py"))
        .arg(&local)
        .arg(&cluster)
        .output()
        .unwrap();
    assert!(compare.status.success(), "{}", text(&compare));
    assert!(
        text(&compare).contains(" 0 differences"),
        "{}",
        text(&compare)
    );
    assert_eq!(plan(&cluster)["pending"], 0, "every unit is done");
}

#[test]
fn two_workers_on_one_unit_compute_it_once_and_killed_or_failed_units_are_safe() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let p = plan(&out);
    let train = units(&p, "train");
    let scored = units(&p, "cell")
        .into_iter()
        .find(|c| !c["needs"].as_array().unwrap().is_empty())
        .unwrap();
    let need = scored["needs"][0].as_str().unwrap();

    // A cell of a policy not trained yet fails, naming the unit that trains it.
    let early = spawn_unit(id(scored), &out).wait_with_output().unwrap();
    assert!(!early.status.success());
    assert!(text(&early).contains(need), "{}", text(&early));
    // An unknown id fails, saying so.
    let bogus = spawn_unit("train-0000000000000000", &out)
        .wait_with_output()
        .unwrap();
    assert!(!bogus.status.success());
    assert!(text(&bogus).contains("no unit"), "{}", text(&bogus));

    // A policy folder another process holds is waited for: the worker says so, trains
    // nothing meanwhile, and trains once the claim is let go.
    let folder = out.join("policies/smoke");
    let unit_of = |id: &str| -> Value {
        serde_json::from_str(
            &std::fs::read_to_string(out.join("units").join(format!("{id}.json"))).unwrap(),
        )
        .unwrap()
    };
    let slug = unit_of(need)["work"]["slug"].as_str().unwrap().to_string();
    let first = while_claimed(
        &folder.join(format!(".{slug}-seed0.lock")),
        need,
        &out,
        &folder.join(format!("{slug}-seed0")),
    );
    assert!(
        text(&first).contains("waiting for another process"),
        "{}",
        text(&first)
    );
    assert!(text(&first).contains(": training "), "{}", text(&first));

    // Two workers handed the same training unit at once: neither trains it again.
    let other = train.iter().map(|u| id(u)).find(|t| *t != need).unwrap();
    let (a, b) = (spawn_unit(other, &out), spawn_unit(other, &out));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(
        a.status.success() && b.status.success(),
        "{}{}",
        text(&a),
        text(&b)
    );
    let trained = [&a, &b]
        .iter()
        .filter(|o| text(o).contains(": training "))
        .count();
    assert_eq!(trained, 1, "{}\n---\n{}", text(&a), text(&b));

    // Killed half-way through the slowest cell, a worker leaves no claim behind: the
    // next one computes it (or finds it, if the kill came late).
    let slow = units(&p, "cell")
        .into_iter()
        .filter(|c| c["label"].as_str().unwrap().contains("mppi"))
        .max_by_key(|c| c["size"].as_u64().unwrap())
        .unwrap();
    let mut killed = spawn_unit(id(slow), &out);
    std::thread::sleep(Duration::from_millis(400));
    killed.kill().unwrap();
    killed.wait().unwrap();
    let again = spawn_unit(id(slow), &out).wait_with_output().unwrap();
    assert!(again.status.success(), "{}", text(&again));

    // A cell another process holds is waited for, not computed beside it.
    let unit = unit_of(id(scored));
    let work = out.join(unit["work"]["dir"].as_str().unwrap()).join("work");
    let key = unit["work"]["key"].as_str().unwrap();
    while_claimed(
        &work.join(format!("{key}.lock")),
        id(scored),
        &out,
        &work.join(format!("{key}.json")),
    );
    let stored: Value =
        serde_json::from_slice(&std::fs::read(work.join(format!("{key}.json"))).unwrap()).unwrap();
    assert!(stored["output"].as_array().is_some_and(|r| !r.is_empty()));
    // No temporary file is left beside it.
    let partial = files_under(&out, &|f| f.to_string_lossy().ends_with(".partial"));
    assert!(partial.is_empty(), "{partial:?}");
}
