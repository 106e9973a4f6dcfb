//! `rcvgrasp`: one subcommand per job. The logic lives in the libraries; this file only parses
//! arguments and reports errors.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod grasp_views;
mod plots;
mod viewer;

pub mod commands;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "rcvgrasp",
    version,
    about = "Zero-shot parallel-jaw grasps from local surface patches"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

// Parsed once per run: the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Write synthetic labelled patch pairs as safetensors shards.
    Synth(commands::synth::Args),
    /// Score a labelled data set and report accuracy.
    Eval(commands::eval::Args),
    /// Train the siamese PointNet++ on synthetic pairs.
    Train(commands::train::Args),
    /// Detect grasps on a point cloud, mesh or depth image.
    Detect(commands::detect::Args),
    /// Plot a training run's loss and accuracy curves (PNG).
    PlotTraining(commands::plot_training::Args),
    /// Simulated depth images of a mesh from two opposing (or N) viewpoints.
    Render(commands::render::Args),
    /// Object-level evaluation on meshes: thesis protocol, physical validity, baselines, ACRONYM.
    EvalObjects(commands::eval_objects::Args),
    /// Simulated grasp execution (rapier3d): close, lift and shake each grasp on the true mesh.
    Simulate(commands::simulate::Args),
    /// Serve detection over HTTP/JSON (POST /detect, GET /health); the model is loaded once.
    Serve(commands::serve::Args),
    /// Stereo camera pairs: calibrate, reconstruct, measure, register (the `stereo` feature).
    #[cfg(feature = "stereo")]
    Stereo(commands::stereo::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Synth(a) => commands::synth::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Train(a) => commands::train::run(a),
        Command::Detect(a) => commands::detect::run(a),
        Command::Render(a) => commands::render::run(a),
        Command::EvalObjects(a) => commands::eval_objects::run(a),
        Command::PlotTraining(a) => commands::plot_training::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Serve(a) => commands::serve::run(a),
        #[cfg(feature = "stereo")]
        Command::Stereo(a) => commands::stereo::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
