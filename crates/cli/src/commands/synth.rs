//! `rcvgrasp synth`: write a synthetic data set.
use super::{progress_bar, ConstraintArgs};
use anyhow::{bail, Context};
use rcvgrasp_core::dataset::write_dataset;
use rcvgrasp_core::synth::{Generator, Labels, Preset, SensorEffects, SynthConfig};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output folder (created if needed).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of pairs (even numbers give exact 50/50 classes).
    /// 1–1 000 000.
    #[arg(long, required_unless_present = "preset", conflicts_with = "preset", value_parser = super::bounds::pair_count)]
    pub count: Option<usize>,
    /// Seed (< 2^32; larger seeds are reserved for the fixed test sets).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A fixed data set: reference-test, robustness, validation, mechanics-validation,
    /// mechanics-test, sensed-validation or sensed-test.
    #[arg(long)]
    pub preset: Option<String>,
    /// Widen every augmentation range by this factor (1.25 for a robustness-style set).
    #[arg(long, default_value_t = 1.0)]
    pub widen: f32,
    /// Make planar, noiseless, untilted pairs.
    #[arg(long)]
    pub no_augment: bool,
    /// Label mode: `thesis` (the thesis' constraints, default) or `mechanics` (parallel-jaw
    /// contact mechanics at μ = 0.35 on real-object surfaces). Presets carry their own.
    #[arg(long, value_enum, conflicts_with = "preset")]
    pub labels: Option<LabelsArg>,
    /// Patches as a depth sensor sees them: half of them sampled as a cloud, seen by a simulated
    /// camera (σ(z), grazing dropout, 0.5 mm steps, some with an unobserved border) and cut by the
    /// detector's extractor; two-view registration offsets; thin walls with rims. Needs
    /// `--labels mechanics`.
    #[arg(long, conflicts_with = "preset")]
    pub sensor: bool,
    #[command(flatten)]
    pub constraints: ConstraintArgs,
}

/// `--labels` of `synth` and `train`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LabelsArg {
    Thesis,
    Mechanics,
}

impl From<LabelsArg> for Labels {
    fn from(a: LabelsArg) -> Self {
        match a {
            LabelsArg::Thesis => Labels::Thesis,
            LabelsArg::Mechanics => Labels::Mechanics,
        }
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (config, seed, count) = match &a.preset {
        Some(name) => {
            let p = Preset::from_name(name).with_context(|| {
                format!("unknown preset `{name}` (known: reference-test, robustness, validation, mechanics-validation, mechanics-test, sensed-validation, sensed-test)")
            })?;
            (p.config(), p.seed(), p.count())
        }
        None => {
            let count = a.count.expect("clap requires count without preset");
            if a.seed >= rcvgrasp_core::synth::RESERVED_SEED_START {
                bail!("--seed must be < 2^32 (larger seeds are reserved for the fixed test sets)");
            }
            if !(a.widen.is_finite() && a.widen > 0.0) {
                bail!("--widen must be a positive factor, got {}", a.widen);
            }
            let labels = a.labels.map_or(Labels::Thesis, Labels::from);
            if a.sensor && labels != Labels::Mechanics {
                bail!("--sensor needs --labels mechanics");
            }
            let mut cfg = SynthConfig {
                constraints: a.constraints.constraints()?,
                sensor: a.sensor.then(SensorEffects::default),
                ..SynthConfig::with_labels(labels)
            };
            cfg.augment = if a.no_augment {
                rcvgrasp_core::synth::Augmentations::none()
            } else {
                cfg.augment.widened(a.widen)
            };
            (cfg, a.seed, count)
        }
    };
    let gen = Generator::new(config, seed)?;
    let bar = progress_bar(count as u64, "synth");
    let t = std::time::Instant::now();
    let manifest = write_dataset(&gen, count, &a.out, |done| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    eprintln!(
        "wrote {} pairs ({} shards) to {} in {:.1} s",
        manifest.count,
        manifest.shards.len(),
        a.out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
