//! The numbers docs/REPRODUCING.md, docs/AGENT.md and the README quote from the published
//! results are checked against the summaries they come from
//! (`docs/results/<profile>/<experiment>/summary.json`): each check names a doc, the text as
//! the doc prints it with `{}` where the number goes, the summary, a JSON pointer to the
//! number, a scale (100 for a percentage) and the decimals the doc prints. Numbers copied by
//! hand drifted from the data before; after a republish, the failing checks name what to
//! update in the docs (or in this table, where a number's place in a summary moved).

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One number a doc quotes from a summary.json.
struct Check {
    /// The doc, relative to the repository root.
    doc: &'static str,
    /// The text as the doc prints it, `{}` standing for the number.
    text: &'static str,
    /// The summary.json, relative to the repository root.
    summary: &'static str,
    /// Where the number is in it (RFC 6901, as `Value::pointer` reads it).
    pointer: &'static str,
    /// What the doc prints is the number times this (100 for a percentage).
    scale: f64,
    /// Decimals the doc prints.
    decimals: usize,
}

const fn c(
    doc: &'static str,
    text: &'static str,
    summary: &'static str,
    pointer: &'static str,
    scale: f64,
    decimals: usize,
) -> Check {
    Check {
        doc,
        text,
        summary,
        pointer,
        scale,
        decimals,
    }
}

const R: &str = "docs/REPRODUCING.md";
const A: &str = "docs/AGENT.md";
const RM: &str = "README.md";
const PA: &str = "docs/results/paper/ablation/summary.json";
const QA: &str = "docs/results/quick/ablation/summary.json";
const PC: &str = "docs/results/paper/compare-baselines/summary.json";
const QC: &str = "docs/results/quick/compare-baselines/summary.json";
const PD: &str = "docs/results/paper/dynamic-test/summary.json";
const QD: &str = "docs/results/quick/dynamic-test/summary.json";
const PS: &str = "docs/results/paper/sweep-friction-inertia/summary.json";
const QS: &str = "docs/results/quick/sweep-friction-inertia/summary.json";
const PP: &str = "docs/results/paper/protocol-study/summary.json";
const PR: &str = "docs/results/paper/regime-study/summary.json";
const QM: &str = "docs/results/quick/memory-ablation/summary.json";
const PG: &str = "docs/results/paper/generalise/summary.json";

/// E2d's speeds are 0–4 m/s in steps of 0.25 (quick, `speeds/16` is 4 m/s) and of 0.1
/// (paper, `speeds/40`); E4a's `success_rate` is `[μ index][τ index]`, μ 0.2–0.9, τ
/// 0.05–0.45; the protocol study's `finals` are the arms' (PPO-GRU normalised, PPO-GRU raw,
/// PPO normalised, PPO raw) mean then sampled rows on the training task (0–7), then on
/// Table 6 (8–15), and its `curves` the same arms' six snapshots (102,500 to 615,000 steps).
#[rustfmt::skip]
const CHECKS: &[Check] = &[
    c(R, "PPO-GRU-512 {} ± 41.4 min per seed, PPO with 3 × 512 MLPs", PA, "/results/e1a/training_minutes/PPO-GRU/mean", 1.0, 1),
    c(R, "PPO-GRU-512 53.3 ± {} min per seed, PPO with 3 × 512 MLPs 56.3", PA, "/results/e1a/training_minutes/PPO-GRU/std", 1.0, 1),
    c(R, "41.4 min per seed, PPO with 3 × 512 MLPs {} ± 45.9 min per\n  seed over the five seeds.", PA, "/results/e1a/training_minutes/PPO/mean", 1.0, 1),
    c(R, "min per seed, PPO with 3 × 512 MLPs 56.3 ± {} min per\n  seed over the five seeds. The", PA, "/results/e1a/training_minutes/PPO/std", 1.0, 1),
    c(R, "seed 0 ran nearly alone in {} min", PA, "/results/e1a/training_minutes/PPO/values/0", 1.0, 1),
    c(R, "training PPO {} ± 0.0 and PPO-GRU", QA, "/results/e1a/training_minutes/PPO/mean", 1.0, 1),
    c(R, "training PPO 0.8 ± {} and PPO-GRU", QA, "/results/e1a/training_minutes/PPO/std", 1.0, 1),
    c(R, "and PPO-GRU {} ± 0.0 min", QA, "/results/e1a/training_minutes/PPO-GRU/mean", 1.0, 1),
    c(R, "and PPO-GRU 0.9 ± {} min", QA, "/results/e1a/training_minutes/PPO-GRU/std", 1.0, 1),
    c(R, "compare-baselines' evaluations {} s with ORCA", QC, "/evaluation_s", 1.0, 0),
    c(R, "dynamic-test {} s (DWA and ORCA", QD, "/evaluation_s", 1.0, 0),
    c(R, "sweep-friction-inertia {} s; training PPO", QS, "/evaluation_s", 1.0, 0),
    c(R, "took ablation {} s,\n  compare-baselines 3,750 s, dynamic-test", PA, "/evaluation_s", 1.0, 0),
    c(R, "compare-baselines 3,750 s, dynamic-test {} s and sweep-friction-inertia 424 s (each", PD, "/evaluation_s", 1.0, 0),
    c(R, "dynamic-test 244 s and sweep-friction-inertia {} s (each\n  report's header: every cell's", PS, "/evaluation_s", 1.0, 0),
    c(R, "scoring the 72 snapshots both ways {} s.", PP, "/evaluation_s", 1.0, 0),
    c(R, "10 minutes, and {} s of", QM, "/evaluation_s", 1.0, 0),
    c(R, "Table 6 scoring {} s, no training", PR, "/evaluation_s", 1.0, 0),
    c(R, "| {}% [92.3–98.0] vs 97.5% [94.3–98.9]: no |", QA, "/results/e1c/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 96.0% [{}–98.0] vs 97.5% [94.3–98.9]: no |", QA, "/results/e1c/rows/1/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 96.0% [92.3–{}] vs 97.5% [94.3–98.9]: no |", QA, "/results/e1c/rows/1/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "[92.3–98.0] vs {}% [94.3–98.9]: no |", QA, "/results/e1c/rows/0/success_rate/mean", 100.0, 1),
    c(R, "[92.3–98.0] vs 97.5% [{}–98.9]: no |", QA, "/results/e1c/rows/0/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "[92.3–98.0] vs 97.5% [94.3–{}]: no |", QA, "/results/e1c/rows/0/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| {}% [90.6–95.1] vs 95.0% [92.7–96.6]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 93.2% [{}–95.1] vs 95.0% [92.7–96.6]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/1/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 93.2% [90.6–{}] vs 95.0% [92.7–96.6]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/1/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| 93.2% [90.6–95.1] vs {}% [92.7–96.6]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/0/success_rate/mean", 100.0, 1),
    c(R, "| 93.2% [90.6–95.1] vs 95.0% [{}–96.6]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/0/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 93.2% [90.6–95.1] vs 95.0% [92.7–{}]: no, PPO is ahead | both fall 3 points |", PA, "/results/e1c/rows/0/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| {}%: yes | 93.2% ± 3.0 over seeds (94, 94,", QA, "/results/e1c/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 96.0%: yes | {}% ± 3.0 over seeds (94, 94, 88, 94, 96),", PA, "/results/e1c/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 96.0%: yes | 93.2% ± {} over seeds (94, 94, 88, 94, 96), seed-aware", PA, "/results/e1c/rows/1/success_rate/std", 100.0, 1),
    c(R, "| 96.0%: yes | 93.2% ± 3.0 over seeds ({}, 94, 88, 94, 96), seed-aware [89.6–96.2]:", PA, "/results/e1c/rows/1/success_rate/values/0", 100.0, 0),
    c(R, "96.0%: yes | 93.2% ± 3.0 over seeds (94, {}, 88, 94, 96), seed-aware [89.6–96.2]: yes,", PA, "/results/e1c/rows/1/success_rate/values/1", 100.0, 0),
    c(R, "96.0%: yes | 93.2% ± 3.0 over seeds (94, 94, {}, 94, 96), seed-aware [89.6–96.2]: yes, at", PA, "/results/e1c/rows/1/success_rate/values/2", 100.0, 0),
    c(R, "yes | 93.2% ± 3.0 over seeds (94, 94, 88, {}, 96), seed-aware [89.6–96.2]: yes, at the", PA, "/results/e1c/rows/1/success_rate/values/3", 100.0, 0),
    c(R, "93.2% ± 3.0 over seeds (94, 94, 88, 94, {}), seed-aware [89.6–96.2]: yes, at the edge", PA, "/results/e1c/rows/1/success_rate/values/4", 100.0, 0),
    c(R, "seeds (94, 94, 88, 94, 96), seed-aware [{}–96.2]: yes, at the edge (the pooled [90.6–95.1]", PA, "/results/e1c/rows/1/seed_ci95/0", 100.0, 1),
    c(R, "seeds (94, 94, 88, 94, 96), seed-aware [89.6–{}]: yes, at the edge (the pooled [90.6–95.1]", PA, "/results/e1c/rows/1/seed_ci95/1", 100.0, 1),
    c(R, "[89.6–96.2]: yes, at the edge (the pooled [{}–95.1] says no) | yes |", PA, "/results/e1c/rows/1/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "[89.6–96.2]: yes, at the edge (the pooled [90.6–{}] says no) | yes |", PA, "/results/e1c/rows/1/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| {} vs 0.03: no | 0.09 vs 0.09: no (6.6% against", QA, "/results/e1c/rows/1/collisions/mean", 1.0, 2),
    c(R, "| 0.04 vs {}: no | 0.09 vs 0.09: no (6.6% against 5.0%", QA, "/results/e1c/rows/0/collisions/mean", 1.0, 2),
    c(R, "| 0.04 vs 0.03: no | {} vs 0.09: no (6.6% against 5.0% of episodes", PA, "/results/e1c/rows/1/collisions/mean", 1.0, 2),
    c(R, "| 0.04 vs 0.03: no | 0.09 vs {}: no (6.6% against 5.0% of episodes with", PA, "/results/e1c/rows/0/collisions/mean", 1.0, 2),
    c(R, "| yes ({} vs 33.1 rad) |", QA, "/results/e1b/1/total_turning_rad", 1.0, 1),
    c(R, "| yes (5.0 vs {} rad) |", QA, "/results/e1b/0/total_turning_rad", 1.0, 1),
    c(R, "| PPO-GRU passes ({} rad);", PA, "/results/e1b/1/total_turning_rad", 1.0, 1),
    c(R, "touches the disc, turning {} rad", PA, "/results/e1b/0/total_turning_rad", 1.0, 1),
    c(R, "| {}% vs 0%: yes | 98.4% [96.9–99.2] vs 0%: yes | — |", QC, "/results/e2b/rows/4/success_rate/mean", 100.0, 1),
    c(R, "| 97.5% vs {}%: yes | 98.4% [96.9–99.2] vs 0%: yes | — |", QC, "/results/e2b/rows/0/success_rate/mean", 100.0, 0),
    c(R, "| 97.5% vs 0%: yes | {}% [96.9–99.2] vs 0%: yes | — |", PC, "/results/e2b/rows/5/success_rate/mean", 100.0, 1),
    c(R, "| 97.5% vs 0%: yes | 98.4% [{}–99.2] vs 0%: yes | — |", PC, "/results/e2b/rows/5/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 97.5% vs 0%: yes | 98.4% [96.9–{}] vs 0%: yes | — |", PC, "/results/e2b/rows/5/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| 97.5% vs 0%: yes | 98.4% [96.9–99.2] vs {}%: yes | — |", PC, "/results/e2b/rows/0/success_rate/mean", 100.0, 0),
    c(R, "| {}% vs 57.0%: yes | 76.5% [73.8–79.0] vs 60.5% [53.6–67.0]: yes | — |", QC, "/results/e2d/speeds/16/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 73.0% vs {}%: yes | 76.5% [73.8–79.0] vs 60.5% [53.6–67.0]: yes | — |", QC, "/results/e2d/speeds/16/rows/0/success_rate/mean", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | {}% [73.8–79.0] vs 60.5% [53.6–67.0]: yes | — |", PC, "/results/e2d/speeds/40/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | 76.5% [{}–79.0] vs 60.5% [53.6–67.0]: yes | — |", PC, "/results/e2d/speeds/40/rows/1/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | 76.5% [73.8–{}] vs 60.5% [53.6–67.0]: yes | — |", PC, "/results/e2d/speeds/40/rows/1/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | 76.5% [73.8–79.0] vs {}% [53.6–67.0]: yes | — |", PC, "/results/e2d/speeds/40/rows/0/success_rate/mean", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | 76.5% [73.8–79.0] vs 60.5% [{}–67.0]: yes | — |", PC, "/results/e2d/speeds/40/rows/0/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 73.0% vs 57.0%: yes | 76.5% [73.8–79.0] vs 60.5% [53.6–{}]: yes | — |", PC, "/results/e2d/speeds/40/rows/0/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| no ({}% at 0 m/s) | no (DWA 80.5%, PPO-GRU 82.4% at 0 m/s); PPO-GRU 90.5–92.2% at 0.1–0.5 m/s, DWA 99–100% |", QC, "/results/e2d/speeds/0/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| no (79.5% at 0 m/s) | no (DWA {}%, PPO-GRU 82.4% at 0 m/s); PPO-GRU 90.5–92.2% at 0.1–0.5 m/s, DWA 99–100% |", PC, "/results/e2d/speeds/0/rows/0/success_rate/mean", 100.0, 1),
    c(R, "| no (79.5% at 0 m/s) | no (DWA 80.5%, PPO-GRU {}% at 0 m/s); PPO-GRU 90.5–92.2% at 0.1–0.5 m/s, DWA 99–100% |", PC, "/results/e2d/speeds/0/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| no (79.5% at 0 m/s) | no (DWA 80.5%, PPO-GRU 82.4% at 0 m/s); PPO-GRU {}–92.2% at 0.1–0.5 m/s, DWA 99–100% |", PC, "/results/e2d/speeds/3/rows/1/success_rate/mean", 100.0, 1),
    c(R, "| no (79.5% at 0 m/s) | no (DWA 80.5%, PPO-GRU 82.4% at 0 m/s); PPO-GRU 90.5–{}% at 0.1–0.5 m/s, DWA 99–100% |", PC, "/results/e2d/speeds/1/rows/1/success_rate/mean", 100.0, 1),
    c(R, "m/s); PPO-GRU 90.5–92.2% at 0.1–0.5 m/s, DWA {}–100% |", PC, "/results/e2d/speeds/5/rows/0/success_rate/mean", 100.0, 0),
    c(R, "PPO-GRU 90.5–92.2% at 0.1–0.5 m/s, DWA 99–{}% |", PC, "/results/e2d/speeds/2/rows/0/success_rate/mean", 100.0, 0),
    c(R, "| {}% [94.8–98.3]: yes | 93.3% [90.7–95.7] (seed-aware; pooled [91.6–94.7]): no | yes |", QD, "/results/e3/row/success_rate/mean", 100.0, 1),
    c(R, "| 97.0% [{}–98.3]: yes | 93.3% [90.7–95.7] (seed-aware; pooled [91.6–94.7]): no | yes |", QD, "/results/e3/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 97.0% [94.8–{}]: yes | 93.3% [90.7–95.7] (seed-aware; pooled [91.6–94.7]): no | yes |", QD, "/results/e3/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "| 97.0% [94.8–98.3]: yes | {}% [90.7–95.7] (seed-aware; pooled [91.6–94.7]): no | yes |", PD, "/results/e3/row/success_rate/mean", 100.0, 1),
    c(R, "| 97.0% [94.8–98.3]: yes | 93.3% [{}–95.7] (seed-aware; pooled [91.6–94.7]): no | yes |", PD, "/results/e3/row/seed_ci95/0", 100.0, 1),
    c(R, "| 97.0% [94.8–98.3]: yes | 93.3% [90.7–{}] (seed-aware; pooled [91.6–94.7]): no | yes |", PD, "/results/e3/row/seed_ci95/1", 100.0, 1),
    c(R, "| 97.0% [94.8–98.3]: yes | 93.3% [90.7–95.7] (seed-aware; pooled [{}–94.7]): no | yes |", PD, "/results/e3/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "| 97.0% [94.8–98.3]: yes | 93.3% [90.7–95.7] (seed-aware; pooled [91.6–{}]): no | yes |", PD, "/results/e3/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "A* collides with a mover (paper profile: in most of 20 scenes) | yes (one scene) | {}% of 20", PC, "/results/e2c/scenes/rows/0/collided/0/hits", 5.0, 0),
    c(R, "| DWA 100% [100–100], PPO-GRU {}% [88–99]: yes |", PC, "/results/e2c/scenes/rows/4/success_rate/mean", 100.0, 0),
    c(R, "| {}%: yes | 78.8%: no | yes |", QD, "/results/e3/share_of_v_max", 100.0, 1),
    c(R, "| 81.3%: yes | {}%: no | yes |", PD, "/results/e3/share_of_v_max", 100.0, 1),
    c(R, "| {}% at μ 0.2, τ 0.4, no other cell within one", PS, "/results/e4a/success_rate/0/7", 100.0, 1),
    c(R, "claim failed) | the grid is nearly flat (88–{}% at quick, 89–96% at paper): which cell", QS, "/results/e4a/success_rate/3/4", 100.0, 0),
    c(R, "the grid is nearly flat (88–97% at quick, {}–96% at paper): which cell is worst turns", PS, "/results/e4a/success_rate/0/7", 100.0, 0),
    c(R, "grid is nearly flat (88–97% at quick, 89–{}% at paper): which cell is worst turns on", PS, "/results/e4a/success_rate/6/2", 100.0, 0),
    c(R, "| {}–97%: no (better) | 94–96%: no (better) |", QS, "/results/e4a/success_rate/6/2", 100.0, 0),
    c(R, "| 93–{}%: no (better) | 94–96%: no (better) |", QS, "/results/e4a/success_rate/3/4", 100.0, 0),
    c(R, "| 93–97%: no (better) | {}–96%: no (better) |", PS, "/results/e4a/success_rate/2/6", 100.0, 0),
    c(R, "| 93–97%: no (better) | 94–{}%: no (better) |", PS, "/results/e4a/success_rate/6/2", 100.0, 0),
    c(R, "On Table 6 the MLP's five seeds\nscore {}, 98, 95, 92 and 92%, the GRU's 94, 94, 88, 94 and 96%", PA, "/results/e1c/rows/0/success_rate/values/0", 100.0, 0),
    c(R, "On Table 6 the MLP's five seeds\nscore 98, {}, 95, 92 and 92%, the GRU's 94, 94, 88, 94 and 96%", PA, "/results/e1c/rows/0/success_rate/values/1", 100.0, 0),
    c(R, "On Table 6 the MLP's five seeds\nscore 98, 98, {}, 92 and 92%, the GRU's 94, 94, 88, 94 and 96%", PA, "/results/e1c/rows/0/success_rate/values/2", 100.0, 0),
    c(R, "On Table 6 the MLP's five seeds\nscore 98, 98, 95, {} and 92%, the GRU's 94, 94, 88, 94 and 96%", PA, "/results/e1c/rows/0/success_rate/values/3", 100.0, 0),
    c(R, "On Table 6 the MLP's five seeds\nscore 98, 98, 95, 92 and {}%, the GRU's 94, 94, 88, 94 and 96%", PA, "/results/e1c/rows/0/success_rate/values/4", 100.0, 0),
    c(R, "pooled intervals overlap (PPO-GRU's upper\n{}% against PPO's lower 92.7%), the two are", PA, "/results/e1c/rows/1/pooled/success_rate/ci95/1", 100.0, 1),
    c(R, "(PPO-GRU's upper\n95.1% against PPO's lower {}%), the two are not apart at the seed level,", PA, "/results/e1c/rows/0/pooled/success_rate/ci95/0", 100.0, 1),
    c(R, "Of PPO-GRU's {} failed Table 6\n  episodes (500 pooled),", PA, "/results/e1c/rows/1/failures/failed", 1.0, 0),
    c(R, "PPO-GRU's 34 failed Table 6\n  episodes ({} pooled), 33 reached every target and failed", PA, "/results/e1c/rows/1/failures/episodes", 1.0, 0),
    c(R, "failed Table 6\n  episodes (500 pooled), {} reached every target and failed only because", PA, "/results/e1c/rows/1/failures/all_targets_reached", 1.0, 0),
    c(R, "moving disc on the way; one timed out. PPO's {} failures are all of the first\n  kind. On", PA, "/results/e1c/rows/0/failures/failed", 1.0, 0),
    c(R, "are all of the first\n  kind. On Table 7's {} episodes, 66 of PPO-GRU's 67 failures are", PD, "/results/e3/row/failures/episodes", 1.0, 0),
    c(R, "first\n  kind. On Table 7's 1000 episodes, {} of PPO-GRU's 67 failures are mover contacts", PD, "/results/e3/row/failures/touched_mover", 1.0, 0),
    c(R, "Table 7's 1000 episodes, 66 of PPO-GRU's {} failures are mover contacts with every", PD, "/results/e3/row/failures/failed", 1.0, 0),
    c(R, "  {} m), and seeds 1 and 2 drive 11–13 m", PC, "/results/e2a/1/path_length", 1.0, 1),
    c(R, "seeds 1 and 2 drive {}–13 m", PC, "/results/e2a/3/path_length", 1.0, 0),
    c(R, "seeds 1 and 2 drive 11–{} m", PC, "/results/e2a/2/path_length", 1.0, 0),
    c(R, "both DWA ({} of 200) and PPO-GRU (154 of 1000) time out", PC, "/results/e2d/speeds/0/rows/0/failures/timed_out", 1.0, 0),
    c(R, "both DWA (39 of {}) and PPO-GRU (154 of 1000) time out", PC, "/results/e2d/speeds/0/rows/0/failures/episodes", 1.0, 0),
    c(R, "both DWA (39 of 200) and PPO-GRU ({} of 1000) time out", PC, "/results/e2d/speeds/0/rows/1/failures/timed_out", 1.0, 0),
    c(R, "both DWA (39 of 200) and PPO-GRU (154 of {}) time out", PC, "/results/e2d/speeds/0/rows/1/failures/episodes", 1.0, 0),
    c(R, "default with {} of 8", PR, "/results/fingerprints/0/matched", 1.0, 0),
    c(R, "|ln ratio| {} against 1.04); (e) matches 1 of 8", PR, "/results/fingerprints/1/distance", 1.0, 2),
    c(R, "|ln ratio| 1.77 against {}); (e) matches 1 of 8", PR, "/results/fingerprints/0/distance", 1.0, 2),
    c(R, "|ln ratio| 1.77 against 1.04); (e) matches {} of 8", PR, "/results/fingerprints/2/matched", 1.0, 0),
    c(R, "PPO-GRU {}% against PPO 97.0%, Welch", PR, "/results/readings/0/policies/1/row/success_rate/mean", 100.0, 1),
    c(R, "PPO-GRU 92.0% against PPO {}%, Welch", PR, "/results/readings/0/policies/0/row/success_rate/mean", 100.0, 1),
    c(R, "(PPO-GRU {}%, PPO 91.5%, two seeds)", PR, "/results/readings/1/policies/1/row/success_rate/mean", 100.0, 1),
    c(R, "(PPO-GRU 89.0%, PPO {}%, two seeds)", PR, "/results/readings/1/policies/0/row/success_rate/mean", 100.0, 1),
    c(R, "drives ({} m/s mean, 322 m", PR, "/results/readings/2/policies/1/row/mean_linear_speed/mean", 1.0, 2),
    c(R, "drives (2.37 m/s mean, {} m", PR, "/results/readings/2/policies/1/row/path_length/mean", 1.0, 0),
    c(R, "({}% success, 19% with every target,", PR, "/results/readings/2/policies/1/success/0", 100.0, 0),
    c(R, "(17% success, {}% with every target,", PR, "/results/readings/2/policies/1/success_targets/0", 100.0, 0),
    c(R, "plateaus fell to {} and", PR, "/results/fingerprints/2/values/3/1", 1.0, 0),
    c(A, "| PPO-GRU, normalised obs | {}% ± 30.1 [24.5–34.7] |", PP, "/results/finals/0/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± {} [24.5–34.7] |", PP, "/results/finals/0/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [{}–34.7] |", PP, "/results/finals/0/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–{}] |", PP, "/results/finals/0/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | {}% ± 28.4 |", PP, "/results/finals/1/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± {} |", PP, "/results/finals/1/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | {}% ± 29.6 [16.8–26.0] |", PP, "/results/finals/8/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | 21.0% ± {} [16.8–26.0] |", PP, "/results/finals/8/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | 21.0% ± 29.6 [{}–26.0] |", PP, "/results/finals/8/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | 21.0% ± 29.6 [16.8–{}] |", PP, "/results/finals/8/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | 21.0% ± 29.6 [16.8–26.0] | {}% ± 20.6 |", PP, "/results/finals/9/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, normalised obs | 29.3% ± 30.1 [24.5–34.7] | 21.7% ± 28.4 | 21.0% ± 29.6 [16.8–26.0] | 14.3% ± {} |", PP, "/results/finals/9/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | {}% ± 3.0 [87.2–93.7] |", PP, "/results/finals/2/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± {} [87.2–93.7] |", PP, "/results/finals/2/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [{}–93.7] |", PP, "/results/finals/2/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–{}] |", PP, "/results/finals/2/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | {}% ± 4.6 |", PP, "/results/finals/3/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± {} |", PP, "/results/finals/3/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | {}% ± 6.7 [86.5–93.2] |", PP, "/results/finals/10/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | 90.3% ± {} [86.5–93.2] |", PP, "/results/finals/10/row/success_rate/std", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | 90.3% ± 6.7 [{}–93.2] |", PP, "/results/finals/10/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | 90.3% ± 6.7 [86.5–{}] |", PP, "/results/finals/10/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | 90.3% ± 6.7 [86.5–93.2] | {}% ± 0.6 |", PP, "/results/finals/11/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO-GRU, raw obs | 91.0% ± 3.0 [87.2–93.7] | 91.0% ± 4.6 | 90.3% ± 6.7 [86.5–93.2] | 89.3% ± {} |", PP, "/results/finals/11/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, normalised obs | {}% ± 34.4 [70.5–80.2] |", PP, "/results/finals/4/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± {} [70.5–80.2] |", PP, "/results/finals/4/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [{}–80.2] |", PP, "/results/finals/4/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–{}] |", PP, "/results/finals/4/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | {}% ± 41.9 |", PP, "/results/finals/5/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± {} |", PP, "/results/finals/5/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | {}% ± 38.8 [65.3–75.5] |", PP, "/results/finals/12/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | 70.7% ± {} [65.3–75.5] |", PP, "/results/finals/12/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | 70.7% ± 38.8 [{}–75.5] |", PP, "/results/finals/12/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | 70.7% ± 38.8 [65.3–{}] |", PP, "/results/finals/12/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | 70.7% ± 38.8 [65.3–75.5] | {}% ± 46.5 |", PP, "/results/finals/13/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, normalised obs | 75.7% ± 34.4 [70.5–80.2] | 69.3% ± 41.9 | 70.7% ± 38.8 [65.3–75.5] | 66.7% ± {} |", PP, "/results/finals/13/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, raw obs | {}% ± 2.9 [92.7–97.5] |", PP, "/results/finals/6/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± {} [92.7–97.5] |", PP, "/results/finals/6/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [{}–97.5] |", PP, "/results/finals/6/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–{}] |", PP, "/results/finals/6/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | {}% ± 1.0 |", PP, "/results/finals/7/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± {} |", PP, "/results/finals/7/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | {}% ± 3.1 [88.8–94.8] |", PP, "/results/finals/14/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | 92.3% ± {} [88.8–94.8] |", PP, "/results/finals/14/row/success_rate/std", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | 92.3% ± 3.1 [{}–94.8] |", PP, "/results/finals/14/row/pooled/success_rate/ci95/0", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | 92.3% ± 3.1 [88.8–{}] |", PP, "/results/finals/14/row/pooled/success_rate/ci95/1", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | 92.3% ± 3.1 [88.8–94.8] | {}% ± 3.5 |", PP, "/results/finals/15/row/success_rate/mean", 100.0, 1),
    c(A, "| PPO, raw obs | 95.7% ± 2.9 [92.7–97.5] | 97.0% ± 1.0 | 92.3% ± 3.1 [88.8–94.8] | 92.0% ± {} |", PP, "/results/finals/15/row/success_rate/std", 100.0, 1),
    c(A, "2-core Intel Xeon, {} s of", PP, "/evaluation_s", 1.0, 0),
    c(A, "training rate passes {}% by 205k (seed 2)", PP, "/results/curves/1/training_success/1/values/2", 100.0, 0),
    c(A, "(seed 2) and {}% by 307k (seed 0) steps", PP, "/results/curves/1/training_success/2/values/0", 100.0, 0),
    c(A, "(seed 0) steps, and {}% by\n  512k on seed 1;", PP, "/results/curves/1/training_success/4/values/1", 100.0, 0),
    c(A, "PPO's {}% by 205k (seed 2)", PP, "/results/curves/3/training_success/1/values/2", 100.0, 0),
    c(A, "{}% by 410k (seed 1)", PP, "/results/curves/3/training_success/3/values/1", 100.0, 0),
    c(A, "{}% by 512k (seed 0)", PP, "/results/curves/3/training_success/4/values/0", 100.0, 0),
    c(A, "PPO-GRU is at {}%, 2% and 44% at 615k", PP, "/results/curves/0/training_success/5/values/0", 100.0, 0),
    c(A, "PPO-GRU is at 8%, {}% and 44% at 615k", PP, "/results/curves/0/training_success/5/values/1", 100.0, 0),
    c(A, "PPO-GRU is at 8%, 2% and {}% at 615k", PP, "/results/curves/0/training_success/5/values/2", 100.0, 0),
    c(A, "(scored {}/4/62% on 50", PP, "/results/curves/0/mean_success/5/values/0", 100.0, 0),
    c(A, "(scored 16/{}/62% on 50", PP, "/results/curves/0/mean_success/5/values/1", 100.0, 0),
    c(A, "(scored 16/4/{}% on 50", PP, "/results/curves/0/mean_success/5/values/2", 100.0, 0),
    c(A, "and PPO at {}%, 96%, 98%:", PP, "/results/curves/2/training_success/5/values/0", 100.0, 0),
    c(A, "and PPO at 22%, {}%, 98%:", PP, "/results/curves/2/training_success/5/values/1", 100.0, 0),
    c(A, "and PPO at 22%, 96%, {}%:", PP, "/results/curves/2/training_success/5/values/2", 100.0, 0),
    c(A, "normalised arms 88–{}% time out", PP, "/results/finals/8/failures/timed_out", 100.0, 0),
    c(A, "std of the bearing falls from {}", PP, "/results/normaliser/0/groups/goal_bearing/std", 1.0, 2),
    c(A, "  to {} between 102k and 615k steps", PP, "/results/normaliser/1/groups/goal_bearing/std", 1.0, 2),
    c(A, "(PPO-GRU seed 0; PPO {} → 0.19)", PP, "/results/normaliser/2/groups/goal_bearing/std", 1.0, 2),
    c(A, "(PPO-GRU seed 0; PPO 0.41 → {})", PP, "/results/normaliser/3/groups/goal_bearing/std", 1.0, 2),
    c(A, "(raw obs: {} vs 91.0%, 95.7 vs 97.0% on the training task;", PP, "/results/finals/2/row/success_rate/mean", 100.0, 1),
    c(A, "(raw obs: 91.0 vs {}%, 95.7 vs 97.0% on the training task;", PP, "/results/finals/3/row/success_rate/mean", 100.0, 1),
    c(A, "(raw obs: 91.0 vs 91.0%, {} vs 97.0% on the training task;", PP, "/results/finals/6/row/success_rate/mean", 100.0, 1),
    c(A, "(raw obs: 91.0 vs 91.0%, 95.7 vs {}% on the training task;", PP, "/results/finals/7/row/success_rate/mean", 100.0, 1),
    c(A, "on the training task; {} vs 89.3%, 92.3 vs 92.0%", PP, "/results/finals/10/row/success_rate/mean", 100.0, 1),
    c(A, "on the training task; 90.3 vs {}%, 92.3 vs 92.0%", PP, "/results/finals/11/row/success_rate/mean", 100.0, 1),
    c(A, "on the training task; 90.3 vs 89.3%, {} vs 92.0%", PP, "/results/finals/14/row/success_rate/mean", 100.0, 1),
    c(A, "on the training task; 90.3 vs 89.3%, 92.3 vs {}%", PP, "/results/finals/15/row/success_rate/mean", 100.0, 1),
    c(A, "(PPO-GRU raw seed 1 at 512k: {}% vs 96%;", PP, "/results/curves/1/mean_success/4/values/1", 100.0, 0),
    c(A, "(PPO-GRU raw seed 1 at 512k: 50% vs {}%;", PP, "/results/curves/1/sampled_success/4/values/1", 100.0, 0),
    c(A, "seed 0 at 512k: {}% vs 100%)", PP, "/results/curves/3/mean_success/4/values/0", 100.0, 0),
    c(A, "seed 0 at 512k: 66% vs {}%)", PP, "/results/curves/3/sampled_success/4/values/0", 100.0, 0),
    c(A, "catches up by 615k ({}% vs 94%; 94% vs 96%)", PP, "/results/curves/1/mean_success/5/values/1", 100.0, 0),
    c(A, "catches up by 615k (86% vs {}%; 94% vs 96%)", PP, "/results/curves/1/sampled_success/5/values/1", 100.0, 0),
    c(A, "catches up by 615k (86% vs 94%; {}% vs 96%)", PP, "/results/curves/3/mean_success/5/values/0", 100.0, 0),
    c(A, "catches up by 615k (86% vs 94%; 94% vs {}%)", PP, "/results/curves/3/sampled_success/5/values/0", 100.0, 0),
    c(A, "collisions with movers ({}% of its", PP, "/results/finals/6/failures/collided", 100.0, 0),
    c(A, "failures on the training task, {}% on Table 6)", PP, "/results/finals/14/failures/collided", 100.0, 0),
    c(A, "mostly timeouts ({}%/69%)", PP, "/results/finals/2/failures/timed_out", 100.0, 0),
    c(A, "mostly timeouts (74%/{}%)", PP, "/results/finals/10/failures/timed_out", 100.0, 0),
    c(A, "(on the training task {}% of their steps idle", PP, "/results/finals/2/failures/idle_share", 100.0, 0),
    c(A, "(training rate {}–98%, scored 86–100%)", PP, "/results/curves/1/training_success/5/values/2", 100.0, 0),
    c(A, "(training rate 88–{}%, scored 86–100%)", PP, "/results/curves/3/training_success/5/values/1", 100.0, 0),
    c(A, "(training rate 88–98%, scored {}–100%)", PP, "/results/curves/1/mean_success/5/values/1", 100.0, 0),
    c(A, "(training rate 88–98%, scored 86–{}%)", PP, "/results/curves/3/mean_success/5/values/1", 100.0, 0),
    // Issue 31's navigator: the paper profile's generalise (families: 0 E2a U-trap, 1–3
    // U-traps far, mouth, inside, 4–5 corridors outside, inside, 6 Table 6, 7 doorways,
    // 8 rooms, 9–15 held out; rows: 0 generalist, 1 PPO-GRU, 2 navigator, 3 PPO, 4 APF,
    // 5 A*, 6 DWA, 7 MPPI, 8 ORCA; E2d rows: navigator, PPO-GRU, PPO, DWA, MPPI).
    c(R, "evaluations {} s on the 2-core AMD EPYC, beside two builds", PG, "/evaluation_s", 1.0, 0),
    c(R, "pooled (clone\n    {}%, residual navigator", PG, "/results/navigator/pooled_held_out/5/success_rate/mean", 100.0, 1),
    c(R, "65.7%, residual navigator {}%, navigator 54.1%)", PG, "/results/navigator/pooled_held_out/4/success_rate/mean", 100.0, 1),
    c(R, "residual navigator 60.7%, navigator {}%)", PG, "/results/navigator/pooled_held_out/2/success_rate/mean", 100.0, 1),
    c(R, "it on rooms ({}% against the clone's 4.0%)", PG, "/results/families/8/rows/4/success_rate/mean", 100.0, 1),
    c(R, "it on rooms (21.7% against the clone's {}%)", PG, "/results/families/8/rows/5/success_rate/mean", 100.0, 1),
    c(R, "the 3 × 3 rooms ({}% against\n    5.7%)", PG, "/results/families/13/rows/4/success_rate/mean", 100.0, 1),
    c(R, "the 3 × 3 rooms (21.7% against\n    {}%)", PG, "/results/families/13/rows/5/success_rate/mean", 100.0, 1),
    c(R, "the clone's worst cell is {}% (mean 96.2%)", PG, "/results/e4a/5/worst/success_rate", 100.0, 1),
    c(R, "the clone's worst cell is 93.0% (mean {}%)", PG, "/results/e4a/5/mean", 100.0, 1),
    c(R, "navigator's {}% (mean 80.9%) and the paper", PG, "/results/e4a/4/worst/success_rate", 100.0, 1),
    c(R, "navigator's 80.0% (mean {}%) and the paper", PG, "/results/e4a/4/mean", 100.0, 1),
    c(R, "the paper's PPO's {}% (mean 96.4%)", PG, "/results/e4a/3/worst/success_rate", 100.0, 1),
    c(R, "the paper's PPO's 93.0% (mean {}%)", PG, "/results/e4a/3/mean", 100.0, 1),
    c(R, "(at 2 m/s {}%\n    against the clone's 66.0%)", PG, "/results/navigator/e2d/rows/0/rows/4/success_rate/mean", 100.0, 1),
    c(R, "(at 2 m/s 83.3%\n    against the clone's {}%)", PG, "/results/navigator/e2d/rows/4/rows/4/success_rate/mean", 100.0, 1),
    c(R, "residual navigator finishes at most {}%.", PG, "/results/navigator/e2d/rows/3/rows/0/success_rate/mean", 100.0, 1),
    c(R, "| Table 6 | {}% | 95.3% | 99.0% | 100.0% | 100.0% |", PG, "/results/families/6/rows/2/success_rate/mean", 100.0, 1),
    c(R, "| Table 6 | 91.0% | {}% | 99.0% | 100.0% | 100.0% |", PG, "/results/families/6/rows/5/success_rate/mean", 100.0, 1),
    c(R, "| Table 6 | 91.0% | 95.3% | {}% | 100.0% | 100.0% |", PG, "/results/families/6/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| Table 6 | 91.0% | 95.3% | 99.0% | {}% | 100.0% |", PG, "/results/families/6/rows/10/success_rate/mean", 100.0, 1),
    c(R, "| Table 6 | 91.0% | 95.3% | 99.0% | 100.0% | {}% |", PG, "/results/families/6/rows/8/success_rate/mean", 100.0, 1),
    c(R, "| corridor inside | {}% | 87.3% | 99.0% | 100.0% | 89.0% |", PG, "/results/families/5/rows/2/success_rate/mean", 100.0, 1),
    c(R, "| corridor inside | 88.0% | {}% | 99.0% | 100.0% | 89.0% |", PG, "/results/families/5/rows/5/success_rate/mean", 100.0, 1),
    c(R, "| corridor inside | 88.0% | 87.3% | {}% | 100.0% | 89.0% |", PG, "/results/families/5/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| corridor inside | 88.0% | 87.3% | 99.0% | {}% | 89.0% |", PG, "/results/families/5/rows/10/success_rate/mean", 100.0, 1),
    c(R, "| corridor inside | 88.0% | 87.3% | 99.0% | 100.0% | {}% |", PG, "/results/families/5/rows/8/success_rate/mean", 100.0, 1),
    c(R, "| doorways | {}% | 44.7% | 98.0% | 100.0% | 0.0% |", PG, "/results/families/7/rows/2/success_rate/mean", 100.0, 1),
    c(R, "| doorways | 0.0% | {}% | 98.0% | 100.0% | 0.0% |", PG, "/results/families/7/rows/5/success_rate/mean", 100.0, 1),
    c(R, "| doorways | 0.0% | 44.7% | {}% | 100.0% | 0.0% |", PG, "/results/families/7/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| doorways | 0.0% | 44.7% | 98.0% | {}% | 0.0% |", PG, "/results/families/7/rows/10/success_rate/mean", 100.0, 1),
    c(R, "| doorways | 0.0% | 44.7% | 98.0% | 100.0% | {}% |", PG, "/results/families/7/rows/8/success_rate/mean", 100.0, 1),
    c(R, "| rooms | {}% | 4.0% | 66.0% | 89.0% | 0.0% |", PG, "/results/families/8/rows/2/success_rate/mean", 100.0, 1),
    c(R, "| rooms | 1.7% | {}% | 66.0% | 89.0% | 0.0% |", PG, "/results/families/8/rows/5/success_rate/mean", 100.0, 1),
    c(R, "| rooms | 1.7% | 4.0% | {}% | 89.0% | 0.0% |", PG, "/results/families/8/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| rooms | 1.7% | 4.0% | 66.0% | {}% | 0.0% |", PG, "/results/families/8/rows/10/success_rate/mean", 100.0, 1),
    c(R, "| rooms | 1.7% | 4.0% | 66.0% | 89.0% | {}% |", PG, "/results/families/8/rows/8/success_rate/mean", 100.0, 1),
    c(R, "| held out, pooled (7 families) | {}% | 65.7% | 93.4% | 96.1% | 55.7% |", PG, "/results/navigator/pooled_held_out/2/success_rate/mean", 100.0, 1),
    c(R, "| held out, pooled (7 families) | 54.1% | {}% | 93.4% | 96.1% | 55.7% |", PG, "/results/navigator/pooled_held_out/5/success_rate/mean", 100.0, 1),
    c(R, "| held out, pooled (7 families) | 54.1% | 65.7% | {}% | 96.1% | 55.7% |", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    c(R, "| held out, pooled (7 families) | 54.1% | 65.7% | 93.4% | {}% | 55.7% |", PG, "/results/navigator/pooled_held_out/10/success_rate/mean", 100.0, 1),
    c(R, "| held out, pooled (7 families) | 54.1% | 65.7% | 93.4% | 96.1% | {}% |", PG, "/results/navigator/pooled_held_out/8/success_rate/mean", 100.0, 1),
    // The residual navigator's table: the shipped navigator's and MPPI's columns.
    c(R, "[64.6–81.6] | 78.0% | {}% | 99.0% |", PG, "/results/families/6/rows/2/success_rate/mean", 100.0, 1),
    c(R, "[64.6–81.6] | 78.0% | 91.0% | {}% |", PG, "/results/families/6/rows/9/success_rate/mean", 100.0, 1),
    c(R, "[20.1–37.5] | 22.0% | {}% | 98.0% |", PG, "/results/families/7/rows/2/success_rate/mean", 100.0, 1),
    c(R, "[20.1–37.5] | 22.0% | 0.0% | {}% |", PG, "/results/families/7/rows/9/success_rate/mean", 100.0, 1),
    c(R, "[10.1–24.4] | 21.7% | {}% | 66.0% |", PG, "/results/families/8/rows/2/success_rate/mean", 100.0, 1),
    c(R, "[10.1–24.4] | 21.7% | 1.7% | {}% |", PG, "/results/families/8/rows/9/success_rate/mean", 100.0, 1),
    // The imitation pilots' table: MPPI's column.
    c(R, "| 95.0% | 94.0% | 78.0% | {}% |", PG, "/results/families/6/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 90.0% | 85.0% | 85.7% | {}% |", PG, "/results/families/5/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 34.0% | 42.0% | 22.0% | {}% |", PG, "/results/families/7/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 3.0% | 3.0% | 21.7% | {}% |", PG, "/results/families/8/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 59.9% | 63.3% | 60.7% | {}% |", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    // The clone's three seeds: MPPI's column.
    c(R, "| 95.3% | 96.0% | 78.0% | {}% |", PG, "/results/families/6/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 87.3% | 85.0% | 85.7% | {}% |", PG, "/results/families/5/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 44.7% | 31.5% | 22.0% | {}% |", PG, "/results/families/7/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 4.0% | 3.0% | 21.7% | {}% |", PG, "/results/families/8/rows/9/success_rate/mean", 100.0, 1),
    c(R, "| 65.7% | 58.2% | 60.7% | {}% |", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    c(R, "| 59.4% | 60.7% | {}% | 93.4% |", PG, "/results/navigator/pooled_held_out/2/success_rate/mean", 100.0, 1),
    c(R, "| 59.4% | 60.7% | 54.1% | {}% |", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    c(R, "against the navigator's {}% and MPPI's 93.4%", PG, "/results/navigator/pooled_held_out/2/success_rate/mean", 100.0, 1),
    c(R, "against the navigator's 54.1% and MPPI's {}%", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    c(R, "(at 4 m/s {}% against 91.0%)", PG, "/results/navigator/e2d/rows/0/rows/8/success_rate/mean", 100.0, 1),
    c(R, "(at 4 m/s 60.3% against {}%)", PG, "/results/navigator/e2d/rows/6/rows/8/success_rate/mean", 100.0, 1),
    c(R, "dead ends, pooled, {}% against the", PG, "/results/pooled/corridor/2/success_rate/mean", 100.0, 1),
    c(R, "quick generalist's {}% and DWA's 88.5%", PG, "/results/pooled/corridor/0/success_rate/mean", 100.0, 1),
    c(R, "and DWA's {}%; the held-out deep", PG, "/results/pooled/corridor/8/success_rate/mean", 100.0, 1),
    c(R, "{}% against 73.0%; the held-out long", PG, "/results/families/10/rows/2/success_rate/mean", 100.0, 1),
    c(R, "94.0% against {}%; the held-out long", PG, "/results/families/10/rows/0/success_rate/mean", 100.0, 1),
    c(R, "the held-out long corridors {}% against 1.7%", PG, "/results/families/11/rows/2/success_rate/mean", 100.0, 1),
    c(R, "long corridors 56.0% against {}%.", PG, "/results/families/11/rows/0/success_rate/mean", 100.0, 1),
    c(R, "worst cell is {}% (μ 0.7, τ 0.45 s)", PG, "/results/e4a/2/worst/success_rate", 100.0, 1),
    c(R, "mean {}%, against the generalist's", PG, "/results/e4a/2/mean", 100.0, 1),
    c(R, "against the generalist's {}% and the open-map PPO-GRU's", PG, "/results/e4a/0/mean", 100.0, 1),
    c(R, "the open-map PPO-GRU's {}%;", PG, "/results/e4a/1/mean", 100.0, 1),
    c(R, "fast crowd too ({}% against", PG, "/results/families/14/rows/2/success_rate/mean", 100.0, 1),
    c(R, "against the generalist's {}%).", PG, "/results/families/14/rows/0/success_rate/mean", 100.0, 1),
    c(R, "physics, where MPPI's {}% leads", PG, "/results/families/15/rows/9/success_rate/mean", 100.0, 1),
    c(R, "leads ORCA's {}%)", PG, "/results/families/15/rows/10/success_rate/mean", 100.0, 1),
    c(R, "85.0% [76.7–90.7] | {}% (88.3%) |", PG, "/results/families/6/rows/2/success_rate/mean", 100.0, 1),
    c(R, "91.0% [83.8–95.2] | {}% (83.0%) |", PG, "/results/families/1/rows/2/success_rate/mean", 100.0, 1),
    c(R, "94.0% [87.5–97.2] | {}% (84.0%) |", PG, "/results/families/2/rows/2/success_rate/mean", 100.0, 1),
    c(R, "93.0% [86.3–96.6] | {}% (82.0%) |", PG, "/results/families/3/rows/2/success_rate/mean", 100.0, 1),
    c(R, "92.0% [85.0–95.9] | {}% (89.0%) |", PG, "/results/families/4/rows/2/success_rate/mean", 100.0, 1),
    c(R, "86.0% [77.9–91.5] | {}% (60.3%) |", PG, "/results/families/5/rows/2/success_rate/mean", 100.0, 1),
    c(R, "0.0% [0.0–3.7] | {}% (0.0%) |", PG, "/results/families/7/rows/2/success_rate/mean", 100.0, 1),
    c(R, "0.0% [0.0–3.7] | {}% (0.3%) |", PG, "/results/families/8/rows/2/success_rate/mean", 100.0, 1),
    c(R, "93.0% [86.3–96.6] | {}% (88.3%) |", PG, "/results/families/9/rows/2/success_rate/mean", 100.0, 1),
    c(R, "90.0% [82.6–94.5] | {}% (76.7%) |", PG, "/results/families/10/rows/2/success_rate/mean", 100.0, 1),
    c(R, "52.0% [42.3–61.5] | {}% (52.3%) |", PG, "/results/families/11/rows/2/success_rate/mean", 100.0, 1),
    c(R, "0.0% [0.0–3.7] | {}% (0.0%) |", PG, "/results/families/12/rows/2/success_rate/mean", 100.0, 1),
    c(R, "0.0% [0.0–3.7] | {}% (0.0%) |", PG, "/results/families/13/rows/2/success_rate/mean", 100.0, 1),
    c(R, "63.0% [53.2–71.8] | {}% (71.0%) |", PG, "/results/families/14/rows/2/success_rate/mean", 100.0, 1),
    c(R, "78.0% [68.9–85.0] | {}% (83.3%) |", PG, "/results/families/15/rows/2/success_rate/mean", 100.0, 1),
    c(RM, "({}% on the dead ends pooled, against", PG, "/results/pooled/corridor/2/success_rate/mean", 100.0, 1),
    c(RM, "against\nDWA's {}%; 94.0% on held-out", PG, "/results/pooled/corridor/8/success_rate/mean", 100.0, 1),
    c(RM, "DWA's 88.5%; {}% on held-out deeper U-traps", PG, "/results/families/10/rows/2/success_rate/mean", 100.0, 1),
    c(RM, "above it nowhere: {}% on the held-out", PG, "/results/navigator/pooled_held_out/2/success_rate/mean", 100.0, 1),
    c(RM, "MPPI's {}% and ORCA's 96.1%.", PG, "/results/navigator/pooled_held_out/9/success_rate/mean", 100.0, 1),
    c(RM, "MPPI's 93.4% and ORCA's {}%.", PG, "/results/navigator/pooled_held_out/10/success_rate/mean", 100.0, 1),
];

fn read(root: &Path, file: &str) -> String {
    std::fs::read_to_string(root.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn the_numbers_the_docs_quote_are_the_published_summaries() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut docs: BTreeMap<&str, String> = BTreeMap::new();
    let mut summaries: BTreeMap<&str, Value> = BTreeMap::new();
    let mut failures = Vec::new();
    for check in CHECKS {
        assert_eq!(
            check.text.matches("{}").count(),
            1,
            "{}: `{}` must hold one {{}}",
            check.doc,
            check.text
        );
        let doc = docs
            .entry(check.doc)
            .or_insert_with(|| read(&root, check.doc));
        let summary = summaries.entry(check.summary).or_insert_with(|| {
            serde_json::from_str::<Value>(&read(&root, check.summary))
                .unwrap_or_else(|e| panic!("{}: {e}", check.summary))
        });
        let Some(value) = summary.pointer(check.pointer).and_then(Value::as_f64) else {
            failures.push(format!(
                "{}: `{}`: {} holds no number at {}",
                check.doc, check.text, check.summary, check.pointer
            ));
            continue;
        };
        let number = format!("{:.*}", check.decimals, value * check.scale);
        let expected = check.text.replacen("{}", &number, 1);
        if !doc.contains(&expected) {
            failures.push(format!(
                "{}: no `{}`: {} {} now holds {} (× {}, {} decimals: {})",
                check.doc,
                expected,
                check.summary,
                check.pointer,
                value,
                check.scale,
                check.decimals,
                number
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} numbers quoted in the docs differ from the published summaries:\n{}",
        failures.len(),
        CHECKS.len(),
        failures.join("\n")
    );
}
