//! An exported policy run by tract (a pure-Rust ONNX runtime), one step at a time at
//! batch 1, and the same as a controller of the one harness (`evaluate --planner onnx`).

use crate::contract::Contract;
use crate::export::read_contract;
use omninav_agent::controller::twist_of;
use omninav_env::harness::{Controller, EpisodeBrief, Percept};
use omninav_kinematics::{BodyTwist, SpeedLimits};
use prost::Message;
use std::path::Path;
use std::sync::Arc;
use thiserror::Error;
use tract_onnx::pb::ModelProto;
use tract_onnx::prelude::*;

#[derive(Debug, Error)]
pub enum RuntimeError {
    #[error("{path}: {message}")]
    Model { path: String, message: String },
}

/// One step's outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutput {
    /// The action mean (normalised units; the environment clips to [−1, 1]).
    pub actions: Vec<f32>,
    /// `clip(actions) · limits`: m/s, m/s, rad/s.
    pub twist: Vec<f32>,
    pub value: f32,
}

/// An exported policy loaded into tract, with its recurrent state.
pub struct OnnxPolicy {
    plan: Arc<TypedRunnableModel>,
    contract: Contract,
    /// One tensor per [`Contract::state`] entry, `[1, size]`.
    state: Vec<Vec<f32>>,
}

impl OnnxPolicy {
    pub fn load(path: &Path) -> Result<Self, RuntimeError> {
        let bytes = std::fs::read(path).map_err(|e| model_err(path, e))?;
        Self::from_bytes(&bytes).map_err(|e| model_err(path, e))
    }

    /// A model's bytes (as [`crate::Exported::to_bytes`] gives them).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let proto = ModelProto::decode(bytes).map_err(|e| e.to_string())?;
        let contract =
            read_contract(&proto).ok_or("no omninav contract in the model's metadata")?;
        let plan = plan(&proto, &contract).map_err(|e| format!("{e:#}"))?;
        let state = contract.state.iter().map(|s| vec![0.0; s.size]).collect();
        Ok(Self {
            plan,
            contract,
            state,
        })
    }

    pub fn contract(&self) -> &Contract {
        &self.contract
    }

    /// Zeroes the recurrent state: call at the start of every episode.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| s.fill(0.0));
    }

    /// One step on a raw observation; carries the state to the next step.
    pub fn step(&mut self, obs: &[f32]) -> StepOutput {
        assert_eq!(
            obs.len(),
            self.contract.obs_dim,
            "observation of {} values for a policy of {}",
            obs.len(),
            self.contract.obs_dim
        );
        let mut inputs: TVec<TValue> = tvec![row(obs).into()];
        inputs.extend(self.state.iter().map(|s| row(s).into()));
        let out = self
            .plan
            .run(inputs)
            .expect("an exported policy that loaded runs");
        let values = |i: usize| -> Vec<f32> {
            out[i]
                .to_plain_array_view::<f32>()
                .expect("f32 outputs")
                .iter()
                .copied()
                .collect()
        };
        // Outputs in the graph's order: actions, twist, log_std, value, then the state.
        for (k, s) in self.state.iter_mut().enumerate() {
            s.copy_from_slice(&values(4 + k));
        }
        StepOutput {
            actions: values(0),
            twist: values(1),
            value: values(3)[0],
        }
    }
}

fn row(v: &[f32]) -> Tensor {
    Tensor::from_shape(&[1, v.len()], v).expect("a row's shape matches its values")
}

/// The model with every input fixed at batch 1, optimised for tract.
fn plan(proto: &ModelProto, contract: &Contract) -> TractResult<Arc<TypedRunnableModel>> {
    let mut model = tract_onnx::onnx().model_for_proto_model(proto)?;
    let sizes = std::iter::once(contract.obs_dim).chain(contract.state.iter().map(|s| s.size));
    for (i, size) in sizes.enumerate() {
        model = model.with_input_fact(i, f32::fact([1, size]).into())?;
    }
    model.into_optimized()?.into_runnable()
}

fn model_err(path: &Path, e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Model {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// An exported policy as a harness controller: it answers with the clipped mean action
/// scaled to the episode's limits through [`twist_of`], as the checkpoint's own
/// controller does, so the two score the same episodes alike.
pub struct OnnxController {
    policy: OnnxPolicy,
    name: String,
    limits: SpeedLimits,
}

impl OnnxController {
    pub fn new(policy: OnnxPolicy, name: impl Into<String>) -> Self {
        Self {
            policy,
            name: name.into(),
            limits: SpeedLimits::default(),
        }
    }

    pub fn load(path: &Path) -> Result<Self, RuntimeError> {
        let policy = OnnxPolicy::load(path)?;
        let name = format!("{} (ONNX, tract)", policy.contract().label);
        Ok(Self::new(policy, name))
    }
}

impl Controller for OnnxController {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self, brief: &EpisodeBrief) -> Result<(), String> {
        let a = &self.policy.contract().action;
        if (a.linear_limit_mps, a.angular_limit_radps)
            != (brief.limits.linear, brief.limits.angular)
        {
            return Err(format!(
                "exported for limits {} m/s, {} rad/s; the episode's are {} m/s, {} rad/s",
                a.linear_limit_mps,
                a.angular_limit_radps,
                brief.limits.linear,
                brief.limits.angular
            ));
        }
        self.limits = brief.limits;
        self.policy.reset();
        Ok(())
    }

    fn act(&mut self, percept: &Percept) -> BodyTwist {
        twist_of(&self.policy.step(percept.observation).actions, self.limits)
    }
}
