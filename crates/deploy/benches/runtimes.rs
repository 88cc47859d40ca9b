//! One policy step at batch 1 for the shipped paper policies (PPO-GRU-512 and PPO's
//! 3 × 512 MLPs): the project's engine (the checkpoint's controller) against the exported
//! graph in tract. onnxruntime's figure comes from `scripts/onnx-latency.py` on the same
//! observations.

use criterion::{Criterion, criterion_group, criterion_main};
use omninav_agent::{AnyController, Backend};
use omninav_deploy::{OnnxPolicy, Trace, export_checkpoint};
use omninav_env::{ACTION_DIM, ObservationLayout, OmniWheelConfig};
use std::hint::black_box;
use std::path::Path;

fn runtimes(c: &mut Criterion) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let env = OmniWheelConfig::load(&repo.join("configs/env/table6.ron")).unwrap();
    let obs_dim = ObservationLayout::of(&env).dim();
    for slug in ["ppo-gru-seed0", "ppo-seed0"] {
        let dir = repo.join("docs/results/paper/policies").join(slug);
        let load = || AnyController::load(&dir, obs_dim, ACTION_DIM, Backend::default().device());
        // Real observations: one Table 6 episode's.
        let trace = Trace::record(load().unwrap(), &env, "table6", "", 0, 200).unwrap();
        let obs: Vec<Vec<f32>> = trace.episodes.into_iter().flat_map(|e| e.obs).collect();
        let mut engine = load().unwrap();
        let mut k = 0;
        c.bench_function(&format!("{slug}_step_engine"), |b| {
            b.iter(|| {
                k = (k + 1) % obs.len();
                black_box(engine.act(black_box(&obs[k])))
            })
        });
        let bytes = export_checkpoint(&dir).unwrap().to_bytes();
        let mut onnx = OnnxPolicy::from_bytes(&bytes).unwrap();
        c.bench_function(&format!("{slug}_step_tract"), |b| {
            b.iter(|| {
                k = (k + 1) % obs.len();
                black_box(onnx.step(black_box(&obs[k])))
            })
        });
    }
}

criterion_group!(benches, runtimes);
criterion_main!(benches);
