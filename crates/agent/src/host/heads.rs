//! The linear actor and critic heads on a recurrent layer's output: the part of a
//! recurrent net that does not depend on its cell.

use super::layout::{Layout, Param, Part, Tower};
use super::linalg::{add_bias, add_column_sums, matmul, matmul_nt, matmul_nt_add, matmul_tn};

#[derive(Clone, Debug)]
pub struct Heads {
    hidden: usize,
    act_dim: usize,
    actor_w: usize,
    actor_b: usize,
    critic_w: usize,
    critic_b: usize,
}

impl Heads {
    /// The heads of `layout`, on hidden states of width `hidden`.
    pub fn new(layout: &Layout, hidden: usize, act_dim: usize) -> Self {
        let at = |t, p| layout.offset(Param::Head(t, p));
        Self {
            hidden,
            act_dim,
            actor_w: at(Tower::Actor, Part::Weight),
            actor_b: at(Tower::Actor, Part::Bias),
            critic_w: at(Tower::Critic, Part::Weight),
            critic_b: at(Tower::Critic, Part::Bias),
        }
    }

    /// Means `[rows, A]` and values `[rows]` from hidden states `[rows, H]`.
    pub fn forward(&self, p: &[f32], hs: &[f32], rows: usize, mean: &mut [f32], value: &mut [f32]) {
        let (h, a) = (self.hidden, self.act_dim);
        let aw = &p[self.actor_w..self.actor_w + h * a];
        matmul(mean, hs, aw, rows, h, a);
        add_bias(mean, &p[self.actor_b..self.actor_b + a]);
        let cw = &p[self.critic_w..self.critic_w + h];
        matmul(value, hs, cw, rows, h, 1);
        add_bias(value, &p[self.critic_b..self.critic_b + 1]);
    }

    /// Given the gradients w.r.t. the means and values, writes the heads' weight
    /// gradients into `grad` (biases accumulated into) and returns the gradient w.r.t. the
    /// hidden states `[rows, H]`.
    pub fn backward(
        &self,
        p: &[f32],
        hs: &[f32],
        d_mean: &[f32],
        d_value: &[f32],
        rows: usize,
        grad: &mut [f32],
    ) -> Vec<f32> {
        let (h, a) = (self.hidden, self.act_dim);
        let aw = self.actor_w..self.actor_w + h * a;
        let cw = self.critic_w..self.critic_w + h;
        matmul_tn(&mut grad[aw.clone()], hs, d_mean, h, rows, a);
        add_column_sums(&mut grad[self.actor_b..self.actor_b + a], d_mean, a);
        matmul_tn(&mut grad[cw.clone()], hs, d_value, h, rows, 1);
        add_column_sums(&mut grad[self.critic_b..self.critic_b + 1], d_value, 1);
        let mut d_out = vec![0.0f32; rows * h];
        matmul_nt(&mut d_out, d_mean, &p[aw], rows, a, h);
        matmul_nt_add(&mut d_out, d_value, &p[cw], rows, 1, h);
        d_out
    }
}
