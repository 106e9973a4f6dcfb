//! `rcvgrasp stereo register`: rig B → rig A transform from one chessboard both rigs see.
use anyhow::Context;
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::stereo::chessboard::Board;
use rcvgrasp_core::stereo::register::{matrix_text, rig_to_rig};
use rcvgrasp_core::stereo::rig_file::Rig;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Rig A (the target frame).
    #[arg(long)]
    pub rig_a: PathBuf,
    /// Rig A's left image showing the board.
    #[arg(long)]
    pub image_a: PathBuf,
    /// Rig B (the rig whose frame is moved).
    #[arg(long)]
    pub rig_b: PathBuf,
    /// Rig B's left image showing the same board, unmoved.
    #[arg(long)]
    pub image_b: PathBuf,
    /// Inner corners of the board, COLSxROWS.
    #[arg(long, default_value = "9x6", value_parser = super::parse_board)]
    pub board: (u32, u32),
    /// Side of one square (mm).
    #[arg(long, default_value_t = 25.0)]
    pub square_mm: f64,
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
    let (m, [ea, eb]) = rig_to_rig(
        (&rig_a, &a.rig_a, &a.image_a),
        (&rig_b, &a.rig_b, &a.image_b),
        &board,
    )
    .context("rig registration")?;
    println!("board pose RMS reprojection error: rig A {ea:.3} px, rig B {eb:.3} px");
    let text = matrix_text(&m);
    print!("rig B → rig A:\n{text}");
    write_all(&[(a.out.as_path(), text.into_bytes())])?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
