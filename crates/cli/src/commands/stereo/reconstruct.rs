//! `rcvgrasp stereo reconstruct`: a left/right pair + rig → cloud (PLY) and disparity (PNG).
use super::sgbm_args::SgbmArgs;
use anyhow::Context;
use rcvgrasp_core::cloud::io::{encode_ply_ascii, read_npy_f32};
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::stereo::depth_error::depth_errors;
use rcvgrasp_core::stereo::reconstruct::reconstruct;
use rcvgrasp_core::stereo::rig_file::Rig;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Left image (any format OpenCV reads).
    pub left: PathBuf,
    /// Right image.
    pub right: PathBuf,
    /// Rig file from `stereo calibrate` (or `render --stereo`).
    #[arg(long)]
    pub rig: PathBuf,
    /// Point cloud to write (ASCII PLY, metres, left camera frame; the camera is the viewpoint).
    #[arg(long)]
    pub out: PathBuf,
    /// Disparity map to write (16-bit PNG, disparity × 16, 0 = none).
    #[arg(long)]
    pub disparity: Option<PathBuf>,
    #[command(flatten)]
    pub sgbm: SgbmArgs,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
    /// True depth of the left (rectified) image, H×W .npy in metres, 0 = unknown (as `render
    /// --stereo` writes it): prints the depth error of the reconstruction.
    #[arg(long)]
    pub depth_truth: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let rig = Rig::load(&a.rig)?;
    let opts = a.sgbm.options(rig.image_size[0]);
    let r = reconstruct(&a.left, &a.right, &rig, &a.rig, &opts).with_context(|| {
        format!(
            "stereo reconstruction of {} and {}",
            a.left.display(),
            a.right.display()
        )
    })?;
    let total = start.elapsed().as_secs_f64() * 1e3;
    let pixels = r.disparity.width * r.disparity.height;
    println!(
        "{} of {} pixels with a disparity ({:.1} %), {} points within {}–{} m",
        r.disparity.valid_count(),
        pixels,
        100.0 * r.disparity.valid_count() as f64 / pixels as f64,
        r.cloud.points.len(),
        opts.range.min_m,
        opts.range.max_m
    );
    if a.timings {
        for (stage, ms) in &r.timings_ms {
            println!("  {stage:<10} {ms:9.1} ms");
        }
        println!("  {:<10} {total:9.1} ms", "total");
    }
    if let Some(t) = &a.depth_truth {
        let (shape, truth) = read_npy_f32(t)?;
        if shape.len() < 2 || shape[0] * shape[1] != r.depth.len() {
            anyhow::bail!(
                "{}: shape {shape:?} does not match the {}×{} images",
                t.display(),
                r.disparity.width,
                r.disparity.height
            );
        }
        let mask = vec![true; truth.len()];
        match depth_errors(&r.depth, &truth, &mask) {
            Some(e) => println!(
                "depth error vs {}: median {:.2} mm, p90 {:.2} mm, {:.1} % of {} true-depth pixels reconstructed",
                t.display(),
                e.median_mm,
                e.p90_mm,
                e.valid_pct,
                e.pixels
            ),
            None => anyhow::bail!("{}: no pixel has a true depth", t.display()),
        }
    }
    let comment = format!(
        "rcvgrasp stereo reconstruct {} {}; metres, left camera frame, viewpoint 0 0 0",
        a.left.display(),
        a.right.display()
    );
    let mut files: Vec<(&Path, Vec<u8>)> =
        vec![(&a.out, encode_ply_ascii(&comment, &r.cloud.points, None))];
    if let Some(p) = &a.disparity {
        files.push((p, r.disparity.png()));
    }
    write_all(&files)?;
    for (p, _) in &files {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
