//! Synthetic stereo rigs: grey left/right images of a mesh on a table, with a procedural surface
//! texture (SGBM needs texture to match), Lambertian shading, Gaussian sensor noise, and the
//! exact rig file and true depth, so the stereo path can be measured end to end without cameras.
//!
//! Two rigs face each other like the thesis' two depth views ([`opposing_cameras`]); each rig's
//! right camera sits `baseline` metres along its left camera's +x, same orientation, so the pair
//! is already rectified and [`Rig::ideal`] is its exact calibration.
use super::render::{opposing_cameras, Camera};
use super::single_view::{merged, table_under};
use crate::error::{CoreError, Result};
use crate::geometry::{add, dot, normalize, scale, P3};
use crate::mechanics::MeshIndex;
use crate::mesh::TriMesh;
use crate::stereo::rig_file::Rig;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

/// The simulated camera pair and scene light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoSetup {
    pub width: usize,
    pub height: usize,
    /// Focal length (px), both axes.
    pub f: f32,
    /// Left-to-right camera distance (m).
    pub baseline: f32,
    /// Left camera distance from the object's bounding-box centre (m).
    pub distance: f32,
    /// Gaussian sensor noise σ in grey levels (of 255).
    pub noise_grey: f32,
    pub seed: u64,
}

impl Default for StereoSetup {
    /// The thesis' 1920 × 1080 (Raspberry Pi HQ camera); f = 1400 px (a 69° horizontal field of
    /// view, the HQ camera's 6 mm lens), a 6 cm baseline, 0.5 m to the object (about 170 px of
    /// disparity), noise σ = 2 grey levels.
    fn default() -> Self {
        StereoSetup {
            width: 1920,
            height: 1080,
            f: 1400.0,
            baseline: 0.06,
            distance: 0.5,
            noise_grey: 2.0,
            seed: 0,
        }
    }
}

/// One rendered rig.
pub struct StereoShot {
    pub left: Vec<u8>,
    pub right: Vec<u8>,
    /// True left-camera depth (m) per pixel, 0 where nothing (or only the background) is seen.
    pub depth: Vec<f32>,
    /// Left pixels that see the object (not the table).
    pub object: Vec<bool>,
    pub rig: Rig,
    /// Left camera → mesh frame.
    pub pose: [[f32; 4]; 4],
}

/// Value noise on a unit lattice, smooth (trilinear with smoothstep weights), in [0, 1].
fn value_noise(p: P3, salt: u32) -> f32 {
    let hash = |x: i32, y: i32, z: i32| {
        let mut h = (x as u32).wrapping_mul(0x8da6_b343)
            ^ (y as u32).wrapping_mul(0xd816_3841)
            ^ (z as u32).wrapping_mul(0xcb1a_b31f)
            ^ salt.wrapping_mul(0x9e37_79b9);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2c1b_3c6d);
        h ^= h >> 12;
        (h & 0xffff) as f32 / 65535.0
    };
    let i = p.map(|c| c.floor());
    let t = [p[0] - i[0], p[1] - i[1], p[2] - i[2]].map(|x| x * x * (3.0 - 2.0 * x));
    let [x, y, z] = i.map(|c| c as i32);
    let mut acc = 0.0;
    for dz in 0..2 {
        for dy in 0..2 {
            for dx in 0..2 {
                let w = (if dx == 1 { t[0] } else { 1.0 - t[0] })
                    * (if dy == 1 { t[1] } else { 1.0 - t[1] })
                    * (if dz == 1 { t[2] } else { 1.0 - t[2] });
                acc += w * hash(x + dx, y + dy, z + dz);
            }
        }
    }
    acc
}

/// Albedo in [0.15, 1]: three octaves of value noise with the finest features `cell` metres
/// across (a few pixels at working distance), different per surface (`salt`).
fn albedo(p: P3, cell: f32, salt: u32) -> f32 {
    let mut a = 0.0;
    let mut w = 0.0;
    for (o, amp) in [(1.0f32, 0.5f32), (2.5, 0.3), (6.0, 0.2)] {
        a += amp * value_noise(scale(p, 1.0 / (cell * o)), salt + o as u32);
        w += amp;
    }
    0.15 + 0.85 * (a / w)
}

/// Ambient share of the light; the rest is one directional light from above and one side.
const AMBIENT: f32 = 0.3;

/// What `cam` sees of the scene: grey level (0–255, noise-free) and true depth (0 = background).
fn shade(scene: &MeshIndex, table_z: f32, cam: &Camera) -> (Vec<f32>, Vec<f32>, Vec<bool>) {
    let light = normalize([0.35, 0.25, 1.0]);
    let k = cam.intrinsics();
    let eye = cam.centre();
    let n = cam.width * cam.height;
    let mut grey = vec![0.0f32; n];
    let mut depth = vec![0.0f32; n];
    let mut object = vec![false; n];
    grey.par_chunks_mut(cam.width)
        .zip(depth.par_chunks_mut(cam.width))
        .zip(object.par_chunks_mut(cam.width))
        .enumerate()
        .for_each(|(v, ((g, d), o))| {
            for u in 0..cam.width {
                let dir = cam.cam_to_world_dir(k.ray(u as f32, v as f32));
                match scene.ray(eye, dir, f32::MAX) {
                    Some(h) => {
                        let on_object = h.point[2] > table_z + 1e-4;
                        let a = if on_object {
                            albedo(h.point, 0.003, 1)
                        } else {
                            albedo(h.point, 0.006, 7)
                        };
                        let lambert = dot(h.normal, light).max(0.0);
                        g[u] = 255.0 * a * (AMBIENT + (1.0 - AMBIENT) * lambert);
                        d[u] = h.t;
                        o[u] = on_object;
                    }
                    // A far textured backdrop (at infinity: no disparity, no points).
                    None => g[u] = 255.0 * 0.5 * albedo(scale(normalize(dir), 40.0), 1.0, 13),
                }
            }
        });
    (grey, depth, object)
}

fn with_noise(grey: &[f32], sigma: f32, seed: u64) -> Result<Vec<u8>> {
    let noise = Normal::new(0.0f32, sigma)
        .map_err(|e| CoreError::Config(format!("stereo render: noise σ {sigma}: {e}")))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Ok(grey
        .iter()
        .map(|&g| (g + noise.sample(&mut rng)).round().clamp(0.0, 255.0) as u8)
        .collect())
}

/// Renders `mesh` (metres, z up) on its table with two opposing rigs.
pub fn render_stereo_rigs(mesh: &TriMesh, setup: &StereoSetup) -> Result<[StereoShot; 2]> {
    if !(setup.baseline > 0.0 && setup.f > 0.0 && setup.noise_grey >= 0.0) {
        return Err(CoreError::Config(
            "stereo render: need baseline > 0, f > 0 and noise ≥ 0".into(),
        ));
    }
    let (table, plane) = table_under(mesh)?;
    let table_z = -plane[3];
    let scene = MeshIndex::new(&merged(mesh, &table))?;
    let (cx, cy) = (
        (setup.width as f32 - 1.0) / 2.0,
        (setup.height as f32 - 1.0) / 2.0,
    );
    let k = [[setup.f, 0.0, cx], [0.0, setup.f, cy], [0.0, 0.0, 1.0]];
    let lefts = opposing_cameras(mesh, setup.distance, k, setup.width, setup.height)?;
    let mut shots = Vec::with_capacity(2);
    for (i, left) in lefts.iter().enumerate() {
        let mut right = *left;
        let c = add(left.centre(), scale(left.axis(0), setup.baseline));
        for r in 0..3 {
            right.pose[r][3] = c[r];
        }
        let (gl, depth, object) = shade(&scene, table_z, left);
        let (gr, _, _) = shade(&scene, table_z, &right);
        let seed = setup.seed.wrapping_mul(4).wrapping_add(2 * i as u64);
        let k64 = k.map(|r| r.map(f64::from));
        shots.push(StereoShot {
            left: with_noise(&gl, setup.noise_grey, seed)?,
            right: with_noise(&gr, setup.noise_grey, seed + 1)?,
            depth,
            object,
            rig: Rig::ideal(
                k64,
                [setup.width as u32, setup.height as u32],
                setup.baseline as f64,
            ),
            pose: left.pose,
        });
    }
    let b = shots.pop().expect("two shots");
    let a = shots.pop().expect("two shots");
    Ok([a, b])
}

impl StereoShot {
    /// The rig's files under `dir`: `left.png`, `right.png` (8-bit grey), `rig.toml`,
    /// `extrinsic.txt` (4×4 left camera → mesh frame, the text `--extrinsic` reads) and
    /// `depth.npy` (true left depth, metres, 0 = none).
    pub fn files(&self, dir: &std::path::Path) -> Vec<(std::path::PathBuf, Vec<u8>)> {
        let (w, h) = (
            self.rig.image_size[0] as usize,
            self.rig.image_size[1] as usize,
        );
        let extrinsic: String = self
            .pose
            .iter()
            .map(|row| row.map(|v| v.to_string()).join(" ") + "\n")
            .collect();
        vec![
            (dir.join("left.png"), grey_png(&self.left, w, h)),
            (dir.join("right.png"), grey_png(&self.right, w, h)),
            (dir.join("rig.toml"), self.rig.to_toml().into_bytes()),
            (dir.join("extrinsic.txt"), extrinsic.into_bytes()),
            (
                dir.join("depth.npy"),
                crate::cloud::io::encode_npy_f32(&[h, w], &self.depth),
            ),
        ]
    }
}

/// An 8-bit grey PNG of a rendered image.
pub fn grey_png(pixels: &[u8], width: usize, height: usize) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().expect("in-memory PNG header");
        w.write_image_data(pixels).expect("in-memory PNG data");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> TriMesh {
        let h = 0.04;
        let v: Vec<P3> = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { -h } else { h },
                    if i & 2 == 0 { -h } else { h },
                    if i & 4 == 0 { 0.0 } else { 2.0 * h },
                ]
            })
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        TriMesh {
            vertices: v,
            triangles: t,
        }
    }

    #[test]
    fn rigs_see_the_object_with_texture_and_shifted_views() {
        let setup = StereoSetup {
            width: 160,
            height: 120,
            f: 120.0,
            ..Default::default()
        };
        let [a, b] = render_stereo_rigs(&cube(), &setup).unwrap();
        for s in [&a, &b] {
            let seen = s.object.iter().filter(|&&o| o).count();
            assert!(seen > 300, "{seen} object pixels");
            // Textured: grey levels on the object spread widely.
            let g: Vec<f32> = s
                .left
                .iter()
                .zip(&s.object)
                .filter(|(_, &o)| o)
                .map(|(&g, _)| g as f32)
                .collect();
            let mean = g.iter().sum::<f32>() / g.len() as f32;
            let sd = (g.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / g.len() as f32).sqrt();
            assert!(sd > 10.0, "grey sd {sd}");
            assert_ne!(s.left, s.right);
            // Depth at the object is about the camera distance minus the half size.
            let d: Vec<f32> = s
                .depth
                .iter()
                .zip(&s.object)
                .filter(|(_, &o)| o)
                .map(|(&d, _)| d)
                .collect();
            assert!(
                d.iter().all(|&z| (0.4..0.55).contains(&z)),
                "depths {:?}",
                &d[..5]
            );
        }
        // The rigs face each other.
        assert!(
            dot(
                [a.pose[0][2], a.pose[1][2], a.pose[2][2]],
                [b.pose[0][2], b.pose[1][2], b.pose[2][2]]
            ) < -0.5
        );
    }
}
