//! `rcvgrasp stereo disparity-error`: SGBM on a rectified pair against ground truth.
use super::sgbm_args::SgbmArgs;
use rcvgrasp_core::stereo::cv::read_grey_bytes;
use rcvgrasp_core::stereo::disparity_error::disparity_errors;
use rcvgrasp_core::stereo::reconstruct::disparity_of_rectified;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Left image of a rectified pair.
    pub left: PathBuf,
    /// Right image.
    pub right: PathBuf,
    /// Ground-truth disparity (8-bit PNG, 0 = unknown).
    #[arg(long)]
    pub gt: PathBuf,
    /// GT value per pixel of disparity (Middlebury full-size maps: 1).
    #[arg(long, default_value_t = 1.0)]
    pub gt_scale: f64,
    #[command(flatten)]
    pub sgbm: SgbmArgs,
    /// Print the figures as JSON instead.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (gt, size) = read_grey_bytes(&a.gt)?;
    let p = a.sgbm.params(size[0]);
    let t = Instant::now();
    let disp = disparity_of_rectified(&a.left, &a.right, &p)?;
    let ms = t.elapsed().as_secs_f64() * 1e3;
    if [disp.width as u32, disp.height as u32] != size {
        anyhow::bail!(
            "{}: ground truth is {}×{}, the pair {}×{}",
            a.gt.display(),
            size[0],
            size[1],
            disp.width,
            disp.height
        );
    }
    let e = disparity_errors(&disp, &gt, a.gt_scale).map_err(|e| e.in_file(&a.gt))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&e)?);
        return Ok(());
    }
    println!("SGBM {p:?}");
    println!(
        "{} known pixels, {:.1} % with a disparity; bad-1 {:.2} %, bad-2 {:.2} % (missing = bad); \
         over estimated pixels: bad-1 {:.2} %, bad-2 {:.2} %, MAE {:.3} px; SGBM {:.0} ms",
        e.known,
        e.coverage_pct,
        e.bad1_pct,
        e.bad2_pct,
        e.bad1_valid_pct,
        e.bad2_valid_pct,
        e.mae_px,
        ms
    );
    Ok(())
}
