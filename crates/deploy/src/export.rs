//! A trained policy as an ONNX graph, written from the engine's own parameters.
//!
//! The route: burn 0.22 imports ONNX but exports none, so the graph is written here as
//! ONNX protobuf messages (tract's prost-generated `pb`, the same definitions tract
//! reads). The recurrent layer is ONNX's own `GRU` (`linear_before_reset = 1`: the reset
//! gate scales `U_n h + b_hn`, PyTorch's and burn's `reset_after` formula) or `LSTM`
//! operator, whose gate order differs from the engine's fused blocks (GRU: ONNX z, r, h;
//! engine r, z, n. LSTM: ONNX i, o, f, c; engine i, f, g, o); the blocks are reordered
//! here. One operator per layer is what PyTorch's exporter writes for `nn.GRU` and what
//! runtimes fuse; a hand-built cell from MatMul/Sigmoid/Tanh would compute the same.
//!
//! The graph, for a batch of `B` rows (`B` free):
//! `obs [B, D]` → (normaliser, if the run had one) → MLP towers or recurrent layer →
//! `actions [B, 3]` (the mean), `twist [B, 3]` (m/s, m/s, rad/s), `log_std [3]`,
//! `value [B]`, and for a recurrent policy `h_in [B, H]` → `h_out [B, H]` (and `c_in` →
//! `c_out` for an LSTM).
//!
//! The bytes are a function of the checkpoint alone (no timestamps, fixed order), so a
//! shipped `policy.onnx` can be checked against a fresh export byte for byte.

use crate::contract::{Action, CONTRACT_KEY, Contract, IR_VERSION, Lidar, OPSET, State, names};
use omninav_agent::checkpoint::{self, fnv1a};
use omninav_agent::host::layout::{Param, Part, Projection, Tower};
use omninav_agent::host::{HostNet, Layout};
use omninav_agent::{
    ActionPrior, Activation, AnyController, Backend, HostView, PolicyConfig, PolicyKind,
};
use omninav_env::{ACTION_DIM, ObservationLayout, OmniWheelConfig};
use prost::Message;
use std::f32::consts::PI;
use std::path::{Path, PathBuf};
use thiserror::Error;
use tract_onnx::pb::{
    AttributeProto, GraphProto, ModelProto, NodeProto, OperatorSetIdProto, StringStringEntryProto,
    TensorProto, TensorShapeProto, TypeProto, ValueInfoProto, attribute_proto::AttributeType,
    tensor_proto::DataType, tensor_shape_proto::Dimension, tensor_shape_proto::dimension,
    type_proto,
};

#[derive(Debug, Error)]
pub enum ExportError {
    #[error(transparent)]
    Checkpoint(#[from] omninav_agent::TrainError),
    #[error(transparent)]
    Env(#[from] omninav_env::EnvError),
    /// A config that does not load, or a scenario its generator cannot build.
    #[error("{0}")]
    Config(String),
    #[error("{path}: {message}")]
    Io { path: PathBuf, message: String },
    #[error("{0}")]
    Unsupported(String),
}

/// Where a policy's parts come from when it is exported.
pub struct Source<'a> {
    pub policy: &'a PolicyConfig,
    pub host: HostView<'a>,
    /// The environment it acts in (observation layout, limits, dt).
    pub env: &'a OmniWheelConfig,
    pub label: String,
    pub steps: u64,
    pub model_hash: String,
    pub config_hash: String,
}

/// An exported policy: the ONNX model and the contract written into it.
pub struct Exported {
    pub model: ModelProto,
    pub contract: Contract,
}

impl Exported {
    /// The model's bytes (protobuf), as written to `policy.onnx`.
    pub fn to_bytes(&self) -> Vec<u8> {
        self.model.encode_to_vec()
    }

    pub fn write(&self, path: &Path) -> Result<(), ExportError> {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| io_err(parent, e))?;
        }
        std::fs::write(path, self.to_bytes()).map_err(|e| io_err(path, e))
    }
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> ExportError {
    ExportError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The environment a checkpoint's policy acts in: its `env.ron`, written beside the
/// checkpoint by training and shipped with every policy.
pub fn checkpoint_env(dir: &Path) -> Result<OmniWheelConfig, ExportError> {
    let path = dir.join("env.ron");
    if !path.exists() {
        return Err(io_err(
            &path,
            "no env.ron beside the checkpoint: the exporter reads the observation layout, limits and dt from it",
        ));
    }
    // The resolved config, whole, as ron's own output (newtype variants wrapped): read
    // with plain `ron`, as the experiments read it.
    let text = std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
    ron::from_str(&text).map_err(|e| ExportError::Config(format!("{}: {e}", path.display())))
}

/// Exports the policy of the checkpoint folder `dir` (a training run's folder or a
/// shipped policy's: `state.json`, `model.bpk`, `env.ron`).
pub fn export_checkpoint(dir: &Path) -> Result<Exported, ExportError> {
    let dir = checkpoint::checkpoint_to_read(dir);
    let state = checkpoint::read_state(&dir)?;
    let env = checkpoint_env(&dir)?;
    let obs_dim = ObservationLayout::of(&env).dim();
    let ctl = AnyController::load(&dir, obs_dim, ACTION_DIM, Backend::default().device())?;
    let config_json = serde_json::to_vec(&state.config).expect("a config serialises");
    let env_bytes = std::fs::read(dir.join("env.ron")).map_err(|e| io_err(&dir, e))?;
    let config_hash = format!(
        "{:016x}",
        fnv1a(&[config_json.as_slice(), env_bytes.as_slice()].concat())
    );
    export(&Source {
        policy: &state.config.policy,
        host: ctl.host(),
        env: &env,
        label: state.config.policy.label(),
        steps: state.steps,
        model_hash: checkpoint::model_hash(&dir)?,
        config_hash,
    })
}

/// Exports a policy from its parts.
pub fn export(src: &Source) -> Result<Exported, ExportError> {
    if src.policy.frame_stack > 1 {
        return Err(ExportError::Unsupported(format!(
            "a policy on a stack of {} frames: export takes one observation a step",
            src.policy.frame_stack
        )));
    }
    let net = src.host.net;
    let obs_dim = net.obs_dim();
    let layout = ObservationLayout::of(src.env);
    if layout.dim() != obs_dim {
        return Err(ExportError::Unsupported(format!(
            "the network reads {obs_dim} values but the environment gives {}",
            layout.dim()
        )));
    }
    let mut g = Graph::default();
    let x = normalised_input(&mut g, &src.host);
    let lay = net.layout();
    let p = src.host.params;
    let (mean, value, state) = match net {
        HostNet::Mlp(_) => {
            let relu = src.policy.activation == Activation::Relu;
            let mean = mlp_tower(&mut g, lay, p, &x, Tower::Actor, relu);
            let value = mlp_tower(&mut g, lay, p, &x, Tower::Critic, relu);
            (mean, value, vec![])
        }
        HostNet::Recurrent(_) => recurrent(&mut g, lay, p, &x, src.policy.kind)?,
    };
    let mean = with_prior(&mut g, src.policy.prior, &mean);
    g.node("Identity", &[&mean], &[names::ACTIONS], vec![]);
    let value_axes = g.init_i64("value_axes", &[1], &[1]);
    g.node("Squeeze", &[&value, &value_axes], &[names::VALUE], vec![]);
    let log_std = g.init_f32("log_std_param", &[ACTION_DIM], &p[lay.range(Param::LogStd)]);
    g.node("Identity", &[&log_std], &[names::LOG_STD], vec![]);
    let limits = src.env.robot.limits;
    let lo = g.init_f32("action_low", &[], &[-1.0]);
    let hi = g.init_f32("action_high", &[], &[1.0]);
    let clipped = g.fresh("clipped");
    g.node("Clip", &[&mean, &lo, &hi], &[&clipped], vec![]);
    let scale = g.init_f32(
        "twist_scale",
        &[ACTION_DIM],
        &[limits.linear, limits.linear, limits.angular],
    );
    g.node("Mul", &[&clipped, &scale], &[names::TWIST], vec![]);

    let h = net.hidden();
    let mut inputs = vec![value_info(names::OBS, &[Dim::Batch, Dim::Fixed(obs_dim)])];
    let mut outputs = vec![
        value_info(names::ACTIONS, &[Dim::Batch, Dim::Fixed(ACTION_DIM)]),
        value_info(names::TWIST, &[Dim::Batch, Dim::Fixed(ACTION_DIM)]),
        value_info(names::LOG_STD, &[Dim::Fixed(ACTION_DIM)]),
        value_info(names::VALUE, &[Dim::Batch]),
    ];
    for s in &state {
        inputs.push(value_info(&s.input, &[Dim::Batch, Dim::Fixed(s.size)]));
        outputs.push(value_info(&s.output, &[Dim::Batch, Dim::Fixed(s.size)]));
    }
    debug_assert_eq!(state.iter().map(|s| s.size).sum::<usize>(), h);

    let scenario =
        (src.env.scenario.scenario(0)).map_err(|e| ExportError::Config(e.to_string()))?;
    let lidar = src.env.lidar;
    let contract = Contract {
        format: 1,
        kind: kind_name(src.policy.kind).into(),
        label: src.label.clone(),
        steps: src.steps,
        obs_dim,
        observation: Contract::observation_fields(src.env),
        goal: src.env.observation.goal,
        movers: src.env.observation.movers,
        prior: src.policy.prior,
        lidar: Lidar {
            beams: lidar.beams,
            sectors: lidar.sectors,
            range_m: lidar.range,
            first_sector_start_rad: -PI,
            sector_width_rad: 2.0 * PI / lidar.sectors as f32,
        },
        arena_diagonal_m: scenario.bounds.diagonal(),
        normaliser_in_graph: src.host.obs_norm.enabled,
        action: Action {
            names: ["v_x", "v_y", "omega"].map(String::from).to_vec(),
            linear_limit_mps: limits.linear,
            angular_limit_radps: limits.angular,
        },
        dt_s: src.env.episode.dt,
        reset: if state.is_empty() {
            "none: the policy has no state".into()
        } else {
            "feed zeros as every state input at the first step of each episode, then each step's outputs as the next step's inputs".into()
        },
        state,
        model_hash: src.model_hash.clone(),
        config_hash: src.config_hash.clone(),
        opset: OPSET,
        producer: producer(),
    };
    let graph = GraphProto {
        node: g.nodes,
        name: format!("omninav {}", contract.label),
        initializer: g.initializers,
        input: inputs,
        output: outputs,
        ..Default::default()
    };
    let model = ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "omninav".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        domain: "org.omninav".into(),
        model_version: 1,
        doc_string: format!(
            "{} trained {} steps in omninav; the contract (observation layout, units, limits, dt, state) is metadata_props[\"{CONTRACT_KEY}\"]",
            contract.label, contract.steps
        ),
        graph: Some(graph),
        metadata_props: vec![StringStringEntryProto {
            key: CONTRACT_KEY.into(),
            value: serde_json::to_string(&contract).expect("a contract serialises"),
        }],
        ..Default::default()
    };
    Ok(Exported { model, contract })
}

/// `mean` plus the policy's action prior ([`ActionPrior`]), which reads the raw
/// observation's goal bearing `b`: `[speed·cos(πb), speed·sin(πb), turn·b]`.
fn with_prior(g: &mut Graph, prior: ActionPrior, mean: &str) -> String {
    let ActionPrior::GoalFollow { speed, turn } = prior else {
        return mean.into();
    };
    let index = g.init_i64(
        "prior_bearing_index",
        &[1],
        &[ObservationLayout::GOAL_BEARING as i64],
    );
    let bearing = g.fresh("prior_bearing");
    g.node(
        "Gather",
        &[names::OBS, &index],
        &[&bearing],
        vec![attr_int("axis", 1)],
    );
    let pi = g.init_f32("prior_pi", &[], &[PI]);
    let phi = g.fresh("prior_phi");
    g.node("Mul", &[&bearing, &pi], &[&phi], vec![]);
    let (cos, sin) = (g.fresh("prior_cos"), g.fresh("prior_sin"));
    g.node("Cos", &[&phi], &[&cos], vec![]);
    g.node("Sin", &[&phi], &[&sin], vec![]);
    let parts = g.fresh("prior_parts");
    g.node(
        "Concat",
        &[&cos, &sin, &bearing],
        &[&parts],
        vec![attr_int("axis", 1)],
    );
    let gains = g.init_f32("prior_gains", &[ACTION_DIM], &[speed, speed, turn]);
    let action = g.fresh("prior_action");
    g.node("Mul", &[&parts, &gains], &[&action], vec![]);
    let sum = g.fresh("actions_with_prior");
    g.node("Add", &[mean, &action], &[&sum], vec![]);
    sum
}

fn producer() -> String {
    format!("omninav-deploy {}", env!("CARGO_PKG_VERSION"))
}

fn kind_name(kind: PolicyKind) -> &'static str {
    match kind {
        PolicyKind::Mlp => "mlp",
        PolicyKind::Gru => "gru",
        PolicyKind::Lstm => "lstm",
    }
}

/// The observation the network reads: `obs` itself, or `clip((obs − μ)/σ, ±c)` with the
/// run's frozen statistics (σ = √(var + 1e-8), as [`omninav_agent::normalize`]).
fn normalised_input(g: &mut Graph, host: &HostView) -> String {
    let norm = host.obs_norm;
    if !norm.enabled {
        return names::OBS.into();
    }
    let d = norm.stats.mean.len();
    let mean: Vec<f32> = norm.stats.mean.iter().map(|&m| m as f32).collect();
    let std: Vec<f32> = norm
        .stats
        .var
        .iter()
        .map(|&v| (v + 1e-8).sqrt() as f32)
        .collect();
    let mean = g.init_f32("obs_mean", &[d], &mean);
    let std = g.init_f32("obs_std", &[d], &std);
    let lo = g.init_f32("obs_clip_low", &[], &[-norm.clip]);
    let hi = g.init_f32("obs_clip_high", &[], &[norm.clip]);
    let centred = g.fresh("obs_centred");
    g.node("Sub", &[names::OBS, &mean], &[&centred], vec![]);
    let scaled = g.fresh("obs_scaled");
    g.node("Div", &[&centred, &std], &[&scaled], vec![]);
    let out = g.fresh("obs_normalised");
    g.node("Clip", &[&scaled, &lo, &hi], &[&out], vec![]);
    out
}

/// A linear layer `x W + b` (weights `[in, out]`, the engine's layout) as `Gemm`.
fn linear(
    g: &mut Graph,
    lay: &Layout,
    p: &[f32],
    x: &str,
    at: impl Fn(Part) -> Param,
    name: &str,
) -> String {
    let w = lay.of(at(Part::Weight));
    let b = lay.of(at(Part::Bias));
    let w = g.init_f32(&format!("{name}.weight"), &w.shape, &p[w.range()]);
    let b = g.init_f32(&format!("{name}.bias"), &b.shape, &p[b.range()]);
    let y = g.fresh(name);
    g.node("Gemm", &[x, &w, &b], &[&y], vec![]);
    y
}

/// One MLP tower: hidden layers with tanh (or ReLU), then the linear head.
fn mlp_tower(g: &mut Graph, lay: &Layout, p: &[f32], x: &str, tower: Tower, relu: bool) -> String {
    let side = match tower {
        Tower::Actor => "actor",
        Tower::Critic => "critic",
    };
    let layers = lay
        .segments
        .iter()
        .filter(|s| matches!(s.param, Param::MlpLayer(t, _, Part::Weight) if t == tower))
        .count();
    let mut h = x.to_string();
    for i in 0..layers {
        let z = linear(
            g,
            lay,
            p,
            &h,
            |part| Param::MlpLayer(tower, i, part),
            &format!("{side}.{i}"),
        );
        h = g.fresh(&format!("{side}.{i}.act"));
        g.node(if relu { "Relu" } else { "Tanh" }, &[&z], &[&h], vec![]);
    }
    linear(
        g,
        lay,
        p,
        &h,
        |part| Param::MlpHead(tower, part),
        &format!("{side}.head"),
    )
}

/// The engine's gate `k` of each of ONNX's gates, in ONNX's order.
fn onnx_gate_order(kind: PolicyKind) -> &'static [usize] {
    use omninav_agent::host::gru::GruGate;
    use omninav_agent::host::lstm::LstmGate;
    const GRU: [usize; 3] = [
        GruGate::Update as usize,
        GruGate::Reset as usize,
        GruGate::New as usize,
    ];
    const LSTM: [usize; 4] = [
        LstmGate::Input as usize,
        LstmGate::Output as usize,
        LstmGate::Forget as usize,
        LstmGate::Cell as usize,
    ];
    match kind {
        PolicyKind::Gru => &GRU,
        _ => &LSTM,
    }
}

/// An engine projection `[rows, G·H]` (gate `k` in columns `k·H..`) as ONNX's
/// `[1, G·H, rows]` in ONNX's gate order.
fn onnx_weights(w: &[f32], rows: usize, h: usize, order: &[usize]) -> Vec<f32> {
    let width = order.len() * h;
    let mut out = Vec::with_capacity(w.len());
    for &k in order {
        for j in 0..h {
            out.extend((0..rows).map(|r| w[r * width + k * h + j]));
        }
    }
    out
}

fn onnx_bias(b: &[f32], h: usize, order: &[usize]) -> Vec<f32> {
    order
        .iter()
        .flat_map(|&k| b[k * h..(k + 1) * h].iter().copied())
        .collect()
}

/// The recurrent layer and its heads: returns the mean, the value `[B, 1]` and the state.
fn recurrent(
    g: &mut Graph,
    lay: &Layout,
    p: &[f32],
    x: &str,
    kind: PolicyKind,
) -> Result<(String, String, Vec<State>), ExportError> {
    let order = onnx_gate_order(kind);
    let w_ih = lay.of(Param::Cell(Projection::Input, Part::Weight));
    let w_hh = lay.of(Param::Cell(Projection::Hidden, Part::Weight));
    let (d, h) = (w_ih.shape[0], w_hh.shape[0]);
    if w_ih.shape[1] != order.len() * h {
        return Err(ExportError::Unsupported(format!(
            "a {kind:?} layer of {} gates",
            w_ih.shape[1] / h
        )));
    }
    let gh = order.len() * h;
    let w = g.init_f32(
        "rnn.W",
        &[1, gh, d],
        &onnx_weights(&p[w_ih.range()], d, h, order),
    );
    let r = g.init_f32(
        "rnn.R",
        &[1, gh, h],
        &onnx_weights(&p[w_hh.range()], h, h, order),
    );
    let b_ih = &p[lay.range(Param::Cell(Projection::Input, Part::Bias))];
    let b_hh = &p[lay.range(Param::Cell(Projection::Hidden, Part::Bias))];
    let mut bias = onnx_bias(b_ih, h, order);
    bias.extend(onnx_bias(b_hh, h, order));
    let b = g.init_f32("rnn.B", &[1, 2 * gh], &bias);
    let axis0 = g.init_i64("axis0", &[1], &[0]);
    let seq = g.fresh("obs_seq");
    g.node("Unsqueeze", &[x, &axis0], &[&seq], vec![]);
    let h0 = g.fresh("h0");
    g.node("Unsqueeze", &[names::H_IN, &axis0], &[&h0], vec![]);
    let y_h = g.fresh("y_h");
    let hidden_size = attr_int("hidden_size", h as i64);
    let mut state = vec![State {
        input: names::H_IN.into(),
        output: names::H_OUT.into(),
        size: h,
    }];
    if kind == PolicyKind::Gru {
        g.node(
            "GRU",
            &[&seq, &w, &r, &b, "", &h0],
            &["", &y_h],
            vec![hidden_size, attr_int("linear_before_reset", 1)],
        );
    } else {
        let c0 = g.fresh("c0");
        g.node("Unsqueeze", &[names::C_IN, &axis0], &[&c0], vec![]);
        let y_c = g.fresh("y_c");
        g.node(
            "LSTM",
            &[&seq, &w, &r, &b, "", &h0, &c0],
            &["", &y_h, &y_c],
            vec![hidden_size],
        );
        g.node("Squeeze", &[&y_c, &axis0], &[names::C_OUT], vec![]);
        state.push(State {
            input: names::C_IN.into(),
            output: names::C_OUT.into(),
            size: h,
        });
    }
    g.node("Squeeze", &[&y_h, &axis0], &[names::H_OUT], vec![]);
    let mean = linear(
        g,
        lay,
        p,
        names::H_OUT,
        |part| Param::Head(Tower::Actor, part),
        "actor_head",
    );
    let value = linear(
        g,
        lay,
        p,
        names::H_OUT,
        |part| Param::Head(Tower::Critic, part),
        "critic_head",
    );
    Ok((mean, value, state))
}

/// Nodes and initialisers, with fresh value names.
#[derive(Default)]
struct Graph {
    nodes: Vec<NodeProto>,
    initializers: Vec<TensorProto>,
    count: usize,
}

impl Graph {
    fn fresh(&mut self, stem: &str) -> String {
        self.count += 1;
        format!("{stem}_{}", self.count)
    }

    fn node(
        &mut self,
        op: &str,
        inputs: &[&str],
        outputs: &[&str],
        attribute: Vec<AttributeProto>,
    ) {
        let name = format!("{op}_{}", self.nodes.len());
        self.nodes.push(NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: outputs.iter().map(|s| s.to_string()).collect(),
            name,
            op_type: op.into(),
            attribute,
            ..Default::default()
        });
    }

    fn init_f32(&mut self, name: &str, dims: &[usize], data: &[f32]) -> String {
        debug_assert_eq!(dims.iter().product::<usize>(), data.len(), "{name}");
        let raw = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.init(name, dims, DataType::Float, raw)
    }

    fn init_i64(&mut self, name: &str, dims: &[usize], data: &[i64]) -> String {
        let raw = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.init(name, dims, DataType::Int64, raw)
    }

    /// An initialiser from its little-endian bytes (`raw_data`).
    fn init(&mut self, name: &str, dims: &[usize], ty: DataType, raw: Vec<u8>) -> String {
        self.initializers.push(TensorProto {
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: ty as i32,
            name: name.into(),
            raw_data: raw,
            ..Default::default()
        });
        name.into()
    }
}

fn attr_int(name: &str, i: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: AttributeType::Int as i32,
        i,
        ..Default::default()
    }
}

enum Dim {
    Batch,
    Fixed(usize),
}

fn value_info(name: &str, dims: &[Dim]) -> ValueInfoProto {
    let dim = dims
        .iter()
        .map(|d| Dimension {
            value: Some(match d {
                Dim::Batch => dimension::Value::DimParam("batch".into()),
                Dim::Fixed(n) => dimension::Value::DimValue(*n as i64),
            }),
            ..Default::default()
        })
        .collect();
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            value: Some(type_proto::Value::TensorType(type_proto::Tensor {
                elem_type: DataType::Float as i32,
                shape: Some(TensorShapeProto { dim }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// The contract written into an ONNX model's bytes, if it has one.
pub fn read_contract(model: &ModelProto) -> Option<Contract> {
    model
        .metadata_props
        .iter()
        .find(|e| e.key == CONTRACT_KEY)
        .and_then(|e| serde_json::from_str(&e.value).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gates_are_reordered_into_onnx_order() {
        // Two gates' worth of columns, h = 2, rows = 2; gate k's column j holds 10k + j,
        // plus 100 on the second row.
        let (h, rows) = (2, 3);
        let order = [2usize, 0, 1];
        let width = order.len() * h;
        let w: Vec<f32> = (0..rows * width)
            .map(|i| {
                let (r, c) = (i / width, i % width);
                (100 * r + 10 * (c / h) + c % h) as f32
            })
            .collect();
        let onnx = onnx_weights(&w, rows, h, &order);
        // ONNX row (g, j) is engine gate order[g]'s column j over the input rows.
        for (g, &k) in order.iter().enumerate() {
            for j in 0..h {
                for r in 0..rows {
                    assert_eq!(onnx[(g * h + j) * rows + r], (100 * r + 10 * k + j) as f32);
                }
            }
        }
        let b: Vec<f32> = (0..width).map(|i| i as f32).collect();
        assert_eq!(onnx_bias(&b, h, &order), [4.0, 5.0, 0.0, 1.0, 2.0, 3.0]);
    }
}
