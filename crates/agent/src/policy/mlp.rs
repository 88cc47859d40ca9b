//! Separate actor and critic MLPs: the paper's PPO.

use super::{ActorCritic, orthogonal, read_linear, read_log_std, write_linear, write_log_std};
use crate::config::{Activation, PolicyConfig};
use crate::host::layout::{self, Tower};
use crate::host::{HostNet, mlp::MlpNet};
use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor};
use rand::Rng;

/// Separate actor and critic MLPs (the paper's PPO baseline: 3 × 512).
#[derive(Module, Debug)]
pub struct MlpActorCritic {
    actor_body: Vec<Linear>,
    actor_head: Linear,
    critic: MlpCritic,
    log_std: Param<Tensor<1>>,
    relu: bool,
}

#[derive(Module, Debug)]
pub struct MlpCritic {
    body: Vec<Linear>,
    head: Linear,
}

fn stack(
    sizes: &[usize],
    d_in: usize,
    gain: f64,
    rng: &mut impl Rng,
    device: &Device,
) -> Vec<Linear> {
    let mut layers = Vec::with_capacity(sizes.len());
    let mut d = d_in;
    for &h in sizes {
        layers.push(orthogonal(d, h, gain, rng, device));
        d = h;
    }
    layers
}

impl MlpActorCritic {
    /// A fresh network; all initial weights come from `rng`.
    pub fn new(
        cfg: &PolicyConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Self {
        let last = *cfg.mlp_hidden.last().unwrap_or(&obs_dim);
        Self {
            actor_body: stack(&cfg.mlp_hidden, obs_dim, cfg.body_gain, rng, device),
            actor_head: orthogonal(last, act_dim, cfg.policy_head_gain, rng, device),
            critic: MlpCritic {
                body: stack(&cfg.mlp_hidden, obs_dim, cfg.body_gain, rng, device),
                head: orthogonal(last, 1, cfg.value_head_gain, rng, device),
            },
            log_std: Param::from_tensor(Tensor::full([act_dim], cfg.initial_log_std, device)),
            relu: cfg.activation == Activation::Relu,
        }
    }

    fn body<const D: usize>(&self, layers: &[Linear], mut x: Tensor<D>) -> Tensor<D> {
        for l in layers {
            x = l.forward(x);
            x = if self.relu { relu(x) } else { tanh(x) };
        }
        x
    }
}

impl ActorCritic for MlpActorCritic {
    fn hidden_size(&self) -> Option<usize> {
        None
    }

    fn step(
        &self,
        obs: Tensor<2>,
        _h: Option<Tensor<2>>,
    ) -> (Tensor<2>, Tensor<1>, Option<Tensor<2>>) {
        let mean = self
            .actor_head
            .forward(self.body(&self.actor_body, obs.clone()));
        let value = self.critic.head.forward(self.body(&self.critic.body, obs));
        (mean, value.squeeze_dim(1), None)
    }

    fn sequence(
        &self,
        obs: Tensor<3>,
        _starts: Tensor<2>,
        _h0: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let mean = self
            .actor_head
            .forward(self.body(&self.actor_body, obs.clone()));
        let value = self.critic.head.forward(self.body(&self.critic.body, obs));
        (mean, value.squeeze_dim(2))
    }

    fn log_std(&self) -> Tensor<1> {
        self.log_std.val()
    }

    fn host_net(&self) -> HostNet {
        let [obs_dim, _] = self
            .actor_body
            .first()
            .unwrap_or(&self.actor_head)
            .weight
            .dims();
        let act_dim = self.actor_head.weight.dims()[1];
        let hidden: Vec<usize> = self.actor_body.iter().map(|l| l.weight.dims()[1]).collect();
        HostNet::Mlp(MlpNet::new(obs_dim, act_dim, &hidden, self.relu))
    }

    fn host_params(&self) -> Vec<f32> {
        let net = self.host_net();
        let lay = net.layout();
        let mut p = vec![0.0f32; lay.len()];
        for (side, body, head) in [
            (Tower::Actor, &self.actor_body, &self.actor_head),
            (Tower::Critic, &self.critic.body, &self.critic.head),
        ] {
            for (i, l) in body.iter().enumerate() {
                read_linear(
                    l,
                    lay,
                    |part| layout::Param::MlpLayer(side, i, part),
                    &mut p,
                );
            }
            read_linear(head, lay, |part| layout::Param::MlpHead(side, part), &mut p);
        }
        read_log_std(&self.log_std, lay, &mut p);
        p
    }

    fn with_host_params(mut self, p: &[f32]) -> Self {
        let net = self.host_net();
        let lay = net.layout();
        let tower = |side: Tower, body: Vec<Linear>, head: Linear| {
            let body = body
                .into_iter()
                .enumerate()
                .map(|(i, l)| {
                    write_linear(l, lay, |part| layout::Param::MlpLayer(side, i, part), p)
                })
                .collect();
            let head = write_linear(head, lay, |part| layout::Param::MlpHead(side, part), p);
            (body, head)
        };
        (self.actor_body, self.actor_head) = tower(Tower::Actor, self.actor_body, self.actor_head);
        (self.critic.body, self.critic.head) =
            tower(Tower::Critic, self.critic.body, self.critic.head);
        self.log_std = write_log_std(self.log_std, lay, p);
        self
    }
}
