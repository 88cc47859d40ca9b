//! Where every parameter lives in the flat vector: its name, shape and offset, for the
//! three networks. The engine takes its offsets from here and `crate::policy` copies burn's
//! tensors to and from the same places, both by [`Param`], so a parameter's name and its
//! place are written once.
//!
//! A recurrent layer's gates are fused: `W_ih` is `[D, G·H]`, gate `k`'s `[D, H]` weights
//! in columns `k·H..(k+1)·H`, and so `b_ih`, `W_hh` `[H, G·H]` and `b_hh`. Which gate is `k`
//! is the cell's gate enum's declaration order (`super::gru::GruGate`,
//! `super::lstm::LstmGate`).

/// The actor's or the critic's part of a network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tower {
    Actor,
    Critic,
}

/// A linear layer's weight `[in, out]` or bias `[out]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Weight,
    Bias,
}

/// A recurrent layer's projection of its input or of its previous output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    Input,
    Hidden,
}

/// One parameter tensor of an actor-critic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// Hidden layer `i` of an MLP tower.
    MlpLayer(Tower, usize, Part),
    /// The output layer of an MLP tower.
    MlpHead(Tower, Part),
    /// A recurrent layer's fused gate projection.
    Cell(Projection, Part),
    /// A linear head on a recurrent layer's output.
    Head(Tower, Part),
    /// The state-independent log σ, one per action dimension.
    LogStd,
}

impl Param {
    /// The name shown in test failures and diagnostics; `cell` names the recurrent layer
    /// (`"gru"`, `"lstm"`).
    fn name(self, cell: &str) -> String {
        let tower = |t: Tower| match t {
            Tower::Actor => "actor",
            Tower::Critic => "critic",
        };
        let part = |p: Part| match p {
            Part::Weight => "weight",
            Part::Bias => "bias",
        };
        match self {
            Param::MlpLayer(t, i, p) => format!("{}.{i}.{}", tower(t), part(p)),
            Param::MlpHead(t, p) => format!("{}.head.{}", tower(t), part(p)),
            Param::Cell(proj, p) => {
                let kind = match p {
                    Part::Weight => "w",
                    Part::Bias => "b",
                };
                let of = match proj {
                    Projection::Input => "ih",
                    Projection::Hidden => "hh",
                };
                format!("{cell}.{kind}_{of}")
            }
            Param::Head(t, p) => format!("{}_head.{}", tower(t), part(p)),
            Param::LogStd => "log_std".into(),
        }
    }
}

/// One named parameter tensor inside the flat vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub param: Param,
    pub name: String,
    pub offset: usize,
    pub shape: Vec<usize>,
}

impl Segment {
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.len()
    }
}

/// Where each parameter tensor lives in the flat vector. Parameters at and after
/// `critic_start` are trained with the critic's learning rate.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub segments: Vec<Segment>,
    pub critic_start: usize,
}

impl Layout {
    /// Separate actor and critic MLPs with hidden widths `hidden`: actor layers, actor
    /// head, log σ, then (critic group) critic layers and head.
    pub fn mlp(obs_dim: usize, act_dim: usize, hidden: &[usize]) -> Self {
        let mut b = Builder::new("");
        for (tower, out) in [(Tower::Actor, act_dim), (Tower::Critic, 1)] {
            if tower == Tower::Critic {
                b.critic_starts();
            }
            let mut d = obs_dim;
            for (i, &h) in hidden.iter().enumerate() {
                b.linear(|p| Param::MlpLayer(tower, i, p), d, h);
                d = h;
            }
            b.linear(|p| Param::MlpHead(tower, p), d, out);
            if tower == Tower::Actor {
                b.push(Param::LogStd, vec![act_dim]);
            }
        }
        b.done()
    }

    /// One recurrent layer `cell` of `gates` fused gates and width `hidden` feeding linear
    /// heads: `W_ih`, `b_ih`, `W_hh`, `b_hh`, actor head, log σ, then (critic group) the
    /// critic head.
    pub fn recurrent(
        cell: &str,
        gates: usize,
        obs_dim: usize,
        hidden: usize,
        act_dim: usize,
    ) -> Self {
        let mut b = Builder::new(cell);
        let width = gates * hidden;
        b.linear(|p| Param::Cell(Projection::Input, p), obs_dim, width);
        b.linear(|p| Param::Cell(Projection::Hidden, p), hidden, width);
        b.linear(|p| Param::Head(Tower::Actor, p), hidden, act_dim);
        b.push(Param::LogStd, vec![act_dim]);
        b.critic_starts();
        b.linear(|p| Param::Head(Tower::Critic, p), hidden, 1);
        b.done()
    }

    pub fn len(&self) -> usize {
        self.segments
            .last()
            .map(|s| s.offset + s.len())
            .unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The segment holding `param`; a parameter the network does not have is a bug in
    /// the caller, so it panics.
    pub fn of(&self, param: Param) -> &Segment {
        self.segments
            .iter()
            .find(|s| s.param == param)
            .unwrap_or_else(|| panic!("the layout has no {param:?}"))
    }

    pub fn offset(&self, param: Param) -> usize {
        self.of(param).offset
    }

    pub fn range(&self, param: Param) -> std::ops::Range<usize> {
        self.of(param).range()
    }
}

/// Appends segments one after another.
struct Builder<'a> {
    cell: &'a str,
    segments: Vec<Segment>,
    critic_start: usize,
}

impl<'a> Builder<'a> {
    fn new(cell: &'a str) -> Self {
        Self {
            cell,
            segments: Vec::new(),
            critic_start: 0,
        }
    }

    fn end(&self) -> usize {
        self.segments
            .last()
            .map(|s| s.offset + s.len())
            .unwrap_or(0)
    }

    fn push(&mut self, param: Param, shape: Vec<usize>) {
        let offset = self.end();
        self.segments.push(Segment {
            param,
            name: param.name(self.cell),
            offset,
            shape,
        });
    }

    /// A linear map `[d_in] → [d_out]`: weight `[d_in, d_out]` (burn's layout), then bias.
    fn linear(&mut self, param: impl Fn(Part) -> Param, d_in: usize, d_out: usize) {
        self.push(param(Part::Weight), vec![d_in, d_out]);
        self.push(param(Part::Bias), vec![d_out]);
    }

    fn critic_starts(&mut self) {
        self.critic_start = self.end();
    }

    fn done(self) -> Layout {
        Layout {
            segments: self.segments,
            critic_start: self.critic_start,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_tile_the_vector_and_keep_their_names() {
        let gru = Layout::recurrent("gru", 3, 5, 4, 2);
        let names: Vec<&str> = gru.segments.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "gru.w_ih",
                "gru.b_ih",
                "gru.w_hh",
                "gru.b_hh",
                "actor_head.weight",
                "actor_head.bias",
                "log_std",
                "critic_head.weight",
                "critic_head.bias"
            ]
        );
        assert_eq!(
            gru.of(Param::Cell(Projection::Hidden, Part::Weight)).shape,
            [4, 12]
        );
        assert_eq!(
            gru.critic_start,
            gru.offset(Param::Head(Tower::Critic, Part::Weight))
        );
        let mlp = Layout::mlp(5, 2, &[8, 8]);
        assert_eq!(mlp.segments[0].name, "actor.0.weight");
        let last = mlp.segments.last().unwrap();
        assert_eq!(
            (last.name.as_str(), &last.shape[..]),
            ("critic.head.bias", &[1][..])
        );
        assert_eq!(
            mlp.critic_start,
            mlp.offset(Param::MlpLayer(Tower::Critic, 0, Part::Weight))
        );
        for lay in [gru, mlp] {
            let mut end = 0;
            for s in &lay.segments {
                assert_eq!(s.offset, end, "{}", s.name);
                end += s.len();
            }
            assert_eq!(end, lay.len());
        }
    }
}
