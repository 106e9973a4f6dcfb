//! `rcvgrasp eval`: accuracy report of a scorer on a labelled data set.
use super::{ConstraintArgs, ScorerArgs};
use anyhow::bail;
use rcvgrasp_core::dataset::read_dataset;
use rcvgrasp_core::pair_metrics::evaluate;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub scorer: ScorerArgs,
    /// A folder written by `rcvgrasp synth`.
    #[arg(long)]
    pub data: PathBuf,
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
    let (manifest, samples) = read_dataset(&a.data)?;
    let spec = manifest.config.spec;
    let scorer = a.scorer.build(spec, a.constraints.constraints()?)?;
    if scorer.patch_spec() != spec {
        bail!(
            "{}: the pairs have patches {:?}, the scorer was trained on {:?}",
            a.data.display(),
            spec,
            scorer.patch_spec()
        );
    }
    let report = evaluate(scorer.as_ref(), &samples, a.threshold)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
