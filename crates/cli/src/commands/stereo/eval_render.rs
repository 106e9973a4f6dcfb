//! `rcvgrasp stereo eval-render`: the stereo path end to end on meshes — two opposing synthetic
//! rigs per mesh, reconstructed, fused, checked against the truth and through the object
//! protocol beside the rendered-depth two-view cloud.
use super::sgbm_args::SgbmArgs;
use crate::commands::eval_objects::{find_meshes, stem};
use crate::commands::ModelArgs;
use anyhow::Context;
use rcvgrasp_core::cloud::io::{load_mesh, Units};
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::object_eval::{ProtocolConfig, HEADLINE_MU};
use rcvgrasp_core::sensing::stereo_render::StereoSetup;
use rcvgrasp_core::stereo::eval_render::{evaluate_stereo_object, StereoObjectResult};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of meshes (.ply/.obj/.stl, searched recursively; units auto).
    #[arg(long)]
    pub meshes: PathBuf,
    /// Report folder: report.md, report.json and each object's rendered rigs.
    #[arg(long)]
    pub out: PathBuf,
    /// Image width and height of the synthetic cameras.
    #[arg(long, default_value_t = 1920)]
    pub width: usize,
    #[arg(long, default_value_t = 1080)]
    pub height: usize,
    /// Focal length (px).
    #[arg(long, default_value_t = 1400.0)]
    pub focal_px: f32,
    /// Baseline (mm).
    #[arg(long, default_value_t = 60.0)]
    pub baseline_mm: f32,
    /// Grey-level noise σ (of 255).
    #[arg(long, default_value_t = 2.0)]
    pub noise_grey: f32,
    /// Contact samples of the object protocol.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    #[arg(long, default_value = "piper")]
    pub gripper: String,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub sgbm: SgbmArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

fn p10(r: &rcvgrasp_core::object_eval::MethodResult) -> String {
    r.precision(10, HEADLINE_MU)
        .map_or("–".into(), |p| format!("{:.0} %", 100.0 * p))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let meshes = find_meshes(&a.meshes)?;
    anyhow::ensure!(!meshes.is_empty(), "no meshes under {}", a.meshes.display());
    let gripper = Gripper::load(&a.gripper)?;
    let model = a.model.load()?;
    let spec = *model.spec();
    let mut cfg = ProtocolConfig::default();
    cfg.detect.samples = a.samples;
    cfg.detect.seed = a.seed;
    let setup = StereoSetup {
        width: a.width,
        height: a.height,
        f: a.focal_px,
        baseline: a.baseline_mm / 1000.0,
        noise_grey: a.noise_grey,
        seed: a.seed,
        ..Default::default()
    };
    let opts = a.sgbm.options(a.width as u32);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut rows: Vec<StereoObjectResult> = Vec::new();
    for path in &meshes {
        let name = stem(path);
        let mesh = load_mesh(path, Units::Auto)?;
        let r = evaluate_stereo_object(
            &mesh,
            &name,
            &setup,
            &opts,
            &model,
            &spec,
            &gripper,
            &cfg,
            &a.out.join(&name),
        )
        .with_context(|| format!("{}", path.display()))?;
        eprintln!(
            "{name}: depth median {:.2}/{:.2} mm, valid {:.1}/{:.1} %, chamfer {:.2} mm, P@10 stereo {} rendered {}, reconstruct {:.0}/{:.0} ms",
            r.depth[0].median_mm,
            r.depth[1].median_mm,
            r.depth[0].valid_pct,
            r.depth[1].valid_pct,
            r.chamfer.chamfer_mm,
            p10(&r.stereo),
            p10(&r.rendered),
            r.reconstruct_ms[0],
            r.reconstruct_ms[1]
        );
        rows.push(r);
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Synthetic stereo rigs: {}×{}, f = {} px, baseline {} mm, grey noise σ = {}, two opposing rigs at 0.5 m; SGBM {:?}; depth range {}–{} m; {} contact samples, model {}.\n",
        a.width, a.height, a.focal_px, a.baseline_mm, a.noise_grey, opts.sgbm, opts.range.min_m, opts.range.max_m, a.samples, a.model.describe()
    );
    let _ = writeln!(md, "| object | depth error median (mm, rig 0 / 1) | p90 (mm) | valid object pixels (%) | fused object points | Chamfer (mm): accuracy / completeness / mean | P@10 μ=0.5 stereo | P@10 μ=0.5 rendered depth | reconstruct (ms per pair) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.1} / {:.1} | {} | {:.2} / {:.2} / {:.2} | {} | {} | {:.0} / {:.0} |",
            r.object,
            r.depth[0].median_mm,
            r.depth[1].median_mm,
            r.depth[0].p90_mm,
            r.depth[1].p90_mm,
            r.depth[0].valid_pct,
            r.depth[1].valid_pct,
            r.object_points,
            r.chamfer.accuracy_mm,
            r.chamfer.completeness_mm,
            r.chamfer.chamfer_mm,
            p10(&r.stereo),
            p10(&r.rendered),
            r.reconstruct_ms[0],
            r.reconstruct_ms[1]
        );
    }
    let n = rows.len() as f64;
    let mean =
        |f: &dyn Fn(&StereoObjectResult) -> Option<f64>| rows.iter().filter_map(f).sum::<f64>() / n;
    let _ = writeln!(
        md,
        "| **mean** | {:.2} | {:.2} | {:.1} | | {:.2} (mean) | {:.0} % | {:.0} % | {:.0} |",
        mean(&|r| Some((r.depth[0].median_mm + r.depth[1].median_mm) / 2.0)),
        mean(&|r| Some((r.depth[0].p90_mm + r.depth[1].p90_mm) / 2.0)),
        mean(&|r| Some((r.depth[0].valid_pct + r.depth[1].valid_pct) / 2.0)),
        mean(&|r| Some(r.chamfer.chamfer_mm)),
        100.0 * mean(&|r| r.stereo.precision(10, HEADLINE_MU)),
        100.0 * mean(&|r| r.rendered.precision(10, HEADLINE_MU)),
        mean(&|r| Some((r.reconstruct_ms[0] + r.reconstruct_ms[1]) / 2.0)),
    );
    print!("{md}");
    let json = serde_json::to_vec_pretty(&rows)?;
    let (mdp, jp) = (a.out.join("report.md"), a.out.join("report.json"));
    write_all(&[(mdp.as_path(), md.into_bytes()), (jp.as_path(), json)])?;
    eprintln!("wrote {} and {}", mdp.display(), jp.display());
    Ok(())
}
