//! `xtask reproduce --profile smoke` end to end: every experiment writes its files, each
//! summary.json has the schema and sane values, a second run reuses everything, and a
//! folder left incomplete is redone.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

const EXPERIMENTS: [&str; 4] = [
    "ablation",
    "compare-baselines",
    "dynamic-test",
    "sweep-friction-inertia",
];

fn reproduce(out: &Path, extra: &[&std::ffi::OsStr]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .current_dir(&root)
        .args(["reproduce", "--profile", "smoke", "--jobs", "2", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reproduce failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn summary(out: &Path, exp: &str) -> Value {
    let p = out.join(exp).join("smoke").join("summary.json");
    serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap()
}

/// Every number under a key ending in `success_rate` (bare, or a stat's mean, values and
/// interval) must be a rate.
fn check_rates(v: &Value, under_rate: bool, path: &str, seen: &mut usize) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let rate = under_rate || k.ends_with("success_rate") || k == "success_rate_mean";
                check_rates(x, rate, &format!("{path}.{k}"), seen);
            }
        }
        Value::Array(xs) => {
            for (i, x) in xs.iter().enumerate() {
                check_rates(x, under_rate, &format!("{path}[{i}]"), seen);
            }
        }
        Value::Number(n) if under_rate => {
            let x = n.as_f64().unwrap();
            assert!((0.0..=1.0).contains(&x), "{path} = {x} is not a rate");
            *seen += 1;
        }
        _ => {}
    }
}

/// A table row (see `experiments::Row`) of `per_seed` episodes for each of `seeds`.
fn check_row(row: &Value, seeds: u64, per_seed: u64) {
    assert_eq!(row["seeds"], seeds, "{row}");
    assert_eq!(row["episodes_per_seed"], per_seed, "{row}");
    assert_eq!(row["pooled"]["episodes"], seeds * per_seed, "{row}");
    for k in ["mean", "std", "ci95"] {
        assert!(!row["success_rate"][k].is_null(), "{row}");
    }
}

#[test]
fn smoke_reproduce_writes_every_output_and_reuses_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let first = String::from_utf8_lossy(&reproduce(out, &[]).stdout).into_owned();
    assert!(first.contains("training"), "{first}");

    for exp in EXPERIMENTS {
        let s = summary(out, exp);
        for k in [
            "experiment",
            "profile",
            "command",
            "elapsed_s",
            "inputs",
            "files",
            "results",
        ] {
            assert!(!s[k].is_null(), "{exp}: summary.json lacks {k}");
        }
        assert_eq!(s["experiment"], exp);
        assert_eq!(s["profile"], "smoke");
        let files = s["files"].as_array().unwrap();
        assert!(files.iter().any(|f| f == "report.md"));
        assert!(files.iter().any(|f| f.as_str().unwrap().ends_with(".svg")));
        for f in files {
            let p = out.join(exp).join("smoke").join(f.as_str().unwrap());
            let bytes = std::fs::read(&p).unwrap_or_else(|_| panic!("{} missing", p.display()));
            assert!(!bytes.is_empty(), "{} is empty", p.display());
            if p.extension().is_some_and(|e| e == "png") {
                assert_eq!(&bytes[1..4], b"PNG", "{}", p.display());
            }
        }
        let report = std::fs::read_to_string(out.join(exp).join("smoke/report.md")).unwrap();
        assert!(
            report.contains("paper"),
            "{exp}: the report compares with the paper"
        );
        let verdicts = s["results"]["verdicts"].as_array().unwrap();
        assert!(verdicts.len() >= 3, "{exp}: the paper's claims are checked");
        for v in verdicts {
            assert!(v["holds"].is_boolean() && v["claim"].is_string(), "{v}");
        }
        let mut seen = 0;
        check_rates(&s["results"], false, exp, &mut seen);
        assert!(seen > 0, "{exp}: no success rate found");
    }

    // Episode counts as the smoke profile asks (configs/experiments/smoke.ron).
    let a = summary(out, "ablation");
    let rows = a["results"]["e1c"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3, "PPO, PPO-GRU and the reference");
    for r in rows {
        check_row(r, 1, 3);
    }
    assert_eq!(a["results"]["e1b"].as_array().unwrap().len(), 2);
    let c = summary(out, "compare-baselines");
    for r in c["results"]["e2b"]["rows"].as_array().unwrap() {
        check_row(r, 1, 2);
    }
    let speeds = c["results"]["e2d"]["speeds"].as_array().unwrap();
    assert_eq!(speeds.len(), 2, "speeds 0 and 4 m/s");
    for s in speeds {
        for r in s["rows"].as_array().unwrap() {
            check_row(r, 1, 2);
        }
    }
    assert_eq!(c["results"]["e2c"]["seed"], 1008);
    let d = summary(out, "dynamic-test");
    check_row(&d["results"]["e3"]["row"], 1, 3);
    let w = summary(out, "sweep-friction-inertia");
    let cells = w["results"]["e4a"]["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4, "2 taus x 2 mus");
    for cell in cells {
        check_row(&cell["row"], 1, 2);
    }
    let episodes_csv =
        std::fs::read_to_string(out.join("sweep-friction-inertia/smoke/e4a_episodes.csv")).unwrap();
    assert_eq!(episodes_csv.lines().count(), 1 + 4 * 2);

    // A second run finds everything complete.
    let published = out.join("published");
    let second = String::from_utf8_lossy(
        &reproduce(out, &["--publish".as_ref(), published.as_os_str()]).stdout,
    )
    .into_owned();
    assert_eq!(second.matches("up to date").count(), 4, "{second}");
    assert!(second.contains("reusing the complete policy"), "{second}");
    assert!(!second.contains("training "), "{second}");

    // The overview lists every claim; the published copy holds every listed file.
    let overview = std::fs::read_to_string(out.join("overview-smoke.md")).unwrap();
    for exp in EXPERIMENTS {
        assert!(
            overview.contains(&format!("{exp}/smoke/report.md")),
            "{overview}"
        );
        let s = summary(out, exp);
        for f in s["files"].as_array().unwrap() {
            let f = f.as_str().unwrap();
            assert!(
                omninav_lab::report::published_file(&published.join(exp), f).is_some(),
                "{exp}/{f}: every file a summary lists is published, the episode CSVs too"
            );
        }
        assert!(published.join(exp).join("summary.json").exists());
    }
    let readme = std::fs::read_to_string(published.join("README.md")).unwrap();
    assert!(readme.contains("ablation/report.md") && readme.contains("holds here"));
    assert!(readme.contains("## Episode data") && readme.contains("e4a_episodes.csv"));

    // A folder with a missing file is redone; the cached episodes make that cheap and
    // give the same table.
    let before = summary(out, "dynamic-test")["results"]["e3"]["row"]["success_rate"].clone();
    std::fs::remove_file(out.join("dynamic-test/smoke/fig17_velocity.png")).unwrap();
    let third = String::from_utf8_lossy(&reproduce(out, &[]).stdout).into_owned();
    assert_eq!(third.matches("up to date").count(), 3, "{third}");
    assert!(out.join("dynamic-test/smoke/fig17_velocity.png").exists());
    let after = summary(out, "dynamic-test")["results"]["e3"]["row"]["success_rate"].clone();
    assert_eq!(before, after);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn editing_a_scenario_file_redoes_only_the_experiment_that_uses_it() {
    let dir = tempfile::tempdir().unwrap();
    let configs = dir.path().join("configs");
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs"),
        &configs,
    );
    let profile = configs.join("experiments/smoke.ron");
    let out = dir.path().join("results");
    let run = || {
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(["reproduce", "--jobs", "2", "--config"])
            .arg(&profile)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    run();
    assert!(
        out.join("sweep-friction-inertia/smoke/summary.json")
            .exists()
    );
    // Only the E4a scene changes: its movers slow down.
    let scene = configs.join("scenarios/sweep.ron");
    let text = std::fs::read_to_string(&scene).unwrap();
    let edited = text.replace("speed: (1.4, 1.4)", "speed: (0.5, 0.5)");
    assert_ne!(edited, text);
    std::fs::write(&scene, edited).unwrap();
    let second = run();
    assert_eq!(second.matches("up to date").count(), 3, "{second}");
    assert!(
        second.contains("sweep-friction-inertia: outputs in"),
        "{second}"
    );
}
