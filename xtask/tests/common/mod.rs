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
