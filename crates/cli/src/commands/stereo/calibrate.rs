//! `rcvgrasp stereo calibrate`: chessboard pairs → rig file.
use anyhow::{bail, Context};
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::stereo::calibrate::calibrate;
use rcvgrasp_core::stereo::chessboard::Board;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Left images: glob patterns or files (repeatable), sorted by name, paired in order with
    /// --right.
    #[arg(long, required = true, num_args = 1..)]
    pub left: Vec<String>,
    /// Right images, as --left.
    #[arg(long, required = true, num_args = 1..)]
    pub right: Vec<String>,
    /// Inner corners of the board, COLSxROWS.
    #[arg(long, default_value = "9x6", value_parser = super::parse_board)]
    pub board: (u32, u32),
    /// Side of one square (mm).
    #[arg(long, default_value_t = 25.0)]
    pub square_mm: f64,
    /// Rig file to write (TOML).
    #[arg(long)]
    pub out: PathBuf,
}

/// The files a list of globs or names stands for, each pattern's matches sorted by name; a
/// pattern matching nothing is an error naming it.
pub fn expand(patterns: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in patterns {
        if Path::new(p).is_file() {
            out.push(PathBuf::from(p));
            continue;
        }
        let mut m: Vec<PathBuf> = glob::glob(p)
            .with_context(|| format!("'{p}' is not a valid glob pattern"))?
            .filter_map(|e| e.ok())
            .filter(|p| p.is_file())
            .collect();
        if m.is_empty() {
            bail!("{p}: no such file, and as a glob pattern it matches no file");
        }
        m.sort();
        out.extend(m);
    }
    Ok(out)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let left = expand(&a.left)?;
    let right = expand(&a.right)?;
    if left.len() != right.len() {
        bail!(
            "{} left images for {} right images: calibration pairs them in order, give as many of each",
            left.len(),
            right.len()
        );
    }
    let board = Board {
        cols: a.board.0,
        rows: a.board.1,
        square_m: a.square_mm / 1000.0,
    };
    let pairs: Vec<_> = left.into_iter().zip(right).collect();
    let c = calibrate(&pairs, &board).context("stereo calibration")?;
    for w in &c.warnings {
        eprintln!("warning: pair dropped: {w}");
    }
    let r = &c.rig;
    let p = &r.provenance;
    println!(
        "{} of {} pairs used; RMS reprojection error: stereo {:.3} px, left {:.3} px, right {:.3} px",
        p.pairs_used.len(),
        pairs.len(),
        p.rms_px,
        p.rms_left_px,
        p.rms_right_px
    );
    println!(
        "mean epipolar (row) error after rectification: {:.3} px; baseline {:.1} mm",
        p.epipolar_error_px,
        1e3 * r.baseline_m()
    );
    for (name, k, d) in [("left", &r.k1, &r.d1), ("right", &r.k2, &r.d2)] {
        println!(
            "{name}: fx {:.2} fy {:.2} cx {:.2} cy {:.2}; D {:?}",
            k[0][0],
            k[1][1],
            k[0][2],
            k[1][2],
            d.iter()
                .map(|v| (v * 1e4).round() / 1e4)
                .collect::<Vec<_>>()
        );
    }
    write_all(&[(a.out.as_path(), r.to_toml().into_bytes())])?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
