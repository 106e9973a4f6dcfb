//! `rcvgrasp detect`: sensor data in, ranked collision-checked grasps out.
use super::{bounds, PairingArg, RankingArg, ScorerArgs, UnitsArg};

/// How contact centres are sampled.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplingArg {
    /// Farthest-point sampling (spread over the cloud).
    Fps,
    /// Uniformly at random.
    Uniform,
}

/// How patches are cut.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchModeArg {
    /// Resampled onto the training patch's grid and extent.
    Extent,
    /// The thesis: the 1 024 nearest points.
    Nearest,
}

/// One view or several.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewsArg {
    /// Single when the input has exactly one viewpoint (a depth image, an organised cloud).
    Auto,
    /// One camera: hypothesise each object's hidden side (a cloud without a viewpoint is taken as
    /// seen from its frame's origin).
    Single,
    /// Two-sided (fused views, meshes): no completion.
    Multi,
}

impl From<ViewsArg> for Views {
    fn from(v: ViewsArg) -> Self {
        match v {
            ViewsArg::Auto => Views::Auto,
            ViewsArg::Single => Views::Single,
            ViewsArg::Multi => Views::Multi,
        }
    }
}
use anyhow::Context;
use rcvgrasp_core::cloud::inputs::InputSet;
use rcvgrasp_core::cloud::PointCloud;
use rcvgrasp_core::detect::explain::explain_empty;
use rcvgrasp_core::detect::extract::ExtractMode;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::options::DetectOptions;
use rcvgrasp_core::detect::output::{graspgroup_npy, markers_ply, write_all, GraspReport};
use rcvgrasp_core::detect::pipeline::Detection;
use rcvgrasp_core::detect::sampling::Sampling;
use rcvgrasp_core::detect::views::Views;
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Point clouds, meshes or depth images: .ply .pcd .obj .stl .npy (N×3 or H×W×3), and with
    /// --intrinsics, depth images (.png 16-bit mm, .npy H×W metres). Several inputs are fused.
    #[arg(required_unless_present = "stereo")]
    pub inputs: Vec<PathBuf>,
    /// A stereo pair as RIG:LEFT:RIGHT (rig file from `stereo calibrate`, left and right image),
    /// repeatable: each is reconstructed and fused with one viewpoint per rig (needs the `stereo`
    /// feature). Their --extrinsic files (rig left camera → target) follow the inputs' ones.
    #[arg(long = "stereo")]
    pub stereo: Vec<String>,
    #[cfg(feature = "stereo")]
    #[command(flatten)]
    pub sgbm: super::stereo::sgbm_args::SgbmArgs,
    /// Camera intrinsics (3×3 text or a .intr JSON): makes .png/.npy inputs depth images.
    #[arg(long)]
    pub intrinsics: Option<PathBuf>,
    /// A sensor→target transform per input, in input order (then one per --stereo rig): 4 lines
    /// of 4 numbers, or an autolab `.tf` file (gqcnn / Dex-Net calibrations: from frame, to
    /// frame, translation, rotation rows); outputs are then in the target frame (name it with
    /// --frame).
    #[arg(long = "extrinsic")]
    pub extrinsics: Vec<PathBuf>,
    /// The depth image's object mask: a PNG of its size, 8- or 16-bit greyscale, 0 = background,
    /// any other value one object (GQ-CNN's segmask, a label image). Contacts go to the objects
    /// only; the background stays an obstacle. One depth image input only.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// Name of the output frame written into the JSON.
    #[arg(long, default_value = "input")]
    pub frame: String,
    /// Units of the input numbers: m, mm, or auto (mm when the extent is > 5 units, with a warning).
    #[arg(long, value_enum, default_value = "auto")]
    pub units: UnitsArg,
    /// Points sampled from a mesh input (1 000–5 000 000).
    #[arg(long, default_value_t = 100_000, value_parser = bounds::mesh_samples)]
    pub mesh_samples: usize,
    /// Gripper preset (piper, franka, robotiq-2f85) or a TOML file.
    #[arg(long, default_value = "piper")]
    pub gripper: String,
    /// Contact centres to sample (thesis: 200 for meshes, 150 on the robot; 2–2 000).
    #[arg(long, default_value_t = 200, value_parser = bounds::samples)]
    pub samples: usize,
    /// Contact sampling.
    #[arg(long, value_enum, default_value = "fps")]
    pub sampling: SamplingArg,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub scorer: ScorerArgs,
    /// Grasp-probability threshold.
    #[arg(long, default_value_t = 0.5)]
    pub threshold: f32,
    /// Grasps to output (1–1 000).
    #[arg(long, default_value_t = 10, value_parser = bounds::top)]
    pub top: usize,
    /// Candidate pairs: both (default: the union of the two), closing-line (each contact with the
    /// surfaces across its closing line) or all-samples (pairs among the sampled contacts, the thesis).
    #[arg(long, value_enum, default_value = "both")]
    pub pairing: PairingArg,
    /// With --pairing all-samples: score all ordered pairs (thesis protocol), not only the ones
    /// the gripper can span.
    #[arg(long)]
    pub all_pairs: bool,
    /// Order of the graspable candidates: friction-margin (default: the score times the chance
    /// that an unknown friction, 0.2–1.0, holds the pair) or score (the thesis).
    #[arg(long, value_enum, default_value = "friction-margin")]
    pub ranking: RankingArg,
    /// Patch extraction.
    #[arg(long, value_enum, default_value = "extent")]
    pub patch_mode: PatchModeArg,
    /// Voxel size for down-sampling in mm (0 disables).
    #[arg(long, default_value_t = 1.0)]
    pub voxel_mm: f32,
    /// Skip statistical outlier removal.
    #[arg(long)]
    pub keep_outliers: bool,
    /// Workspace crop box in metres: x0,y0,z0,x1,y1,z1 (comma-separated, negatives allowed).
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    pub crop: Option<Vec<f32>>,
    /// Remove the dominant plane (a table) with this inlier distance in mm. On a single view the
    /// plane stays an obstacle: no gripper part may cross it.
    #[arg(long)]
    pub remove_plane_mm: Option<f32>,
    /// The table plane when you know it: a,b,c,d of a x + b y + c z + d = 0 in the cloud's frame
    /// (metres, after --extrinsic). Used instead of finding the table (which fails when the camera
    /// is at table height and sees no table top); its points (within --remove-plane-mm, default
    /// 5) and those beyond it are removed, and on a single view it stays an obstacle.
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    pub support_plane: Option<Vec<f32>>,
    /// The direction against gravity in the cloud's frame (x,y,z, after --extrinsic), when known
    /// from a camera IMU or a calibrated mount: the table (as --remove-plane-mm, default band 5
    /// mm) is then found among planes within 10° of level with at most 1 % of the view below
    /// them (or a quarter, for a plane holding half the points), and when none holds 5 % of the
    /// points (a camera at table height sees no table top) it is put under the scene's lowest
    /// points. Crop away a level floor seen past the table's edge. Ignored with --support-plane.
    #[arg(long, value_delimiter = ',', num_args = 1, allow_hyphen_values = true)]
    pub up: Option<Vec<f32>>,
    /// One view (hidden sides hypothesised by mirror symmetry, marked in the output) or several.
    #[arg(long, value_enum, default_value = "auto")]
    pub views: ViewsArg,
    /// On a single view, use the observed surface only (no hypothesised hidden side).
    #[arg(long)]
    pub no_completion: bool,
    /// JSON output (schema in the README).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// graspnetAPI GraspGroup .npy output (N×17).
    #[arg(long)]
    pub graspgroup: Option<PathBuf>,
    /// PLY of the cloud with gripper markers coloured by score.
    #[arg(long)]
    pub ply: Option<PathBuf>,
    /// PNG picture of the cloud with the grasps drawn on it, seen from the sensor side.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Interactive 3-D page (one self-contained HTML file, opens offline in any browser): the
    /// cloud, each gripper's fingers and palm, contacts and normals, the list of grasps.
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Print per-stage timings.
    #[arg(long)]
    pub timings: bool,
}

/// The inputs of `a` as the library reads them (the file inputs, not the stereo pairs).
pub fn input_set(a: &Args) -> anyhow::Result<InputSet> {
    let extrinsics = if a.stereo.is_empty() {
        a.extrinsics.clone()
    } else {
        a.extrinsics[..a.extrinsics.len().min(a.inputs.len())].to_vec()
    };
    Ok(InputSet {
        paths: a.inputs.clone(),
        intrinsics: a.intrinsics.clone(),
        extrinsics,
        units: a.units.into(),
        mesh_samples: a.mesh_samples,
        seed: a.seed,
    })
}

/// Loads and fuses every input in the first input's (or the extrinsics' target) frame, printing
/// the loaders' warnings.
pub fn load_inputs(a: &Args) -> anyhow::Result<PointCloud> {
    let stereo = stereo_cloud(a)?;
    if a.inputs.is_empty() {
        if let Some(c) = stereo {
            return Ok(c);
        }
    }
    let (cloud, warnings) = input_set(a)?.load()?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(match stereo {
        Some(s) => rcvgrasp_core::cloud::io::fuse(vec![cloud, s]),
        None => cloud,
    })
}

/// The fused cloud of the `--stereo` pairs, `None` without any. Their extrinsics are the
/// `--extrinsic` files after the inputs' ones: one per input and rig, or none at all.
#[cfg(feature = "stereo")]
fn stereo_cloud(a: &Args) -> anyhow::Result<Option<PointCloud>> {
    use rcvgrasp_core::stereo::views::{stereo_cloud, StereoView};
    if a.stereo.is_empty() {
        return Ok(None);
    }
    let total = a.inputs.len() + a.stereo.len();
    if !a.extrinsics.is_empty() && a.extrinsics.len() != total {
        anyhow::bail!(
            "{} --extrinsic files for {} inputs and {} --stereo rigs: give one per input and rig (inputs first) or none",
            a.extrinsics.len(),
            a.inputs.len(),
            a.stereo.len()
        );
    }
    let mut views = Vec::with_capacity(a.stereo.len());
    for (i, spec) in a.stereo.iter().enumerate() {
        let mut v = StereoView::parse(spec)?;
        v.extrinsic = a.extrinsics.get(a.inputs.len() + i).cloned();
        views.push(v);
    }
    // Every rig of one run shares the SGBM flags; the width only matters for the OpenCV preset.
    let width = rcvgrasp_core::stereo::rig_file::Rig::load(&views[0].rig)?.image_size[0];
    let (cloud, timings) = stereo_cloud(&views, &a.sgbm.options(width))?;
    if a.timings {
        for (v, t) in views.iter().zip(timings) {
            let ms: Vec<String> = t.iter().map(|(s, ms)| format!("{s} {ms:.0} ms")).collect();
            println!("  stereo {}: {}", v.left.display(), ms.join(", "));
        }
    }
    Ok(Some(cloud))
}

#[cfg(not(feature = "stereo"))]
fn stereo_cloud(a: &Args) -> anyhow::Result<Option<PointCloud>> {
    if a.stereo.is_empty() {
        return Ok(None);
    }
    anyhow::bail!("--stereo needs a build with the `stereo` feature (OpenCV; see the README)")
}

/// A comma list given with exactly `N` numbers, as an array.
fn exactly<const N: usize>(v: &Option<Vec<f32>>) -> Option<[f32; N]> {
    v.as_deref().and_then(|v| v.try_into().ok())
}

/// The detection options of `a` as the library checks them.
pub fn options(a: &Args) -> DetectOptions {
    DetectOptions {
        samples: a.samples,
        sampling: match a.sampling {
            SamplingArg::Fps => Sampling::Farthest,
            SamplingArg::Uniform => Sampling::Uniform,
        },
        seed: a.seed,
        patch_mode: match a.patch_mode {
            PatchModeArg::Extent => ExtractMode::Extent,
            PatchModeArg::Nearest => ExtractMode::Nearest,
        },
        threshold: a.threshold,
        top: a.top,
        pairing: a.pairing.into(),
        all_pairs: a.all_pairs,
        ranking: a.ranking.into(),
        voxel_mm: a.voxel_mm,
        keep_outliers: a.keep_outliers,
        // `run` refuses any other count than six (crop), four (support plane) or three (up).
        crop: exactly(&a.crop),
        remove_plane_mm: a.remove_plane_mm,
        support_plane: exactly(&a.support_plane),
        up: exactly(&a.up),
        views: a.views.into(),
        completion: !a.no_completion,
    }
}

fn print_table(d: &Detection) {
    let single = d.single_view.is_some();
    println!(
        "{:>3}  {:>6}  {:>8}  {:>26}  {:>22}{}",
        "#",
        "score",
        "width mm",
        "position (m)",
        "approach",
        if single {
            "  contacts  obj  unseen"
        } else {
            ""
        }
    );
    for (k, g) in d.grasps.iter().enumerate() {
        let p = g.position;
        let x = g.approach;
        let extra = if single {
            let o = |b: bool| if b { 'o' } else { 'h' };
            format!(
                "  {}{}        {:>3}  {:>5.0} %",
                o(g.contacts_observed[0]),
                o(g.contacts_observed[1]),
                g.cluster.unwrap_or(0),
                100.0 * g.gripper_unobserved_fraction.unwrap_or(0.0)
            )
        } else {
            String::new()
        };
        println!(
            "{:>3}  {:>6.3}  {:>8.1}  ({:>7.4}, {:>7.4}, {:>7.4})  ({:>5.2}, {:>5.2}, {:>5.2}){extra}",
            k + 1,
            g.score,
            g.width * 1e3,
            p[0],
            p[1],
            p[2],
            x[0],
            x[1],
            x[2]
        );
    }
    if let Some(sv) = &d.single_view {
        println!(
            "single view from ({:.3}, {:.3}, {:.3}){}; table {}; contacts: o observed, h hypothesised; unseen = share of the gripper where the sensor did not look",
            sv.viewpoint[0],
            sv.viewpoint[1],
            sv.viewpoint[2],
            if sv.viewpoint_assumed { " (assumed: the input has no viewpoint)" } else { "" },
            if sv.support_plane.is_some() { "removed, kept as an obstacle" } else { "none removed" }
        );
        for c in &sv.clusters {
            let what = match &c.completion {
                None if !c.is_target() => "background of the mask: an obstacle only".to_string(),
                None => "not completed (--no-completion)".to_string(),
                Some(cc) if cc.completed => {
                    let mirror = match cc.plane.filter(|_| cc.mirrored) {
                        Some(p) => format!(
                            "mirror plane: {:.0} % of mirrored points hidden, {:.0} % contradicting the view",
                            100.0 * p.hidden,
                            100.0 * p.violation
                        ),
                        None => "no mirror plane".to_string(),
                    };
                    format!(
                        "{} hypothesised points ({mirror}; {} below the contour down to the table)",
                        cc.hypothesised_points, cc.support_wall_points
                    )
                }
                Some(cc) => format!("not completed: {}", cc.why_not.as_deref().unwrap_or("")),
            };
            let label = c
                .mask_label
                .filter(|&l| l != 0)
                .map_or(String::new(), |l| format!(" (mask label {l})"));
            println!(
                "  object {}{label}: {} observed points, {what}",
                c.id, c.observed_points
            );
        }
    }
    let s = &d.stats;
    println!(
        "{} points → {} used; {} contacts, {} patches ({} closing-line partners); {} of {} ordered pairs scored, {} graspable, {} after NMS, {} of {} tried collision-free",
        s.points_in, s.points_used, s.samples, s.patches, s.partners, s.pairs_scored, s.pairs_total, s.pairs_graspable, s.after_nms, s.collision_free, s.poses_tried
    );
}

/// Front, side and top views of the cloud with the grippers as shaded solids, the front one from
/// the first sensor (or from above one side), coloured by score.
pub fn picture(d: &Detection, gripper: &Gripper, path: &Path) -> anyhow::Result<()> {
    use crate::grasp_views::{gripper_solids, three_views, Legend};
    use crate::viewer::scene::{default_view, score_colour};
    let centre = rcvgrasp_core::geometry::mean(d.cloud.points.iter().copied());
    let (up, front) = default_view(&d.cloud.viewpoints, centre);
    let solids = gripper_solids(&d.grasps, gripper, |k| score_colour(d.grasps[k].score));
    let title = format!(
        "{} grasps, gripper {} (fingers and palm as checked for collision)",
        d.grasps.len(),
        gripper.name
    );
    three_views(
        path,
        &title,
        &d.cloud.points,
        &solids,
        up,
        front,
        &Legend::Score,
    )
}

/// The inputs as named in reports: the files, then each stereo spec.
fn input_names(a: &Args) -> Vec<String> {
    a.inputs
        .iter()
        .map(|p| p.display().to_string())
        .chain(a.stereo.iter().cloned())
        .collect()
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(c) = a.crop.as_ref().filter(|c| c.len() != 6) {
        anyhow::bail!(
            "--crop takes six numbers x0,y0,z0,x1,y1,z1, got {}",
            c.len()
        );
    }
    if let Some(p) = a.support_plane.as_ref().filter(|p| p.len() != 4) {
        anyhow::bail!(
            "--support-plane takes four numbers a,b,c,d (a x + b y + c z + d = 0), got {}",
            p.len()
        );
    }
    if let Some(u) = a.up.as_ref().filter(|u| u.len() != 3) {
        anyhow::bail!(
            "--up takes three numbers x,y,z (the direction against gravity), got {}",
            u.len()
        );
    }
    let gripper = Gripper::load(&a.gripper)?;
    let opts = options(&a);
    opts.config()?;
    let scorer = a
        .scorer
        .build(PatchSpec::default(), GraspConstraints::default())?;
    let mask = match &a.mask {
        Some(m) if !a.stereo.is_empty() => anyhow::bail!(
            "--mask belongs to one depth image; it cannot go with --stereo ({})",
            m.display()
        ),
        Some(m) => Some(input_set(&a)?.load_mask(m)?),
        None => None,
    };
    let cloud = load_inputs(&a)?;
    let d = opts
        .run_masked(cloud, mask, &gripper, scorer.as_ref())
        .with_context(|| format!("detection on {}", input_names(&a).join(", ")))?;
    print_table(&d);
    if d.grasps.is_empty() {
        if let Some(why) = explain_empty(&d.stats) {
            eprintln!("{why}");
        }
    }
    if a.timings {
        for (stage, ms) in &d.stats.timings_ms {
            println!("  {stage:<12} {ms:9.1} ms");
        }
    }
    let inputs = input_names(&a);
    let report = GraspReport::new(
        a.frame.clone(),
        inputs,
        scorer.name().to_string(),
        &gripper,
        &d.grasps,
        &d.stats,
    )
    .with_single_view(d.single_view.as_ref());
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(p) = &a.out {
        files.push((p, serde_json::to_vec_pretty(&report)?));
    }
    if let Some(p) = &a.graspgroup {
        files.push((p, graspgroup_npy(&d.grasps, &gripper)?));
    }
    if let Some(p) = &a.ply {
        files.push((p, markers_ply(&d.cloud, &d.grasps, &gripper)));
    }
    if let Some(p) = &a.png {
        // Drawn to a temporary file first: every output is complete before any is written.
        let tmp = std::env::temp_dir().join(format!("rcvgrasp-{}.png", std::process::id()));
        picture(&d, &gripper, &tmp)?;
        let bytes = std::fs::read(&tmp)?;
        let _ = std::fs::remove_file(&tmp);
        files.push((p, bytes));
    }
    if let Some(p) = &a.html {
        let inputs = a
            .inputs
            .iter()
            .map(|p| p.file_name().unwrap_or(p.as_os_str()).to_string_lossy())
            .chain(a.stereo.iter().map(|s| s.as_str().into()))
            .collect::<Vec<_>>()
            .join(", ");
        let page = crate::viewer::pages::detect_page(&d, &gripper, &inputs);
        files.push((p, crate::viewer::page_html(&page)?.into_bytes()));
    }
    write_all(&files)?;
    for (p, _) in &files {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
