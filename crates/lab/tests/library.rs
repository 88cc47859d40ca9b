//! The experiments library used as a library, not through xtask: a program of one's own
//! opens a profile, runs an experiment and hears everything through its own `Progress`.

use omninav_lab::{Experiment, Lab, ProfileName, Progress, RunOptions, Task};
use std::sync::{Arc, Mutex};

/// Keeps every note and counts the episodes reported done.
#[derive(Default)]
struct Recorder {
    notes: Mutex<Vec<String>>,
    episodes: Arc<Mutex<u64>>,
}

struct Count(Arc<Mutex<u64>>);

impl Task for Count {
    fn inc(&self, n: u64) {
        *self.0.lock().unwrap() += n;
    }
    fn set_position(&self, _: u64) {}
    fn set_message(&self, _: String) {}
    fn finish(&self) {}
}

impl Progress for Recorder {
    fn episodes(&self, _: &str, _: u64) -> Box<dyn Task> {
        Box::new(Count(self.episodes.clone()))
    }
    fn updates(&self, _: u64) -> Box<dyn Task> {
        Box::new(Count(Arc::new(Mutex::new(0))))
    }
    fn note(&self, line: &str) {
        self.notes.lock().unwrap().push(line.to_string());
    }
}

#[test]
fn a_program_runs_the_smoke_ablation_and_hears_where_its_outputs_went() {
    let out = tempfile::tempdir().unwrap();
    let mut options = RunOptions::new(ProfileName::Smoke);
    options.out = out.path().to_path_buf();
    let recorder = Arc::new(Recorder::default());
    let lab = Lab::open(&options, recorder.clone()).unwrap();
    lab.run(Experiment::Ablation).unwrap();

    let dir = out.path().join("ablation/smoke");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["experiment"], "ablation");
    let files = summary["files"].as_array().unwrap();
    assert!(files.iter().all(|f| dir.join(f.as_str().unwrap()).exists()));

    // Table 6's rows link replays of their episodes, each the scored episode itself.
    let links = summary["results"]["e1c"]["replays"].as_array().unwrap();
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let records = std::fs::read_to_string(dir.join("e1c_episodes.csv")).unwrap();
    assert!(!links.is_empty());
    for row in ["PPO", "PPO-GRU", "go-to-goal (reference)"] {
        assert!(links.iter().any(|l| l["row"] == row), "{row} has a replay");
    }
    for l in links {
        let file = l["file"].as_str().unwrap();
        assert!(
            report.contains(&format!("]({file})")),
            "the report links {file}"
        );
        let page = std::fs::read_to_string(dir.join(file)).unwrap();
        let data = omninav_replay::read_data(&page).unwrap();
        let rec = &data["tracks"][0]["record"];
        assert_eq!(rec["seed"], l["seed"]);
        let seed = l["seed"].as_u64().unwrap();
        let train_seed = l["train_seed"]
            .as_u64()
            .map_or(String::new(), |s| s.to_string());
        let row = records
            .lines()
            .find(|line| {
                let c: Vec<&str> = line.split(',').collect();
                c.len() > 2
                    && c[0] == l["row"].as_str().unwrap()
                    && c[1] == train_seed
                    && c[2] == seed.to_string()
            })
            .unwrap_or_else(|| panic!("seed {seed} of {} is in the CSV", l["row"]));
        let c: Vec<&str> = row.split(',').collect();
        assert_eq!(
            c[3],
            rec["success"].to_string(),
            "the replay's outcome is the scored one"
        );
        assert_eq!(c[9], rec["steps"].to_string());
    }

    let notes = recorder.notes.lock().unwrap().clone();
    assert!(
        !notes
            .iter()
            .any(|n| n.contains("differs from its scored record")),
        "{notes:#?}"
    );
    let wrote = format!("ablation: outputs in {}", dir.display());
    assert!(notes.contains(&wrote), "{notes:#?}");
    assert!(
        notes.iter().any(|n| n.contains("training")),
        "the two policies are trained and said so: {notes:#?}"
    );
    let table6 = lab.profile.ablation.table_episodes * lab.profile.seeds as u64 * 2;
    assert!(
        *recorder.episodes.lock().unwrap() >= table6,
        "every Table 6 episode is reported done"
    );

    // A second run finds the folder complete and says so instead of redoing it.
    recorder.notes.lock().unwrap().clear();
    lab.run(Experiment::Ablation).unwrap();
    let notes = recorder.notes.lock().unwrap().clone();
    assert!(notes.iter().any(|n| n.contains("up to date")), "{notes:#?}");
}
