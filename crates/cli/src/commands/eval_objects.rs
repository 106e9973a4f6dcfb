//! `rcvgrasp eval-objects`: the object-level protocol on every mesh of a folder — the learned
//! model, the analytic scorer and the antipodal sampler, each on mesh-sampled and rendered two-view
//! clouds — plus ACRONYM agreement; writes `report.md`, `report.json` and PNG figures. The measuring
//! lives in `rcvgrasp_core::object_eval`; this file orchestrates and writes files.
use super::{progress_bar, ModelArgs, ModelChoice, PairingArg, RankingArg};
use crate::grasp_views::{gripper_solids, three_views, Legend};
use crate::plots::{grouped_bars, histograms, line_panels, Series};
use crate::viewer::pages::write_object_page;
use crate::viewer::scene::{INVALID_COLOUR, VALID_COLOUR};
use anyhow::{bail, Context};
use rcvgrasp_core::cloud::io::{load_mesh, load_mesh_with_warnings, Units};
use rcvgrasp_core::datasets::load_acronym_npy;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::geometry::P3;
use rcvgrasp_core::mesh::TriMesh;
use rcvgrasp_core::object_eval::protocol_notes::protocol_notes;
use rcvgrasp_core::object_eval::simulate_results;
use rcvgrasp_core::object_eval::summary::{ObjectReport, REPORT_SCHEMA};
use rcvgrasp_core::object_eval::{
    acronym_patches, agreement, evaluate_method, means, mu_key, AcronymAgreement, EvalReport,
    MeshTruth, Method, MethodResult, ProtocolConfig, HEADLINE_MU, THESIS_TABLE_4_1,
};
use rcvgrasp_core::scorer::{AnalyticScorer, PairScorer};
use rcvgrasp_core::sensing::{mesh_cloud, rendered_cloud, CloudKind, SensorSetup};
use rcvgrasp_core::simulation::{Actuation, Outcome, SimConfig, SimObject};
use rcvgrasp_core::{GraspConstraints, PatchSpec};
use rcvgrasp_model::{LearnedScorer, ShippedModel};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the development data keeps the ACRONYM mug.
/// (relative to the repository root: `shared/` sits beside the checkout).
pub const DEFAULT_ACRONYM: &str = "../shared/data/grasps/acronym";
/// The files `--acronym` must hold.
const ACRONYM_FILES: [&str; 3] = [
    "Mug_scaled_metres.ply",
    "Mug_grasps_transforms.npy",
    "Mug_grasps_success.npy",
];
/// Points drawn in the object pictures (more only blackens them and grows the PNG).
const PICTURE_POINTS: usize = 12_000;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder searched recursively for meshes (.ply with faces, .obj, .stl; mm detected by size).
    #[arg(long)]
    pub meshes: PathBuf,
    /// Output folder for report.md, report.json and the PNGs (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Gripper preset (piper, franka, robotiq-2f85) or a TOML file.
    #[arg(long, default_value = "piper")]
    pub gripper: String,
    /// Contact centres per cloud (thesis: 200; 2–2 000).
    #[arg(long, default_value_t = 200, value_parser = super::bounds::samples)]
    pub samples: usize,
    /// Points sampled from each mesh for the mesh cloud (1 000–5 000 000).
    #[arg(long, default_value_t = 100_000, value_parser = super::bounds::mesh_samples)]
    pub mesh_points: usize,
    /// ACRONYM folder (Mug_scaled_metres.ply, Mug_grasps_{transforms,success}.npy); by default
    /// the development data's, when it exists.
    #[arg(long)]
    pub acronym: Option<PathBuf>,
    /// Smoke test: 60 samples, 30 000 mesh points, coarser truth, 400 ACRONYM grasps.
    #[arg(long)]
    pub quick: bool,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Candidate pairs: both (default: the union of the two), closing-line (each contact with the
    /// surfaces across its closing line) or all-samples (pairs among the sampled contacts, the thesis).
    #[arg(long, value_enum, default_value = "both")]
    pub pairing: PairingArg,
    /// Order of the graspable candidates: friction-margin (default) or score (the thesis).
    #[arg(long, value_enum, default_value = "friction-margin")]
    pub ranking: RankingArg,
    /// Also simulate every returned grasp (close, lift, shake on the true mesh, as `rcvgrasp
    /// simulate`): simulated success@1/@5/@10 beside force closure and a figure per object of
    /// which of the top 10 held. Needs the gripper's force limit and closing speed.
    #[arg(long, conflicts_with = "single_view")]
    pub sim: bool,
    /// Instead: single views (one camera at 0°, 30°, 60° elevation × 4 azimuths, object on a
    /// table), the model with completion and the antipodal sampler observed-only and completed;
    /// writes single_view.md and single_view.json.
    #[arg(long)]
    pub single_view: bool,
}

/// Mesh files under `dir`, recursively, sorted by path.
pub fn find_meshes(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))?;
        for e in entries {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(
                p.extension()
                    .and_then(|e| e.to_str())
                    .map(|e| e.to_ascii_lowercase())
                    .as_deref(),
                Some("ply" | "obj" | "stl")
            ) {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

pub fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".into())
}

/// Every `step`-th point, about `n` of them.
fn thin(points: &[P3], n: usize) -> Vec<P3> {
    let step = (points.len() / n.max(1)).max(1);
    points.iter().step_by(step).copied().collect()
}

/// Look along the mesh's thinnest bounding-box axis (flat tools from above, boxes from the side),
/// with the longest remaining axis up.
fn picture_view(mesh: &TriMesh) -> (P3, P3) {
    let (lo, hi) = mesh.bounds().unwrap_or_default();
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| ext[a].total_cmp(&ext[b]));
    let axis = |k: usize, s: f32| {
        let mut v = [0.0; 3];
        v[k] = s;
        v
    };
    (axis(order[0], -1.0), axis(order[2], 1.0))
}

/// `path` as the reports record it: relative to the `--meshes` folder it was found under (not
/// the absolute path of the machine that ran it).
fn report_path(path: &Path, meshes: &Path) -> String {
    path.strip_prefix(meshes)
        .unwrap_or(path)
        .display()
        .to_string()
}

/// One object: truth, both clouds, every method; failures are recorded, not fatal.
#[allow(clippy::too_many_arguments)]
fn evaluate_object(
    path: &Path,
    meshes: &Path,
    methods: &[Method],
    spec: &PatchSpec,
    gripper: &Gripper,
    cfg: &ProtocolConfig,
    sensor: &SensorSetup,
    mesh_points: usize,
    seed: u64,
    sim: Option<&Simulation>,
    out: &Path,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<ObjectReport> {
    let name = stem(path);
    let (mesh, warnings) = load_mesh_with_warnings(path, Units::Auto)?;
    for w in warnings {
        // Printed even when the bar is hidden (stderr not a terminal), as `detect` prints it.
        bar.suspend(|| eprintln!("warning: {w}"));
    }
    let truth = MeshTruth::new(&mesh, gripper, cfg, seed)
        .with_context(|| format!("{name}: ground truth"))?;
    bar.inc(1);
    let mut report = ObjectReport {
        object: name.clone(),
        mesh: report_path(path, meshes),
        graspable_surface_fraction: truth.surface.fraction(),
        results: Vec::new(),
        errors: Vec::new(),
    };
    let (view, up) = picture_view(&mesh);
    for kind in CloudKind::ALL {
        let cloud = match kind {
            CloudKind::Mesh => mesh_cloud(&mesh, mesh_points, seed),
            CloudKind::Rendered => rendered_cloud(&mesh, sensor, seed),
            CloudKind::Stereo => unreachable!("CloudKind::ALL has no stereo cloud"),
        };
        let cloud = match cloud {
            Ok(c) => c,
            Err(e) => {
                report.errors.push(format!("{}: {e}", kind.name()));
                bar.inc(methods.len() as u64);
                continue;
            }
        };
        for m in methods {
            match evaluate_method(&cloud, kind, &truth, m, spec, gripper, cfg) {
                Ok(r) => report.results.push(r),
                Err(e) => report
                    .errors
                    .push(format!("{} / {}: {e}", kind.name(), m.name())),
            }
            bar.inc(1);
        }
        if kind == CloudKind::Rendered {
            let file = out.join(format!("{name}_grasps.html"));
            if let Err(e) = write_object_page(&file, &report, kind, &cloud, gripper, (view, up)) {
                report
                    .errors
                    .push(format!("{}: 3-D page: {e:#}", kind.name()));
            }
        }
        // One picture per object, of the realistic case (keeps the report folder small).
        if let Some(r) = report
            .result(kind, "model")
            .filter(|_| kind == CloudKind::Rendered)
        {
            let valid = |k: usize| r.grasps.get(k).is_some_and(|g| g.check.valid(HEADLINE_MU));
            let colour = |k| {
                if valid(k) {
                    VALID_COLOUR
                } else {
                    INVALID_COLOUR
                }
            };
            let file = out.join(format!("{name}_grasps.png"));
            let title = format!(
                "{name} ({} cloud): model top {} grasps, valid at μ = {HEADLINE_MU} on the true mesh",
                kind.name(),
                r.detected.len()
            );
            if let Err(e) = three_views(
                &file,
                &title,
                &thin(&cloud.points, PICTURE_POINTS),
                &gripper_solids(&r.detected, gripper, colour),
                up,
                view,
                &Legend::Validity,
            ) {
                report.errors.push(format!("{}: picture: {e}", kind.name()));
            }
        }
    }
    if let Some(sim) = sim {
        let t = Instant::now();
        match simulate_object(&mesh, &truth, gripper, sim, &mut report) {
            Ok(trials) => {
                let s = t.elapsed().as_secs_f64();
                sim.trials
                    .fetch_add(trials, std::sync::atomic::Ordering::Relaxed);
                sim.millis
                    .fetch_add((1e3 * s) as u64, std::sync::atomic::Ordering::Relaxed);
                bar.println(format!("{name}: {trials} trials simulated in {s:.1} s"));
                plot_simulated(&report, out)?;
            }
            Err(e) => report.errors.push(format!("simulation: {e:#}")),
        }
    }
    let names: Vec<String> = methods.iter().map(|m| m.name()).collect();
    plot_object(&report, &names, out)?;
    Ok(report)
}

/// What `--sim` needs: the trial's settings, the gripper's actuation, and what it cost.
struct Simulation {
    cfg: SimConfig,
    act: Actuation,
    trials: std::sync::atomic::AtomicUsize,
    millis: std::sync::atomic::AtomicU64,
}

/// Every returned grasp of every method and cloud on this object, as one parallel batch.
fn simulate_object(
    mesh: &TriMesh,
    truth: &MeshTruth,
    gripper: &Gripper,
    sim: &Simulation,
    report: &mut ObjectReport,
) -> anyhow::Result<usize> {
    let object = SimObject::with_shape(mesh, sim.cfg.density_kg_m3, sim.cfg.object_shape)?;
    Ok(simulate_results(
        &mut report.results,
        &object,
        &truth.index,
        gripper,
        sim.act,
        &sim.cfg,
    )?)
}

/// `{object}_simulated.png`: which of each method's top 10 held, per cloud.
fn plot_simulated(o: &ObjectReport, out: &Path) -> anyhow::Result<()> {
    let colour = |oc: &Outcome| match oc {
        Outcome::Held => plotters::style::RGBColor(44, 160, 44),
        Outcome::Dropped => plotters::style::RGBColor(255, 127, 14),
        Outcome::Missed => plotters::style::RGBColor(214, 39, 40),
        Outcome::Collision => plotters::style::RGBColor(150, 150, 150),
    };
    let rows: Vec<(String, Vec<plotters::style::RGBColor>)> = o
        .results
        .iter()
        .filter_map(|r| {
            let s = r.simulated.as_ref()?;
            Some((
                format!("{} ({})", r.method, r.cloud.name()),
                s.outcomes.iter().map(colour).collect(),
            ))
        })
        .collect();
    if rows.is_empty() {
        return Ok(());
    }
    crate::plots::outcome_grid(
        &out.join(format!("{}_simulated.png", o.object)),
        &format!(
            "{}: top 10 in simulation (green held, orange dropped, red missed, grey collision, white not returned)",
            o.object
        ),
        &rows,
        10,
    )
}

/// The simulated trial in words, from its configuration.
fn simulation_note(sim: &Simulation, gripper: &Gripper) -> String {
    let c = &sim.cfg;
    format!(
        "Simulated success (--sim): every returned grasp tried in rapier3d on the true mesh \
         ({:?} contact shape, {} kg/m³): `{}` gripper ({} N per finger, {} m/s per finger), \
         μ = {}, jaws open at the grasp, close without gravity until both fingers stall, lift \
         {} m in {} s, hold {} s, then {} shake stages ({}); held = touching both pads after the \
         last. Physics step {:.2} ms with {} solver substep(s) of {} Gauss–Seidel passes.",
        c.object_shape,
        c.density_kg_m3,
        gripper.name,
        sim.act.force_limit_n,
        sim.act.closing_speed_m_s,
        c.friction,
        c.lift_m,
        c.lift_s,
        c.hold_s,
        c.shake.len(),
        c.shake
            .iter()
            .map(|s| s.label())
            .collect::<Vec<_>>()
            .join(", "),
        1e3 * c.dt_s,
        c.solver_iterations,
        c.pgs_iterations
    )
}

/// Per-object precision bars (μ = 0.5) and pair-score histograms.
fn plot_object(o: &ObjectReport, methods: &[String], out: &Path) -> anyhow::Result<()> {
    // Groups are k (grouped_bars labels every other group: P@5 is the unlabelled middle one),
    // bars are method × cloud.
    let labels: Vec<String> = [1, 5, 10].iter().map(|k| format!("P@{k}")).collect();
    let names: Vec<String> = CloudKind::ALL
        .iter()
        .flat_map(|c| methods.iter().map(move |m| format!("{m} ({})", c.name())))
        .collect();
    let series: Vec<(&str, Vec<f64>)> = CloudKind::ALL
        .iter()
        .flat_map(|&c| methods.iter().map(move |m| (c, m.as_str())))
        .zip(&names)
        .map(|((c, m), n)| {
            let v = [1, 5, 10]
                .iter()
                .map(|&k| {
                    o.result(c, m)
                        .and_then(|r| r.precision(k, HEADLINE_MU))
                        .unwrap_or(0.0)
                })
                .collect();
            (n.as_str(), v)
        })
        .collect();
    grouped_bars(
        &out.join(format!("{}_precision.png", o.object)),
        &format!(
            "{}: physically valid grasps among the top 1 / 5 / 10 (μ = 0.5)",
            o.object
        ),
        "precision",
        &labels,
        &series,
    )?;
    let scored: Vec<&MethodResult> = o
        .results
        .iter()
        .filter(|r| !r.pair_scores.is_empty())
        .collect();
    if scored.is_empty() {
        return Ok(());
    }
    let names: Vec<String> = scored
        .iter()
        .map(|r| format!("{} ({})", r.method, r.cloud.name()))
        .collect();
    let lines: Vec<Series> = scored
        .iter()
        .zip(&names)
        .map(|(r, n)| (n.as_str(), score_histogram(&r.pair_scores)))
        .collect();
    line_panels(
        &out.join(format!("{}_scores.png", o.object)),
        &[(
            &format!("{}: scores of all ordered pairs", o.object),
            "score (grasp probability)",
            "fraction of pairs (log)",
            lines,
            true,
        )],
    )
}

/// 20-bin histogram of scores in [0, 1] as fractions; empty bins are NaN so a log axis skips them
/// (almost every pair scores near 0, which a linear axis turns into one spike).
fn score_histogram(v: &[f32]) -> Vec<(f64, f64)> {
    let bins = 20;
    let mut h = vec![0usize; bins];
    for &x in v {
        h[((x.clamp(0.0, 1.0) * bins as f32) as usize).min(bins - 1)] += 1;
    }
    let total = v.len().max(1) as f64;
    h.iter()
        .enumerate()
        .map(|(i, &c)| {
            (
                (i as f64 + 0.5) / bins as f64,
                if c == 0 { f64::NAN } else { c as f64 / total },
            )
        })
        .collect()
}

/// ACRONYM agreement of every scorer and of the analytic force-closure check.
fn acronym(
    dir: &Path,
    scorers: &[&dyn PairScorer],
    spec: &PatchSpec,
    quick: bool,
    seed: u64,
    out: &Path,
) -> anyhow::Result<(Vec<AcronymAgreement>, String)> {
    let started = Instant::now();
    let [mesh_file, transforms, success] = ACRONYM_FILES.map(|f| dir.join(f));
    let mesh = load_mesh(mesh_file, Units::Metres)?;
    let (mut t, mut ok) = load_acronym_npy(transforms, success)?;
    if quick {
        t.truncate(400);
        ok.truncate(400);
    }
    let samples = if quick { 60_000 } else { 150_000 };
    let prep = acronym_patches(&mesh, &t, &ok, spec, samples, seed)?;
    let d_min = GraspConstraints::default().d_min;
    let mut out_rows = Vec::new();
    let mut model_scores = None;
    for s in scorers {
        let scores = prep.score(*s)?;
        out_rows.push(agreement(s.name(), &scores, &ok, 0.5)?);
        if s.name() == "model" {
            model_scores = Some(scores);
        }
    }
    let fc_threshold = HEADLINE_MU.atan().cos();
    out_rows.push(agreement(
        "force closure μ=0.5 (mesh contacts)",
        &prep.force_closure_scores(),
        &ok,
        fc_threshold,
    )?);
    if let Some(scores) = model_scores {
        let split = |want: bool| -> Vec<f32> {
            scores
                .iter()
                .zip(&ok)
                .filter(|(_, &l)| l == want)
                .filter_map(|(s, _)| *s)
                .collect()
        };
        histograms(
            &out.join("acronym_model_scores.png"),
            "ACRONYM mug: model scores by FleX outcome",
            &[("success", split(true)), ("failure", split(false))],
        )?;
    }
    let note = format!(
        "ACRONYM mug: {} grasps ({} FleX successes); {} miss the mesh along the closing line, {} have a contact where no 20 mm patch could be cut (both unmapped: predicted negative for accuracy, left out of the AUC). Patches cut from {samples} mesh samples. Force closure uses cos(cone angle) > cos(atan 0.5). Of the mapped grasps, {} successes and {} failures have contacts closer than {:.0} mm (the thesis' Dmin: the scorers are trained to reject those, FleX's Panda has no minimum). {:.1} s.",
        t.len(),
        ok.iter().filter(|&&l| l).count(),
        prep.no_contacts,
        prep.no_patch,
        prep.mapped_narrower_than(d_min, true),
        prep.mapped_narrower_than(d_min, false),
        d_min * 1e3,
        started.elapsed().as_secs_f64()
    );
    Ok((out_rows, note))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    // An explicit ACRONYM folder is checked before the long per-object loop, not after it.
    if let Some(dir) = &a.acronym {
        for f in ACRONYM_FILES {
            if !dir.join(f).is_file() {
                bail!("--acronym {}: {f} is missing", dir.display());
            }
        }
    }
    let meshes = find_meshes(&a.meshes)?;
    if meshes.is_empty() {
        bail!("no .ply/.obj/.stl files under {}", a.meshes.display());
    }
    let gripper = Gripper::load(&a.gripper)?;
    let model = a.model.load()?;
    let spec = *model.spec();
    let analytic = AnalyticScorer::new(spec, GraspConstraints::default());
    let mut cfg = ProtocolConfig::default();
    cfg.detect.samples = a.samples;
    cfg.detect.seed = a.seed;
    cfg.detect.pairing = a.pairing.into();
    cfg.detect.ranking = a.ranking.into();
    let mut mesh_points = a.mesh_points;
    if a.quick {
        cfg.detect.samples = a.samples.min(60);
        cfg.true_normal_samples = 30_000;
        cfg.graspable_samples = 1500;
        mesh_points = mesh_points.min(30_000);
    }
    let sensor = SensorSetup::default();
    // A gripper without force limits is refused before the long per-object loop.
    let simulation = if a.sim {
        let cfg = SimConfig {
            friction: HEADLINE_MU,
            ..SimConfig::default()
        };
        cfg.validate()?;
        Some(Simulation {
            act: Actuation::from_gripper(&gripper, Path::new(&a.gripper))?,
            cfg,
            trials: Default::default(),
            millis: Default::default(),
        })
    } else {
        None
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    if a.single_view {
        return super::eval_single_view::run(
            &meshes,
            &a.meshes,
            &model,
            &spec,
            &gripper,
            cfg.detect.clone(),
            a.quick,
            &a.out,
        );
    }

    // The thesis reproduction runs beside any other model, so the report shows what changed.
    let thesis = match (&a.model.weights, a.model.model) {
        (None, ModelChoice::Thesis) => None,
        _ => Some(LearnedScorer::shipped(ShippedModel::Thesis)?.named("thesis model")),
    };
    let mut methods = vec![Method::Scorer(&model)];
    if let Some(t) = &thesis {
        methods.push(Method::Scorer(t));
    }
    methods.extend([Method::Scorer(&analytic), Method::Antipodal]);
    let steps_per_mesh = 1 + CloudKind::ALL.len() * methods.len();
    let bar = progress_bar((meshes.len() * steps_per_mesh) as u64, "eval-objects");
    let mut objects = Vec::new();
    for path in &meshes {
        let t = Instant::now();
        match evaluate_object(
            path,
            &a.meshes,
            &methods,
            &spec,
            &gripper,
            &cfg,
            &sensor,
            mesh_points,
            a.seed,
            simulation.as_ref(),
            &a.out,
            &bar,
        ) {
            Ok(o) => {
                bar.println(format!("{}: {:.0} s", o.object, t.elapsed().as_secs_f64()));
                objects.push(o);
            }
            Err(e) => bar.println(format!("warning: {} skipped: {e:#}", path.display())),
        }
    }
    bar.finish_and_clear();

    let acronym_dir = a.acronym.clone().or_else(|| {
        let d = PathBuf::from(DEFAULT_ACRONYM);
        d.is_dir().then_some(d)
    });
    let (acronym_rows, acronym_note) = match &acronym_dir {
        Some(dir) => {
            eprintln!("ACRONYM agreement on {} …", dir.display());
            let mut scorers: Vec<&dyn PairScorer> = vec![&model];
            if let Some(t) = &thesis {
                scorers.push(t);
            }
            scorers.push(&analytic);
            match acronym(dir, &scorers, &spec, a.quick, a.seed, &a.out) {
                Ok((rows, note)) => (rows, Some(note)),
                // An explicitly requested folder that cannot be read is an error; the default one
                // is optional.
                Err(e) if a.acronym.is_some() => {
                    return Err(e.context(format!("ACRONYM in {}", dir.display())))
                }
                Err(e) => (Vec::new(), Some(format!("ACRONYM skipped: {e:#}"))),
            }
        }
        None => (
            Vec::new(),
            Some("ACRONYM skipped: no folder given and the default one is absent.".into()),
        ),
    };

    let report = EvalReport {
        schema: REPORT_SCHEMA,
        protocol: {
            let mut notes = protocol_notes(&cfg, mesh_points, &sensor, &gripper);
            notes.insert(0, format!("Model weights: {}.", a.model.describe()));
            if let Some(sim) = &simulation {
                notes.push(simulation_note(sim, &gripper));
            }
            notes
        },
        means: means(&objects),
        objects,
        thesis_table_4_1: THESIS_TABLE_4_1.to_vec(),
        acronym: acronym_rows,
        acronym_note,
        runtime_s: started.elapsed().as_secs_f64(),
    };
    std::fs::write(
        a.out.join("report.json"),
        serde_json::to_vec_pretty(&report)?,
    )
    .with_context(|| format!("writing {}", a.out.join("report.json").display()))?;
    std::fs::write(
        a.out.join("report.md"),
        rcvgrasp_core::object_eval::markdown::report_markdown(&report),
    )
    .with_context(|| format!("writing {}", a.out.join("report.md").display()))?;
    for m in &report.means {
        println!(
            "{:<9} {:<10} P@10(μ=0.5) {}  graspable {}  after NMS {}",
            m.cloud.name(),
            m.method,
            m.precision_at_10
                .get(&mu_key(HEADLINE_MU))
                .map_or("–".into(), |v| format!("{v:.2}")),
            m.fraction_graspable
                .map_or("–".into(), |f| format!("{:.2} %", 100.0 * f)),
            m.after_nms.map_or("–".into(), |v| format!("{v:.1}"))
        );
    }
    for m in report
        .means
        .iter()
        .filter(|m| m.simulated_success_at_10.is_some())
    {
        let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2}"));
        println!(
            "{:<9} {:<10} simulated S@1 {}  S@5 {}  S@10 {}",
            m.cloud.name(),
            m.method,
            f(m.simulated_success_at_1),
            f(m.simulated_success_at_5),
            f(m.simulated_success_at_10)
        );
    }
    if let Some(sim) = &simulation {
        eprintln!(
            "{} grasps simulated in {:.0} s",
            sim.trials.load(std::sync::atomic::Ordering::Relaxed),
            sim.millis.load(std::sync::atomic::Ordering::Relaxed) as f64 / 1e3
        );
    }
    for r in &report.acronym {
        println!(
            "ACRONYM {:<36} AUC {}  accuracy {:.3}",
            r.predictor,
            r.auc.map_or("–".into(), |v| format!("{v:.3}")),
            r.accuracy
        );
    }
    eprintln!(
        "wrote {} ({:.0} s)",
        a.out.join("report.md").display(),
        report.runtime_s
    );
    Ok(())
}
