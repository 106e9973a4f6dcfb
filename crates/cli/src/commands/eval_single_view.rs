//! `rcvgrasp eval-objects --single-view`: every mesh on a table seen by one camera at 0°, 30° and
//! 60° elevation and four azimuths; the model through `detect`'s single-view path (completion by
//! mirror symmetry) and the antipodal sampler on the observed surface only and on the same
//! completed cloud; validity on the true mesh (and clear of the table). Writes
//! `single_view.md` and `single_view.json`. The measuring lives in
//! `rcvgrasp_core::object_eval::single_view`.
use super::progress_bar;
use anyhow::Context;
use rcvgrasp_core::cloud::io::{load_mesh_with_warnings, Units};
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::pipeline::DetectConfig;
use rcvgrasp_core::mechanics::MeshIndex;
use rcvgrasp_core::object_eval::single_view::{evaluate_single_view, SingleMethod, SingleViewRow};
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::sensing::single_view::{single_view_cloud, AZIMUTHS_DEG, ELEVATIONS_DEG};
use rcvgrasp_core::sensing::SensorSetup;
use rcvgrasp_core::PatchSpec;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// RANSAC band of the table removal (m): ≈ 5σ of the simulated sensor's depth noise at 0.5 m.
pub const TABLE_BAND: f32 = 0.005;

/// Runs the single-view protocol on `meshes` and writes the reports into `out`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    meshes: &[PathBuf],
    root: &Path,
    model: &dyn PairScorer,
    spec: &PatchSpec,
    gripper: &Gripper,
    mut cfg: DetectConfig,
    quick: bool,
    out: &Path,
) -> anyhow::Result<()> {
    let started = Instant::now();
    cfg.preprocess.remove_plane = Some(TABLE_BAND);
    let sensor = SensorSetup::default();
    let azimuths: Vec<f32> = if quick {
        AZIMUTHS_DEG[..1].to_vec()
    } else {
        AZIMUTHS_DEG.to_vec()
    };
    let methods = [
        SingleMethod::Scorer(model),
        SingleMethod::ScorerTableGiven(model),
        SingleMethod::ScorerUpGiven(model),
        SingleMethod::AntipodalObserved,
        SingleMethod::AntipodalCompleted,
    ];
    let views = ELEVATIONS_DEG.len() * azimuths.len();
    let bar = progress_bar(
        (meshes.len() * views * methods.len()) as u64,
        "single views",
    );
    let mut rows: Vec<SingleViewRow> = Vec::new();
    for path in meshes {
        let name = path
            .file_stem()
            .map_or("mesh".into(), |s| s.to_string_lossy().into_owned());
        let (mesh, _) = load_mesh_with_warnings(path, Units::Auto)?;
        let truth = MeshIndex::new(&mesh).with_context(|| format!("{name}: mesh index"))?;
        for &e in &ELEVATIONS_DEG {
            for &a in &azimuths {
                let seed = cfg.seed ^ ((e as u64) << 16) ^ (a as u64);
                match single_view_cloud(&mesh, &sensor, e, a, seed) {
                    Ok((cloud, plane)) => {
                        for m in &methods {
                            rows.push(evaluate_single_view(
                                &name,
                                (e, a),
                                &cloud,
                                plane,
                                &truth,
                                m,
                                spec,
                                gripper,
                                &cfg,
                            ));
                            bar.inc(1);
                        }
                    }
                    Err(err) => {
                        for m in &methods {
                            rows.push(failed(&name, e, a, &m.name(), &err.to_string()));
                            bar.inc(1);
                        }
                    }
                }
            }
        }
        bar.println(format!("{name}: done"));
    }
    bar.finish_and_clear();
    let names: Vec<String> = methods.iter().map(|m| m.name()).collect();
    let md = markdown(
        &rows,
        &names,
        root,
        gripper,
        &cfg,
        started.elapsed().as_secs_f64(),
    );
    std::fs::write(
        out.join("single_view.json"),
        serde_json::to_vec_pretty(&rows)?,
    )
    .with_context(|| format!("writing {}", out.join("single_view.json").display()))?;
    std::fs::write(out.join("single_view.md"), &md)
        .with_context(|| format!("writing {}", out.join("single_view.md").display()))?;
    println!("{md}");
    Ok(())
}

fn failed(object: &str, e: f32, a: f32, method: &str, error: &str) -> SingleViewRow {
    SingleViewRow {
        object: object.into(),
        elevation_deg: e,
        azimuth_deg: a,
        method: method.into(),
        returned: 0,
        valid: 0,
        through_table: 0,
        with_hypothesised_contact: 0,
        returned_by_hypothesised: [0; 3],
        valid_by_hypothesised: [0; 3],
        failed_miss: 0,
        failed_opening: 0,
        failed_collision: 0,
        failed_force_closure: 0,
        precision_at_10: 0.0,
        seconds: 0.0,
        error: Some(error.into()),
    }
}

/// Mean P@10, share of views with 10 grasps, mean grasps returned, grasps through the table,
/// share with a hypothesised contact, mean seconds: over `rows`.
fn summary(rows: &[&SingleViewRow]) -> String {
    let n = rows.len().max(1) as f64;
    let p10 = rows.iter().map(|r| r.precision_at_10).sum::<f64>() / n;
    let full = rows.iter().filter(|r| r.returned >= 10).count() as f64 / n;
    let returned: usize = rows.iter().map(|r| r.returned).sum();
    let hyp: usize = rows.iter().map(|r| r.with_hypothesised_contact).sum();
    let table: usize = rows.iter().map(|r| r.through_table).sum();
    let secs = rows.iter().map(|r| r.seconds).sum::<f64>() / n;
    let sum = |f: fn(&SingleViewRow) -> usize| rows.iter().map(|r| f(r)).sum::<usize>();
    format!(
        "{p10:.2} | {:.0} % | {:.1} | {table} | {:.0} % | {} / {} / {} / {} | {secs:.2}",
        100.0 * full,
        returned as f64 / n,
        100.0 * hyp as f64 / returned.max(1) as f64,
        sum(|r| r.failed_miss),
        sum(|r| r.failed_opening),
        sum(|r| r.failed_collision),
        sum(|r| r.failed_force_closure),
    )
}

fn markdown(
    rows: &[SingleViewRow],
    methods: &[String],
    root: &Path,
    gripper: &Gripper,
    cfg: &DetectConfig,
    seconds: f64,
) -> String {
    let mut s = String::new();
    let objects: Vec<String> = {
        let mut o: Vec<String> = rows.iter().map(|r| r.object.clone()).collect();
        o.dedup();
        o
    };
    let _ = writeln!(s, "# Single-view object evaluation\n");
    let _ = writeln!(
        s,
        "`rcvgrasp eval-objects --meshes {} --single-view` ({seconds:.0} s). Each mesh stands on a table (its lowest point on the plane), one simulated depth camera (640×480, f = 615 px, 0.5 m from the bounding-box centre, σ(z) = 0.5 mm + 1.5 mm/m²·z², dropout beyond 75° incidence, 0.5 mm steps) looks at it from the elevations and azimuths below, table included. `detect`'s single-view path: table removed (RANSAC, {:.0} mm band) and kept as an obstacle (`model (table given)`: the true table plane passed as `--support-plane` instead; `model (up given)`: only the direction against gravity passed as `--up`, 2° off the true table normal, the table found among planes within 10° of level whose points are flat with at most 1 % of the view below them (a quarter for a plane holding half of it), or put under the scene, and refitted through its points and where the objects meet it), Euclidean clusters, hidden side completed by mirror symmetry, {} contacts, top {} collision-free grasps for `{}`. Validity on the true mesh as in `report.md` (real contacts, opening, gripper–mesh collision, force closure at μ = 0.5) and the gripper must stay above the table. P@10 charges missing grasps as failures.\n",
        root.display(),
        cfg.preprocess.remove_plane.unwrap_or(0.0) * 1e3,
        cfg.samples,
        cfg.top_k,
        gripper.name
    );
    let head = "| P@10 (μ = 0.5) | views with 10 grasps | grasps / view | through the table | grasps with a hypothesised contact | failed: miss / opening / collision / force closure | s / view |";
    let rule = "|---:|---:|---:|---:|---:|---:|---:|";
    let _ = writeln!(s, "## All views\n\n| method {head}\n|---{rule}");
    for m in methods {
        let r: Vec<&SingleViewRow> = rows.iter().filter(|r| &r.method == m).collect();
        let _ = writeln!(s, "| {m} | {} |", summary(&r));
    }
    let _ = writeln!(
        s,
        "\n## By elevation\n\n| elevation | method {head}\n|---|---{rule}"
    );
    let mut elevations: Vec<f32> = rows.iter().map(|r| r.elevation_deg).collect();
    elevations.sort_by(f32::total_cmp);
    elevations.dedup();
    for e in elevations {
        for m in methods {
            let r: Vec<&SingleViewRow> = rows
                .iter()
                .filter(|r| &r.method == m && r.elevation_deg == e)
                .collect();
            let _ = writeln!(s, "| {e:.0}° | {m} | {} |", summary(&r));
        }
    }
    let _ = writeln!(
        s,
        "\n## By object\n\n| object | method {head}\n|---|---{rule}"
    );
    for o in &objects {
        for m in methods {
            let r: Vec<&SingleViewRow> = rows
                .iter()
                .filter(|r| &r.method == m && &r.object == o)
                .collect();
            let _ = writeln!(s, "| {o} | {m} | {} |", summary(&r));
        }
    }
    let _ = writeln!(
        s,
        "\n## By contacts measured\n\nReturned grasps by how many of their two contacts are hypothesised (on the completed hidden side), with the share of them valid on the true mesh and clear of the table: how far each kind of grasp can be trusted.\n\n| method | both measured | one hypothesised | both hypothesised |\n|---|---:|---:|---:|"
    );
    for m in methods {
        let r: Vec<&SingleViewRow> = rows.iter().filter(|r| &r.method == m).collect();
        let cell = |k: usize| {
            let n: usize = r.iter().map(|r| r.returned_by_hypothesised[k]).sum();
            let ok: usize = r.iter().map(|r| r.valid_by_hypothesised[k]).sum();
            if n == 0 {
                "0".to_string()
            } else {
                format!("{n}: {:.0} % valid", 100.0 * ok as f64 / n as f64)
            }
        };
        let _ = writeln!(s, "| {m} | {} | {} | {} |", cell(0), cell(1), cell(2));
    }
    let errors: Vec<&SingleViewRow> = rows.iter().filter(|r| r.error.is_some()).collect();
    if !errors.is_empty() {
        let _ = writeln!(s, "\n## Views without a result\n");
        for r in errors {
            let _ = writeln!(
                s,
                "* {} at {:.0}°/{:.0}°, {}: {}",
                r.object,
                r.elevation_deg,
                r.azimuth_deg,
                r.method,
                r.error.as_deref().unwrap_or("")
            );
        }
    }
    s
}
