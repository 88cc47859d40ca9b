//! docs/ARCHITECTURE.md stays true: every source file of every crate is named in it (by
//! its path under the crate's `src/`, a folder module by its folder), and every source
//! path it names exists. A file added, moved or deleted without the map fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The `src/` folders of the workspace: each crate's, xtask's and the root package's.
fn src_dirs() -> Vec<(String, PathBuf)> {
    let root = root();
    let mut dirs = vec![
        ("omninav".to_string(), root.join("src")),
        ("xtask".to_string(), root.join("xtask/src")),
    ];
    let mut crates: Vec<_> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("src").is_dir())
        .collect();
    crates.sort();
    for c in crates {
        let name = c.file_name().unwrap().to_string_lossy().into_owned();
        dirs.push((name, c.join("src")));
    }
    dirs
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// How the map must name `file` (relative to its `src/`): `lib.rs` and `main.rs` are the
/// crate's own paragraph; `a/mod.rs` is the folder `a/`; anything else its path.
fn expected_name(rel: &Path) -> Option<String> {
    let s = rel.to_string_lossy().replace('\\', "/");
    match s.as_str() {
        "lib.rs" | "main.rs" => None,
        _ => Some(match s.strip_suffix("/mod.rs") {
            Some(folder) => format!("{folder}/"),
            None => s,
        }),
    }
}

#[test]
fn every_source_file_is_named_in_the_architecture_map() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let mut missing = Vec::new();
    for (krate, src) in src_dirs() {
        let mut files = Vec::new();
        rs_files(&src, &mut files);
        for f in files {
            let rel = f.strip_prefix(&src).unwrap();
            if let Some(name) = expected_name(rel)
                && !doc.contains(&name)
            {
                missing.push(format!("{krate}: {name}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/ARCHITECTURE.md does not name: {missing:#?}"
    );
}

#[test]
fn every_source_path_the_map_names_exists() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let mut known = BTreeSet::new();
    for (_, src) in src_dirs() {
        let mut files = Vec::new();
        rs_files(&src, &mut files);
        for f in files {
            let rel = f
                .strip_prefix(&src)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let full = f
                .strip_prefix(root())
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            known.insert(format!("src/{rel}"));
            known.insert(rel);
            known.insert(full);
        }
    }
    // Test, bench and example files are named by their path from the crate root too.
    let mut others = Vec::new();
    for sub in ["tests", "benches", "examples", "xtask/tests"] {
        let d = root().join(sub);
        if d.is_dir() {
            rs_files(&d, &mut others);
        }
    }
    for c in std::fs::read_dir(root().join("crates")).unwrap() {
        let c = c.unwrap().path();
        if c.join("build.rs").exists() {
            known.insert("build.rs".to_string());
        }
        for sub in ["tests", "benches", "examples"] {
            if c.join(sub).is_dir() {
                rs_files(&c.join(sub), &mut others);
            }
        }
    }
    for f in others {
        let full = f
            .strip_prefix(root())
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let parts: Vec<&str> = full.split('/').collect();
        // `tests/x.rs`, `crates/agent/tests/x.rs` and `xtask/tests/x.rs` all count.
        for k in 0..parts.len() {
            known.insert(parts[k..].join("/"));
        }
    }
    let mut unknown = Vec::new();
    for span in doc.split('`').skip(1).step_by(2) {
        // Each `a.rs`, `a/b.rs` or `{a,b}.rs`-free path inside backticks.
        for word in span.split([' ', ',', '(', ')']) {
            let w = word.trim_end_matches(['.', ':', ';']);
            if w.ends_with(".rs") && !w.contains('{') && !w.contains('*') && !known.contains(w) {
                unknown.push(w.to_string());
            }
        }
    }
    assert!(
        unknown.is_empty(),
        "docs/ARCHITECTURE.md names files that do not exist: {unknown:#?}"
    );
}
