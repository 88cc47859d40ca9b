//! Behaviour cloning (issue 31): a teacher's demonstrations are what it saw and did in
//! the harness's episodes, and a policy fitted to them drives as the teacher does.

use omninav_agent::imitation::ImitationConfig;
use omninav_agent::{
    Backend, GruActorCritic, PolicyConfig, PolicyController, PolicyKind, TrainConfig, Trainer,
};
use omninav_env::harness::evaluate;
use omninav_env::{Env, OmniWheel, OmniWheelConfig};
use omninav_lab::Quiet;
use omninav_lab::imitation::demonstrate;

fn env_config() -> OmniWheelConfig {
    let mut cfg = OmniWheelConfig::load(&omninav_lab::configs_dir().join("env/easy.ron")).unwrap();
    cfg.episode.max_steps = 300;
    cfg
}

fn imitation(episodes: usize) -> ImitationConfig {
    ImitationConfig {
        teacher: "go-to-goal".into(),
        episodes,
        seed: 70_000,
        epochs: 40,
        sequence_len: 16,
        burn_in: 8,
        minibatch_sequences: 16,
        lr: 3e-3,
        ..Default::default()
    }
}

/// A small GRU run of `im` on two environments.
fn train_config(im: ImitationConfig) -> TrainConfig {
    let mut cfg = TrainConfig {
        policy: PolicyConfig {
            kind: PolicyKind::Gru,
            gru_hidden: 32,
            initial_log_std: -1.6,
            ..Default::default()
        },
        seed: 5,
        imitation: Some(im),
        ..Default::default()
    };
    cfg.ppo.num_envs = 2;
    cfg.ppo.normalize_observations = true;
    cfg
}

fn trainer(im: ImitationConfig) -> Trainer<GruActorCritic, OmniWheel> {
    let cfg = train_config(im);
    let envs = (0..2)
        .map(|_| OmniWheel::new(env_config()).unwrap())
        .collect();
    Trainer::new(cfg, envs, Backend::default().device()).unwrap()
}

fn success(ctl: &mut PolicyController<GruActorCritic>) -> f64 {
    let seeds: Vec<u64> = (0..20).map(|k| 90_000 + k).collect();
    evaluate(ctl, &env_config(), &seeds, false)
        .unwrap()
        .summary
        .success_rate
        .mean
}

#[test]
fn demonstrations_hold_the_observations_and_commands_of_the_teachers_episodes() {
    let im = imitation(4);
    let env = env_config();
    let (demos, records) = demonstrate(&im, &env, Backend::default(), 2, &Quiet).unwrap();
    let (one, _) = demonstrate(&im, &env, Backend::default(), 1, &Quiet).unwrap();
    assert_eq!(demos, one, "demonstrations depend on the number of workers");
    assert_eq!(records.len(), 4);
    let mut e = OmniWheel::new(env.clone()).unwrap();
    for (d, r) in demos.episodes.iter().zip(&records) {
        assert_eq!(d.seed, r.seed);
        assert!(d.success && r.success, "go-to-goal finishes the open map");
        assert_eq!(d.actions.len(), 3 * r.steps as usize);
        assert_eq!(d.observations.len(), demos.obs_dim * r.steps as usize);
        // Replaying the recorded commands gives the recorded observations.
        let (obs, _) = e.reset(Some(d.seed)).unwrap();
        assert_eq!(&d.observations[..demos.obs_dim], &obs[..]);
        for t in 0..r.steps as usize - 1 {
            let s = e.step(&d.actions[3 * t..3 * t + 3]).unwrap();
            let next = &d.observations[(t + 1) * demos.obs_dim..(t + 2) * demos.obs_dim];
            assert_eq!(&s.observation[..], next, "step {t} of seed {}", d.seed);
        }
        // Go-to-goal drives at full speed: its commands fill the action box's edge.
        let first = &d.actions[..3];
        assert!((first[0].hypot(first[1]) - 1.0).abs() < 1e-3, "{first:?}");
    }
}

#[test]
fn a_cloned_policy_drives_as_its_teacher_and_an_untrained_one_does_not() {
    let im = imitation(24);
    let (demos, records) = demonstrate(&im, &env_config(), Backend::default(), 2, &Quiet).unwrap();
    assert!(records.iter().all(|r| r.success));
    let mut t = trainer(im.clone());
    let before = success(&mut t.controller());
    let history = t.imitate(&demos, 40, |_| {}).unwrap();
    let after = success(&mut t.controller());
    let (first, last) = (history[0].mse, history.last().unwrap().mse);
    eprintln!("success {before:.2} -> {after:.2}; mse {first:.4} -> {last:.4}");
    assert_eq!(history.len(), im.epochs);
    assert!(last < 0.25 * first, "mse {first} -> {last}");
    assert!(
        before <= 0.2,
        "the untrained policy already drives: {before}"
    );
    assert!(
        after >= 0.9,
        "the clone finishes {after} of the teacher's 1.0"
    );

    // The same run again gives the same network, bit for bit.
    let mut again = trainer(im);
    again.imitate(&demos, 40, |_| {}).unwrap();
    let p = |t: &Trainer<GruActorCritic, OmniWheel>| {
        use omninav_agent::ActorCritic;
        t.model().host_params()
    };
    assert_eq!(p(&t), p(&again));
}

#[test]
fn demonstrations_of_another_environment_are_refused() {
    let mut env = env_config();
    env.lidar.sectors = 12;
    let im = imitation(1);
    let (demos, _) = demonstrate(&im, &env, Backend::default(), 1, &Quiet).unwrap();
    let err = trainer(im)
        .imitate(&demos, 40, |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("observations"), "{err}");
}

/// The whole path a training config takes: demonstrations, the clone, a DAgger round in
/// which the clone drives and the teacher labels, and the checkpoint PPO would start from
/// (`--steps 0`: the clone alone), which scores as a policy on disk.
#[test]
fn a_training_run_with_dagger_writes_its_rounds_and_a_clone_that_drives() {
    let out = tempfile::tempdir().unwrap();
    let mut cfg = train_config(ImitationConfig {
        dagger_rounds: 1,
        dagger_episodes: 6,
        dagger_epochs: 10,
        ..imitation(12)
    });
    cfg.total_steps = 0;
    omninav_lab::train::train(
        cfg,
        env_config(),
        out.path(),
        Backend::default(),
        false,
        &Quiet,
    )
    .unwrap();
    let csv = std::fs::read_to_string(out.path().join("imitation.csv")).unwrap();
    let rounds: Vec<&str> = csv.lines().skip(1).map(|l| &l[..2]).collect();
    assert_eq!(rounds.iter().filter(|r| **r == "0,").count(), 40);
    assert_eq!(rounds.iter().filter(|r| **r == "1,").count(), 10);
    let dagger = std::fs::read_to_string(out.path().join("dagger-1.csv")).unwrap();
    assert_eq!(dagger.lines().count(), 1 + 6);
    assert!(out.path().join("demonstrations.bin").exists());

    let clone = omninav_lab::PolicyRef::open(&out.path().join("checkpoint"), None).unwrap();
    let seeds: Vec<u64> = (0..20).map(|k| 90_000 + k).collect();
    let records = omninav_lab::planner::run_episodes(
        &omninav_lab::Planner::Policy(clone),
        &env_config(),
        &seeds,
        Backend::default(),
        2,
        &Quiet,
    )
    .unwrap();
    let wins = records.iter().filter(|r| r.success).count();
    assert!(wins >= 18, "the clone finished {wins} of 20");
}

/// Stops the run, as a kill would, when a DAgger round has been driven.
struct StopAfterRound;

impl omninav_lab::progress::Progress for StopAfterRound {
    fn episodes(&self, label: &str, len: u64) -> Box<dyn omninav_lab::progress::Task> {
        Quiet.episodes(label, len)
    }
    fn updates(&self, len: u64) -> Box<dyn omninav_lab::progress::Task> {
        Quiet.updates(len)
    }
    fn note(&self, line: &str) {
        assert!(!line.starts_with("DAgger round 1:"), "stopped");
    }
}

/// A run stopped in its first DAgger round and resumed clones again (from the
/// demonstrations on disk) to the clone of the unbroken run, rather than resuming from
/// the half-cloned student as if its cloning were done.
#[test]
fn a_run_stopped_in_a_dagger_round_resumes_to_the_unbroken_clone() {
    let mut cfg = train_config(ImitationConfig {
        epochs: 6,
        dagger_rounds: 2,
        dagger_episodes: 2,
        dagger_epochs: 3,
        ..imitation(4)
    });
    cfg.total_steps = 0;
    let run =
        |out: &std::path::Path, resume: bool, progress: &dyn omninav_lab::progress::Progress| {
            omninav_lab::train::train(
                cfg.clone(),
                env_config(),
                out,
                Backend::default(),
                resume,
                progress,
            )
        };
    let straight = tempfile::tempdir().unwrap();
    run(straight.path(), false, &Quiet).unwrap();
    let broken = tempfile::tempdir().unwrap();
    let stopped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run(broken.path(), false, &StopAfterRound)
    }));
    assert!(stopped.is_err(), "the run was not stopped in its round");
    assert!(!broken.path().join("checkpoint").exists());
    run(broken.path(), true, &Quiet).unwrap();
    let cloning =
        |out: &std::path::Path| std::fs::read_to_string(out.join("imitation.csv")).unwrap();
    assert_eq!(cloning(straight.path()), cloning(broken.path()));
    let params = |out: &std::path::Path| {
        use omninav_agent::ActorCritic;
        let envs = (0..2)
            .map(|_| OmniWheel::new(env_config()).unwrap())
            .collect();
        Trainer::<GruActorCritic, OmniWheel>::resume(
            &out.join("checkpoint"),
            envs,
            Backend::default().device(),
        )
        .unwrap()
        .model()
        .host_params()
    };
    assert_eq!(params(straight.path()), params(broken.path()));
    assert!(!broken.path().join("student").exists());
}

/// DART: the executed commands carry the noise, the labels stay the teacher's clean
/// commands, and the noise is the episode seed's, so demonstrations still reproduce.
#[test]
fn noisy_demonstrations_label_the_clean_command_and_reproduce() {
    let env = env_config();
    let clean = demonstrate(&imitation(3), &env, Backend::default(), 2, &Quiet)
        .unwrap()
        .0;
    let noisy_cfg = ImitationConfig {
        noise: 0.3,
        successes_only: false,
        ..imitation(3)
    };
    let noisy = demonstrate(&noisy_cfg, &env, Backend::default(), 2, &Quiet)
        .unwrap()
        .0;
    let again = demonstrate(&noisy_cfg, &env, Backend::default(), 1, &Quiet)
        .unwrap()
        .0;
    assert_eq!(noisy, again);
    let d = noisy.obs_dim;
    for (c, n) in clean.episodes.iter().zip(&noisy.episodes) {
        // Same start, then the noise moves the robot off the clean path.
        assert_eq!(c.observations[..d], n.observations[..d]);
        assert_ne!(c.observations[d..2 * d], n.observations[d..2 * d]);
        for a in n.actions.chunks(3) {
            assert!((a[0].hypot(a[1]) - 1.0).abs() < 1e-3, "a noisy label {a:?}");
        }
    }
}

/// metrics.csv as cells, its wall-clock column (`steps_per_second`, found by name) dropped.
fn metrics(out: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let mut rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let wall = rows[0]
        .iter()
        .position(|h| h == "steps_per_second")
        .unwrap();
    for r in &mut rows {
        r.remove(wall);
    }
    rows
}

/// Demonstrations beside PPO's loss (DAPG): the term's error is logged once the actor
/// learns, and a run stopped halfway resumes, DAgger's episodes read back from disk, to
/// the numbers of the unbroken run; without its demonstrations it refuses to go on.
#[test]
fn demonstrations_beside_the_ppo_loss_resume_exactly() {
    let mut cfg = train_config(ImitationConfig {
        epochs: 4,
        dagger_rounds: 1,
        dagger_episodes: 2,
        dagger_epochs: 2,
        critic_warmup: 1,
        ppo_coef: 1.0,
        ppo_coef_decay: 0.9,
        ppo_sequences: 2,
        ..imitation(4)
    });
    cfg.ppo.steps_per_update = 128;
    cfg.ppo.minibatch_size = 64;
    cfg.ppo.epochs = 2;
    cfg.checkpoint_every = 1;
    let run = |out: &std::path::Path, steps: u64, resume: bool| {
        let mut c = cfg.clone();
        c.total_steps = steps;
        omninav_lab::train::train(c, env_config(), out, Backend::default(), resume, &Quiet)
    };
    let straight = tempfile::tempdir().unwrap();
    run(straight.path(), 4 * 128, false).unwrap();
    let broken = tempfile::tempdir().unwrap();
    run(broken.path(), 2 * 128, false).unwrap();
    run(broken.path(), 4 * 128, true).unwrap();
    let (a, b) = (metrics(straight.path()), metrics(broken.path()));
    assert_eq!(a.len(), 5);
    assert_eq!(a, b, "the resumed run differs from the unbroken one");
    let demo = a[0].iter().position(|h| h == "demo_mse").unwrap();
    assert_eq!(
        a[1][demo], "",
        "the critic's warm-up has no demonstration term"
    );
    for row in &a[2..] {
        let e: f64 = row[demo].parse().unwrap();
        assert!(e.is_finite() && e > 0.0, "demo_mse {e}");
    }

    std::fs::remove_file(broken.path().join("dagger-1.bin")).unwrap();
    let err = run(broken.path(), 5 * 128, true).unwrap_err();
    assert!(format!("{err:#}").contains("dagger-1.bin"), "{err:#}");
}

/// `near_movers`' weights enter the loss: a step weighted 0 adds nothing (the cloned
/// network is bit for bit the same whatever its label says) and one weighted 1 does.
#[test]
fn a_step_weighted_zero_leaves_the_clone_as_it_is_and_a_weighted_one_moves_it() {
    let im = imitation(4);
    let (demos, _) = demonstrate(&im, &env_config(), Backend::default(), 2, &Quiet).unwrap();
    // Every other step of the first episode weighted 0; those steps' labels then changed.
    let mut weighted = demos.clone();
    let first = &mut weighted.episodes[0];
    let steps = first.actions.len() / 3;
    first.weights = (0..steps).map(|k| (k % 2) as f32).collect();
    let mut relabelled = weighted.clone();
    for (k, a) in relabelled.episodes[0].actions.chunks_mut(3).enumerate() {
        if k % 2 == 0 {
            a.copy_from_slice(&[-1.0, 1.0, 0.5]);
        }
    }
    let cloned = |d: &omninav_agent::Demonstrations| {
        use omninav_agent::ActorCritic;
        let mut t = trainer(im.clone());
        t.imitate(d, 3, |_| {}).unwrap();
        t.model().host_params()
    };
    let base = cloned(&weighted);
    assert_eq!(
        base,
        cloned(&relabelled),
        "a 0-weighted label moved the clone"
    );
    let mut counted = relabelled.clone();
    counted.episodes[0].weights.clear();
    assert_ne!(
        base,
        cloned(&counted),
        "the relabelled steps, weighted 1, changed nothing"
    );
}

/// One demonstrated episode of the observations `obs` (`d` each), every command zero.
fn one_episode(obs: Vec<f32>, d: usize) -> omninav_agent::Demonstrations {
    let steps = obs.len() / d;
    omninav_agent::Demonstrations {
        obs_dim: d,
        act_dim: 3,
        episodes: vec![omninav_agent::imitation::Demonstration {
            observations: obs,
            actions: vec![0.0; 3 * steps],
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// `near_movers` reads the nearest tracked mover's edge from the observation's slots and
/// is refused on an environment without them.
#[test]
fn near_movers_weighs_the_steps_a_tracked_mover_is_near() {
    use omninav_agent::NearMovers;
    use omninav_lab::imitation::Weigher;
    let im = ImitationConfig {
        near_movers: Some(NearMovers {
            within: 3.0,
            weight: 5.0,
        }),
        ..imitation(1)
    };
    let err = Weigher::new(&im, &env_config()).err().unwrap().to_string();
    assert!(err.contains("imitation.near_movers") && err.contains("observation.movers"));

    let env =
        OmniWheelConfig::load(&omninav_lab::configs_dir().join("env/train-navigator-movers.ron"))
            .unwrap();
    let movers = env.observation.movers.unwrap();
    let layout = omninav_env::ObservationLayout::of(&env);
    let d = layout.dim();
    // Three steps: a mover 1 m off, one at exactly 3 m, and none tracked.
    let mut obs = vec![0.0f32; 3 * d];
    let slot = |obs: &mut [f32], step: usize, present: f32, edge: f32| {
        let s = step * d + layout.movers_start();
        obs[s] = present;
        obs[s + 5] = edge / movers.reach;
    };
    slot(&mut obs, 0, 1.0, 1.0);
    slot(&mut obs, 1, 1.0, 3.0);
    slot(&mut obs, 2, 0.0, 1.0);
    let mut demos = one_episode(obs, d);
    Weigher::new(&im, &env).unwrap().weigh(&mut demos);
    assert_eq!(demos.episodes[0].weights, [5.0, 5.0, 1.0]);
    demos.episodes[0].weights.clear();
    Weigher::new(&imitation(1), &env).unwrap().weigh(&mut demos);
    assert!(
        demos.episodes[0].weights.is_empty(),
        "without near_movers every step weighs 1"
    );
}

/// `near_walls` reads the nearest return from the observation's LiDAR sectors, and with
/// `near_movers` too a step weighs the larger of its two weights.
#[test]
fn near_walls_weighs_the_steps_the_scan_shows_something_near() {
    use omninav_agent::NearMovers;
    use omninav_lab::imitation::Weigher;
    let rule = |within, weight| Some(NearMovers { within, weight });
    let env =
        OmniWheelConfig::load(&omninav_lab::configs_dir().join("env/train-navigator-movers.ron"))
            .unwrap();
    let layout = omninav_env::ObservationLayout::of(&env);
    let (d, range) = (layout.dim(), env.lidar.range);
    let scan = omninav_env::ObservationLayout::SCAN_START;
    // Four steps, every sector clear but one: its return 0.5 m, 0.8 m and 5 m off, then
    // nothing near but a tracked mover 1 m off.
    let mut obs = vec![0.0f32; 4 * d];
    for (step, nearest) in [0.5, 0.8, 5.0, range].into_iter().enumerate() {
        let s = step * d + scan;
        obs[s..s + layout.sectors].fill(1.0);
        obs[s + layout.sectors / 3] = nearest / range;
    }
    let m = 3 * d + layout.movers_start();
    obs[m] = 1.0;
    obs[m + 5] = 1.0 / env.observation.movers.unwrap().reach;
    let mut demos = one_episode(obs, d);
    let walls = ImitationConfig {
        near_walls: rule(0.8, 4.0),
        ..imitation(1)
    };
    // No mover slots needed for the scan alone.
    Weigher::new(&walls, &env_config()).unwrap();
    Weigher::new(&walls, &env).unwrap().weigh(&mut demos);
    assert_eq!(demos.episodes[0].weights, [4.0, 4.0, 1.0, 1.0]);
    let both = ImitationConfig {
        near_movers: rule(3.0, 5.0),
        near_walls: rule(0.8, 4.0),
        ..imitation(1)
    };
    Weigher::new(&both, &env).unwrap().weigh(&mut demos);
    assert_eq!(demos.episodes[0].weights, [4.0, 4.0, 1.0, 5.0]);
}

/// A DAgger round's episodes end at the first contact, as training episodes do, unless
/// `dagger_through_contacts` lets them go on: then the teacher labels the steps in and
/// after the contact, every one of the episode's steps.
#[test]
fn dagger_episodes_go_on_after_a_contact_only_when_asked() {
    // Go-to-goal drives straight at the targets, through the rooms' walls.
    let mut env = OmniWheelConfig::load(&omninav_lab::configs_dir().join("env/rooms.ron")).unwrap();
    env.episode.mode = omninav_env::EpisodeMode::Training;
    let student = omninav_lab::Planner::shipped("go-to-goal").unwrap();
    let round = |through: bool| {
        let im = ImitationConfig {
            dagger_episodes: 4,
            dagger_max_steps: Some(300),
            dagger_through_contacts: through,
            ..imitation(1)
        };
        omninav_lab::imitation::dagger_round(&im, &env, &student, 0, Backend::default(), 2, &Quiet)
            .unwrap()
    };
    let (cut, cut_records) = round(false);
    let (on, on_records) = round(true);
    let mut went_on = 0;
    for (k, (c, o)) in cut_records.iter().zip(&on_records).enumerate() {
        assert_eq!(c.seed, o.seed);
        let steps = |d: &omninav_agent::Demonstrations| d.episodes[k].actions.len() / 3;
        assert_eq!(steps(&cut), c.steps as usize);
        assert_eq!(steps(&on), o.steps as usize);
        if c.contact_steps > 0 {
            assert!(!c.success && !o.success);
            assert_eq!(c.contact_steps, 1, "a training episode ends at its contact");
            assert!(
                o.steps > c.steps,
                "episode {k}: {} against {}",
                o.steps,
                c.steps
            );
            went_on += (o.contact_steps > 1) as usize;
        }
    }
    assert!(went_on > 0, "no episode stayed in contact: {on_records:?}");
}
