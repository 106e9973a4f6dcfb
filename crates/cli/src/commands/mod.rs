pub mod bounds;
pub mod detect;
pub mod eval;
pub mod eval_objects;
pub mod eval_single_view;
pub mod plot_training;
pub mod render;
pub mod serve;
pub mod simulate;
#[cfg(feature = "stereo")]
pub mod stereo;
pub mod synth;
pub mod train;

use rcvgrasp_core::detect::pairing::Pairing;
use rcvgrasp_core::detect::ranking::Ranking;
use rcvgrasp_core::scorer::{AnalyticScorer, PairScorer};
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use rcvgrasp_model::{LearnedScorer, ShippedModel};
use std::path::PathBuf;

/// `--pairing`: how candidate pairs of contacts are formed.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairingArg {
    /// Each sampled contact with the surfaces its closing line crosses within the gripper's
    /// opening (partner patches cut there).
    ClosingLine,
    /// Ordered pairs among the sampled contacts only (the thesis).
    AllSamples,
    /// Both: pairs among the samples and each sample with its closing-line partners.
    Both,
}

impl From<PairingArg> for Pairing {
    fn from(p: PairingArg) -> Self {
        match p {
            PairingArg::ClosingLine => Pairing::ClosingLine,
            PairingArg::AllSamples => Pairing::AllSamples,
            PairingArg::Both => Pairing::Both,
        }
    }
}

/// `--ranking`: the order of the graspable candidates through NMS and the pose search.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum RankingArg {
    /// The score times the probability that an unknown friction coefficient (uniform over
    /// 0.2–1.0) holds the pair, from the angle between the closing line and the contact normals.
    FrictionMargin,
    /// The scorer's probability alone (the thesis).
    Score,
}

impl From<RankingArg> for Ranking {
    fn from(r: RankingArg) -> Self {
        match r {
            RankingArg::FrictionMargin => Ranking::FrictionMargin,
            RankingArg::Score => Ranking::Score,
        }
    }
}

/// Units of the numbers in an input file.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitsArg {
    M,
    Mm,
    /// Millimetres when the bounding box is more than 5 units across (with a warning), else metres.
    Auto,
}

impl From<UnitsArg> for rcvgrasp_core::cloud::io::Units {
    fn from(u: UnitsArg) -> Self {
        use rcvgrasp_core::cloud::io::Units;
        match u {
            UnitsArg::M => Units::Metres,
            UnitsArg::Mm => Units::Millimetres,
            UnitsArg::Auto => Units::Auto,
        }
    }
}

/// Grasp-constraint flags shared by the commands that generate or judge pairs.
#[derive(clap::Args, Clone, Debug)]
pub struct ConstraintArgs {
    /// Smallest jaw opening Dmin (mm).
    #[arg(long, default_value_t = 20.0)]
    pub d_min_mm: f32,
    /// Largest jaw opening Dmax (mm).
    #[arg(long, default_value_t = 80.0)]
    pub d_max_mm: f32,
    /// Antipodal tolerance θ (degrees).
    #[arg(long, default_value_t = 8.0)]
    pub max_angle_deg: f32,
    /// Alignment tolerance A (mm), 5–15.
    #[arg(long, default_value_t = 10.0)]
    pub max_lateral_mm: f32,
}

impl ConstraintArgs {
    pub fn constraints(&self) -> anyhow::Result<GraspConstraints> {
        let c = GraspConstraints {
            d_min: self.d_min_mm / 1000.0,
            d_max: self.d_max_mm / 1000.0,
            max_angle_deg: self.max_angle_deg,
            max_lateral: self.max_lateral_mm / 1000.0,
        };
        c.validate()?;
        Ok(c)
    }
}

/// Which pair scorer a command uses.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScorerKind {
    /// The learned siamese PointNet++.
    Model,
    /// The rule-based classifier (the thesis' constraints measured on the points).
    Analytic,
}

/// Built-in weights (`--weights FILE` overrides).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelChoice {
    /// Trained on contact-mechanics labels (friction cone μ = 0.35, slip-stable contacts, 1–150 mm).
    Mechanics,
    /// The thesis reproduction (the thesis' constraint labels: 20–80 mm, 8°, 10 mm).
    Thesis,
}

impl ModelChoice {
    pub fn shipped(self) -> ShippedModel {
        match self {
            ModelChoice::Mechanics => ShippedModel::Mechanics,
            ModelChoice::Thesis => ShippedModel::Thesis,
        }
    }
}

/// Which learned weights to use.
#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// Built-in weights of the learned scorer.
    #[arg(long, value_enum, default_value_t = ModelChoice::Mechanics)]
    pub model: ModelChoice,
    /// A weights file (.safetensors) instead of the built-in weights.
    #[arg(long)]
    pub weights: Option<PathBuf>,
}

impl ModelArgs {
    pub fn load(&self) -> anyhow::Result<LearnedScorer> {
        Ok(match &self.weights {
            Some(path) => LearnedScorer::load(path)?,
            None => LearnedScorer::shipped(self.model.shipped())?,
        })
    }

    /// Where the weights came from, for reports.
    pub fn describe(&self) -> String {
        match &self.weights {
            Some(path) => format!("file `{}`", path.display()),
            None => format!("built-in `{}`", self.model.shipped().name()),
        }
    }
}

/// Scorer flags shared by `detect` and `eval`.
#[derive(clap::Args, Clone, Debug)]
pub struct ScorerArgs {
    /// Pair scorer.
    #[arg(long, value_enum, default_value_t = ScorerKind::Model)]
    pub scorer: ScorerKind,
    #[command(flatten)]
    pub model: ModelArgs,
}

impl ScorerArgs {
    /// The one scorer factory. The analytic scorer judges patches of `spec` with `constraints`;
    /// the learned one brings the patch spec it was trained on.
    pub fn build(
        &self,
        spec: PatchSpec,
        constraints: GraspConstraints,
    ) -> anyhow::Result<Box<dyn PairScorer + Send>> {
        Ok(match self.scorer {
            ScorerKind::Analytic => Box::new(AnalyticScorer::new(spec, constraints)),
            ScorerKind::Model => Box::new(self.model.load()?),
        })
    }
}

/// A progress bar with the house style.
pub fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} [{{bar:40}}] {{pos}}/{{len}} {{per_sec}} ETA {{eta}}"
        ))
        .expect("template")
        .progress_chars("=> "),
    );
    bar
}
