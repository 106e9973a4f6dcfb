//! `rcvgrasp simulate`: close, lift and shake grasps on the true mesh in rapier3d
//! (`rcvgrasp_core::simulation`), either `detect`'s JSON on a mesh or an ACRONYM grasp file
//! (`--acronym`, compared with FleX's labels). Writes per-grasp outcomes as JSON; nothing is
//! written unless every grasp ran.
use anyhow::{bail, Context};
use rcvgrasp_core::cloud::io::load_mesh;
use rcvgrasp_core::datasets::{load_acronym_h5, AcronymFile};
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::output::write_all;
use rcvgrasp_core::mechanics::MeshIndex;
use rcvgrasp_core::mesh::TriMesh;
use rcvgrasp_core::object_eval::{agreement, AcronymAgreement};
use rcvgrasp_core::simulation::acronym::{acronym_sim_grasp, force_closure_scores};
use rcvgrasp_core::simulation::grasps_file::load_detect_json;
use rcvgrasp_core::simulation::{
    run_trials, Actuation, SimConfig, SimGrasp, SimObject, TrialBatch,
};
use serde_json::json;
use std::path::{Path, PathBuf};

pub const SIM_SCHEMA: &str = "rcvgrasp.sim/1";

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The object mesh (closed; .ply/.obj/.stl), in the frame of the grasps.
    #[arg(long, required_unless_present = "acronym", conflicts_with = "acronym")]
    pub mesh: Option<PathBuf>,
    /// Grasps to try: a `detect --out` JSON (rcvgrasp.grasps/1) in the mesh's frame.
    #[arg(long, requires = "mesh")]
    pub grasps: Option<PathBuf>,
    /// An ACRONYM grasp file (.h5): its Panda poses on the mesh it names, compared with FleX's
    /// `object_in_gripper` labels.
    #[arg(long)]
    pub acronym: Option<PathBuf>,
    /// Folder holding ACRONYM's `meshes/…` (default: beside the .h5).
    #[arg(long, requires = "acronym")]
    pub mesh_root: Option<PathBuf>,
    /// Units of --mesh.
    #[arg(long, value_enum, default_value = "auto")]
    pub units: super::UnitsArg,
    /// Gripper preset or TOML (needs finger_force_limit_n and closing_speed_m_s). Default: the
    /// gripper stored in the grasps file; franka for --acronym.
    #[arg(long)]
    pub gripper: Option<String>,
    /// Coulomb friction μ (default 0.5; with --acronym the file's `object/friction`).
    #[arg(long)]
    pub friction: Option<f32>,
    /// Object density in kg/m³ (default 400; with --acronym the file's `object/density`).
    #[arg(long)]
    pub density: Option<f32>,
    /// Only the first N grasps (smoke tests).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Output JSON (rcvgrasp.sim/1).
    #[arg(long)]
    pub out: PathBuf,
    /// With --acronym: also write the agreement table as Markdown.
    #[arg(long, requires = "acronym")]
    pub report: Option<PathBuf>,
}

fn gripper_from(name: &str) -> anyhow::Result<(Gripper, Actuation)> {
    let g = Gripper::load(name)?;
    let act = Actuation::from_gripper(&g, Path::new(name))?;
    Ok((g, act))
}

/// The object ready to simulate, and the index the collision test needs.
pub fn sim_object(
    mesh: &TriMesh,
    path: &Path,
    cfg: &SimConfig,
) -> anyhow::Result<(SimObject, MeshIndex)> {
    let object = SimObject::with_shape(mesh, cfg.density_kg_m3, cfg.object_shape)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let index = MeshIndex::new(mesh)?;
    Ok((object, index))
}

fn batch_json(batch: &TrialBatch, cfg: &SimConfig) -> serde_json::Value {
    json!({
        "trials": batch.results.len(),
        "held": batch.successes(),
        "wall_s": batch.wall_s,
        "trials_per_s": batch.trials_per_s(),
        "threads": rayon::current_num_threads(),
        "stages": cfg.stage_labels(),
    })
}

/// Balanced accuracy of a predictor: the mean of its true-positive and true-negative rates.
pub fn balanced_accuracy(a: &AcronymAgreement) -> f64 {
    let tpr = a.true_positives as f64 / (a.true_positives + a.false_negatives).max(1) as f64;
    let tnr = a.true_negatives as f64 / (a.true_negatives + a.false_positives).max(1) as f64;
    (tpr + tnr) / 2.0
}

/// The agreement table (Markdown) of the simulated outcome, its margin and force closure.
pub fn agreement_markdown(object: &str, rows: &[AcronymAgreement], notes: &str) -> String {
    let mut s = format!(
        "ACRONYM `{object}`: {} grasps, {} successful in FleX (`object_in_gripper`). {notes}\n\n\
         | predictor | accuracy | balanced accuracy | ROC AUC | TP | FP | TN | FN |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
        rows.first().map_or(0, |r| r.grasps),
        rows.first().map_or(0, |r| r.successes),
    );
    for r in rows {
        s += &format!(
            "| {} | {:.3} | {:.3} | {} | {} | {} | {} | {} |\n",
            r.predictor,
            r.accuracy,
            balanced_accuracy(r),
            r.auc.map_or("–".into(), |a| format!("{a:.3}")),
            r.true_positives,
            r.false_positives,
            r.true_negatives,
            r.false_negatives
        );
    }
    s
}

fn run_acronym(a: &Args, h5: &Path) -> anyhow::Result<()> {
    let file: AcronymFile = load_acronym_h5(h5)?;
    let mesh_path = file
        .mesh_path(h5, a.mesh_root.as_deref())
        .with_context(|| {
            format!(
                "{}: the mesh it names ({}) is neither under --mesh-root nor beside it",
                h5.display(),
                file.object_file
            )
        })?;
    let mesh = file.load_mesh(&mesh_path)?;
    let cfg = SimConfig {
        friction: a.friction.or(file.friction).unwrap_or(0.5),
        density_kg_m3: a.density.or(file.density).unwrap_or(400.0),
        ..SimConfig::default()
    };
    cfg.validate()?;
    let (gripper, act) = gripper_from(a.gripper.as_deref().unwrap_or("franka"))?;
    let (object, index) = sim_object(&mesh, &mesh_path, &cfg)?;
    let n = a.limit.unwrap_or(usize::MAX).min(file.transforms.len());
    let transforms = &file.transforms[..n];
    let labels = &file.object_in_gripper[..n];
    let grasps: Vec<SimGrasp> = transforms.iter().map(acronym_sim_grasp).collect();
    eprintln!(
        "simulating {n} ACRONYM grasps on {} ({:.1} g, {} convex parts, μ = {}, {} N per finger)",
        file.object_name(),
        1000.0 * object.mass_kg(),
        object.parts,
        cfg.friction,
        act.force_limit_n
    );
    let batch = run_trials(&object, &index, &gripper, act, &grasps, &cfg)?;
    let stages = cfg.stage_labels().len() as f32;
    let held: Vec<Option<f32>> = batch
        .results
        .iter()
        .map(|r| Some(r.success() as u8 as f32))
        .collect();
    let margin: Vec<Option<f32>> = batch.results.iter().map(|r| Some(r.margin)).collect();
    let fc = force_closure_scores(&index, transforms)?;
    let fc_threshold = cfg.friction.atan().cos() - 1e-6;
    let rows = vec![
        agreement("simulated: held after the shake", &held, labels, 0.5)?,
        agreement(
            "simulated margin (stages survived)",
            &margin,
            labels,
            stages - 0.5,
        )?,
        agreement(
            &format!("two-point force closure at μ = {}", cfg.friction),
            &fc,
            labels,
            fc_threshold,
        )?,
    ];
    let notes = format!(
        "Gripper `{}` ({} N per finger, {} m/s), μ = {}, density {} kg/m³ ({:.1} g), {:.1} trials/s on {} threads.",
        gripper.name,
        act.force_limit_n,
        act.closing_speed_m_s,
        cfg.friction,
        cfg.density_kg_m3,
        1000.0 * object.mass_kg(),
        batch.trials_per_s(),
        rayon::current_num_threads()
    );
    let md = agreement_markdown(&file.object_name(), &rows, &notes);
    print!("{md}");
    let trials: Vec<_> = batch
        .results
        .iter()
        .zip(labels)
        .enumerate()
        .map(|(i, (r, l))| json!({"index": i, "flex_object_in_gripper": l, "result": r}))
        .collect();
    let out = json!({
        "schema": SIM_SCHEMA,
        "acronym": p(h5),
        "object": file.object_name(),
        "mesh": p(&mesh_path),
        "gripper": gripper,
        "actuation": act,
        "config": cfg,
        "mass_kg": object.mass_kg(),
        "volume_m3": object.volume_m3,
        "convex_parts": object.parts,
        "summary": batch_json(&batch, &cfg),
        "agreement": rows.iter().map(|r| json!({"row": r, "balanced_accuracy": balanced_accuracy(r)})).collect::<Vec<_>>(),
        "trials": trials,
    });
    let mut files = vec![(a.out.as_path(), serde_json::to_vec_pretty(&out)?)];
    if let Some(r) = &a.report {
        files.push((r.as_path(), md.into_bytes()));
    }
    write_all(&files)?;
    Ok(())
}

fn p(path: &Path) -> String {
    path.display().to_string()
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(h5) = &a.acronym {
        return run_acronym(&a, h5);
    }
    let (Some(mesh_path), Some(grasps_path)) = (&a.mesh, &a.grasps) else {
        bail!("give --mesh and --grasps, or --acronym");
    };
    let detect = load_detect_json(grasps_path)?;
    let (gripper, act) = match (&a.gripper, detect.gripper) {
        (Some(name), _) => gripper_from(name)?,
        (None, Some(g)) => {
            let act = Actuation::from_gripper(&g, grasps_path)?;
            (g, act)
        }
        (None, None) => bail!(
            "{}: names no gripper; pass --gripper (a preset or a TOML file)",
            grasps_path.display()
        ),
    };
    let cfg = SimConfig {
        friction: a.friction.unwrap_or(0.5),
        density_kg_m3: a.density.unwrap_or(400.0),
        ..SimConfig::default()
    };
    cfg.validate()?;
    let mesh = load_mesh(mesh_path, a.units.into())?;
    let (object, index) = sim_object(&mesh, mesh_path, &cfg)?;
    let n = a.limit.unwrap_or(usize::MAX).min(detect.grasps.len());
    let batch = run_trials(&object, &index, &gripper, act, &detect.grasps[..n], &cfg)
        .with_context(|| format!("simulating {}", grasps_path.display()))?;
    eprintln!(
        "{}/{} grasps held ({:.1} trials/s, {:.1} g object)",
        batch.successes(),
        n,
        batch.trials_per_s(),
        1000.0 * object.mass_kg()
    );
    let out = json!({
        "schema": SIM_SCHEMA,
        "mesh": p(mesh_path),
        "grasps": p(grasps_path),
        "frame": detect.frame,
        "gripper": gripper,
        "actuation": act,
        "config": cfg,
        "mass_kg": object.mass_kg(),
        "volume_m3": object.volume_m3,
        "convex_parts": object.parts,
        "summary": batch_json(&batch, &cfg),
        "trials": batch.results.iter().enumerate().map(|(i, r)| json!({"index": i, "result": r})).collect::<Vec<_>>(),
    });
    write_all(&[(a.out.as_path(), serde_json::to_vec_pretty(&out)?)])?;
    Ok(())
}
