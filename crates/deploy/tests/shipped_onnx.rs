//! Every shipped paper policy of PPO and PPO-GRU carries its `policy.onnx`, and every
//! shipped `policy.onnx` is byte for byte what the exporter writes from the `model.bpk`
//! beside it: a retrained or re-exported policy cannot leave a stale graph behind.

use omninav_deploy::export_checkpoint;
use std::path::Path;

const SHIPPED: &str = "docs/results/paper/policies";
/// The paper's two policies and issue 31's navigator: each of their shipped seeds must
/// carry a graph. (The regime study's variants beside them are exported on demand, to keep
/// the clone small.)
const MUST_CARRY: [&str; 3] = ["ppo-seed", "ppo-gru-seed", "ppo-gru-navigator-seed"];

#[test]
fn shipped_onnx_models_are_in_sync_with_their_checkpoints() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(SHIPPED);
    let mut checked = 0;
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    for dir in dirs {
        let slug = dir.file_name().unwrap().to_string_lossy().into_owned();
        // A partial run shipped for resuming has no model.bpk yet.
        if !dir.join("model.bpk").exists() {
            continue;
        }
        let onnx = dir.join("policy.onnx");
        let must = MUST_CARRY.iter().any(|p| {
            slug.strip_prefix(p)
                .is_some_and(|s| s.parse::<u32>().is_ok())
        });
        if !onnx.exists() {
            assert!(
                !must,
                "{slug}: no policy.onnx; run `cargo xtask export --checkpoint {SHIPPED}/{slug}`"
            );
            continue;
        }
        let shipped = std::fs::read(&onnx).unwrap();
        let fresh = export_checkpoint(&dir).unwrap().to_bytes();
        assert!(
            shipped == fresh,
            "{slug}: policy.onnx is not the export of model.bpk; run `cargo xtask export --checkpoint {SHIPPED}/{slug}`"
        );
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} shipped graphs checked");
}
