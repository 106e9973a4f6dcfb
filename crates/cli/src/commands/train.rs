//! `rcvgrasp train`: train the learned scorer; `--resume` continues a run folder.
use super::synth::LabelsArg;
#[cfg(feature = "train")]
use anyhow::Context;
#[cfg(feature = "train")]
use rcvgrasp_core::synth::{Labels, SensorEffects, SynthConfig};
#[cfg(feature = "train")]
use rcvgrasp_model::run::{RunFiles, TrainConfig};
#[cfg(feature = "train")]
use rcvgrasp_model::train::{train, TrainEvent};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run folder: checkpoints, state, metrics.
    #[arg(long, default_value = "runs/train")]
    pub out: PathBuf,
    /// Continue the run in `--out` (its config.json wins over the flags below).
    #[arg(long)]
    pub resume: bool,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value_t = 30)]
    pub epochs: usize,
    /// Fresh synthetic pairs per epoch.
    #[arg(long, default_value_t = 16384)]
    pub epoch_pairs: usize,
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    #[arg(long, default_value_t = 0.7)]
    pub lr_gamma: f64,
    #[arg(long, default_value_t = 3)]
    pub lr_step_epochs: usize,
    #[arg(long, default_value_t = 2000)]
    pub val_pairs: usize,
    /// Stop after this many minutes (finishing the current epoch).
    #[arg(long)]
    pub max_minutes: Option<f64>,
    /// Label mode of the training data (and of the validation set): `mechanics` (parallel-jaw
    /// contact mechanics, μ = 0.35, 1–150 mm) or `thesis`. Ignored with `--resume`: the run's
    /// config.json wins, and a config without the field (every run before label modes) is thesis.
    #[arg(long, value_enum, default_value = "mechanics")]
    pub labels: LabelsArg,
    /// Train on sensed patches (see `synth --sensor`), validated on `sensed-validation`. Needs
    /// mechanics labels; ignored with `--resume`.
    #[arg(long)]
    pub sensor: bool,
}

#[cfg(not(feature = "train"))]
pub fn run(_: Args) -> anyhow::Result<()> {
    anyhow::bail!(
        "this rcvgrasp was built without training support (burn); rebuild it with \
         `cargo install --path crates/cli --features train`"
    )
}

/// Draws an epoch's progress bar and prints one line per finished epoch.
#[cfg(feature = "train")]
fn report_progress(bar: &mut Option<indicatif::ProgressBar>, event: TrainEvent) {
    match event {
        TrainEvent::EpochStart {
            epoch,
            epochs,
            steps,
        } => {
            let b = super::progress_bar(steps as u64, &format!("epoch {epoch}/{epochs}"));
            *bar = Some(b);
        }
        TrainEvent::Step {
            done,
            loss,
            accuracy,
        } => {
            if let Some(b) = bar {
                b.set_position(done as u64);
                if done % 20 == 0 {
                    b.set_message(format!("loss {loss:.4} acc {accuracy:.3}"));
                }
            }
        }
        TrainEvent::EpochEnd(m) => {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
            eprintln!(
                "epoch {:3}  lr {:.2e}  train loss {:.4} acc {:.4}  val loss {:.4} acc {:.4}  {:.0} pairs/s  {:.1} min",
                m.epoch, m.lr, m.train_loss, m.train_accuracy, m.val_loss, m.val_accuracy,
                m.pairs_per_s, m.elapsed_s / 60.0
            );
        }
    }
}

#[cfg(feature = "train")]
pub fn run(a: Args) -> anyhow::Result<()> {
    let cfg = if a.resume {
        let p = a.out.join("config.json");
        let text = std::fs::read_to_string(&p)
            .with_context(|| format!("{}: cannot resume", p.display()))?;
        let mut cfg: TrainConfig =
            serde_json::from_str(&text).with_context(|| format!("{}: corrupt", p.display()))?;
        cfg.epochs = cfg.epochs.max(a.epochs);
        cfg.max_minutes = a.max_minutes;
        cfg
    } else {
        TrainConfig {
            seed: a.seed,
            epochs: a.epochs,
            epoch_pairs: a.epoch_pairs,
            batch: a.batch,
            lr: a.lr,
            lr_gamma: a.lr_gamma,
            lr_step_epochs: a.lr_step_epochs,
            val_pairs: a.val_pairs,
            max_minutes: a.max_minutes,
            synth: SynthConfig {
                sensor: a.sensor.then(SensorEffects::default),
                ..SynthConfig::with_labels(Labels::from(a.labels))
            },
            ..Default::default()
        }
    };
    if cfg.synth.sensor.is_some() && cfg.synth.labels != Labels::Mechanics {
        anyhow::bail!("--sensor needs --labels mechanics");
    }
    let command: Vec<String> = std::env::args().collect();
    let summary = serde_json::json!({ "command": command.join(" ") });
    let mut bar = None;
    let metrics = train(&cfg, &a.out, a.resume, summary, &mut |e| {
        report_progress(&mut bar, e)
    })?;
    let png = a.out.join("curves.png");
    super::plot_training::plot(&a.out, &png)?;
    eprintln!("wrote {}", png.display());
    if let Some(m) = metrics.last() {
        eprintln!(
            "done: epoch {} val accuracy {:.4}; best weights in {}",
            m.epoch,
            m.val_accuracy,
            RunFiles { dir: a.out.clone() }.best().display()
        );
    }
    Ok(())
}
