//! The learned policies an experiment scores: which of them exist on disk, and
//! training, resuming or reusing (a shipped pretrained one included) what is missing.

use crate::ctx::Ctx;
use crate::files::{Claim, claim};
use crate::options::shown;
use crate::planner::{PolicyRef, Trained};
use crate::settings::PolicyFiles;
use crate::units::{self, Work};
use anyhow::Context;
use omninav_agent::TrainConfig;
use omninav_agent::checkpoint;
use omninav_env::OmniWheelConfig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The two learned policies of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Agent {
    Ppo,
    PpoGru,
}

impl Agent {
    pub fn label(self) -> &'static str {
        match self {
            Agent::Ppo => "PPO",
            Agent::PpoGru => "PPO-GRU",
        }
    }

    pub fn slug(self) -> &'static str {
        match self {
            Agent::Ppo => "ppo",
            Agent::PpoGru => "ppo-gru",
        }
    }
}

/// A learned policy a study lists: a training config, named in tables, its folders
/// `<out>/policies/<profile>/<slug>-seed<k>` (a slug of the main experiments' policies,
/// `ppo` or `ppo-gru`, shares their folders and must name the same config).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    pub name: String,
    pub slug: String,
    /// Training config, relative to the profile file.
    pub config: String,
}

impl Policy {
    /// Why this policy may not use its slug: `ppo` and `ppo-gru` are the folders of the
    /// profile's own policies, and another config there would retrain them.
    pub fn folder_conflict(&self, main: &PolicyFiles) -> Option<String> {
        let own = match self.slug.as_str() {
            "ppo" => &main.ppo,
            "ppo-gru" => &main.ppo_gru,
            _ => return None,
        };
        (*own != self.config).then(|| {
            format!(
                "slug `{}` is the folder of the profile's own policy (config `{own}`): \
                 name that config or choose another slug",
                self.slug
            )
        })
    }
}

/// What a policy folder on disk holds, against the config and environment wanted.
struct Found {
    /// It has a readable state.json.
    started: bool,
    same_config: bool,
    same_env: bool,
    /// Trained to the config's total steps.
    complete: bool,
}

impl Found {
    /// `checkpoint` is the folder holding state.json (a checkpoint or a shipped policy).
    fn read(
        checkpoint: &Path,
        env_file: &Path,
        config: &TrainConfig,
        env: &OmniWheelConfig,
    ) -> Self {
        // Compared as values, not as text: a field added to a config struct since the
        // policy was trained reads back with its default and must not force retraining.
        // (Plain `ron::from_str`: the file is ron's own output, newtype variants wrapped.)
        let same_env = std::fs::read_to_string(env_file)
            .ok()
            .and_then(|t| ron::from_str::<OmniWheelConfig>(&t).ok())
            .is_some_and(|e| e == *env);
        let head = checkpoint::read_state(checkpoint).ok();
        let same_config = head.as_ref().is_some_and(|h| h.config == *config);
        let complete = head.as_ref().is_some_and(|h| h.steps >= config.total_steps);
        Self {
            started: head.is_some(),
            same_config,
            same_env,
            complete,
        }
    }
}

impl Ctx {
    /// The trained policies of `agent`, one per training seed, training or resuming
    /// whatever is missing.
    pub fn policies(&self, agent: Agent) -> anyhow::Result<Vec<Trained>> {
        (0..self.settings.seeds)
            .map(|k| self.policy(agent, k))
            .collect()
    }

    /// Training seeds `0..n` of the policy of `config_rel` (see [`Ctx::trained`]).
    pub fn trained_seeds(
        &self,
        label: &str,
        slug: &str,
        config_rel: &str,
        n: usize,
    ) -> anyhow::Result<Vec<Trained>> {
        (0..n)
            .map(|k| self.trained(label, slug, config_rel, k))
            .collect()
    }

    /// Records that `dir` is retrained by this process; false when it already was.
    pub fn mark_retrained(&self, dir: &Path) -> bool {
        self.retrained.borrow_mut().insert(dir.to_path_buf())
    }

    fn policy(&self, agent: Agent, k: usize) -> anyhow::Result<Trained> {
        let rel = match agent {
            Agent::Ppo => &self.settings.policies.ppo,
            Agent::PpoGru => &self.settings.policies.ppo_gru,
        };
        self.trained(agent.label(), agent.slug(), rel, k)
    }

    /// Training seed `k` of the policy of training config `config_rel` (relative to the
    /// profile file), named `label`, in `<out>/policies/<profile>/<slug>-seed<seed>`:
    /// reused when complete for this config and environment (or shipped pretrained under
    /// `<pretrained>/<slug>-seed<seed>`), resumed when partial, trained otherwise; under
    /// `--retrain` trained afresh once per process. The network kind is the config's.
    pub fn trained(
        &self,
        label: &str,
        slug: &str,
        config_rel: &str,
        k: usize,
    ) -> anyhow::Result<Trained> {
        let rel = config_rel;
        let cfg_path = self.resolve(rel);
        let mut config = TrainConfig::load(&cfg_path)?;
        config.seed += k as u64;
        let env_config = OmniWheelConfig::load(&config.env_path(&cfg_path))?;
        let dir = self
            .options
            .out
            .join("policies")
            .join(&self.profile_name)
            .join(format!("{slug}-seed{}", config.seed));
        // Held to the end: another process (a cluster worker handed the same unit, or a
        // local run beside one) waits here rather than training into the same folder.
        let _claim = match self.planning {
            Some(_) => None,
            None => Some(claim_folder(&dir, || {
                self.note(&format!(
                    "{label} seed {}: waiting for another process training {}",
                    config.seed,
                    dir.display()
                ))
            })?),
        };
        if self.options.retrain && self.mark_retrained(&dir) && dir.exists() {
            std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
        }
        let checkpoint = dir.join("checkpoint");
        let found = Found::read(
            &checkpoint::checkpoint_to_read(&checkpoint),
            &dir.join("env.ron"),
            &config,
            &env_config,
        );
        let (same_config, same_env, complete, head) = (
            found.same_config,
            found.same_env,
            found.complete,
            found.started,
        );
        let seed = config.seed;
        let name = label;
        let label = format!("{name} seed {seed}");
        let own_complete = same_config && same_env && complete;
        if !own_complete
            && !self.options.retrain
            && let Some(shipped) = self.shipped(slug, &config, &env_config)
        {
            self.note(&format!(
                "{label}: reusing the pretrained policy shipped in {} (no training; --retrain trains it here)",
                shown(&shipped)
            ));
            return Ok(Trained {
                train_seed: seed,
                dir: shipped.clone(),
                policy: PolicyRef::open(&shipped, Some(name))?
                    .with_actions(self.settings.policy_actions),
            });
        }
        let rel = self.out_relative(&dir);
        let unit = || {
            units::unit_id(
                "train",
                &serde_json::json!({ "config": &config, "env": &env_config, "dir": &rel }),
            )
        };
        if let Some(plan) = &self.planning {
            let id = unit();
            plan.add(
                &id,
                format!("{label} ({} steps)", config.total_steps),
                vec![],
                (
                    Work::Train {
                        label: name.to_string(),
                        slug: slug.to_string(),
                        config: config_rel.to_string(),
                        k,
                        steps: config.total_steps,
                    },
                    &rel,
                ),
                own_complete,
            );
            if !own_complete {
                return Ok(Trained {
                    train_seed: seed,
                    dir: plan.run_folder(&id, config.total_steps)?,
                    policy: units::placeholder_policy(
                        &id,
                        name,
                        config.policy.kind,
                        &checkpoint,
                        config.total_steps,
                        self.settings.policy_actions,
                        &env_config.observation,
                    ),
                });
            }
        }
        anyhow::ensure!(
            own_complete || !self.options.assemble,
            "{label} is not trained in {} (unit {}; {})",
            dir.display(),
            unit(),
            units::ASSEMBLE_HINT
        );
        if own_complete {
            self.note(&format!(
                "{label}: reusing the complete policy in {}",
                dir.display()
            ));
        } else {
            let resume = same_config && same_env;
            if !resume && dir.exists() {
                // A policy of another config or environment: its checkpoint and metrics
                // would mislead, so the folder starts over.
                std::fs::remove_dir_all(&dir)
                    .with_context(|| format!("removing {}", dir.display()))?;
            }
            self.note(&format!(
                "{label}: {} {} ({} steps)",
                if resume && head {
                    "resuming"
                } else {
                    "training"
                },
                shown(&cfg_path),
                config.total_steps
            ));
            crate::train::train(
                config,
                env_config,
                &dir,
                self.options.backend,
                resume,
                self.progress.as_ref(),
            )?;
        }
        Ok(Trained {
            train_seed: seed,
            dir: dir.clone(),
            policy: PolicyRef::open(&checkpoint, Some(name))?
                .with_actions(self.settings.policy_actions),
        })
    }

    /// The profile's pretrained policy `<pretrained>/<slug>-seed<k>/` of exactly this
    /// config and environment, complete, if the profile names a folder and it holds one.
    fn shipped(&self, slug: &str, config: &TrainConfig, env: &OmniWheelConfig) -> Option<PathBuf> {
        let root = self.resolve(self.settings.pretrained.as_deref()?);
        let dir = root.join(format!("{slug}-seed{}", config.seed));
        let f = Found::read(&dir, &dir.join("env.ron"), config, env);
        (f.same_config && f.same_env && f.complete && dir.join(checkpoint::MODEL_FILE).exists())
            .then_some(dir)
    }
}

/// Claims the policy folder `dir` for this process (`.<name>.lock` beside it).
pub(crate) fn claim_folder(dir: &Path, waiting: impl FnOnce()) -> anyhow::Result<Claim> {
    let name = dir.file_name().unwrap_or_default().to_string_lossy();
    claim(&dir.with_file_name(format!(".{name}.lock")), waiting)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::configs_dir;

    #[test]
    fn a_stored_environment_reads_back_equal() {
        // Policies are reused only when the env.ron their training wrote reads back equal
        // to the current config; an old file without a newer field takes its default.
        let path = configs_dir().join("env/train-fast.ron");
        let env = OmniWheelConfig::load(&path).unwrap();
        let text = ron::ser::to_string_pretty(&env, ron::ser::PrettyConfig::default()).unwrap();
        assert_eq!(ron::from_str::<OmniWheelConfig>(&text).unwrap(), env);
        let older = text.replacen("placement: Uniform,", "", 1);
        assert_ne!(older, text, "the test removes a field");
        assert_eq!(ron::from_str::<OmniWheelConfig>(&older).unwrap(), env);
    }
}
