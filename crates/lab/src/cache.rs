//! Evaluations kept between runs: each output is stored under `<dir>/work/<key>.json`
//! beside the inputs it was computed from and reused only for exactly those inputs; the
//! cache also counts the seconds of evaluation behind an experiment's numbers.
//!
//! A missing output is computed under a claim on `<dir>/work/<key>.lock`, so that two
//! processes given the same work (two workers of a cluster handed one unit, or a worker
//! and a local run) compute it once: the second waits and then reads the first's output.

use crate::files::{claim, write_atomic};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};
use std::cell::Cell;
use std::path::Path;
use std::time::Instant;

/// How a refusal of `--assemble` ends: what to do about the missing unit (here, where
/// the cache refuses to compute, so the cache needs nothing of the units' planning).
pub const ASSEMBLE_HINT: &str =
    "--assemble computes nothing: run its unit, `cargo xtask plan` lists them";

/// The evaluation cache of one process; its count of seconds restarts with each
/// experiment.
#[derive(Default)]
pub struct Cache {
    /// Seconds of evaluation behind the current experiment's numbers, cached or not, so
    /// that a report rebuilt from cached episodes still says what its numbers cost.
    work_s: Cell<f64>,
    /// Assembling only (`--assemble`): a missing output is an error, not computed.
    strict: bool,
}

impl Cache {
    /// A cache that computes what it lacks, or, `strict`, refuses to.
    pub fn new(strict: bool) -> Self {
        Self {
            strict,
            ..Self::default()
        }
    }

    /// `f()`, or its stored output when `<dir>/work/<key>.json` was written for the
    /// same `inputs`. `--force` does not bypass this: the same inputs give the same
    /// records, so recomputing them would only cost time.
    pub fn get_or_run<T: Serialize + DeserializeOwned>(
        &self,
        dir: &Path,
        key: &str,
        inputs: &Value,
        f: impl FnOnce() -> anyhow::Result<T>,
    ) -> anyhow::Result<T> {
        let path = dir.join("work").join(format!("{key}.json"));
        if let Some(out) = self.stored(&path, inputs) {
            return Ok(out);
        }
        anyhow::ensure!(
            !self.strict,
            "evaluation {key} is not in {} ({ASSEMBLE_HINT})",
            path.display()
        );
        let _claim = claim(&path.with_extension("lock"), || {})?;
        // Another process may have written it while this one waited for the claim.
        if let Some(out) = self.stored(&path, inputs) {
            return Ok(out);
        }
        let start = Instant::now();
        let out = f()?;
        let seconds = start.elapsed().as_secs_f64();
        self.add_work(seconds);
        write_atomic(
            &path,
            serde_json::to_string(
                &json!({ "inputs": inputs, "seconds": seconds, "output": &out }),
            )?
            .as_bytes(),
        )?;
        Ok(out)
    }

    /// The output stored at `path` for exactly `inputs`, if there is one.
    pub fn stored<T: DeserializeOwned>(&self, path: &Path, inputs: &Value) -> Option<T> {
        let bytes = std::fs::read(path).ok()?;
        let stored = serde_json::from_slice::<Value>(&bytes).ok()?;
        if stored["inputs"] != *inputs {
            return None;
        }
        let out = serde_json::from_value::<T>(stored["output"].clone()).ok()?;
        self.add_work(stored["seconds"].as_f64().unwrap_or(0.0));
        Some(out)
    }

    /// Seconds of evaluation behind the outputs returned since [`Cache::restart_count`].
    pub fn work_s(&self) -> f64 {
        self.work_s.get()
    }

    /// Starts counting an experiment's evaluation seconds from zero.
    pub fn restart_count(&self) {
        self.work_s.set(0.0);
    }

    fn add_work(&self, seconds: f64) {
        self.work_s.set(self.work_s.get() + seconds);
    }
}

/// `v` as it reads back from JSON text. An `f32` turned straight into a `Value` widens
/// to f64 (0.99 becomes 0.9900000095367432) while its text is "0.99", so stored and
/// fresh inputs only compare equal in this form.
pub fn canonical(v: &impl Serialize) -> Value {
    serde_json::to_string(v)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cached_work_is_reused_only_for_the_same_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::default();
        let calls = std::cell::Cell::new(0);
        let run = |x: u32| {
            cache
                .get_or_run(dir.path(), "k", &json!({ "x": x }), || {
                    calls.set(calls.get() + 1);
                    Ok(x * 2)
                })
                .unwrap()
        };
        assert_eq!(run(1), 2);
        assert_eq!(run(1), 2);
        assert_eq!(calls.get(), 1, "same inputs: computed once");
        assert_eq!(run(2), 4);
        assert_eq!(calls.get(), 2, "other inputs: computed again");
        // A truncated file (a run killed while writing it by a non-atomic writer) is redone.
        std::fs::write(dir.path().join("work/k.json"), b"{\"inputs\": {\"x\"").unwrap();
        assert_eq!(run(2), 4);
        assert_eq!(calls.get(), 3);
    }
}
