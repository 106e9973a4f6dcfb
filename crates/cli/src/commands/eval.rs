//! `rcvgrasp eval`: accuracy report of a scorer on a labelled data set.
use super::{ConstraintArgs, DEFAULT_WEIGHTS};
use anyhow::bail;
use rcvgrasp_core::dataset::read_dataset;
use rcvgrasp_core::eval::evaluate;
use rcvgrasp_core::scorer::{AnalyticScorer, PairScorer};
use rcvgrasp_model::LearnedScorer;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which scorer: `analytic` or `model`.
    #[arg(long)]
    pub scorer: String,
    /// A folder written by `rcvgrasp synth`.
    #[arg(long)]
    pub data: PathBuf,
    /// Weights file for `--scorer model`.
    #[arg(long, default_value = DEFAULT_WEIGHTS)]
    pub weights: PathBuf,
    /// Decision threshold on the grasp probability.
    #[arg(long, default_value_t = 0.5)]
    pub threshold: f32,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub constraints: ConstraintArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if !(0.0..=1.0).contains(&a.threshold) {
        bail!("--threshold must be in [0, 1], got {}", a.threshold);
    }
    if !["analytic", "model"].contains(&a.scorer.as_str()) {
        bail!("unknown scorer `{}` (known: analytic, model)", a.scorer);
    }
    let (manifest, samples) = read_dataset(&a.data)?;
    let spec = manifest.config.spec;
    let scorer: Box<dyn PairScorer> = match a.scorer.as_str() {
        "analytic" => Box::new(AnalyticScorer::new(spec, a.constraints.constraints()?)),
        "model" => Box::new(LearnedScorer::load(&a.weights, &spec)?),
        other => bail!("unknown scorer `{other}` (known: analytic, model)"),
    };
    let report = evaluate(scorer.as_ref(), &samples, a.threshold)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
