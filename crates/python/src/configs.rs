//! Config files found on disk, or among the copies of the repository's `configs/` bundled
//! into the module (by `build.rs`) for an installed package run from anywhere.
//!
//! The loader reads files, and an environment file names its parts by relative path, so
//! the bundle is written out once per process into a folder named by its contents' hash
//! and loaded from there like any checkout.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

include!(concat!(env!("OUT_DIR"), "/bundled_configs.rs"));

/// The bundled files' names, e.g. `env/train.ron`.
pub fn names() -> Vec<&'static str> {
    FILES.iter().map(|(n, _)| *n).collect()
}

/// The file to load for `path`: `path` itself when it exists, else the bundled file it
/// names (`configs/env/train.ron`, `env/train.ron` or just `train`).
pub fn resolve(path: &str) -> Result<PathBuf, String> {
    let p = Path::new(path);
    if p.exists() {
        return Ok(p.to_path_buf());
    }
    let mut name = path.trim_start_matches("./");
    if let Some(i) = name.rfind("configs/") {
        name = &name[i + "configs/".len()..];
    }
    let name = if name.contains('/') || name.ends_with(".ron") {
        name.to_string()
    } else {
        format!("env/{name}.ron")
    };
    if !FILES.iter().any(|(n, _)| *n == name) {
        let envs: Vec<&str> = FILES
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| n.starts_with("env/"))
            .collect();
        return Err(format!(
            "{path}: no such file, and not a bundled config (bundled environments: {})",
            envs.join(", ")
        ));
    }
    Ok(bundle_dir()?.join(name))
}

/// The folder the bundle is written to, once per process.
fn bundle_dir() -> Result<PathBuf, String> {
    static DIR: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    DIR.get_or_init(write_bundle).clone()
}

fn write_bundle() -> Result<PathBuf, String> {
    // FNV-1a over names and contents: a new bundle never reuses an old folder.
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for (n, bytes) in FILES {
        for b in n.bytes().chain(bytes.iter().copied()) {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    let dir = std::env::temp_dir().join(format!("omninav-configs-{h:016x}"));
    let fail =
        |p: &Path, e: std::io::Error| format!("writing the bundled config {}: {e}", p.display());
    for (n, bytes) in FILES {
        let file = dir.join(n);
        if std::fs::read(&file).is_ok_and(|b| b == *bytes) {
            continue;
        }
        let parent = file.parent().unwrap_or(&dir);
        std::fs::create_dir_all(parent).map_err(|e| fail(parent, e))?;
        // Written aside and renamed, so a process reading meanwhile sees a whole file.
        let tmp = file.with_extension(format!("ron.{}", std::process::id()));
        std::fs::write(&tmp, bytes).map_err(|e| fail(&tmp, e))?;
        std::fs::rename(&tmp, &file).map_err(|e| fail(&file, e))?;
    }
    Ok(dir)
}
