//! `eval-objects` writes a 3-D page per object: every method's returned grasps on the rendered
//! cloud, valid ones as the report counts them, each invalid one with its reason; the report links
//! it; and (with chromium) the page renders with every grasp listed.
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::chromium;
use common::cli::{demo, succeeded, BIN};
const OBJECT: &str = "006_mustard_bottle";
const REASONS: [&str; 5] = [
    "valid",
    "no contact",
    "collision",
    "opening out of range",
    "outside the friction cone",
];

/// `eval-objects --quick` on the demo mesh, run from `dir` (so no ACRONYM folder is found).
fn eval_demo(dir: &Path) -> (serde_json::Value, PathBuf) {
    let meshes = dir.join("meshes");
    std::fs::create_dir(&meshes).unwrap();
    std::fs::copy(demo(), meshes.join(format!("{OBJECT}.ply"))).unwrap();
    succeeded(Command::new(BIN).current_dir(dir).args([
        "eval-objects",
        "--meshes",
        "meshes",
        "--out",
        "report",
        "--quick",
    ]));
    let report = dir.join("report");
    let json = serde_json::from_slice(&std::fs::read(report.join("report.json")).unwrap()).unwrap();
    (json, report.join(format!("{OBJECT}_grasps.html")))
}

/// The page data embedded in a page.
fn page_data(page: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(page).unwrap();
    let start = html.find("id=\"rcvgrasp-data\">").unwrap() + "id=\"rcvgrasp-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn object_page_shows_each_methods_grasps_with_the_reports_validity() {
    let dir = tempfile::tempdir().unwrap();
    let (report, page) = eval_demo(dir.path());
    let md = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    assert!(md.contains(&format!("({OBJECT}_grasps.html)")), "no link");
    let data = page_data(&page);
    let grasps = data["grasps"].as_array().unwrap();
    let results: Vec<&serde_json::Value> = report["objects"][0]["results"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["cloud"] == "rendered")
        .collect();
    assert!(!results.is_empty());
    for r in results {
        let method = r["method"].as_str().unwrap();
        let mine: Vec<_> = grasps.iter().filter(|g| g["group"] == method).collect();
        assert_eq!(
            mine.len(),
            r["grasps"].as_array().unwrap().len(),
            "{method}"
        );
        // P@10 at μ = 0.5 counts the valid ones among at most 10 returned.
        let valid = mine.iter().filter(|g| g["valid"] == true).count();
        let p10 = r["precision_at_10"]["0.5"].as_f64().unwrap();
        assert_eq!(valid, (p10 * 10.0).round() as usize, "{method}");
        for g in mine {
            let status = g["status"].as_str().unwrap();
            assert!(REASONS.contains(&status), "{method}: {status}");
            assert_eq!(g["valid"] == true, status == "valid");
        }
    }
}

#[test]
#[ignore = "needs chromium (apt-get install chromium)"]
fn object_page_renders_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let (_, page) = eval_demo(dir.path());
    let data = page_data(&page);
    let shot = chromium::open(&page, dir.path());
    // The first method's grasps are shown first; the scene holds every method's.
    shot.assert_clean(data["grasps"].as_array().unwrap().len());
    assert!(
        shot.dom.contains("<label id=\"group-row\">"),
        "method choice shown"
    );
}
