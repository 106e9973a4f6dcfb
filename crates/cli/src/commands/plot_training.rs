//! `rcvgrasp plot-training RUN`: loss and accuracy curves of a training run as a PNG.
use crate::plots::line_panels;
use anyhow::Context;
use rcvgrasp_model::run::{EpochMetrics, RunFiles};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run folder (holds metrics.json).
    pub run: PathBuf,
    /// Output PNG (default: RUN/curves.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Draws `metrics.json` of `run` into `out`.
pub fn plot(run: &Path, out: &Path) -> anyhow::Result<()> {
    let files = RunFiles {
        dir: run.to_path_buf(),
    };
    let text = std::fs::read_to_string(files.json())
        .with_context(|| format!("{}: cannot read", files.json().display()))?;
    let m: Vec<EpochMetrics> = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a metrics file", files.json().display()))?;
    let series = |f: fn(&EpochMetrics) -> f64| {
        m.iter()
            .map(|e| (e.pairs_seen as f64 / 1000.0, f(e)))
            .collect::<Vec<_>>()
    };
    line_panels(
        out,
        &[
            (
                "binary cross-entropy",
                "training pairs seen (thousands)",
                "loss",
                vec![
                    ("train", series(|e| e.train_loss)),
                    ("validation", series(|e| e.val_loss)),
                ],
                true,
            ),
            (
                "accuracy",
                "training pairs seen (thousands)",
                "accuracy",
                vec![
                    ("train", series(|e| e.train_accuracy)),
                    ("validation", series(|e| e.val_accuracy)),
                ],
                false,
            ),
        ],
    )
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let out = a.out.unwrap_or_else(|| a.run.join("curves.png"));
    plot(&a.run, &out)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
