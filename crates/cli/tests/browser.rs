//! `detect --html` on the bundled demo, opened in headless Chromium: the scene renders, every
//! returned grasp is listed and drawn, no JavaScript error, a picture that is not blank. CI
//! installs chromium and runs this with `--include-ignored`.
use std::process::Command;

mod common;
use common::chromium;
use common::cli::{demo, succeeded, BIN};

#[test]
#[ignore = "needs chromium (apt-get install chromium)"]
fn detect_html_renders_every_grasp_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    succeeded(
        Command::new(BIN)
            .current_dir(dir.path())
            .arg("detect")
            .arg(demo())
            .args(["--out", "g.json", "--html", "g.html"]),
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("g.json")).unwrap()).unwrap();
    let n = json["grasps"].as_array().unwrap().len();
    assert!(n > 0, "the demo has grasps");
    let shot = chromium::open(&dir.path().join("g.html"), dir.path());
    shot.assert_clean(n);
    // Grippers are drawn in their score colour (every demo grasp scores > 0.9: green).
    let green = shot.count_pixels(|[r, g, b]| g as i32 > r as i32 + 60 && g as i32 > b as i32 + 60);
    assert!(green > 5000, "{green} gripper-green pixels");
    // The list shows each grasp's score as the JSON has it.
    let first = format!("{:.3}", json["grasps"][0]["score"].as_f64().unwrap());
    assert!(shot.dom.contains(&first), "score {first} not listed");
}
