//! The still picture of grasps (`detect --png`, the README, the reports): the cloud and each
//! gripper's fingers and palm as shaded solids, seen from the front, the side and the top in one
//! PNG, with a legend. Orthographic; depth order by the painter's algorithm (cloud points and box
//! faces sorted far to near), which is exact for the convex boxes and good enough for points.
use crate::plots::{err, font};
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::pipeline::Grasp;
use rcvgrasp_core::detect::pose::gripper_boxes;
use rcvgrasp_core::geometry::{add, cross, dot, normalize, scale, sub, P3};
use std::path::Path;

/// One gripper box in the cloud's frame: its six faces (corners in order) with outward normals.
pub struct Solid {
    pub faces: Vec<([P3; 4], P3)>,
    pub colour: [u8; 3],
}

/// What the gripper colours mean, drawn as the legend.
pub enum Legend {
    /// Red (score 0.5) → green (score 1.0).
    Score,
    /// Green valid, red invalid.
    Validity,
}

/// Each grasp's three boxes (the collision model's, [`gripper_boxes`]) as solids, coloured by
/// `colour(grasp index)`.
pub fn gripper_solids(
    grasps: &[Grasp],
    gripper: &Gripper,
    colour: impl Fn(usize) -> [u8; 3],
) -> Vec<Solid> {
    let mut out = Vec::new();
    for (k, g) in grasps.iter().enumerate() {
        let axes = [0, 1, 2].map(|c| [g.rotation[0][c], g.rotation[1][c], g.rotation[2][c]]);
        let world = |l: P3| {
            let d = add(
                add(scale(axes[0], l[0]), scale(axes[1], l[1])),
                scale(axes[2], l[2]),
            );
            add(g.position, d)
        };
        for (lo, hi) in gripper_boxes(gripper, g.width) {
            let corner = |i: usize| {
                world([
                    if i & 1 == 0 { lo[0] } else { hi[0] },
                    if i & 2 == 0 { lo[1] } else { hi[1] },
                    if i & 4 == 0 { lo[2] } else { hi[2] },
                ])
            };
            // Faces as corner-index quads (bit 1: x, 2: y, 4: z), with the local axis they face.
            let quads: [([usize; 4], usize, f32); 6] = [
                ([0, 2, 6, 4], 0, -1.0),
                ([1, 3, 7, 5], 0, 1.0),
                ([0, 1, 5, 4], 1, -1.0),
                ([2, 3, 7, 6], 1, 1.0),
                ([0, 1, 3, 2], 2, -1.0),
                ([4, 5, 7, 6], 2, 1.0),
            ];
            let faces = quads
                .iter()
                .map(|(q, axis, s)| (q.map(&corner), scale(axes[*axis], *s)))
                .collect();
            out.push(Solid {
                faces,
                colour: colour(k),
            });
        }
    }
    out
}

/// A view: image right, image down and the viewing direction (into the picture).
struct View {
    name: &'static str,
    right: P3,
    down: P3,
    into: P3,
}

/// Front (along `front`), side (from the right of the front view) and top (down `up`), with
/// `up` up in the front and side views and `front` up in the top view.
fn views(up: P3, front: P3) -> [View; 3] {
    let up = normalize(up);
    let f = normalize(sub(front, scale(up, dot(front, up))));
    let f = if f.iter().all(|v| v.is_finite()) {
        f
    } else {
        rcvgrasp_core::geometry::any_perpendicular(up)
    };
    let right = cross(f, up);
    let down = scale(up, -1.0);
    [
        View {
            name: "front",
            right,
            down,
            into: f,
        },
        View {
            name: "side",
            right: scale(f, -1.0),
            down,
            into: right,
        },
        View {
            name: "top",
            right,
            down: scale(f, -1.0),
            into: scale(up, -1.0),
        },
    ]
}

/// Something to draw, with its depth along the view.
enum Item {
    Point(usize, f32),
    Face(usize, usize, f32),
}

impl Item {
    fn depth(&self) -> f32 {
        match self {
            Item::Point(_, d) | Item::Face(_, _, d) => *d,
        }
    }
}

fn shade(c: [u8; 3], light: f32) -> RGBColor {
    let f = |v: u8| (v as f32 * light).clamp(0.0, 255.0) as u8;
    RGBColor(f(c[0]), f(c[1]), f(c[2]))
}

/// One panel: `points` grey by depth, `solids` lit from over the viewer's left shoulder.
fn panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    view: &View,
    points: &[P3],
    solids: &[Solid],
    frame: (P3, f32),
) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let (centre, half) = frame;
    let s = 0.46 * (w.min(h) as f32) / half.max(1e-6);
    let px = |p: P3| {
        let d = sub(p, centre);
        (
            (dot(d, view.right) * s + w as f32 / 2.0) as i32,
            (dot(d, view.down) * s + h as f32 / 2.0 + 12.0) as i32,
        )
    };
    let depth = |p: P3| dot(sub(p, centre), view.into);
    let mut items: Vec<Item> = (0..points.len())
        .map(|i| Item::Point(i, depth(points[i])))
        .collect();
    for (k, solid) in solids.iter().enumerate() {
        for (f, (corners, normal)) in solid.faces.iter().enumerate() {
            // Back faces are hidden by the box's front faces.
            if dot(*normal, view.into) < 0.0 {
                let d = corners.iter().map(|c| depth(*c)).sum::<f32>() / 4.0;
                items.push(Item::Face(k, f, d));
            }
        }
    }
    items.sort_by(|a, b| b.depth().total_cmp(&a.depth()));
    let (z0, z1) = points
        .iter()
        .map(|p| depth(*p))
        .fold((f32::MAX, f32::MIN), |(a, b), z| (a.min(z), b.max(z)));
    let light = normalize(add(
        scale(view.into, -1.0),
        add(scale(view.down, -0.6), scale(view.right, -0.4)),
    ));
    for item in &items {
        match *item {
            Item::Point(i, z) => {
                let t = ((z - z0) / (z1 - z0).max(1e-6)).clamp(0.0, 1.0);
                let g = (80.0 + 140.0 * t) as u8;
                let (x, y) = px(points[i]);
                area.draw(&Rectangle::new(
                    [(x, y), (x + 1, y + 1)],
                    RGBColor(g, g, g + 8).filled(),
                ))
                .map_err(err)?;
            }
            Item::Face(k, f, _) => {
                let (corners, normal) = &solids[k].faces[f];
                let lit = 0.45 + 0.65 * dot(*normal, light).max(0.0);
                let poly: Vec<(i32, i32)> = corners.iter().map(|c| px(*c)).collect();
                area.draw(&Polygon::new(
                    poly.clone(),
                    shade(solids[k].colour, lit).filled(),
                ))
                .map_err(err)?;
                let mut outline = poly;
                outline.push(outline[0]);
                area.draw(&PathElement::new(
                    outline,
                    shade(solids[k].colour, 0.45).stroke_width(1),
                ))
                .map_err(err)?;
            }
        }
    }
    area.draw_text(
        &format!("{} view", view.name),
        &("sans-serif", 20).into_text_style(area),
        (10, 6),
    )
    .map_err(err)?;
    Ok(())
}

/// The legend strip: what the gripper colours and the cloud's shading mean.
fn legend(area: &DrawingArea<BitMapBackend, plotters::coord::Shift>, kind: &Legend) -> Result<()> {
    let text = ("sans-serif", 18).into_text_style(area);
    match kind {
        Legend::Score => {
            area.draw_text("gripper colour = score:", &text, (10, 10))
                .map_err(err)?;
            let (x0, width) = (230, 300);
            for i in 0..width {
                let t = i as f32 / (width - 1) as f32;
                let c = crate::viewer::scene::score_colour(0.5 + 0.5 * t);
                area.draw(&Rectangle::new(
                    [(x0 + i, 10), (x0 + i + 1, 30)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(err)?;
            }
            for (t, label) in [(0.0, "0.5"), (0.5, "0.75"), (1.0, "1.0")] {
                let x = x0 + (t * (width - 1) as f32) as i32;
                area.draw_text(label, &text, (x - 12, 34)).map_err(err)?;
            }
        }
        Legend::Validity => {
            use crate::viewer::scene::{INVALID_COLOUR, VALID_COLOUR};
            for (k, (c, label)) in [(VALID_COLOUR, "valid"), (INVALID_COLOUR, "invalid")]
                .iter()
                .enumerate()
            {
                let x = 10 + 160 * k as i32;
                area.draw(&Rectangle::new(
                    [(x, 12), (x + 22, 30)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(err)?;
                area.draw_text(label, &text, (x + 30, 10)).map_err(err)?;
            }
        }
    }
    area.draw_text("cloud: grey, darker = nearer", &text, (620, 10))
        .map_err(err)?;
    Ok(())
}

/// The three-view picture of `points` and `solids` at `path`.
pub fn three_views(
    path: &Path,
    title: &str,
    points: &[P3],
    solids: &[Solid],
    up: P3,
    front: P3,
    kind: &Legend,
) -> Result<()> {
    font();
    if points.is_empty() {
        return Err(anyhow!("nothing to draw"));
    }
    // One scale for all three panels: the sphere around the cloud's box centre holding every
    // point and box corner.
    let corners = solids.iter().flat_map(|s| s.faces.iter().flat_map(|f| f.0));
    let (lo, hi) = points.iter().copied().chain(corners.clone()).fold(
        ([f32::MAX; 3], [f32::MIN; 3]),
        |(lo, hi), p| {
            (
                [0, 1, 2].map(|k| lo[k].min(p[k])),
                [0, 1, 2].map(|k| hi[k].max(p[k])),
            )
        },
    );
    let centre = scale(add(lo, hi), 0.5);
    let half = points
        .iter()
        .copied()
        .chain(corners)
        .map(|p| rcvgrasp_core::geometry::norm(sub(p, centre)))
        .fold(0.0f32, f32::max);
    let (pw, ph) = (620u32, 620u32);
    let root = BitMapBackend::new(path, (3 * pw, ph + 110)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, rest) = root.split_vertically(40);
    top.draw_text(title, &("sans-serif", 24).into_text_style(&top), (10, 8))
        .map_err(err)?;
    let (panels, bottom) = rest.split_vertically(ph);
    for (area, view) in panels
        .split_evenly((1, 3))
        .iter()
        .zip(views(up, front).iter())
    {
        panel(area, view, points, solids, (centre, half))?;
    }
    legend(&bottom, kind)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 mm cube's faces as points, and one top-down grasp across it scoring 1 (green).
    fn cube() -> (Vec<P3>, Grasp) {
        let mut pts = Vec::new();
        for face in 0..6 {
            let (axis, side) = (face / 2, if face % 2 == 0 { -0.03 } else { 0.03 });
            for i in 0..30 {
                for j in 0..30 {
                    let mut p = [0.0; 3];
                    p[axis] = side;
                    p[(axis + 1) % 3] = -0.03 + 0.002 * i as f32;
                    p[(axis + 2) % 3] = -0.03 + 0.002 * j as f32;
                    pts.push(p);
                }
            }
        }
        let g = Grasp {
            score: 1.0,
            position: [0.0, 0.0, 0.02],
            rotation: [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
            quaternion: [0.0, 0.0, 0.0, 1.0],
            width: 0.06,
            approach: [0.0, 0.0, -1.0],
            contacts: [[-0.03, 0.0, 0.02], [0.03, 0.0, 0.02]],
            contact_normals: [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            contacts_observed: [true; 2],
            cluster: None,
            gripper_unobserved_fraction: None,
        };
        (pts, g)
    }

    #[test]
    fn every_view_shows_the_cloud_and_the_shaded_gripper() {
        let (pts, g) = cube();
        let gripper = Gripper::load("piper").unwrap();
        let solids = gripper_solids(std::slice::from_ref(&g), &gripper, |_| [0, 255, 40]);
        assert_eq!(solids.len(), 3);
        assert!(solids.iter().all(|s| s.faces.len() == 6));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v.png");
        let (up, front) = ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]);
        three_views(&path, "cube", &pts, &solids, up, front, &Legend::Score).unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let n = info.color_type.samples();
        let (w, h) = (info.width as usize, info.height as usize);
        // Per panel (thirds of the width, above the legend): grippers green in several shades
        // (lit faces), cloud grey.
        for panel in 0..3 {
            let (mut green, mut grey) = (0, 0);
            let mut shades = std::collections::BTreeSet::new();
            for y in 40..h - 70 {
                for x in panel * w / 3..(panel + 1) * w / 3 {
                    let p = &buf[(y * w + x) * n..(y * w + x) * n + 3];
                    if p[1] > 60 && p[1] as i32 > p[0] as i32 + 50 {
                        green += 1;
                        shades.insert(p[1] / 8);
                    } else if p[0] == p[1] && p[0] < 230 && p[0] > 60 {
                        grey += 1;
                    }
                }
            }
            assert!(green > 2000, "panel {panel}: {green} gripper pixels");
            assert!(grey > 500, "panel {panel}: {grey} cloud pixels");
            assert!(
                shades.len() >= 2,
                "panel {panel}: the gripper is not shaded"
            );
        }
    }
}
