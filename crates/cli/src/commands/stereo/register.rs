//! `rcvgrasp stereo register`: rig B → rig A transform from one chessboard both rigs see.
use anyhow::Context;
use rcvgrasp_core::cloud::io::{load_cloud, LoadOptions, Units};
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::stereo::chessboard::Board;
use rcvgrasp_core::stereo::icp_refine::refine;
use rcvgrasp_core::stereo::register::{matrix_text, rig_to_rig};
use rcvgrasp_core::stereo::rig_file::Rig;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Rig A (the target frame).
    #[arg(long)]
    pub rig_a: PathBuf,
    /// Rig A's left image showing the board; repeat for more board placements (averaged),
    /// in the order of --image-b.
    #[arg(long, required = true)]
    pub image_a: Vec<PathBuf>,
    /// Rig B (the rig whose frame is moved).
    #[arg(long)]
    pub rig_b: PathBuf,
    /// Rig B's left image showing the same board placement, one per --image-a.
    #[arg(long, required = true)]
    pub image_b: Vec<PathBuf>,
    /// Inner corners of the board, COLSxROWS.
    #[arg(long, default_value = "9x6", value_parser = super::parse_board)]
    pub board: (u32, u32),
    /// Side of one square (mm).
    #[arg(long, default_value_t = 25.0)]
    pub square_mm: f64,
    /// Refine with ICP on the two rigs' clouds (`stereo reconstruct` outputs, each in its own
    /// rig's frame, overlapping in part): rig A's cloud, then rig B's.
    #[arg(long, num_args = 2, value_names = ["CLOUD_A", "CLOUD_B"])]
    pub icp: Option<Vec<PathBuf>>,
    /// 4×4 rig B → rig A transform to write (the text `detect --extrinsic` reads).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let rig_a = Rig::load(&a.rig_a)?;
    let rig_b = Rig::load(&a.rig_b)?;
    let board = Board {
        cols: a.board.0,
        rows: a.board.1,
        square_m: a.square_mm / 1000.0,
    };
    if a.image_a.len() != a.image_b.len() {
        anyhow::bail!(
            "{} --image-a for {} --image-b: give one image of each rig per board placement",
            a.image_a.len(),
            a.image_b.len()
        );
    }
    let placements: Vec<_> = a
        .image_a
        .iter()
        .zip(&a.image_b)
        .map(|(x, y)| (x.as_path(), y.as_path()))
        .collect();
    let reg = rig_to_rig((&rig_a, &a.rig_a), (&rig_b, &a.rig_b), &placements, &board)
        .context("rig registration")?;
    for ((ia, _), [ea, eb]) in placements.iter().zip(&reg.pose_rms_px) {
        println!(
            "{}: board pose RMS reprojection error rig A {ea:.3} px, rig B {eb:.3} px",
            ia.display()
        );
    }
    println!(
        "{} placements; largest deviation from the mean: {:.2} mm, {:.3}°",
        placements.len(),
        1e3 * reg.spread.0,
        reg.spread.1
    );
    let mut m = reg.b_to_a;
    if let Some(c) = &a.icp {
        let load = |p: &PathBuf| -> anyhow::Result<Vec<[f32; 3]>> {
            let opts = LoadOptions {
                mesh_samples: 100_000,
                seed: 0,
                units: Units::Metres,
            };
            Ok(load_cloud(p, &opts)?.0.points)
        };
        let fit = refine(&m, &load(&c[0])?, &load(&c[1])?).context("ICP refinement")?;
        println!(
            "ICP: corrected by {:.2} mm and {:.3}°; median distance of B's points to A's {:.2} → {:.2} mm",
            fit.correction_mm, fit.correction_deg, fit.median_before_mm, fit.median_after_mm
        );
        m = fit.b_to_a;
    }
    let text = matrix_text(&m);
    print!("rig B → rig A:\n{text}");
    write_all(&[(a.out.as_path(), text.into_bytes())])?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
