//! Depth images of a mesh by ray casting, a depth-sensor noise model, and the camera rigs the
//! thesis uses (two opposing views, or a ring), so clouds can be simulated from object meshes.
//!
//! Conventions: pinhole camera with intrinsics `k` (the [`crate::camera`] model: pixel `(u, v)`
//! has its centre at integer coordinates, OpenCV-style), camera looks along +z with x right and y
//! down; `pose` is the camera-to-world transform, row-major (`pose[r][c]`, translation in column
//! 3). Depth is the camera-frame z in metres, 0 where nothing is hit, images are row-major
//! (`v * width + u`).
use crate::camera::Intrinsics;
use crate::cloud::PointCloud;
use crate::error::{CoreError, Result};
use crate::geometry::{add, angle_deg, cross, dot, norm, normalize, scale, sub, P3};
use crate::mechanics::mesh_index::MeshIndex;
use crate::mesh::TriMesh;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// Largest image we agree to render, so a typo in the size cannot allocate gigabytes.
const MAX_PIXELS: usize = 64 << 20;

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub k: [[f32; 3]; 3],
    pub width: usize,
    pub height: usize,
    /// Camera-to-world; camera looks along +z, x right, y down.
    pub pose: [[f32; 4]; 4],
}

impl Camera {
    /// Optical centre in the world frame.
    pub fn centre(&self) -> P3 {
        [self.pose[0][3], self.pose[1][3], self.pose[2][3]]
    }

    /// Camera axis `c` (0 = x, 1 = y, 2 = z) in the world frame.
    pub fn axis(&self, c: usize) -> P3 {
        [self.pose[0][c], self.pose[1][c], self.pose[2][c]]
    }

    /// Checks sizes, intrinsics (positive focal lengths, last row `0 0 1`) and that the pose's
    /// rotation is orthonormal and right-handed, so rendering cannot silently produce garbage.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(CoreError::Input(format!("camera: {m}")));
        if self.width == 0 || self.height == 0 {
            return bad("width and height must be positive");
        }
        if self
            .width
            .checked_mul(self.height)
            .is_none_or(|n| n > MAX_PIXELS)
        {
            return bad("image is larger than 64 Mpixel");
        }
        if let Err(m) = Intrinsics::from_matrix(&self.k) {
            return bad(&m);
        }
        if self.pose.iter().flatten().any(|v| !v.is_finite()) {
            return bad("pose is not finite");
        }
        let (x, y, z) = (self.axis(0), self.axis(1), self.axis(2));
        let tol = 1e-3;
        let unit = |a: P3| (norm(a) - 1.0).abs() < tol;
        if !(unit(x) && unit(y) && unit(z))
            || dot(x, y).abs() > tol
            || dot(y, z).abs() > tol
            || dot(x, z).abs() > tol
            || dot(cross(x, y), z) < 0.0
        {
            return bad("pose rotation must be orthonormal and right-handed");
        }
        Ok(())
    }

    /// The pinhole model of `k` (valid once [`Camera::validate`] passed).
    pub fn intrinsics(&self) -> Intrinsics {
        Intrinsics::from_matrix_unchecked(&self.k)
    }

    pub(crate) fn cam_to_world_dir(&self, d: P3) -> P3 {
        add(
            add(scale(self.axis(0), d[0]), scale(self.axis(1), d[1])),
            scale(self.axis(2), d[2]),
        )
    }
}

/// Intrinsics matrix from focal lengths and principal point.
pub fn intrinsics(fx: f32, fy: f32, cx: f32, cy: f32) -> [[f32; 3]; 3] {
    Intrinsics::new(fx, fy, cx, cy).matrix()
}

/// Camera-to-world pose at `eye` looking at `target`, with image "up" (−y) toward `up`. When
/// `up` is (nearly) parallel to the view direction a perpendicular one is chosen, so ring rigs
/// at ±90° elevation still work.
pub fn look_at(eye: P3, target: P3, up: P3) -> Result<[[f32; 4]; 4]> {
    if eye.iter().chain(&target).chain(&up).any(|v| !v.is_finite()) {
        return Err(CoreError::Input("look_at: non-finite input".into()));
    }
    let f = sub(target, eye);
    if norm(f) < 1e-9 {
        return Err(CoreError::Input("look_at: eye and target coincide".into()));
    }
    let z = normalize(f);
    let mut x = cross(z, up);
    if norm(x) < 1e-6 * norm(up).max(1e-30) || norm(up) < 1e-12 {
        x = cross(z, crate::geometry::any_perpendicular(z));
    }
    let x = normalize(x);
    let y = cross(z, x);
    Ok([
        [x[0], y[0], z[0], eye[0]],
        [x[1], y[1], z[1], eye[1]],
        [x[2], y[2], z[2], eye[2]],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// What a depth sensor does to a perfect depth image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseModel {
    /// Constant Gaussian depth noise σ in metres.
    pub sigma: f32,
    /// Extra σ per m² of depth (structured-light/stereo error grows with depth squared).
    pub sigma_quadratic: f32,
    /// Drop pixels whose surface normal is more than this from the view ray (sensors lose
    /// grazing surfaces first).
    pub grazing_dropout_deg: f32,
    /// Depth step in metres (disparity quantisation), if any.
    pub quantisation: Option<f32>,
    pub seed: u64,
}

impl NoiseModel {
    fn validate(&self) -> Result<()> {
        let ok = |v: f32| v.is_finite() && v >= 0.0;
        if !(ok(self.sigma) && ok(self.sigma_quadratic) && ok(self.grazing_dropout_deg)) {
            return Err(CoreError::Config(
                "noise: sigma, sigma_quadratic and grazing_dropout_deg must be finite and ≥ 0"
                    .into(),
            ));
        }
        if let Some(q) = self.quantisation {
            if !(q.is_finite() && q > 0.0) {
                return Err(CoreError::Config(
                    "noise: quantisation step must be finite and > 0".into(),
                ));
            }
        }
        Ok(())
    }
}

/// Ideal depth image of `mesh` seen by `camera`.
pub fn render_depth(mesh: &TriMesh, camera: &Camera) -> Result<Vec<f32>> {
    render_depth_indexed(&MeshIndex::new(mesh)?, camera)
}

/// [`render_depth`] on a prebuilt index (render many views without rebuilding the BVH).
pub fn render_depth_indexed(index: &MeshIndex, camera: &Camera) -> Result<Vec<f32>> {
    Ok(cast_all(index, camera)?
        .into_iter()
        .map(|(d, _)| d)
        .collect())
}

/// Depth image with sensor noise: grazing dropout first (from the true normals), then Gaussian
/// noise of σ(z) = sigma + sigma_quadratic·z², then quantisation. Pixels pushed to z ≤ 0 become 0.
/// Deterministic for a given seed.
pub fn render_depth_noisy(mesh: &TriMesh, camera: &Camera, noise: &NoiseModel) -> Result<Vec<f32>> {
    render_depth_noisy_indexed(&MeshIndex::new(mesh)?, camera, noise)
}

/// [`render_depth_noisy`] on a prebuilt index.
pub fn render_depth_noisy_indexed(
    index: &MeshIndex,
    camera: &Camera,
    noise: &NoiseModel,
) -> Result<Vec<f32>> {
    noise.validate()?;
    let hits = cast_all(index, camera)?;
    // Sequential RNG after the parallel cast keeps the result independent of the thread count.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(noise.seed);
    Ok(hits
        .into_iter()
        .map(|(z, incidence_deg)| {
            if z <= 0.0 || incidence_deg > noise.grazing_dropout_deg {
                return 0.0;
            }
            let n: f32 = StandardNormal.sample(&mut rng);
            let mut d = z + n * (noise.sigma + noise.sigma_quadratic * z * z);
            if let Some(q) = noise.quantisation {
                d = (d / q).round() * q;
            }
            if d > 0.0 && d.is_finite() {
                d
            } else {
                0.0
            }
        })
        .collect())
}

/// Per pixel: (depth, angle in degrees between the surface normal and the ray back to the camera).
fn cast_all(index: &MeshIndex, cam: &Camera) -> Result<Vec<(f32, f32)>> {
    cam.validate()?;
    let eye = cam.centre();
    let k = cam.intrinsics();
    let mut out = vec![(0.0f32, 0.0f32); cam.width * cam.height];
    out.par_chunks_mut(cam.width)
        .enumerate()
        .for_each(|(v, row)| {
            for (u, px) in row.iter_mut().enumerate() {
                // Camera-frame ray with z = 1, so the ray parameter equals depth.
                let dir = cam.cam_to_world_dir(k.ray(u as f32, v as f32));
                if let Some(h) = index.ray(eye, dir, f32::MAX) {
                    *px = (h.t, angle_deg(h.normal, scale(dir, -1.0)));
                }
            }
        });
    Ok(out)
}

/// Back-projects a depth image into the world frame. Pixels that are 0, negative or not finite
/// are skipped. The viewpoint is the camera centre; normals are left to the preprocessing.
pub fn depth_to_world_cloud(depth: &[f32], camera: &Camera) -> Result<PointCloud> {
    camera.validate()?;
    if depth.len() != camera.width * camera.height {
        return Err(CoreError::Input(format!(
            "depth has {} pixels, the camera {}×{}",
            depth.len(),
            camera.width,
            camera.height
        )));
    }
    let eye = camera.centre();
    let k = camera.intrinsics();
    let points = depth
        .iter()
        .enumerate()
        .filter(|(_, &z)| z.is_finite() && z > 0.0)
        .map(|(i, &z)| {
            let (u, v) = ((i % camera.width) as f32, (i / camera.width) as f32);
            add(eye, camera.cam_to_world_dir(k.backproject(u, v, z)))
        })
        .collect();
    Ok(PointCloud {
        points,
        normals: None,
        viewpoints: vec![eye],
    })
}

/// Centre of the mesh's axis-aligned bounding box (the mesh must be valid).
fn bbox_centre(mesh: &TriMesh) -> Result<P3> {
    mesh.validate()
        .map_err(|problem| CoreError::Input(problem.to_string()))?;
    let (lo, hi) = mesh.bounds().expect("a valid mesh has vertices");
    Ok(scale(add(lo, hi), 0.5))
}

/// Elevation of the thesis' opposing pair: slightly above the object so the top is seen too.
const OPPOSING_ELEVATION_DEG: f32 = 15.0;

/// The thesis' two opposing viewpoints: front (−x side) and back (+x side) of the bounding-box
/// centre at `distance`, elevated by 15° about world +z (the meshes are z-up).
pub fn opposing_cameras(
    mesh: &TriMesh,
    distance: f32,
    k: [[f32; 3]; 3],
    width: usize,
    height: usize,
) -> Result<[Camera; 2]> {
    let v = ring_cameras_from(
        mesh,
        2,
        distance,
        OPPOSING_ELEVATION_DEG,
        k,
        width,
        height,
        180.0,
    )?;
    Ok([v[0], v[1]])
}

/// `n` cameras evenly spaced in azimuth around the bounding-box centre at `distance`, raised by
/// `elevation_deg` above the horizontal (world z up), all looking at the centre. The first is
/// on the +x side.
pub fn ring_cameras(
    mesh: &TriMesh,
    n: usize,
    distance: f32,
    elevation_deg: f32,
    k: [[f32; 3]; 3],
    width: usize,
    height: usize,
) -> Result<Vec<Camera>> {
    ring_cameras_from(mesh, n, distance, elevation_deg, k, width, height, 0.0)
}

#[allow(clippy::too_many_arguments)]
fn ring_cameras_from(
    mesh: &TriMesh,
    n: usize,
    distance: f32,
    elevation_deg: f32,
    k: [[f32; 3]; 3],
    width: usize,
    height: usize,
    azimuth0_deg: f32,
) -> Result<Vec<Camera>> {
    if n == 0 {
        return Err(CoreError::Config("ring_cameras: n must be ≥ 1".into()));
    }
    if !(distance.is_finite() && distance > 0.0 && elevation_deg.is_finite()) {
        return Err(CoreError::Config(
            "ring_cameras: distance must be finite and > 0, elevation finite".into(),
        ));
    }
    let c = bbox_centre(mesh)?;
    let e = elevation_deg.to_radians();
    (0..n)
        .map(|i| {
            let a = (azimuth0_deg + 360.0 * i as f32 / n as f32).to_radians();
            let eye = add(
                c,
                scale([e.cos() * a.cos(), e.cos() * a.sin(), e.sin()], distance),
            );
            let cam = Camera {
                k,
                width,
                height,
                pose: look_at(eye, c, [0.0, 0.0, 1.0])?,
            };
            cam.validate()?;
            Ok(cam)
        })
        .collect()
}

/// All views rendered (with noise if given; view `i` uses seed `seed + i`) and fused into one
/// cloud in the world/mesh frame. Normals are None; viewpoints are all camera centres.
pub fn render_fused(
    mesh: &TriMesh,
    cameras: &[Camera],
    noise: Option<&NoiseModel>,
) -> Result<PointCloud> {
    let index = MeshIndex::new(mesh)?;
    let mut fused = PointCloud::default();
    for (i, cam) in cameras.iter().enumerate() {
        let depth = match noise {
            Some(nm) => {
                let nm = NoiseModel {
                    seed: nm.seed.wrapping_add(i as u64),
                    ..*nm
                };
                render_depth_noisy_indexed(&index, cam, &nm)?
            }
            None => render_depth_indexed(&index, cam)?,
        };
        let view = depth_to_world_cloud(&depth, cam)?;
        fused.points.extend(view.points);
        fused.viewpoints.push(cam.centre());
    }
    Ok(fused)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::{box_mesh, icosphere};

    fn cam_at(eye: P3, target: P3, f: f32, w: usize, h: usize) -> Camera {
        Camera {
            k: intrinsics(f, f, (w / 2) as f32, (h / 2) as f32),
            width: w,
            height: h,
            pose: look_at(eye, target, [0.0, -1.0, 0.0]).unwrap(),
        }
    }

    #[test]
    fn look_at_axes() {
        let p = look_at([0.0, 0.0, -2.0], [0.0; 3], [0.0, -1.0, 0.0]).unwrap();
        let c = Camera {
            k: intrinsics(1.0, 1.0, 0.0, 0.0),
            width: 1,
            height: 1,
            pose: p,
        };
        c.validate().unwrap();
        assert_eq!(c.axis(2), [0.0, 0.0, 1.0]);
        // up = −y world means image y (down) = +y world, x right = −x world... check handedness only.
        assert!((dot(cross(c.axis(0), c.axis(1)), c.axis(2)) - 1.0).abs() < 1e-6);
        assert!(
            dot(c.axis(1), [0.0, -1.0, 0.0]) < -0.99,
            "image down is away from up"
        );
        assert!(look_at([1.0; 3], [1.0; 3], [0.0, 0.0, 1.0]).is_err());
        // Up parallel to the view still gives a valid pose.
        let p = look_at([0.0, 0.0, 1.0], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
        Camera { pose: p, ..c }.validate().unwrap();
    }

    #[test]
    fn cube_centre_depth_and_background() {
        let cube = box_mesh([0.0; 3], [0.5; 3]);
        let cam = cam_at([0.0, 0.0, -2.0], [0.0; 3], 50.0, 65, 65);
        let d = render_depth(&cube, &cam).unwrap();
        assert_eq!(d.len(), 65 * 65);
        assert!(
            (d[32 * 65 + 32] - 1.5).abs() < 1e-5,
            "centre depth {}",
            d[32 * 65 + 32]
        );
        // The front face projects to ±16.7 px; corners are background.
        assert_eq!(d[0], 0.0);
        assert_eq!(d[65 * 65 - 1], 0.0);
        // All hit pixels see the front face at constant depth 1.5 (camera z, not ray length).
        assert!(d
            .iter()
            .filter(|&&z| z > 0.0)
            .all(|&z| (z - 1.5).abs() < 1e-5));
    }

    #[test]
    fn sphere_centre_depth_within_tessellation_error() {
        let s = icosphere([0.0; 3], 0.1, 4);
        let cam = cam_at([0.0, 0.0, -0.5], [0.0; 3], 200.0, 101, 101);
        let d = render_depth(&s, &cam).unwrap();
        let c = d[50 * 101 + 50];
        // Level-4 icosphere: faces sit at most ~0.1 % of the radius inside the sphere.
        assert!((c - 0.4).abs() < 5e-4, "centre depth {c}");
        assert_eq!(d[0], 0.0);
    }

    #[test]
    fn noise_has_requested_sigma() {
        // A large plane at z = 1 (two triangles) facing the camera.
        let plane = TriMesh {
            vertices: vec![
                [-5.0, -5.0, 1.0],
                [5.0, -5.0, 1.0],
                [5.0, 5.0, 1.0],
                [-5.0, 5.0, 1.0],
            ],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        };
        let cam = cam_at([0.0; 3], [0.0, 0.0, 1.0], 100.0, 100, 100);
        for (sigma, quad, eye_z, want) in [(0.005, 0.0, 0.0, 0.005), (0.001, 0.001, -1.0, 0.005)] {
            let cam = Camera {
                pose: look_at([0.0, 0.0, eye_z], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]).unwrap(),
                ..cam
            };
            let truth = 1.0 - eye_z;
            let nm = NoiseModel {
                sigma,
                sigma_quadratic: quad,
                grazing_dropout_deg: 90.0,
                quantisation: None,
                seed: 7,
            };
            let d = render_depth_noisy(&plane, &cam, &nm).unwrap();
            let n = d.len() as f64;
            let m = d.iter().map(|&z| z as f64).sum::<f64>() / n;
            let sd = (d.iter().map(|&z| (z as f64 - m).powi(2)).sum::<f64>() / n).sqrt();
            assert!((m - truth as f64).abs() < 2e-4, "mean {m}");
            assert!((sd / want - 1.0).abs() < 0.05, "σ {sd} want {want}");
            // Same seed, same image.
            assert_eq!(d, render_depth_noisy(&plane, &cam, &nm).unwrap());
        }
        let q = NoiseModel {
            sigma: 0.0,
            sigma_quadratic: 0.0,
            grazing_dropout_deg: 90.0,
            quantisation: Some(0.3),
            seed: 0,
        };
        let d = render_depth_noisy(&plane, &cam, &q).unwrap();
        assert!(d.iter().all(|&z| (z - 0.9).abs() < 1e-6));
        let bad = NoiseModel { sigma: -1.0, ..q };
        assert!(render_depth_noisy(&plane, &cam, &bad).is_err());
    }

    #[test]
    fn grazing_dropout_removes_the_rim() {
        let s = icosphere([0.0; 3], 0.1, 4);
        let cam = cam_at([0.0, 0.0, -0.5], [0.0; 3], 200.0, 101, 101);
        let clean = render_depth(&s, &cam).unwrap();
        let nm = NoiseModel {
            sigma: 0.0,
            sigma_quadratic: 0.0,
            grazing_dropout_deg: 60.0,
            quantisation: None,
            seed: 1,
        };
        let noisy = render_depth_noisy(&s, &cam, &nm).unwrap();
        let kept = noisy.iter().filter(|&&z| z > 0.0).count();
        let hit = clean.iter().filter(|&&z| z > 0.0).count();
        assert!(kept > 0 && kept < hit, "kept {kept} of {hit}");
        let dropped: Vec<f32> = clean
            .iter()
            .zip(&noisy)
            .map(|(&c, &n)| if c > 0.0 && n == 0.0 { c } else { 0.0 })
            .collect();
        let pts = depth_to_world_cloud(&dropped, &cam).unwrap().points;
        assert_eq!(pts.len(), hit - kept);
        // Every dropped pixel sees the true sphere normal at > 60° (minus facet error).
        for p in pts {
            let incidence = angle_deg(p, sub(cam.centre(), p));
            assert!(incidence > 55.0, "dropped pixel at incidence {incidence}°");
        }
        assert!(noisy[50 * 101 + 50] > 0.0);
    }

    #[test]
    fn back_projection_and_rigs() {
        let cube = box_mesh([0.0; 3], [0.5; 3]);
        let k = intrinsics(60.0, 60.0, 32.0, 24.0);
        let cams = opposing_cameras(&cube, 3.0, k, 64, 48).unwrap();
        assert!(cams[0].centre()[0] < 0.0 && cams[1].centre()[0] > 0.0);
        for c in &cams {
            assert!((norm(c.centre()) - 3.0).abs() < 1e-5);
            assert!(c.centre()[2] > 0.0, "elevated");
        }
        let cloud = render_fused(&cube, &cams, None).unwrap();
        assert_eq!(cloud.viewpoints.len(), 2);
        assert!(cloud.normals.is_none());
        assert!(cloud.points.len() > 1000);
        for p in &cloud.points {
            let m = p.iter().fold(0f32, |a, &v| a.max(v.abs()));
            assert!((m - 0.5).abs() < 1e-4, "point {p:?} off the cube surface");
        }
        // Both sides of the cube are seen.
        assert!(
            cloud.points.iter().any(|p| p[0] < -0.49) && cloud.points.iter().any(|p| p[0] > 0.49)
        );

        let ring = ring_cameras(&cube, 6, 2.0, 30.0, k, 64, 48).unwrap();
        assert_eq!(ring.len(), 6);
        for c in &ring {
            assert!((c.centre()[2] - 1.0).abs() < 1e-5);
        }
        assert!(ring_cameras(&cube, 0, 2.0, 30.0, k, 64, 48).is_err());
        let top = ring_cameras(&cube, 1, 2.0, 90.0, k, 64, 48).unwrap();
        assert!(render_depth(&cube, &top[0]).unwrap()[24 * 64 + 32] > 0.0);
    }

    #[test]
    fn fused_noisy_sphere_lies_near_the_surface() {
        let s = icosphere([0.2, -0.1, 0.05], 0.1, 3);
        let k = intrinsics(300.0, 300.0, 40.0, 30.0);
        let cams = ring_cameras(&s, 4, 0.6, 20.0, k, 80, 60).unwrap();
        let nm = NoiseModel {
            sigma: 0.001,
            sigma_quadratic: 0.0,
            grazing_dropout_deg: 75.0,
            quantisation: None,
            seed: 3,
        };
        let cloud = render_fused(&s, &cams, Some(&nm)).unwrap();
        assert_eq!(cloud.viewpoints.len(), 4);
        assert!(cloud.points.len() > 500);
        for p in &cloud.points {
            let r = norm(sub(*p, [0.2, -0.1, 0.05]));
            assert!((r - 0.1).abs() < 0.02, "radius {r}");
        }
    }

    #[test]
    fn rejects_bad_input() {
        let cube = box_mesh([0.0; 3], [0.5; 3]);
        let good = cam_at([0.0, 0.0, -2.0], [0.0; 3], 50.0, 8, 8);
        assert!(render_depth(&cube, &Camera { width: 0, ..good }).is_err());
        let mut k = good.k;
        k[0][0] = -1.0;
        assert!(render_depth(&cube, &Camera { k, ..good }).is_err());
        let mut pose = good.pose;
        pose[0][0] = 2.0;
        assert!(render_depth(&cube, &Camera { pose, ..good }).is_err());
        assert!(depth_to_world_cloud(&[1.0; 3], &good).is_err());
        assert!(render_depth(&TriMesh::default(), &good).is_err());
    }
}
