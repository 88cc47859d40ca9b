//! Separate actor and critic MLPs on flat parameters: forward with the activations kept,
//! and the backward pass that turns output gradients into parameter gradients.

use super::layout::{Layout, Param, Part, Tower as Side};
use super::linalg::{
    add_bias, add_column_sums, matmul, matmul_nt, matmul_tn, relu_backward, relu_in_place,
    tanh_backward, tanh_in_place,
};

/// One MLP body + head, as offsets into the flat parameter vector.
#[derive(Clone, Debug)]
struct Tower {
    /// `(weight [d_in, d_out], bias [d_out], d_in, d_out)` of each hidden layer.
    layers: Vec<(usize, usize, usize, usize)>,
    head_w: usize,
    head_b: usize,
    head_out: usize,
}

/// The paper's PPO network: actor MLP → action means, critic MLP → value.
#[derive(Clone, Debug)]
pub struct MlpNet {
    obs_dim: usize,
    act_dim: usize,
    relu: bool,
    actor: Tower,
    critic: Tower,
    layout: Layout,
}

/// What the backward pass needs: every layer's output, actor then critic.
pub struct MlpCache {
    rows: usize,
    actor: Vec<Vec<f32>>,
    critic: Vec<Vec<f32>>,
}

impl Tower {
    /// The offsets of `side`'s layers (widths `hidden`) and head in `layout`.
    fn of(layout: &Layout, side: Side, hidden: &[usize], d_in: usize, out: usize) -> Self {
        let mut layers = Vec::new();
        let mut d = d_in;
        for (i, &h) in hidden.iter().enumerate() {
            let w = layout.offset(Param::MlpLayer(side, i, Part::Weight));
            let b = layout.offset(Param::MlpLayer(side, i, Part::Bias));
            layers.push((w, b, d, h));
            d = h;
        }
        Tower {
            layers,
            head_w: layout.offset(Param::MlpHead(side, Part::Weight)),
            head_b: layout.offset(Param::MlpHead(side, Part::Bias)),
            head_out: out,
        }
    }
}

impl MlpNet {
    /// On the parameters of [`Layout::mlp`].
    pub fn new(obs_dim: usize, act_dim: usize, hidden: &[usize], relu: bool) -> Self {
        let layout = Layout::mlp(obs_dim, act_dim, hidden);
        Self {
            obs_dim,
            act_dim,
            relu,
            actor: Tower::of(&layout, Side::Actor, hidden, obs_dim, act_dim),
            critic: Tower::of(&layout, Side::Critic, hidden, obs_dim, 1),
            layout,
        }
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    fn activate(&self, x: &mut [f32]) {
        if self.relu {
            relu_in_place(x)
        } else {
            tanh_in_place(x)
        }
    }

    fn tower_forward(
        &self,
        t: &Tower,
        p: &[f32],
        x: &[f32],
        rows: usize,
        out: &mut [f32],
    ) -> Vec<Vec<f32>> {
        let mut ys: Vec<Vec<f32>> = Vec::with_capacity(t.layers.len());
        for &(w, b, d_in, d_out) in &t.layers {
            let input = ys.last().map(|v| v.as_slice()).unwrap_or(x);
            let mut y = vec![0.0f32; rows * d_out];
            matmul(&mut y, input, &p[w..w + d_in * d_out], rows, d_in, d_out);
            add_bias(&mut y, &p[b..b + d_out]);
            self.activate(&mut y);
            ys.push(y);
        }
        let (last, d) = match (ys.last(), t.layers.last()) {
            (Some(y), Some(&(_, _, _, d))) => (y.as_slice(), d),
            _ => (x, self.obs_dim),
        };
        let o = t.head_out;
        matmul(out, last, &p[t.head_w..t.head_w + d * o], rows, d, o);
        add_bias(out, &p[t.head_b..t.head_b + o]);
        ys
    }

    /// Means `[rows, A]` and values `[rows]` of `x` `[rows, D]`.
    pub fn forward(
        &self,
        p: &[f32],
        x: &[f32],
        rows: usize,
        mean: &mut [f32],
        value: &mut [f32],
    ) -> MlpCache {
        let actor = self.tower_forward(&self.actor, p, x, rows, mean);
        let critic = self.tower_forward(&self.critic, p, x, rows, value);
        MlpCache {
            rows,
            actor,
            critic,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn tower_backward(
        &self,
        t: &Tower,
        p: &[f32],
        x: &[f32],
        ys: &[Vec<f32>],
        rows: usize,
        d_out: &[f32],
        grad: &mut [f32],
    ) {
        let o = t.head_out;
        let (last, d) = match (ys.last(), t.layers.last()) {
            (Some(y), Some(&(_, _, _, d))) => (y.as_slice(), d),
            _ => (x, self.obs_dim),
        };
        matmul_tn(
            &mut grad[t.head_w..t.head_w + d * o],
            last,
            d_out,
            d,
            rows,
            o,
        );
        add_column_sums(&mut grad[t.head_b..t.head_b + o], d_out, o);
        if t.layers.is_empty() {
            return;
        }
        // g: gradient w.r.t. the current layer's output.
        let mut g = vec![0.0f32; rows * d];
        matmul_nt(&mut g, d_out, &p[t.head_w..t.head_w + d * o], rows, o, d);
        for (l, &(w, b, d_in, d_o)) in t.layers.iter().enumerate().rev() {
            if self.relu {
                relu_backward(&mut g, &ys[l]);
            } else {
                tanh_backward(&mut g, &ys[l]);
            }
            let input = if l == 0 { x } else { ys[l - 1].as_slice() };
            matmul_tn(&mut grad[w..w + d_in * d_o], input, &g, d_in, rows, d_o);
            add_column_sums(&mut grad[b..b + d_o], &g, d_o);
            if l > 0 {
                let mut gi = vec![0.0f32; rows * d_in];
                matmul_nt(&mut gi, &g, &p[w..w + d_in * d_o], rows, d_o, d_in);
                g = gi;
            }
        }
    }

    /// Writes the gradients of every weight and bias (not log σ) into `grad`, given the
    /// gradients w.r.t. the means `[rows, A]` and values `[rows]`. Bias entries are
    /// accumulated into, weight entries overwritten.
    pub fn backward(
        &self,
        p: &[f32],
        x: &[f32],
        cache: &MlpCache,
        d_mean: &[f32],
        d_value: &[f32],
        grad: &mut [f32],
    ) {
        let rows = cache.rows;
        debug_assert_eq!(d_mean.len(), rows * self.act_dim);
        self.tower_backward(&self.actor, p, x, &cache.actor, rows, d_mean, grad);
        self.tower_backward(&self.critic, p, x, &cache.critic, rows, d_value, grad);
    }
}
