//! The linear actor and critic heads on a recurrent layer's output, and log σ: the part
//! the GRU and LSTM nets share.

use super::linalg::{add_bias, add_column_sums, matmul};
use super::{Layout, Segment};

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
    /// Appends the actor head, log σ, then the critic head to the layout `s`; returns the
    /// heads and where the critic group starts.
    pub fn push(s: &mut Vec<Segment>, hidden: usize, act_dim: usize) -> (Self, usize) {
        let actor_w = Layout::push(s, "actor_head.weight".into(), vec![hidden, act_dim]);
        let actor_b = Layout::push(s, "actor_head.bias".into(), vec![act_dim]);
        Layout::push(s, "log_std".into(), vec![act_dim]);
        let critic_start = Layout::end(s);
        let critic_w = Layout::push(s, "critic_head.weight".into(), vec![hidden, 1]);
        let critic_b = Layout::push(s, "critic_head.bias".into(), vec![1]);
        let heads = Self {
            hidden,
            act_dim,
            actor_w,
            actor_b,
            critic_w,
            critic_b,
        };
        (heads, critic_start)
    }

    /// Means `[rows, A]` and values `[rows]` from hidden states `[rows, H]`.
    pub fn forward(&self, p: &[f32], hs: &[f32], rows: usize, mean: &mut [f32], value: &mut [f32]) {
        let (h, a) = (self.hidden, self.act_dim);
        let aw = &p[self.actor_w..self.actor_w + h * a];
        matmul(mean, hs, aw, rows, h, a, false, false, false);
        add_bias(mean, &p[self.actor_b..self.actor_b + a]);
        let cw = &p[self.critic_w..self.critic_w + h];
        matmul(value, hs, cw, rows, h, 1, false, false, false);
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
        matmul(
            &mut grad[aw.clone()],
            hs,
            d_mean,
            h,
            rows,
            a,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.actor_b..self.actor_b + a], d_mean, a);
        matmul(
            &mut grad[cw.clone()],
            hs,
            d_value,
            h,
            rows,
            1,
            true,
            false,
            false,
        );
        add_column_sums(&mut grad[self.critic_b..self.critic_b + 1], d_value, 1);
        let mut d_out = vec![0.0f32; rows * h];
        matmul(&mut d_out, d_mean, &p[aw], rows, a, h, false, true, false);
        matmul(&mut d_out, d_value, &p[cw], rows, 1, h, false, true, true);
        d_out
    }
}
