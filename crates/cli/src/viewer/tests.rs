//! The page's assembly, and (with chromium installed) the page in a real browser with a made-up
//! cloud, three grippers and a hypothesised surface.
use super::html::{page_html, ORBIT, TEMPLATE, THREE, VIEWER};
use super::points::{subsample, PointSet};
use super::scene::{Legend, PageData, PageGrasp, SCHEMA};
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::pipeline::Grasp;

#[path = "../../tests/common/chromium.rs"]
mod chromium;

#[test]
fn inlined_javascript_cannot_close_its_script_element() {
    for (name, js) in [("three", THREE), ("orbit", ORBIT), ("viewer", VIEWER)] {
        let lower = js.to_ascii_lowercase();
        assert!(!lower.contains("</script"), "{name} holds </script");
        assert!(!lower.contains("<!--"), "{name} holds <!--");
    }
    for key in ["DATA", "THREE", "ORBIT", "VIEWER"] {
        assert_eq!(TEMPLATE.matches(&format!("/*{key}*/")).count(), 1, "{key}");
    }
}

#[test]
fn subsample_keeps_everything_under_the_cap_and_is_seeded_above_it() {
    assert_eq!(subsample(5, 10, 1), vec![0, 1, 2, 3, 4]);
    let a = subsample(1000, 100, 7);
    assert_eq!(a.len(), 100);
    assert!(a.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(a, subsample(1000, 100, 7));
    assert_ne!(a, subsample(1000, 100, 8));
}

#[test]
fn point_set_drops_non_finite_points_and_keeps_colours_aligned() {
    let pts = [[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [1.0, 2.0, 3.0]];
    let colours = [[1, 2, 3], [4, 5, 6], [7, 8, 9]];
    let s = PointSet::new(&pts, Some(&colours), 10, 0);
    assert_eq!((s.count, s.total), (2, 2));
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD;
    let xyz = b64.decode(&s.positions).unwrap();
    assert_eq!(xyz.len(), 2 * 3 * 4);
    assert_eq!(f32::from_le_bytes(xyz[20..24].try_into().unwrap()), 3.0);
    assert_eq!(
        b64.decode(s.colors.unwrap()).unwrap(),
        vec![1, 2, 3, 7, 8, 9]
    );
}

/// A cube's surface (60 mm) sampled on a grid, centred at the origin.
fn cube_points() -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    let n = 40;
    for face in 0..6 {
        let (axis, side) = (face / 2, if face % 2 == 0 { -0.03 } else { 0.03 });
        for i in 0..n {
            for j in 0..n {
                let (u, v) = (
                    -0.03 + 0.06 * i as f32 / (n - 1) as f32,
                    -0.03 + 0.06 * j as f32 / (n - 1) as f32,
                );
                let mut p = [0.0; 3];
                p[axis] = side;
                p[(axis + 1) % 3] = u;
                p[(axis + 2) % 3] = v;
                out.push(p);
            }
        }
    }
    out
}

/// Three top-down grasps across the cube's x faces, at different heights along y.
fn cube_grasps() -> Vec<Grasp> {
    (0..3)
        .map(|k| {
            let y = -0.015 + 0.015 * k as f32;
            Grasp {
                score: 0.6 + 0.15 * k as f32,
                position: [0.0, y, 0.02],
                // Columns: approach −z, closing +x, binormal (−z) × x = −y.
                rotation: [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
                quaternion: [0.0, 0.0, 0.0, 1.0],
                width: 0.06,
                approach: [0.0, 0.0, -1.0],
                contacts: [[-0.03, y, 0.02], [0.03, y, 0.02]],
                contact_normals: [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
                contacts_observed: [true; 2],
                cluster: None,
                gripper_unobserved_fraction: None,
            }
        })
        .collect()
}

/// The made-up page: the cube seen from the side (z up), and a hypothesised slab beside it.
fn cube_page(hypothesised: bool) -> PageData {
    let gripper = Gripper::load("piper").unwrap();
    let hyp: Vec<[f32; 3]> = cube_points()
        .iter()
        .map(|p| [p[0] + 0.09, p[1], p[2] * 0.5])
        .collect();
    PageData {
        schema: SCHEMA,
        title: "made-up cube".into(),
        summary: "three grippers on a cube".into(),
        legend: Legend {
            kind: "score",
            text: String::new(),
        },
        up: [0.0, 0.0, 1.0],
        view: [0.3, 1.0, -0.4],
        cloud: PointSet::new(&cube_points(), None, 150_000, 0),
        hypothesised: hypothesised.then(|| PointSet::new(&hyp, None, 150_000, 0)),
        grasps: cube_grasps()
            .iter()
            .enumerate()
            .map(|(k, g)| PageGrasp::new(k + 1, g, &gripper))
            .collect(),
    }
}

#[test]
fn page_carries_the_data_and_the_hypothesised_set_only_when_given() {
    let with = page_html(&cube_page(true)).unwrap();
    let without = page_html(&cube_page(false)).unwrap();
    assert!(with.contains("\"hypothesised\":{"));
    assert!(!without.contains("\"hypothesised\""));
    assert!(with.contains("\"schema\":\"rcvgrasp.viewer/1\""));
    // The three modules are inlined whole.
    assert!(with.contains(THREE) && with.contains(VIEWER));
    // Nothing is fetched: no http(s) URL in the page outside the vendored library's comments.
    let outside_three = with.replace(THREE, "");
    assert!(!outside_three.contains("src=\"http"), "external script");
}

#[test]
#[ignore = "needs chromium (apt-get install chromium)"]
fn made_up_page_with_a_hypothesised_surface_renders_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("cube.html");
    std::fs::write(&page, page_html(&cube_page(true)).unwrap()).unwrap();
    let shot = chromium::open(&page, dir.path());
    shot.assert_clean(3);
    assert!(
        shot.dom.contains("<label id=\"hyp-row\">"),
        "the hypothesised toggle is shown"
    );
    assert_eq!(shot.body_attr("data-point-sets").as_deref(), Some("2"));
    // The hypothesised surface is drawn in its own orange beside the cube, and its toggle
    // (unticked by the link) hides it.
    let orange = |s: &chromium::Shot| {
        s.count_pixels(|[r, g, b]| {
            (r as i32 - 217).abs() < 30 && (g as i32 - 130).abs() < 30 && (b as i32 - 43).abs() < 40
        })
    };
    assert!(orange(&shot) > 2000, "{} orange pixels", orange(&shot));
    let hidden = chromium::open_with(&page, dir.path(), "#hide=hypothesised");
    hidden.assert_clean(3);
    assert!(
        orange(&hidden) < 50,
        "{} orange pixels when hidden",
        orange(&hidden)
    );
}
