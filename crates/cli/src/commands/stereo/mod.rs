//! `rcvgrasp stereo …`: calibrate a camera pair, reconstruct a pair into a cloud, measure SGBM
//! against ground truth, register two rigs (needs the `stereo` feature: OpenCV).
pub mod calibrate;
pub mod disparity_error;
pub mod eval_render;
pub mod reconstruct;
pub mod register;
pub mod sgbm_args;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Chessboard image pairs → rig file (intrinsics, extrinsics, rectification, errors).
    Calibrate(calibrate::Args),
    /// A left/right pair + rig → point cloud (metres, left camera frame) and disparity map.
    Reconstruct(reconstruct::Args),
    /// SGBM disparity of a rectified pair against a ground-truth map (bad-1, bad-2, MAE).
    DisparityError(disparity_error::Args),
    /// Rig-to-rig transform from one chessboard seen by both rigs' left cameras.
    Register(register::Args),
    /// Two synthetic rigs per mesh → stereo cloud → depth, Chamfer and grasp precision figures.
    EvalRender(eval_render::Args),
}

pub fn run(a: Args) -> anyhow::Result<()> {
    match a.command {
        Command::Calibrate(a) => calibrate::run(a),
        Command::Reconstruct(a) => reconstruct::run(a),
        Command::DisparityError(a) => disparity_error::run(a),
        Command::Register(a) => register::run(a),
        Command::EvalRender(a) => eval_render::run(a),
    }
}

/// `--board 9x6`: inner corners, columns × rows.
pub fn parse_board(s: &str) -> Result<(u32, u32), String> {
    let (c, r) = s
        .split_once(['x', 'X', '×'])
        .ok_or_else(|| format!("'{s}': expected COLSxROWS inner corners, e.g. 9x6"))?;
    let n = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}': expected COLSxROWS inner corners, e.g. 9x6"))
    };
    Ok((n(c)?, n(r)?))
}
