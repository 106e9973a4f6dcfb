//! Helpers shared by the io tests (the shared data folder, temporary files, error checks, a test
//! sphere) and the tests of the dispatch, units and frames.
use super::*;
use crate::geometry::{add, normalize, scale, sub};
use std::io::Write;
use std::path::PathBuf;

/// The path of a file of the project's shared data: `RCVGRASP_SHARED_DATA`, or `shared/data`
/// beside the checkout (as CI lays it out). The tests that call this are `#[ignore]`d so a clone
/// without the data passes; CI runs them with `--include-ignored`, and a missing file fails loudly.
pub(crate) fn data(rel: &str) -> PathBuf {
    let root = std::env::var_os("RCVGRASP_SHARED_DATA").map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")),
        PathBuf::from,
    );
    let path = root.join(rel);
    assert!(
        path.exists(),
        "shared data file {} is missing: this test needs ../shared/data beside the checkout \
         (or RCVGRASP_SHARED_DATA)",
        path.display()
    );
    path
}

pub(crate) fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

pub(crate) fn write(dir: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.path().join(name);
    let mut f = std::fs::File::create(&p).expect("create");
    f.write_all(bytes).expect("write");
    p
}

/// Asserts an error whose message contains every one of `needles`.
#[track_caller]
pub(crate) fn assert_err<T>(r: Result<T>, needles: &[&str]) {
    let msg = match r {
        Ok(_) => panic!("expected an error containing {needles:?}, got Ok"),
        Err(e) => e.to_string(),
    };
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} lacks {n:?}");
    }
}

pub(crate) fn extents(points: &[P3]) -> P3 {
    let (lo, hi) = crate::geometry::bounds(points).unwrap();
    sub(hi, lo)
}

/// The bounding-box extents, smallest first.
pub(crate) fn sorted_extents(points: &[P3]) -> Vec<f32> {
    let mut e = extents(points).to_vec();
    e.sort_by(f32::total_cmp);
    e
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn ply_linemod_ape_and_auto_units() {
    let m = match load_ply(data("meshes/linemod/ape.ply")).unwrap() {
        Loaded::Mesh(m) => m,
        _ => panic!("ape should be a mesh"),
    };
    assert_eq!((m.vertices.len(), m.triangles.len()), (5841, 11678));
    let opts = LoadOptions {
        mesh_samples: 2000,
        ..Default::default()
    };
    let (c, warnings) = load_cloud(&data("meshes/linemod/ape.ply"), &opts).unwrap();
    assert_eq!(c.points.len(), 2000);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("millimetres") && warnings[0].contains("ape.ply"));
    let e = extents(&c.points);
    assert!(e.iter().all(|&v| v > 0.06 && v < 0.095), "{e:?}");
    // Explicit metres keeps the numbers; YCB (metres) under Auto has no warning.
    let (c, w) = load_cloud(
        &data("meshes/linemod/ape.ply"),
        &LoadOptions {
            units: Units::Metres,
            mesh_samples: 100,
            seed: 1,
        },
    )
    .unwrap();
    assert!(w.is_empty() && extents(&c.points)[2] > 50.0);
    let (_, w) = load_cloud(&data("meshes/ycb/013_apple.ply"), &opts).unwrap();
    assert!(w.is_empty(), "{w:?}");
    let mm = load_mesh(data("meshes/linemod/ape.ply"), Units::Millimetres).unwrap();
    assert!((extents(&mm.vertices)[2] - 0.09177).abs() < 0.001);
    // The mesh loader gives the same unit warning as the cloud loader.
    let (auto, w) = load_mesh_with_warnings(data("meshes/linemod/ape.ply"), Units::Auto).unwrap();
    assert_eq!(w, warnings);
    assert_eq!(auto.vertices, mm.vertices);
    let (_, w) = load_mesh_with_warnings(data("meshes/ycb/013_apple.ply"), Units::Auto).unwrap();
    assert!(w.is_empty(), "{w:?}");
}

pub(crate) fn sphere(levels: usize, invert: bool) -> TriMesh {
    let mut v: Vec<P3> = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let mut t: Vec<[u32; 3]> = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut nt = Vec::new();
        for tri in &t {
            let mut m = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[k] = *mid.entry(key).or_insert_with(|| {
                    v.push(normalize(scale(add(v[a as usize], v[b as usize]), 0.5)));
                    (v.len() - 1) as u32
                });
            }
            nt.push([tri[0], m[0], m[2]]);
            nt.push([tri[1], m[1], m[0]]);
            nt.push([tri[2], m[2], m[1]]);
            nt.push(m);
        }
        t = nt;
    }
    if invert {
        for tri in &mut t {
            tri.swap(1, 2);
        }
    }
    TriMesh {
        vertices: v,
        triangles: t,
    }
}

#[test]
fn extrinsic_and_fuse() {
    let mut c = PointCloud {
        points: vec![[1.0, 0.0, 0.0]],
        normals: Some(vec![[1.0, 0.0, 0.0]]),
        viewpoints: vec![[0.0; 3]],
    };
    // Rotate 90° about z, then translate by (0, 0, 1).
    let t = [
        [0.0, -1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 1.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    apply_extrinsic(&mut c, crate::camera::extrinsics_from_matrix(&t).unwrap());
    assert_eq!(c.points[0], [0.0, 1.0, 1.0]);
    assert_eq!(c.normals.as_ref().unwrap()[0], [0.0, 1.0, 0.0]);
    assert_eq!(c.viewpoints[0], [0.0, 0.0, 1.0]);
    let d = PointCloud {
        points: vec![[5.0; 3], [6.0; 3]],
        normals: None,
        viewpoints: vec![[0.0, 0.0, 1.0], [2.0; 3]],
    };
    let f = fuse(vec![c.clone(), d]);
    assert_eq!(f.points.len(), 3);
    assert!(f.normals.is_none());
    assert_eq!(f.viewpoints.len(), 2);
    let f = fuse(vec![c.clone(), c.clone()]);
    assert_eq!(f.normals.as_ref().unwrap().len(), 2);
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn bad_paths_and_extensions() {
    // 43. nonexistent files, for every loader
    let missing = Path::new("/nonexistent/dir/missing_file.ply");
    assert_err(load_ply(missing), &["missing_file.ply", "cannot read"]);
    assert_err(load_pcd("/nonexistent/a.pcd"), &["a.pcd", "cannot read"]);
    assert_err(load_obj("/nonexistent/a.obj"), &["a.obj"]);
    assert_err(load_stl("/nonexistent/a.stl"), &["a.stl", "cannot read"]);
    assert_err(
        load_npy_points("/nonexistent/a.npy"),
        &["a.npy", "cannot read"],
    );
    assert_err(
        load_depth("/nonexistent/d.png", Intrinsics::new(1.0, 1.0, 0.0, 0.0)),
        &["d.png", "cannot read"],
    );
    assert_err(
        load_cloud(missing, &LoadOptions::default()),
        &["missing_file.ply"],
    );
    // 44. unknown extension
    let dir = tmp();
    let p = write(&dir, "cloud.xyz", b"0 0 0\n");
    assert_err(
        load_cloud(&p, &LoadOptions::default()),
        &["cloud.xyz", "unknown"],
    );
    assert_err(load_mesh(&p, Units::Metres), &["cloud.xyz", "unknown"]);
    let p = write(&dir, "noext", b"0 0 0\n");
    assert_err(
        load_cloud(&p, &LoadOptions::default()),
        &["noext", "unknown"],
    );
    // 45. a mesh sampled with 0 samples through load_cloud names the file
    let opts = LoadOptions {
        mesh_samples: 0,
        ..Default::default()
    };
    assert_err(
        load_cloud(&data("meshes/ycb/013_apple.ply"), &opts),
        &["013_apple.ply", "count"],
    );
}

#[test]
fn units_parse() {
    assert_eq!("m".parse::<Units>().unwrap(), Units::Metres);
    assert_eq!("mm".parse::<Units>().unwrap(), Units::Millimetres);
    assert_eq!("auto".parse::<Units>().unwrap(), Units::Auto);
    let e = "furlongs".parse::<Units>().unwrap_err().to_string();
    assert!(e.contains("furlongs") && e.contains("m, mm, auto"), "{e}");
    let p = Path::new("x.ply");
    assert_eq!(Units::Auto.scale_for(p, 5.0), (1.0, None));
    let (s, w) = Units::Auto.scale_for(p, 5.5);
    assert!(s == 0.001 && w.unwrap().contains("x.ply"));
    assert_eq!(Units::Millimetres.scale_for(p, 0.1), (0.001, None));
    assert_eq!(Units::Metres.scale_for(p, 100.0), (1.0, None));
}
