pub mod detect;
pub mod eval;
pub mod eval_objects;
pub mod plot_training;
pub mod render;
pub mod synth;
pub mod train;

use rcvgrasp_core::detect::pairing::Pairing;
use rcvgrasp_core::GraspConstraints;

/// `--pairing`: how candidate pairs of contacts are formed.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairingArg {
    /// Each sampled contact with the surfaces its closing line crosses within the gripper's
    /// opening (partner patches cut there).
    ClosingLine,
    /// Ordered pairs among the sampled contacts only (the thesis).
    AllSamples,
}

impl From<PairingArg> for Pairing {
    fn from(p: PairingArg) -> Self {
        match p {
            PairingArg::ClosingLine => Pairing::ClosingLine,
            PairingArg::AllSamples => Pairing::AllSamples,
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

/// The shipped weights, relative to the repository root.
pub const DEFAULT_WEIGHTS: &str = "weights/rcvgrasp-pointnet.rcvg";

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
