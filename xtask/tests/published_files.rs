//! Every file a published summary.json lists is published beside it (a CSV over 1 MiB as
//! `<name>.gz`), and every summary names the CPU it ran on: a reader can recompute each
//! quoted number from the published files.
//!
//! `STALE` lists the gaps left by summaries published before the episode data was
//! published (issue 29). An entry that is no longer missing fails the test, so the list
//! can only shrink: the next `reproduce --publish` of a profile removes its entries.

use omninav_lab::report::published_file;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// (summary folder under docs/results, file) published before issue 29, with the command
/// that republishes it.
const STALE: &[(&str, &str)] = &[
    // `cargo xtask protocol-study --profile paper` (its policies are not shipped: the
    // study trains them, about 3 hours on 2 cores)
    ("paper/protocol-study", "final_episodes.csv"),
    // `cargo xtask reproduce --profile quick --publish docs/results/quick` and the quick
    // studies' own commands
    ("quick/ablation", "e1a_training_curves.csv"),
    ("quick/ablation", "e1c_episodes.csv"),
    ("quick/compare-baselines", "e2b_episodes.csv"),
    ("quick/compare-baselines", "e2d_episodes.csv"),
    ("quick/dynamic-test", "e3_episodes.csv"),
    ("quick/generalise", "episodes.csv"),
    ("quick/generalise", "e4a_episodes.csv"),
    ("quick/memory-ablation", "episodes.csv"),
    ("quick/memory-ablation", "speed_episodes.csv"),
    ("quick/sweep-friction-inertia", "e4a_episodes.csv"),
];

/// Summaries written before the CPU was recorded.
const NO_CPU: &[&str] = &["paper/protocol-study"];

fn summaries(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for profile in std::fs::read_dir(root).unwrap() {
        let profile = profile.unwrap().path();
        if !profile.is_dir() {
            continue;
        }
        for exp in std::fs::read_dir(&profile).unwrap() {
            let dir = exp.unwrap().path();
            if dir.join("summary.json").exists() {
                out.push(dir);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_file_a_published_summary_lists_is_published() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results");
    let dirs = summaries(&root);
    assert!(
        dirs.len() >= 10,
        "{} summaries under {}",
        dirs.len(),
        root.display()
    );
    let mut missing = Vec::new();
    let mut stale_seen = Vec::new();
    for dir in &dirs {
        let rel = dir
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let s: Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap())
            .unwrap_or_else(|e| panic!("{rel}/summary.json: {e}"));
        let files = s["files"]
            .as_array()
            .unwrap_or_else(|| panic!("{rel}/summary.json lists no files"));
        for f in files.iter().map(|f| f.as_str().unwrap()) {
            let stale = STALE.contains(&(rel.as_str(), f));
            match (published_file(dir, f), stale) {
                (Some(_), true) => panic!(
                    "{rel}/{f} is published now: remove it from STALE in {}",
                    file!()
                ),
                (Some(_), false) => {}
                (None, true) => stale_seen.push((rel.clone(), f.to_string())),
                (None, false) => missing.push(format!("{rel}/{f}")),
            }
        }
        let cpu = s["cpu"].as_str().is_some_and(|c| !c.is_empty());
        assert!(
            cpu || NO_CPU.contains(&rel.as_str()),
            "{rel}/summary.json does not name its CPU"
        );
    }
    assert!(
        missing.is_empty(),
        "listed by their summary but not published: {missing:?}"
    );
    // Every STALE entry names a real gap, not a summary that has gone.
    for (rel, f) in STALE {
        assert!(
            stale_seen.iter().any(|(r, g)| r == rel && g == f),
            "STALE entry {rel}/{f} matches no published summary's list: remove it"
        );
    }
}

#[test]
fn a_large_csv_is_published_gzipped_and_reads_back() {
    use std::io::Read;
    let small = b"a,b\n1,2\n".to_vec();
    let (name, bytes) = omninav_lab::report::publish_csv("x.csv", &small).unwrap();
    assert_eq!(
        (name.as_str(), bytes.as_slice()),
        ("x.csv", small.as_slice())
    );
    let big: Vec<u8> = (0..200_000)
        .flat_map(|k| format!("{k},{}\n", k % 7).into_bytes())
        .collect();
    assert!(big.len() > omninav_lab::report::GZIP_ABOVE_BYTES);
    let (name, gz) = omninav_lab::report::publish_csv("e.csv", &big).unwrap();
    assert_eq!(name, "e.csv.gz");
    assert!(gz.len() < big.len() / 3);
    let mut back = Vec::new();
    flate2::read::GzDecoder::new(gz.as_slice())
        .read_to_end(&mut back)
        .unwrap();
    assert_eq!(back, big);
    // The same data give the same bytes: no time stamp in the header.
    assert_eq!(
        gz,
        omninav_lab::report::publish_csv("e.csv", &big).unwrap().1
    );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("e.csv.gz"), &gz).unwrap();
    assert!(published_file(dir.path(), "e.csv").is_some());
    assert!(published_file(dir.path(), "f.csv").is_none());
}
