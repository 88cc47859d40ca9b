//! What the end-to-end tests of the experiment commands share.

use std::path::Path;
use std::process::{Command, Output};

/// Runs the xtask binary from the workspace root with `args` and `--out out`; a failure
/// fails the test with the command's output.
pub fn xtask(args: &[&str], out: &Path) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(&root)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// After a local run of `command` (smoke profile) into `out`: `plan` lists exactly the
/// work it did, all of it done: one cell per evaluation the run cached, none pending.
/// Units are found by running the command in a planning mode (issue 32); a cell that
/// planning misses would be computed only by the assembling run, not by a cluster.
#[allow(dead_code)]
pub fn plan_matches_the_run(command: &str, out: &Path) {
    let o = xtask(&["plan", command, "--profile", "smoke", "--json"], out);
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(plan["pending"], 0, "{plan:#}");
    let cells = plan["units"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|u| u["kind"] == "cell")
        .count();
    fn cached(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .map(|p| match p.is_dir() {
                true => cached(&p),
                false => usize::from(
                    p.extension().is_some_and(|e| e == "json")
                        && p.parent().is_some_and(|d| d.ends_with("work")),
                ),
            })
            .sum()
    }
    assert_eq!(cells, cached(out), "one unit per cached evaluation");
}
