//! A trained policy as a controller: deterministic mean action, observation
//! normaliser frozen, hidden state reset at each episode start.

use crate::config::{PolicyConfig, TrainConfig};
use crate::normalize::ObsNormalizer;
use crate::policy::ActorCritic;
use crate::train::{BuildPolicy, TrainError};
use burn::tensor::{Device, Tensor, TensorData};
use std::path::Path;

pub struct PolicyController<P: ActorCritic> {
    model: P,
    obs_norm: ObsNormalizer,
    device: Device,
    hidden: Option<Tensor<2>>,
}

impl<P: ActorCritic> PolicyController<P> {
    /// `model` on the plain (non-autodiff) `device`.
    pub fn new(model: P, obs_norm: ObsNormalizer, device: Device) -> Self {
        Self {
            model,
            obs_norm,
            device,
            hidden: None,
        }
    }

    /// Call at the start of every episode.
    pub fn reset(&mut self) {
        self.hidden = None;
    }

    /// The mean action for one observation (raw, as the environment gives it).
    pub fn act(&mut self, observation: &[f32]) -> Vec<f32> {
        let mut obs = observation.to_vec();
        self.obs_norm.normalize(&mut obs);
        let d = obs.len();
        let x = Tensor::from_data(TensorData::new(obs, [1, d]), &self.device);
        let (mean, _, h) = self.model.step(x, self.hidden.take());
        self.hidden = h;
        mean.into_data().try_into_vec::<f32>().expect("f32 tensor")
    }

    pub fn model(&self) -> &P {
        &self.model
    }
}

impl<P: BuildPolicy> PolicyController<P> {
    /// Loads the policy of a checkpoint folder written by `Trainer::save`.
    pub fn load(
        dir: &Path,
        obs_dim: usize,
        act_dim: usize,
        device: Device,
    ) -> Result<Self, TrainError> {
        let state_path = dir.join("state.json");
        let err = |e: &dyn std::fmt::Display| TrainError::Checkpoint {
            path: state_path.clone(),
            message: e.to_string(),
        };
        let text = std::fs::read(&state_path).map_err(|e| err(&e))?;
        #[derive(serde::Deserialize)]
        struct Head {
            config: TrainConfig,
            obs_norm: ObsNormalizer,
        }
        let head: Head = serde_json::from_slice(&text).map_err(|e| err(&e))?;
        let policy: &PolicyConfig = &head.config.policy;
        let model_path = dir.join("model.bpk");
        let model = P::build(policy, obs_dim, act_dim, 0, &device)
            .try_load_file(&model_path)
            .map_err(|e| TrainError::Checkpoint {
                path: model_path.clone(),
                message: e.to_string(),
            })?;
        Ok(Self::new(model, head.obs_norm, device))
    }
}
