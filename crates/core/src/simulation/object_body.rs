//! The object as a rigid body: parry's VHACD convex decomposition of the closed mesh for contact
//! (or, as an option, the mesh's own triangles), and mass, centre of mass and inertia from the
//! mesh's enclosed volume at a stated density. Built once per mesh and shared by every trial on it.
//!
//! Why convex parts stay the default although they over-cover the surface by up to a voxel and
//! fill the chord of curved thin walls: on the triangles a pad touches dozens of triangles, each a
//! manifold of its own, and rapier's friction held worse and 7× slower (traced: the mustard
//! bottle slid 12 mm along the pads under a 0.5 g shake; on the first 100 ACRONYM mug grasps the
//! jaws closed through the mug on 28 % of the trials with triangles, 39 % with convex parts,
//! at 1.8 vs 12.4 trials/s).
use crate::mesh::TriMesh;
use crate::{CoreError, Result};
use parry3d::mass_properties::MassProperties;
use parry3d::math::Point;
use parry3d::shape::{SharedShape, TriMeshFlags};
use parry3d::transformation::vhacd::VHACDParameters;
use std::collections::HashMap;

/// Smallest enclosed volume simulated (1 cm³): below it the mesh is a sheet, not a solid.
pub const MIN_VOLUME_M3: f64 = 1e-6;

/// The object's contact geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectShape {
    /// The mesh's triangles, one-sided (outward normals) with internal edges fixed, so a pad is
    /// pushed out along the true surface normal and thin walls keep their thickness.
    Mesh,
    /// parry's VHACD convex decomposition at this voxel resolution (parry's default 64).
    ConvexParts { resolution: u32 },
}

impl Default for ObjectShape {
    fn default() -> Self {
        Self::ConvexParts {
            resolution: VHACDParameters::default().resolution,
        }
    }
}

/// A mesh ready to simulate: validated, with its contact shape and mass properties.
#[derive(Clone)]
pub struct SimObject {
    /// The triangle mesh or the compound of convex parts, in the mesh frame.
    pub shape: SharedShape,
    pub kind: ObjectShape,
    pub parts: usize,
    pub volume_m3: f64,
    pub mass_properties: MassProperties,
    pub density_kg_m3: f32,
}

/// Why a mesh cannot be simulated as a rigid solid.
#[derive(Debug, thiserror::Error)]
pub enum SolidProblem {
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshProblem),
    #[error(
        "mesh is not closed: {open} edges are not shared by exactly two faces, more than one in a \
         thousand (a solid is needed for mass and inside/outside; thin shells are refused)"
    )]
    NotClosed { open: usize },
    #[error("mesh encloses {volume_m3:.3e} m³, less than 1 cm³ (flat, inside out or degenerate)")]
    NoVolume { volume_m3: f64 },
}

/// Counts edges used by other than two faces (0 for a closed manifold surface) and all edges.
/// Vertices at the same position count as one: OBJ and PLY loaders may split a vertex per face.
fn open_edges(mesh: &TriMesh) -> (usize, usize) {
    let mut id: HashMap<[u32; 3], u32> = HashMap::new();
    let welded: Vec<u32> = mesh
        .vertices
        .iter()
        .map(|v| {
            let n = id.len() as u32;
            *id.entry(v.map(|c| (c + 0.0).to_bits())).or_insert(n)
        })
        .collect();
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        let t = t.map(|i| welded[i as usize]);
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    (uses.values().filter(|&&n| n != 2).count(), uses.len())
}

/// Signed enclosed volume (m³, f64 sums): positive for outward-wound closed meshes.
pub fn signed_volume(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].map(f64::from));
            (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0
        })
        .sum()
}

/// Checks the mesh is a closed, outward-wound solid of at least [`MIN_VOLUME_M3`]. Up to one
/// edge in a thousand may be open or non-manifold (scanned meshes such as YCB's mustard bottle
/// have 3 of ~25 000): the enclosed volume is then still well defined to that order.
pub fn check_solid(mesh: &TriMesh) -> std::result::Result<f64, SolidProblem> {
    mesh.validate()?;
    let (open, edges) = open_edges(mesh);
    if open * 1000 > edges {
        return Err(SolidProblem::NotClosed { open });
    }
    let volume_m3 = signed_volume(mesh);
    if volume_m3.is_nan() || volume_m3 < MIN_VOLUME_M3 {
        return Err(SolidProblem::NoVolume { volume_m3 });
    }
    Ok(volume_m3)
}

impl SimObject {
    /// `mesh` (metres, closed) decomposed at parry's default resolution, with its mass
    /// properties at `density_kg_m3`.
    pub fn new(mesh: &TriMesh, density_kg_m3: f32) -> Result<Self> {
        Self::with_shape(mesh, density_kg_m3, ObjectShape::default())
    }

    /// [`SimObject::new`] with another contact shape. VHACD runs with parry's defaults besides
    /// the resolution (concavity 0.01 of the object's size, flood fill).
    pub fn with_shape(mesh: &TriMesh, density_kg_m3: f32, kind: ObjectShape) -> Result<Self> {
        let volume_m3 =
            check_solid(mesh).map_err(|e| CoreError::Input(format!("cannot simulate: {e}")))?;
        if !(density_kg_m3.is_finite() && density_kg_m3 > 0.0) {
            return Err(CoreError::Input(format!(
                "density must be finite and > 0, got {density_kg_m3}"
            )));
        }
        let vertices: Vec<Point<f32>> = mesh
            .vertices
            .iter()
            .map(|v| Point::new(v[0], v[1], v[2]))
            .collect();
        let mass_properties =
            MassProperties::from_trimesh(density_kg_m3, &vertices, &mesh.triangles);
        let shape = match kind {
            ObjectShape::Mesh => SharedShape::trimesh_with_flags(
                vertices,
                mesh.triangles.clone(),
                TriMeshFlags::FIX_INTERNAL_EDGES,
            ),
            ObjectShape::ConvexParts { resolution } => {
                let params = VHACDParameters {
                    resolution,
                    ..VHACDParameters::default()
                };
                SharedShape::convex_decomposition_with_params(&vertices, &mesh.triangles, &params)
            }
        };
        let parts = shape.as_compound().map_or(1, |c| c.shapes().len());
        Ok(Self {
            shape,
            kind,
            parts,
            volume_m3,
            mass_properties,
            density_kg_m3,
        })
    }

    pub fn mass_kg(&self) -> f32 {
        self.mass_properties.mass()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::primitives::{box_mesh, icosphere};

    #[test]
    fn box_mass_and_volume() {
        let o = SimObject::new(&box_mesh([0.1, 0.0, 0.0], [0.02, 0.03, 0.05]), 1000.0).unwrap();
        assert!((o.volume_m3 - 0.04 * 0.06 * 0.1).abs() < 1e-9);
        assert!((o.mass_kg() - 0.24).abs() < 1e-4, "{}", o.mass_kg());
        let c = o.mass_properties.local_com;
        assert!((c.x - 0.1).abs() < 1e-5 && c.y.abs() < 1e-5);
        assert!(o.parts >= 1);
    }

    #[test]
    fn open_flat_and_inverted_meshes_are_refused() {
        let mut open = icosphere([0.0; 3], 0.05, 2);
        open.triangles.pop();
        let e = SimObject::new(&open, 500.0).err().unwrap().to_string();
        assert!(e.contains("not closed"), "{e}");
        let mut inverted = box_mesh([0.0; 3], [0.02; 3]);
        for t in &mut inverted.triangles {
            t.swap(1, 2);
        }
        let e = SimObject::new(&inverted, 500.0).err().unwrap().to_string();
        assert!(e.contains("less than 1 cm³"), "{e}");
        let flat = box_mesh([0.0; 3], [0.02, 0.02, 0.0]);
        assert!(SimObject::new(&flat, 500.0).is_err());
        assert!(SimObject::new(&box_mesh([0.0; 3], [0.02; 3]), f32::NAN).is_err());
    }
}
