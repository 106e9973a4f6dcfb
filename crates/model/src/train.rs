//! Training on pairs generated on the fly (METHOD.md §3): BCE with the thesis label convention
//! (graspable = 0), Adam, global-norm gradient clipping, StepLR, validation every epoch, atomic
//! checkpoints, metrics as CSV and JSON.
//!
//! Resuming restores the weights, the epoch, the data position and the learning rate; Adam's
//! moment estimates are not saved (burn 0.22 has no optimizer record) and restart from zero.
use crate::batch::{pair_tensor, PatchBatch};
use crate::burn_bridge::{net_from_tensors, tensors_of};
use crate::grouping::prepare;
use crate::network::Net;
use crate::preprocess::Prepared;
use crate::run::{EpochMetrics, RunFiles, TrainConfig, TrainState};
use crate::scorer::LearnedScorer;
use crate::weights::{self, WeightsHeader};
use crate::{ModelError, Result};
use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::loss::BinaryCrossEntropyLossConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rcvgrasp_core::synth::{Generator, Preset};
use serde::Serialize;
use std::fs;
use std::io::Write;
use std::path::Path;
use std::sync::mpsc::sync_channel;
use std::time::Instant;

/// Sum of squared gradients, then scaling: one global norm over all parameters.
struct SquaredNorm<'a> {
    grads: &'a GradientsParams,
    parts: Vec<Tensor<1>>,
}
impl ModuleVisitor for SquaredNorm<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(p.id) {
            self.parts.push(g.square().sum());
        }
    }
}
struct ScaleGrads<'a> {
    grads: &'a mut GradientsParams,
    factor: f32,
}
impl ModuleVisitor for ScaleGrads<'_> {
    fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(p.id) {
            self.grads.register::<D>(p.id, g.mul_scalar(self.factor));
        }
    }
}

/// Scales all gradients together so their global L2 norm is at most `max_norm`; returns the norm.
pub fn clip_global_norm(net: &Net, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    let mut v = SquaredNorm {
        grads,
        parts: Vec::new(),
    };
    net.visit(&mut v);
    if v.parts.is_empty() {
        return 0.0;
    }
    let norm = Tensor::cat(v.parts, 0).sum().into_scalar::<f32>().sqrt();
    if norm > max_norm {
        net.visit(&mut ScaleGrads {
            grads,
            factor: max_norm / (norm + 1e-6),
        });
    }
    norm
}

/// A training batch: `2·n` prepared patches (all `a`s, then all `b`s) and thesis labels.
struct Batch {
    patches: Vec<Prepared>,
    labels: Vec<i64>,
}

fn make_batch(gen: &Generator, cfg: &TrainConfig, first: u64) -> Batch {
    let items: Vec<(Prepared, Prepared, i64)> = (first..first + cfg.batch as u64)
        .into_par_iter()
        .map(|i| {
            let s = gen.sample(i);
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5A5A_5A5A);
            rng.set_stream(i);
            let (a, b) = (
                prepare(&s.pair.a, &cfg.synth.spec, &cfg.net),
                prepare(&s.pair.b, &cfg.synth.spec, &cfg.net),
            );
            // Random order: the head must not learn that contact 1 comes first.
            let (a, b) = if rng.gen::<bool>() { (b, a) } else { (a, b) };
            (a, b, (!s.truth.graspable) as i64)
        })
        .collect();
    let mut patches = Vec::with_capacity(2 * items.len());
    let mut labels = Vec::with_capacity(items.len());
    let mut bs = Vec::with_capacity(items.len());
    for (a, b, y) in items {
        patches.push(a);
        bs.push(b);
        labels.push(y);
    }
    patches.extend(bs);
    Batch { patches, labels }
}

/// Loss and accuracy of a non-autodiff network on prepared validation pairs.
fn validation(scorer: &LearnedScorer, prepared: &[Prepared], graspable: &[bool]) -> (f64, f64) {
    let pairs: Vec<(usize, usize)> = (0..graspable.len()).map(|i| (2 * i, 2 * i + 1)).collect();
    let (p, _) = scorer.score_prepared(prepared, &pairs);
    let mut loss = 0.0;
    let mut correct = 0;
    for (&q, &g) in p.iter().zip(graspable) {
        let q = (q as f64).clamp(1e-7, 1.0 - 1e-7);
        loss -= if g { q.ln() } else { (1.0 - q).ln() };
        correct += ((q > 0.5) == g) as usize;
    }
    (loss / p.len() as f64, correct as f64 / p.len() as f64)
}

fn write_json(path: &Path, v: &impl Serialize) -> Result<()> {
    let bytes = serde_json::to_vec_pretty(v).expect("serialises");
    Ok(rcvgrasp_core::io_util::write_atomic(path, &bytes)?)
}

/// What training reports while it runs (the caller draws progress; the library prints nothing).
#[derive(Clone, Debug)]
pub enum TrainEvent {
    /// An epoch of `steps` batches begins (`epoch` counts from 1).
    EpochStart {
        epoch: usize,
        epochs: usize,
        steps: usize,
    },
    /// `done` batches of the epoch are finished; running loss and accuracy.
    Step {
        done: usize,
        loss: f64,
        accuracy: f64,
    },
    /// The epoch is validated and checkpointed.
    EpochEnd(EpochMetrics),
}

/// Trains into `dir`; with `resume`, continues from `dir/checkpoint.safetensors` and
/// `dir/state.json`. Returns the metrics of every epoch run by this call. The same `cfg` gives
/// the same run: data, batch order and initial weights all follow `cfg.seed`.
pub fn train(
    cfg: &TrainConfig,
    dir: &Path,
    resume: bool,
    summary: serde_json::Value,
    progress: &mut dyn FnMut(TrainEvent),
) -> Result<Vec<EpochMetrics>> {
    cfg.validate()?;
    let files = RunFiles {
        dir: dir.to_path_buf(),
    };
    fs::create_dir_all(dir)
        .map_err(|e| ModelError::Train(format!("{}: cannot create: {e}", dir.display())))?;
    let device = Device::flex().autodiff();
    let (mut net, mut state, mut history) = if resume {
        let text = fs::read_to_string(files.state()).map_err(|e| {
            ModelError::Train(format!("{}: cannot resume: {e}", files.state().display()))
        })?;
        let state: TrainState = serde_json::from_str(&text).map_err(|e| {
            ModelError::Train(format!("{}: corrupt state: {e}", files.state().display()))
        })?;
        let (header, tensors) = weights::load(&files.checkpoint())?;
        if header.net != cfg.net || header.spec != cfg.synth.spec {
            return Err(ModelError::Train(format!(
                "{}: the checkpoint's architecture or patch spec differs from this run's",
                files.checkpoint().display()
            )));
        }
        let net = net_from_tensors(&cfg.net, &tensors, &device)?;
        let history: Vec<EpochMetrics> = fs::read_to_string(files.json())
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        (net, state, history)
    } else {
        // burn draws the initial weights from its backend's global generator, seeded from
        // entropy unless told: seeded here, a run is the same for the same seed (as long as no
        // other thread of the process draws burn random numbers while the network is built).
        device.seed(cfg.seed);
        (
            Net::new(&cfg.net, &device),
            TrainState::default(),
            Vec::new(),
        )
    };
    write_json(&files.config(), cfg)?;
    if !resume {
        fs::write(files.csv(), "epoch,pairs_seen,elapsed_s,lr,train_loss,train_accuracy,val_loss,val_accuracy,pairs_per_s\n")
            .map_err(|e| ModelError::Train(format!("{}: {e}", files.csv().display())))?;
    }

    let gen = Generator::new(cfg.synth.clone(), cfg.seed)?;
    // Validation uses the labels the run trains on (a mechanics run is not judged by thesis labels).
    let val_preset = Preset::validation(&cfg.synth);
    let val_gen = Generator::new(val_preset.config(), val_preset.seed())?;
    let val = val_gen.samples(0, cfg.val_pairs);
    let val_prep: Vec<Prepared> = val
        .par_iter()
        .flat_map_iter(|s| [&s.pair.a, &s.pair.b])
        .map(|p| prepare(p, &cfg.synth.spec, &cfg.net))
        .collect();
    let val_truth: Vec<bool> = val.iter().map(|s| s.truth.graspable).collect();

    let mut optim = AdamConfig::new().with_epsilon(1e-8).init();
    let loss_fn = BinaryCrossEntropyLossConfig::new()
        .with_logits(true)
        .init(&device);
    let header = |state: &TrainState| {
        WeightsHeader::new(
            cfg.net.clone(),
            cfg.synth.spec,
            cfg.synth.constraints,
            serde_json::json!({ "summary": summary, "state": state, "seed": cfg.seed, "synth": cfg.synth }),
        )
    };
    let started = Instant::now();
    let elapsed0 = state.elapsed_s;
    let steps = cfg.epoch_pairs / cfg.batch;
    let mut new_metrics = Vec::new();

    for epoch in state.epoch..cfg.epochs {
        if let Some(m) = cfg.max_minutes {
            if started.elapsed().as_secs_f64() / 60.0 >= m {
                break;
            }
        }
        let lr = cfg.lr_at(epoch);
        progress(TrainEvent::EpochStart {
            epoch: epoch + 1,
            epochs: cfg.epochs,
            steps,
        });
        let first = epoch as u64 * (steps * cfg.batch) as u64;
        let (tx, rx) = sync_channel::<Batch>(2);
        let producer = {
            let (gen, cfg) = (gen.clone(), cfg.clone());
            std::thread::spawn(move || {
                for s in 0..steps {
                    if tx
                        .send(make_batch(&gen, &cfg, first + (s * cfg.batch) as u64))
                        .is_err()
                    {
                        break;
                    }
                }
            })
        };
        let t_epoch = Instant::now();
        let (mut loss_sum, mut correct, mut seen) = (0.0f64, 0usize, 0usize);
        for step in 0..steps {
            let b = rx
                .recv()
                .map_err(|_| ModelError::Train("data producer stopped".into()))?;
            let n = b.labels.len();
            let refs: Vec<&Prepared> = b.patches.iter().collect();
            let pb = PatchBatch::new(&refs, &cfg.net, &device);
            let f = net.encode(&pb, &cfg.net);
            let g: Vec<(&Prepared, &Prepared)> =
                (0..n).map(|i| (&b.patches[i], &b.patches[n + i])).collect();
            let logits = net.head(
                f.clone().narrow(0, 0, n),
                f.narrow(0, n, n),
                pair_tensor(&g, &device),
            );
            let y = Tensor::<1, Int>::from_data(TensorData::new(b.labels.clone(), [n]), &device);
            let loss = loss_fn.forward(logits.clone(), y);
            let mut grads = GradientsParams::from_grads(loss.backward(), &net);
            clip_global_norm(&net, &mut grads, cfg.clip_norm);
            net = optim.step(lr, net, grads);
            let lv = loss.into_scalar::<f32>() as f64;
            let lg = logits.into_data().try_to_vec::<f32>().expect("f32");
            correct += lg
                .iter()
                .zip(&b.labels)
                .filter(|(l, y)| ((**l > 0.0) as i64) == **y)
                .count();
            loss_sum += lv * n as f64;
            seen += n;
            progress(TrainEvent::Step {
                done: step + 1,
                loss: loss_sum / seen as f64,
                accuracy: correct as f64 / seen as f64,
            });
        }
        let _ = producer.join();
        let tensors = tensors_of(&net.valid());
        let scorer = LearnedScorer::from_parts(header(&state), &tensors)?;
        let (val_loss, val_acc) = validation(&scorer, &val_prep, &val_truth);
        state.epoch = epoch + 1;
        state.pairs_seen += seen as u64;
        state.elapsed_s = elapsed0 + started.elapsed().as_secs_f64();
        let m = EpochMetrics {
            epoch: epoch + 1,
            pairs_seen: state.pairs_seen,
            elapsed_s: state.elapsed_s,
            lr,
            train_loss: loss_sum / seen as f64,
            train_accuracy: correct as f64 / seen as f64,
            val_loss,
            val_accuracy: val_acc,
            pairs_per_s: seen as f64 / t_epoch.elapsed().as_secs_f64(),
        };
        if val_acc > state.best_val_accuracy {
            state.best_val_accuracy = val_acc;
            state.best_epoch = epoch + 1;
            weights::save(&tensors, &header(&state), &files.best())?;
        }
        weights::save(&tensors, &header(&state), &files.checkpoint())?;
        write_json(&files.state(), &state)?;
        let mut csv = fs::OpenOptions::new()
            .append(true)
            .open(files.csv())
            .map_err(|e| ModelError::Train(format!("{}: {e}", files.csv().display())))?;
        let _ = writeln!(
            csv,
            "{},{},{:.1},{:.3e},{:.5},{:.5},{:.5},{:.5},{:.1}",
            m.epoch,
            m.pairs_seen,
            m.elapsed_s,
            m.lr,
            m.train_loss,
            m.train_accuracy,
            m.val_loss,
            m.val_accuracy,
            m.pairs_per_s
        );
        history.push(m.clone());
        write_json(&files.json(), &history)?;
        progress(TrainEvent::EpochEnd(m.clone()));
        new_metrics.push(m);
    }
    Ok(new_metrics)
}
