//! `rcvgrasp render`: simulated depth images of a mesh (ray cast, with sensor noise) from the
//! thesis' two opposing viewpoints or a ring of N, written so `rcvgrasp detect` can read them back:
//! `depth_K.npy` (float32 metres, H×W, 0 = no reading), `K.txt`, `extrinsic_K.txt` (camera → mesh
//! frame) and the fused cloud `fused.ply`.
use anyhow::{bail, Context};
use rcvgrasp_core::cloud::io::{encode_npy_f32, encode_ply_ascii, load_mesh};
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::mechanics::MeshIndex;
use rcvgrasp_core::sensing::render::{depth_to_world_cloud, render_depth_noisy_indexed};
use rcvgrasp_core::sensing::{NoiseModel, SensorSetup};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Mesh to render (.ply with faces, .obj, .stl).
    #[arg(long)]
    pub mesh: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// 2: the thesis' opposing pair (front/back, 15° up); other N: a ring around the object.
    #[arg(long, default_value_t = 2, value_parser = super::bounds::views)]
    pub views: usize,
    /// Camera distance from the bounding-box centre (m).
    #[arg(long, default_value_t = 0.5)]
    pub distance: f32,
    /// Elevation of a ring of N ≠ 2 views (degrees).
    #[arg(long, default_value_t = 15.0)]
    pub elevation_deg: f32,
    /// Image width in pixels (16–8 192).
    #[arg(long, default_value_t = 640, value_parser = super::bounds::image_side)]
    pub width: usize,
    /// Image height in pixels (16–8 192).
    #[arg(long, default_value_t = 480, value_parser = super::bounds::image_side)]
    pub height: usize,
    #[arg(long, default_value_t = 615.0)]
    pub fx: f32,
    /// Defaults to fx.
    #[arg(long)]
    pub fy: Option<f32>,
    /// Defaults to the image centre.
    #[arg(long)]
    pub cx: Option<f32>,
    #[arg(long)]
    pub cy: Option<f32>,
    /// Constant depth noise σ (mm).
    #[arg(long, default_value_t = 0.5)]
    pub noise_sigma_mm: f32,
    /// Depth noise growing with depth²: σ(z) = sigma + this · z² (mm per m²).
    #[arg(long, default_value_t = 1.5)]
    pub noise_quadratic_mm: f32,
    /// Surfaces seen at more than this incidence are lost (degrees; 90 keeps all).
    #[arg(long, default_value_t = 75.0)]
    pub dropout_deg: f32,
    /// Depth quantisation step (mm; 0 = none).
    #[arg(long, default_value_t = 0.5)]
    pub quantisation_mm: f32,
    /// Units of the mesh file: m, mm, or auto.
    #[arg(long, value_enum, default_value = "auto")]
    pub units: super::UnitsArg,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Render two opposing synthetic stereo rigs instead of depth views: grey left/right PNGs of
    /// the textured, Lambertian-shaded mesh on a textured table, their exact rig files,
    /// rig → mesh extrinsics and the true left depth (`rig_{0,1}/`), for `stereo reconstruct` and
    /// `detect --stereo`. Uses the --stereo-* flags, --distance and --seed.
    #[arg(long)]
    pub stereo: bool,
    /// Stereo image width (the thesis' Raspberry Pi HQ cameras: 1920 × 1080).
    #[arg(long, default_value_t = 1920, value_parser = super::bounds::image_side)]
    pub stereo_width: usize,
    #[arg(long, default_value_t = 1080, value_parser = super::bounds::image_side)]
    pub stereo_height: usize,
    /// Stereo focal length (px).
    #[arg(long, default_value_t = 1400.0)]
    pub stereo_focal_px: f32,
    /// Stereo baseline (mm).
    #[arg(long, default_value_t = 60.0)]
    pub baseline_mm: f32,
    /// Sensor noise σ of the stereo images (grey levels of 255).
    #[arg(long, default_value_t = 2.0)]
    pub noise_grey: f32,
}

/// `--stereo`: both rigs' files under `out/rig_{0,1}/`, written only once both are rendered.
fn run_stereo(a: &Args, mesh: &rcvgrasp_core::mesh::TriMesh) -> anyhow::Result<()> {
    use rcvgrasp_core::sensing::stereo_render::{render_stereo_rigs, StereoSetup};
    let setup = StereoSetup {
        width: a.stereo_width,
        height: a.stereo_height,
        f: a.stereo_focal_px,
        baseline: a.baseline_mm / 1000.0,
        distance: a.distance,
        noise_grey: a.noise_grey,
        seed: a.seed,
    };
    let shots = render_stereo_rigs(mesh, &setup)?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let d = a.out.join(format!("rig_{i}"));
        std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
        let seen = s.object.iter().filter(|&&o| o).count();
        eprintln!(
            "rig {i}: {seen} left pixels see the object, camera at {:?}",
            [s.pose[0][3], s.pose[1][3], s.pose[2][3]]
        );
        files.extend(s.files(&d));
    }
    let refs: Vec<(&Path, Vec<u8>)> = files
        .iter_mut()
        .map(|(p, b)| (p.as_path(), std::mem::take(b)))
        .collect();
    write_all(&refs)?;
    eprintln!("wrote two stereo rigs to {}", a.out.display());
    Ok(())
}

/// The sensor the flags describe.
pub fn setup(a: &Args) -> anyhow::Result<SensorSetup> {
    let mm = |v: f32, name: &str| -> anyhow::Result<f32> {
        if !(v.is_finite() && v >= 0.0) {
            bail!("--{name} must be a number ≥ 0, got {v}");
        }
        Ok(v / 1000.0)
    };
    let q = mm(a.quantisation_mm, "quantisation-mm")?;
    Ok(SensorSetup {
        width: a.width,
        height: a.height,
        fx: a.fx,
        fy: a.fy.unwrap_or(a.fx),
        cx: a.cx.unwrap_or((a.width as f32 - 1.0) / 2.0),
        cy: a.cy.unwrap_or((a.height as f32 - 1.0) / 2.0),
        distance: a.distance,
        elevation_deg: a.elevation_deg,
        noise: NoiseModel {
            sigma: mm(a.noise_sigma_mm, "noise-sigma-mm")?,
            sigma_quadratic: mm(a.noise_quadratic_mm, "noise-quadratic-mm")?,
            grazing_dropout_deg: a.dropout_deg,
            quantisation: (q > 0.0).then_some(q),
            seed: a.seed,
        },
    })
}

/// Rows of numbers, one line each (shortest round-trip formatting).
fn matrix_text<const C: usize>(rows: &[[f32; C]]) -> Vec<u8> {
    let mut s = String::new();
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| v.to_string()).collect();
        let _ = writeln!(s, "{}", line.join(" "));
    }
    s.into_bytes()
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let units = a.units.into();
    let setup = setup(&a)?;
    let mesh = load_mesh(&a.mesh, units)?;
    if a.stereo {
        std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
        return run_stereo(&a, &mesh);
    }
    let cams = setup.cameras(&mesh, a.views)?;
    let index = MeshIndex::new(&mesh)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![(a.out.join("K.txt"), matrix_text(&setup.k()))];
    let mut fused = Vec::new();
    for (i, cam) in cams.iter().enumerate() {
        // View i uses seed + i, as `render_fused` does.
        let noise = NoiseModel {
            seed: setup.noise.seed.wrapping_add(i as u64),
            ..setup.noise
        };
        let depth = render_depth_noisy_indexed(&index, cam, &noise)?;
        let hits = depth.iter().filter(|&&z| z > 0.0).count();
        fused.extend(depth_to_world_cloud(&depth, cam)?.points);
        eprintln!(
            "view {i}: {hits} pixels see the mesh, camera at {:?}",
            cam.centre()
        );
        files.push((
            a.out.join(format!("depth_{i}.npy")),
            encode_npy_f32(&[cam.height, cam.width], &depth),
        ));
        files.push((
            a.out.join(format!("extrinsic_{i}.txt")),
            matrix_text(&cam.pose),
        ));
    }
    if fused.is_empty() {
        bail!(
            "no view sees the mesh: is it in metres (try --units mm) and within {} m?",
            a.distance
        );
    }
    let comment = "rcvgrasp render: fused views, mesh frame, metres";
    files.push((
        a.out.join("fused.ply"),
        encode_ply_ascii(comment, &fused, None),
    ));
    let refs: Vec<(&Path, Vec<u8>)> = files
        .iter_mut()
        .map(|(p, b)| (p.as_path(), std::mem::take(b)))
        .collect();
    write_all(&refs)?;
    eprintln!(
        "wrote {} views and {} fused points to {}",
        cams.len(),
        fused.len(),
        a.out.display()
    );
    Ok(())
}
