//! Save and load, exact resume, and seeded reproducibility.

use omninav_agent::tasks::CueMemory;
use omninav_agent::{
    AnyController, AnyTrainer, Backend, BuildPolicy, GruActorCritic, LstmActorCritic,
    MlpActorCritic, PolicyConfig, PolicyController, PolicyKind, TrainConfig, Trainer, read_state,
};

fn config(kind: PolicyKind) -> TrainConfig {
    let mut cfg = TrainConfig {
        policy: PolicyConfig {
            kind,
            mlp_hidden: vec![16, 16],
            gru_hidden: 16,
            lstm_hidden: 16,
            ..Default::default()
        },
        seed: 9,
        ..Default::default()
    };
    cfg.ppo.num_envs = 4;
    cfg.ppo.steps_per_update = 4 * 10;
    cfg.ppo.minibatch_size = 20;
    cfg.ppo.epochs = 2;
    cfg
}

fn envs() -> Vec<CueMemory> {
    (0..4).map(|_| CueMemory::new(3)).collect()
}

fn dev() -> burn::tensor::Device {
    Backend::default().device()
}

#[test]
fn save_then_load_gives_identical_actions() {
    save_then_load::<GruActorCritic>(PolicyKind::Gru);
    save_then_load::<LstmActorCritic>(PolicyKind::Lstm);
}

fn save_then_load<P: BuildPolicy>(kind: PolicyKind) {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Trainer::<P, CueMemory>::new(config(kind), envs(), dev()).unwrap();
    t.train_update().unwrap();
    t.save(dir.path()).unwrap();
    let mut a = t.controller();
    let mut b = PolicyController::<P>::load(dir.path(), 2, 1, dev()).unwrap();
    for step in 0..6 {
        let obs = [if step == 0 { 1.0 } else { 0.0 }, step as f32 / 3.0];
        assert_eq!(a.act(&obs), b.act(&obs), "step {step}");
    }
}

#[test]
fn same_seed_same_first_update_and_other_seed_differs() {
    let run = |seed| {
        let mut cfg = config(PolicyKind::Mlp);
        cfg.seed = seed;
        let mut t = Trainer::<MlpActorCritic, CueMemory>::new(cfg, envs(), dev()).unwrap();
        let m = t.train_update().unwrap();
        (
            m.ppo.policy_loss,
            m.ppo.value_loss,
            m.ppo.approx_kl,
            m.mean_return,
        )
    };
    assert_eq!(run(1), run(1));
    assert_ne!(run(1), run(2));
}

#[test]
fn resume_continues_the_run_exactly() {
    resume_exactly::<GruActorCritic>(PolicyKind::Gru);
    resume_exactly::<LstmActorCritic>(PolicyKind::Lstm);
}

fn resume_exactly<P: BuildPolicy>(kind: PolicyKind) {
    let dir = tempfile::tempdir().unwrap();
    let mut straight = Trainer::<P, CueMemory>::new(config(kind), envs(), dev()).unwrap();
    for _ in 0..2 {
        straight.train_update().unwrap();
    }
    straight.save(dir.path()).unwrap();
    let want: Vec<_> = (0..2).map(|_| straight.train_update().unwrap()).collect();

    let mut resumed = Trainer::<P, CueMemory>::resume(dir.path(), envs(), dev()).unwrap();
    assert_eq!(resumed.updates(), 2);
    let got: Vec<_> = (0..2).map(|_| resumed.train_update().unwrap()).collect();
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.steps, w.steps);
        assert_eq!(g.episodes, w.episodes);
        assert_eq!(g.ppo.policy_loss, w.ppo.policy_loss);
        assert_eq!(g.ppo.value_loss, w.ppo.value_loss);
        assert_eq!(g.mean_return, w.mean_return);
    }
    let mut a = straight.controller();
    let mut b = resumed.controller();
    assert_eq!(a.act(&[1.0, 0.0]), b.act(&[1.0, 0.0]));
}

#[test]
fn a_corrupt_checkpoint_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    t.save(dir.path()).unwrap();
    std::fs::write(dir.path().join("model.bpk"), b"not a model").unwrap();
    assert!(PolicyController::<MlpActorCritic>::load(dir.path(), 2, 1, dev()).is_err());
    assert!(Trainer::<MlpActorCritic, CueMemory>::resume(dir.path(), envs(), dev()).is_err());
}

#[cfg(feature = "ndarray")]
#[test]
fn the_ndarray_backend_trains_too() {
    let mut t = Trainer::<GruActorCritic, CueMemory>::new(
        config(PolicyKind::Gru),
        envs(),
        Backend::Ndarray.device(),
    )
    .unwrap();
    let m = t.train_update().unwrap();
    assert!(m.ppo.value_loss.is_finite());
}

#[test]
fn a_nan_in_an_update_keeps_the_last_good_parameters_and_says_where() {
    let mut t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    t.train_update().unwrap();
    let before = omninav_agent::reference::parameter_norm(t.model());
    let mut batch = t.collect().unwrap();
    batch.advantages[3] = f32::NAN; // the injected fault
    let err = t.update_with(&batch).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("update 2") && msg.contains("loss") && msg.contains("NaN"),
        "{msg}"
    );
    assert_eq!(omninav_agent::reference::parameter_norm(t.model()), before);
    assert_eq!(t.updates(), 1);
    // Training goes on from the kept parameters.
    t.train_update().unwrap();
}

#[test]
fn an_interrupted_save_leaves_the_previous_checkpoint_usable() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("checkpoint");
    let mut t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    t.train_update().unwrap();
    t.save(&dir).unwrap();
    // A kill between the two renames of the next save: the old folder is moved aside
    // and the new one is not in place yet.
    std::fs::rename(&dir, root.path().join(".checkpoint.previous")).unwrap();
    let r = Trainer::<MlpActorCritic, CueMemory>::resume(&dir, envs(), dev()).unwrap();
    assert_eq!(r.updates(), 1);
    // The next save cleans up.
    r.save(&dir).unwrap();
    assert!(dir.join("state.json").exists());
    assert!(!root.path().join(".checkpoint.previous").exists());
}

#[test]
fn removing_a_checkpoint_also_removes_what_an_interrupted_save_left() {
    use omninav_agent::checkpoint::{checkpoint_to_read, previous_dir, remove_checkpoint};
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("student");
    let t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    t.save(&dir).unwrap();
    // Interrupted between the renames: only the moved-aside copy is whole, and a
    // staging folder is left beside it.
    std::fs::rename(&dir, previous_dir(&dir)).unwrap();
    std::fs::create_dir_all(root.path().join(".student.writing")).unwrap();
    assert_eq!(checkpoint_to_read(&dir), previous_dir(&dir));
    remove_checkpoint(&dir).unwrap();
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0);
    assert!(Trainer::<MlpActorCritic, CueMemory>::resume(&dir, envs(), dev()).is_err());
    // Nothing there is not an error.
    remove_checkpoint(&dir).unwrap();
}

#[test]
fn a_checkpoint_of_another_architecture_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let t =
        Trainer::<GruActorCritic, CueMemory>::new(config(PolicyKind::Gru), envs(), dev()).unwrap();
    t.save(dir.path()).unwrap();
    // The state says hidden 16; a model file from hidden 32 must not load silently.
    let mut big = config(PolicyKind::Gru);
    big.policy.gru_hidden = 32;
    let other = Trainer::<GruActorCritic, CueMemory>::new(big, envs(), dev()).unwrap();
    let other_dir = tempfile::tempdir().unwrap();
    other.save(other_dir.path()).unwrap();
    std::fs::copy(
        other_dir.path().join("model.bpk"),
        dir.path().join("model.bpk"),
    )
    .unwrap();
    let err = PolicyController::<GruActorCritic>::load(dir.path(), 2, 1, dev())
        .err()
        .expect("must fail");
    eprintln!("{err}");
    assert!(err.to_string().contains("model.bpk"));
}

#[test]
fn a_truncated_checkpoint_or_another_observation_size_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    t.save(dir.path()).unwrap();
    // The right files, the wrong observation size.
    let err = PolicyController::<MlpActorCritic>::load(dir.path(), 5, 1, dev())
        .err()
        .expect("must fail");
    assert!(err.to_string().contains("shape mismatch"), "{err}");
    // A model file cut in half.
    let model = dir.path().join("model.bpk");
    let bytes = std::fs::read(&model).unwrap();
    std::fs::write(&model, &bytes[..bytes.len() / 2]).unwrap();
    let err = PolicyController::<MlpActorCritic>::load(dir.path(), 2, 1, dev())
        .err()
        .expect("must fail");
    assert!(err.to_string().contains("model.bpk"), "{err}");
    // A state file cut short.
    let state = dir.path().join("state.json");
    let text = std::fs::read(&state).unwrap();
    std::fs::write(&state, &text[..text.len() / 3]).unwrap();
    let err = Trainer::<MlpActorCritic, CueMemory>::resume(dir.path(), envs(), dev())
        .err()
        .expect("must fail");
    assert!(err.to_string().contains("state.json"), "{err}");
}

/// Sampled scoring: the draws depend on the episode seed alone (so they reproduce in any
/// order or thread), differ between episodes, and have the policy's σ around the mean.
#[test]
fn sampled_actions_are_seeded_per_episode_and_spread_by_sigma() {
    use omninav_agent::ActionMode;
    let t =
        Trainer::<MlpActorCritic, CueMemory>::new(config(PolicyKind::Mlp), envs(), dev()).unwrap();
    let obs = [1.0f32, 0.5];
    let mut mean_ctl = t.controller();
    let mean = mean_ctl.act(&obs)[0];
    assert_eq!(mean_ctl.actions(), ActionMode::Mean);
    assert_eq!(
        mean_ctl.act(&obs)[0],
        mean,
        "the mean action is deterministic"
    );
    let draws = |seed: u64, n: usize| {
        let mut c = t.controller().with_actions(ActionMode::Sampled);
        c.seed_sampling(seed);
        (0..n).map(|_| c.act(&obs)[0]).collect::<Vec<f32>>()
    };
    assert_eq!(draws(7, 5), draws(7, 5), "same episode seed, same draws");
    assert_ne!(draws(7, 5), draws(8, 5), "another episode, other draws");
    let xs = draws(11, 4000);
    let n = xs.len() as f32;
    let m = xs.iter().sum::<f32>() / n;
    let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f32>() / n).sqrt();
    let sigma = t.controller().action_std()[0];
    assert!((m - mean).abs() < 4.0 * sigma / n.sqrt(), "{m} vs {mean}");
    assert!((sd / sigma - 1.0).abs() < 0.05, "{sd} vs σ {sigma}");
}

/// The kind a config or a checkpoint names picks the network at run time: the trainer
/// built from a config saves a checkpoint whose typed state, controller and resumed run
/// are of that kind and continue it exactly.
#[test]
fn any_trainer_and_controller_take_the_kind_from_the_config_and_the_checkpoint() {
    for kind in [PolicyKind::Mlp, PolicyKind::Gru, PolicyKind::Lstm] {
        let dir = tempfile::tempdir().unwrap();
        let mut t = AnyTrainer::<CueMemory>::new(config(kind), envs(), dev()).unwrap();
        assert_eq!(t.kind(), kind);
        t.train_update().unwrap();
        t.save(dir.path()).unwrap();

        let state = read_state(dir.path()).unwrap();
        assert_eq!(state.config, *t.config());
        assert_eq!((state.steps, state.updates), (t.steps(), t.updates()));
        assert_eq!(state.obs_norm.stats.mean.len(), 2, "the task's observation");

        let mut a = t.controller();
        let mut b = AnyController::load(dir.path(), 2, 1, dev()).unwrap();
        assert_eq!(b.kind(), kind);
        for step in 0..4 {
            let obs = [if step == 0 { 1.0 } else { 0.0 }, step as f32 / 3.0];
            assert_eq!(a.act(&obs), b.act(&obs), "{kind:?} step {step}");
        }

        let mut r = AnyTrainer::<CueMemory>::resume(dir.path(), envs(), dev()).unwrap();
        assert_eq!((r.kind(), r.updates()), (kind, 1));
        let (want, got) = (t.train_update().unwrap(), r.train_update().unwrap());
        assert_eq!(got.ppo.policy_loss, want.ppo.policy_loss, "{kind:?}");
        assert_eq!(got.mean_return, want.mean_return, "{kind:?}");
    }
}
