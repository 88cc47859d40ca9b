//! The exported graph run by tract against the project's own engine: the same action
//! means over 1,000-step recurrent rollouts on Table 6's harness episodes, for policies
//! of every kind (normaliser in the graph included) and for the shipped paper policies;
//! and the exported policy scored by the harness with the checkpoint's own records.

use omninav_agent::normalize::ObsNormalizer;
use omninav_agent::{
    ActionPrior, Activation, AnyController, Backend, BuildPolicy, GruActorCritic, LstmActorCritic,
    MlpActorCritic, PolicyConfig, PolicyController, PolicyKind,
};
use omninav_deploy::export::{Source, export, export_checkpoint};
use omninav_deploy::{OnnxController, OnnxPolicy, Trace};
use omninav_env::harness::{EpisodeRecord, evaluate};
use omninav_env::{ACTION_DIM, ObservationLayout, OmniWheelConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// The bound on the largest difference of any action component.
const TOLERANCE: f32 = 1e-5;
const STEPS: usize = 1000;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn table6() -> OmniWheelConfig {
    OmniWheelConfig::load(&repo().join("configs/env/table6.ron")).unwrap()
}

fn config(kind: PolicyKind, activation: Activation) -> PolicyConfig {
    PolicyConfig {
        kind,
        mlp_hidden: vec![48, 40],
        gru_hidden: 40,
        lstm_hidden: 40,
        activation,
        // Gains of 1 everywhere: with the paper's 0.01 head a wrong weight would move
        // the actions by less than the tolerance.
        policy_head_gain: 1.0,
        ..PolicyConfig::default()
    }
}

fn controller(cfg: &PolicyConfig, obs_dim: usize, norm: ObsNormalizer) -> AnyController {
    let device = Backend::default().device();
    let seed = 7;
    match cfg.kind {
        PolicyKind::Mlp => AnyController::Mlp(PolicyController::new(
            MlpActorCritic::build(cfg, obs_dim, ACTION_DIM, seed, &device),
            norm,
            device,
        )),
        PolicyKind::Gru => AnyController::Gru(PolicyController::new(
            GruActorCritic::build(cfg, obs_dim, ACTION_DIM, seed, &device),
            norm,
            device,
        )),
        PolicyKind::Lstm => AnyController::Lstm(PolicyController::new(
            LstmActorCritic::build(cfg, obs_dim, ACTION_DIM, seed, &device),
            norm,
            device,
        )),
    }
}

/// Frozen statistics of some spread, so that the normaliser's arithmetic matters.
fn normaliser(dim: usize) -> ObsNormalizer {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut n = ObsNormalizer::new(dim, 5.0, true);
    for (m, v) in n.stats.mean.iter_mut().zip(&mut n.stats.var) {
        *m = rng.random_range(-0.3..0.3);
        *v = rng.random_range(0.01..0.5);
    }
    n
}

#[test]
fn every_kind_of_policy_exports_with_the_engines_actions() {
    let env = table6();
    let obs_dim = ObservationLayout::of(&env).dim();
    // Issue 31's residual navigator: the graph adds the prior to the network's mean.
    let prior = ActionPrior::GoalFollow {
        speed: 0.4,
        turn: 0.3,
    };
    let none = ActionPrior::None;
    let cases = [
        (PolicyKind::Mlp, Activation::Tanh, false, none),
        (PolicyKind::Mlp, Activation::Relu, true, none),
        (PolicyKind::Mlp, Activation::Tanh, true, prior),
        (PolicyKind::Gru, Activation::Tanh, false, none),
        (PolicyKind::Gru, Activation::Tanh, true, none),
        (PolicyKind::Gru, Activation::Tanh, false, prior),
        (PolicyKind::Lstm, Activation::Tanh, true, none),
    ];
    for (kind, activation, normalised, prior) in cases {
        let cfg = PolicyConfig {
            prior,
            ..config(kind, activation)
        };
        let norm = if normalised {
            normaliser(obs_dim)
        } else {
            ObsNormalizer::new(obs_dim, 5.0, false)
        };
        let ctl = controller(&cfg, obs_dim, norm).with_prior(prior);
        let exported = export(&Source {
            policy: &cfg,
            host: ctl.host(),
            env: &env,
            label: cfg.label(),
            steps: 0,
            model_hash: "test".into(),
            config_hash: "test".into(),
        })
        .unwrap();
        let mut onnx = OnnxPolicy::from_bytes(&exported.to_bytes()).unwrap();
        assert_eq!(onnx.contract(), &exported.contract);
        let trace = Trace::record(ctl, &env, "table6", "test", 0, STEPS).unwrap();
        assert!(trace.steps() >= STEPS);
        let worst = trace.max_difference(&mut onnx);
        let case = format!("{kind:?} {activation:?} normalised {normalised} prior {prior:?}");
        assert!(worst <= TOLERANCE, "{case}: actions differ by {worst}");
        // The actions move: a test of constant outputs would prove nothing.
        let first = &trace.episodes[0].actions;
        let spread = first
            .iter()
            .map(|a| (a[0] - first[0][0]).abs())
            .fold(0.0f32, f32::max);
        assert!(spread > 0.05, "{case}: the actions barely move ({spread})");
    }
}

fn shipped(slug: &str) -> PathBuf {
    repo().join("docs/results/paper/policies").join(slug)
}

#[test]
fn the_shipped_paper_policies_export_with_the_engines_actions() {
    let env = table6();
    for slug in ["ppo-gru-seed0", "ppo-seed0"] {
        let dir = shipped(slug);
        let exported = export_checkpoint(&dir).unwrap();
        let mut onnx = OnnxPolicy::from_bytes(&exported.to_bytes()).unwrap();
        let obs_dim = ObservationLayout::of(&env).dim();
        let ctl =
            AnyController::load(&dir, obs_dim, ACTION_DIM, Backend::default().device()).unwrap();
        let trace =
            Trace::record(ctl, &env, "table6", &exported.contract.model_hash, 0, STEPS).unwrap();
        let worst = trace.max_difference(&mut onnx);
        assert!(worst <= TOLERANCE, "{slug}: actions differ by {worst}");
    }
}

/// Two records of one episode: the same outcome (every count, the success, the error)
/// and sums of the trajectory that agree to float rounding. The runtimes' products round
/// differently (1e-7 relative on the actions), which moves a path length in its 7th digit.
fn same_episode(a: &EpisodeRecord, b: &EpisodeRecord) {
    let counts = |r: &EpisodeRecord| {
        (
            r.seed,
            r.success,
            r.collisions,
            r.targets_reached,
            r.steps,
            r.timed_out,
            r.contact_steps,
            r.mover_contact_steps,
            r.idle_steps,
            r.error.clone(),
        )
    };
    assert_eq!(counts(a), counts(b));
    // Each quantity against its own size; the return against the size of its terms,
    // which near an obstacle cancel to a small sum (-1681 + 1800 + ...).
    let t = |r: &EpisodeRecord| {
        let t = &r.terms;
        [
            t.attraction,
            t.repulsion,
            t.dynamic,
            t.heading,
            t.smoothness,
            t.yaw,
            t.time,
            t.event,
        ]
    };
    let gross: f32 = t(a).iter().map(|v| v.abs()).sum();
    let mut pairs = vec![(a.reward, b.reward, gross)];
    for (x, y) in [
        (a.path_length, b.path_length),
        (a.turning, b.turning),
        (a.mean_linear_speed, b.mean_linear_speed),
        (a.mean_heading_error, b.mean_heading_error),
    ]
    .into_iter()
    .chain(t(a).into_iter().zip(t(b)))
    {
        pairs.push((x, y, x.abs().max(y.abs())));
    }
    for (x, y, size) in pairs {
        assert!(
            (x - y).abs() <= 1e-4 * size.max(1.0),
            "seed {}: {x} against {y}\n{a:?}\n{b:?}",
            a.seed
        );
    }
}

#[test]
fn the_harness_scores_an_exported_policy_as_its_checkpoint() {
    let env = table6();
    let dir = shipped("ppo-gru-seed0");
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("policy.onnx");
    export_checkpoint(&dir).unwrap().write(&path).unwrap();
    let mut onnx = OnnxController::load(&path).unwrap();
    let obs_dim = ObservationLayout::of(&env).dim();
    let mut engine =
        AnyController::load(&dir, obs_dim, ACTION_DIM, Backend::default().device()).unwrap();
    let seeds: Vec<u64> = (0..8).collect();
    let a = evaluate(&mut onnx, &env, &seeds, false).unwrap();
    let b = evaluate(&mut engine, &env, &seeds, false).unwrap();
    for (x, y) in a.records.iter().zip(&b.records) {
        same_episode(x, y);
    }
}

#[test]
fn an_episode_of_other_limits_is_refused() {
    let mut env = table6();
    let dir = shipped("ppo-seed0");
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("policy.onnx");
    export_checkpoint(&dir).unwrap().write(&path).unwrap();
    let mut onnx = OnnxController::load(&path).unwrap();
    env.robot.limits.linear *= 2.0;
    let e = evaluate(&mut onnx, &env, &[0], false).unwrap();
    let error = e.records[0].error.clone().unwrap_or_default();
    assert!(error.contains("exported for limits"), "{error}");
}

#[test]
fn the_export_is_a_function_of_the_checkpoint() {
    let dir = shipped("ppo-gru-seed0");
    let a = export_checkpoint(&dir).unwrap().to_bytes();
    let b = export_checkpoint(&dir).unwrap().to_bytes();
    assert_eq!(a, b);
}
