//! A training run's settings, state and metrics, and the files of its folder. Plain data (no
//! burn), so `plot-training` and the model card tools read runs without the training stack.
use crate::config::NetConfig;
use crate::{ModelError, Result};
use rcvgrasp_core::synth::{Preset, SynthConfig, RESERVED_SEED_START};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainConfig {
    pub seed: u64,
    pub epochs: usize,
    /// Fresh synthetic pairs per epoch.
    pub epoch_pairs: usize,
    pub batch: usize,
    pub lr: f64,
    /// StepLR: the rate is multiplied by `lr_gamma` every `lr_step_epochs` epochs.
    pub lr_gamma: f64,
    pub lr_step_epochs: usize,
    /// Global gradient-norm limit (PyTorch `clip_grad_norm_` semantics).
    pub clip_norm: f32,
    /// Pairs of the validation preset used every epoch (≤ 2 000).
    pub val_pairs: usize,
    /// Stop after this many minutes (the last epoch is finished and saved).
    pub max_minutes: Option<f64>,
    pub net: NetConfig,
    pub synth: SynthConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            epochs: 30,
            epoch_pairs: 16384,
            batch: 32,
            lr: 1e-3,
            lr_gamma: 0.7,
            lr_step_epochs: 3,
            clip_norm: 1.0,
            val_pairs: 2000,
            max_minutes: None,
            net: NetConfig::default(),
            synth: SynthConfig::default(),
        }
    }
}

impl TrainConfig {
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(ModelError::Train(m.to_string()));
        if self.seed >= RESERVED_SEED_START {
            return bad(
                "training seeds must be < 2^32 (larger seeds are reserved for the test sets)",
            );
        }
        if self.batch == 0 || self.epoch_pairs < self.batch || self.epochs == 0 {
            return bad("batch, epochs and epoch pairs must be ≥ 1, epoch pairs ≥ batch");
        }
        if !(self.lr > 0.0 && self.lr.is_finite() && self.lr_gamma > 0.0 && self.lr_gamma <= 1.0) {
            return bad("learning rate must be > 0 and γ in (0, 1]");
        }
        if self.lr_step_epochs == 0
            || self.val_pairs == 0
            || self.val_pairs > Preset::Validation.count()
        {
            return bad("lr step must be ≥ 1 epoch; validation pairs in 1..=2000");
        }
        Ok(())
    }
    pub fn lr_at(&self, epoch: usize) -> f64 {
        self.lr * self.lr_gamma.powi((epoch / self.lr_step_epochs) as i32)
    }
}

/// Where training stands; saved beside every checkpoint.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TrainState {
    /// Epochs completed.
    pub epoch: usize,
    pub pairs_seen: u64,
    pub elapsed_s: f64,
    pub best_val_accuracy: f64,
    pub best_epoch: usize,
}

/// One row of `metrics.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EpochMetrics {
    pub epoch: usize,
    pub pairs_seen: u64,
    pub elapsed_s: f64,
    pub lr: f64,
    pub train_loss: f64,
    pub train_accuracy: f64,
    pub val_loss: f64,
    pub val_accuracy: f64,
    pub pairs_per_s: f64,
}

/// Files of a run folder.
pub struct RunFiles {
    pub dir: PathBuf,
}

impl RunFiles {
    pub fn checkpoint(&self) -> PathBuf {
        self.dir.join("checkpoint.safetensors")
    }
    pub fn best(&self) -> PathBuf {
        self.dir.join("best.safetensors")
    }
    pub fn state(&self) -> PathBuf {
        self.dir.join("state.json")
    }
    pub fn config(&self) -> PathBuf {
        self.dir.join("config.json")
    }
    pub fn csv(&self) -> PathBuf {
        self.dir.join("metrics.csv")
    }
    pub fn json(&self) -> PathBuf {
        self.dir.join("metrics.json")
    }
}
