//! Between burn's training network and the plain tensors of a weights file (feature `train`):
//! copy parameters out for saving, load them back for resuming, and the burn inference paths the
//! equivalence tests hold [`crate::inference::FastNet`] against.
use crate::batch::{pair_tensor, PatchBatch};
use crate::config::NetConfig;
use crate::network::Net;
use crate::preprocess::Prepared;
use crate::weights::{NamedTensor, Tensors};
use crate::{ModelError, Result};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Int, Tensor, TensorData};

/// Patches per encoder call and pairs per head call on the burn path.
const ENCODE_CHUNK: usize = 256;
const PAIR_CHUNK: usize = 16384;

/// Dotted path of the parameter being visited.
#[derive(Default)]
struct Path(Vec<String>);

impl Path {
    fn enter(&mut self, name: &str) {
        self.0.push(name.to_string());
    }
    fn exit(&mut self) {
        self.0.pop();
    }
    fn name(&self) -> String {
        self.0.join(".")
    }
}

struct Collect {
    path: Path,
    out: Tensors,
}

impl ModuleVisitor for Collect {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.exit();
    }
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let shape = t.dims().to_vec();
        let values = t.into_data().try_to_vec::<f32>().expect("f32 parameter");
        self.out
            .insert(self.path.name(), NamedTensor { shape, values });
    }
}

/// Every parameter of `net` by its dotted path (the weights file's tensor names).
pub fn tensors_of(net: &Net) -> Tensors {
    let mut c = Collect {
        path: Path::default(),
        out: Tensors::new(),
    };
    net.visit(&mut c);
    c.out
}

struct Assign<'a> {
    path: Path,
    tensors: &'a Tensors,
    device: Device,
    missing: Vec<String>,
}

impl ModuleMapper for Assign<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.enter(name);
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.exit();
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let name = self.path.name();
        match self.tensors.get(&name) {
            Some(t) if t.shape == param.val().dims().to_vec() => {
                let data = TensorData::new(t.values.clone(), t.shape.clone());
                let device = self.device.clone();
                // The new leaf keeps the parameter's gradient setting (autodiff when training).
                param.map(|old| {
                    let grad = old.is_require_grad();
                    Tensor::from_data(data, &device).set_require_grad(grad)
                })
            }
            _ => {
                self.missing.push(name);
                param
            }
        }
    }
}

/// A burn network of architecture `cfg` on `device` holding `tensors` (for resuming training).
pub fn net_from_tensors(cfg: &NetConfig, tensors: &Tensors, device: &Device) -> Result<Net> {
    let mut assign = Assign {
        path: Path::default(),
        tensors,
        device: device.clone(),
        missing: Vec::new(),
    };
    let net = Net::new(cfg, device).map(&mut assign);
    if assign.missing.is_empty() {
        Ok(net)
    } else {
        Err(ModelError::Config(format!(
            "the checkpoint lacks or misshapes tensors {:?}",
            assign.missing
        )))
    }
}

/// Grasp probability from thesis-convention logits (sigmoid = P(not graspable)).
fn grasp_probability(logits: Tensor<1>) -> Vec<f32> {
    sigmoid(logits.neg())
        .into_data()
        .try_to_vec::<f32>()
        .expect("f32 logits")
}

/// The network run by burn, for the equivalence tests and the benchmark's record.
pub struct BurnReference<'a> {
    pub net: &'a Net,
    pub cfg: &'a NetConfig,
    pub device: Device,
}

impl BurnReference<'_> {
    /// φ for every prepared patch: `[n, F]`.
    pub fn encode(&self, prepared: &[Prepared]) -> Tensor<2> {
        let parts: Vec<Tensor<2>> = prepared
            .chunks(ENCODE_CHUNK)
            .map(|c| {
                let refs: Vec<&Prepared> = c.iter().collect();
                self.net
                    .encode(&PatchBatch::new(&refs, self.cfg, &self.device), self.cfg)
            })
            .collect();
        Tensor::cat(parts, 0)
    }

    /// Encode once, then the split head over all pairs: grasp probabilities.
    pub fn score_prepared(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        if pairs.is_empty() {
            return Vec::new();
        }
        let terms = self.net.head_terms(self.encode(prepared), self.cfg);
        let mut out = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(PAIR_CHUNK) {
            let idx = |sel: fn(&(usize, usize)) -> usize| {
                let v: Vec<i64> = chunk.iter().map(|p| sel(p) as i64).collect();
                Tensor::<1, Int>::from_data(TensorData::new(v, [chunk.len()]), &self.device)
            };
            let g: Vec<(&Prepared, &Prepared)> = chunk
                .iter()
                .map(|&(i, j)| (&prepared[i], &prepared[j]))
                .collect();
            let logits = self.net.head_from_terms(
                &terms,
                idx(|p| p.0),
                idx(|p| p.1),
                pair_tensor(&g, &self.device),
                self.cfg,
            );
            out.extend(grasp_probability(logits));
        }
        out
    }

    /// Both patches of every pair re-encoded, full head (the thesis-faithful path).
    pub fn score_per_pair(&self, prepared: &[Prepared], pairs: &[(usize, usize)]) -> Vec<f32> {
        let mut out = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(ENCODE_CHUNK / 2) {
            let refs: Vec<&Prepared> = chunk
                .iter()
                .map(|p| &prepared[p.0])
                .chain(chunk.iter().map(|p| &prepared[p.1]))
                .collect();
            let f = self
                .net
                .encode(&PatchBatch::new(&refs, self.cfg, &self.device), self.cfg);
            let n = chunk.len();
            let g: Vec<(&Prepared, &Prepared)> = chunk
                .iter()
                .map(|&(i, j)| (&prepared[i], &prepared[j]))
                .collect();
            let logits = self.net.head(
                f.clone().narrow(0, 0, n),
                f.narrow(0, n, n),
                pair_tensor(&g, &self.device),
            );
            out.extend(grasp_probability(logits));
        }
        out
    }
}
