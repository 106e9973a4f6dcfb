//! Closed primitive meshes with known geometry (box, icosphere): ground truth for the tests and
//! simple synthetic objects. Triangles are wound counter-clockwise seen from outside.
use crate::geometry::{add, normalize, scale, P3};
use crate::mesh::TriMesh;
use std::collections::HashMap;

/// An axis-aligned box as 12 triangles.
pub fn box_mesh(centre: P3, half_extents: P3) -> TriMesh {
    let [hx, hy, hz] = half_extents;
    let vertices = (0..8)
        .map(|i| {
            let s = |bit: usize| if i & bit != 0 { 1.0 } else { -1.0 };
            add(centre, [s(1) * hx, s(2) * hy, s(4) * hz])
        })
        .collect();
    // Vertex i has x = bit 0, y = bit 1, z = bit 2.
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1], // -z
        [4, 5, 7],
        [4, 7, 6], // +z
        [0, 1, 5],
        [0, 5, 4], // -y
        [2, 6, 7],
        [2, 7, 3], // +y
        [0, 4, 6],
        [0, 6, 2], // -x
        [1, 3, 7],
        [1, 7, 5], // +x
    ];
    TriMesh {
        vertices,
        triangles,
    }
}

/// An icosphere: an icosahedron whose faces are split `subdivisions` times, vertices pushed to
/// the sphere. 20·4^s triangles; the largest radial error shrinks about 4× per subdivision.
pub fn icosphere(centre: P3, radius: f32, subdivisions: u32) -> TriMesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut unit: Vec<P3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .into_iter()
    .map(normalize)
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions.min(8) {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, unit: &mut Vec<P3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                unit.push(normalize(add(unit[a as usize], unit[b as usize])));
                (unit.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let ab = midpoint(a, b, &mut unit);
            let bc = midpoint(b, c, &mut unit);
            let ca = midpoint(c, a, &mut unit);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    TriMesh {
        vertices: unit
            .into_iter()
            .map(|v| add(centre, scale(v, radius)))
            .collect(),
        triangles: tris,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{cross, dot, mean, sub};

    /// Every face normal must point away from the centre (outward winding).
    fn assert_outward(m: &TriMesh, centre: P3) {
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            let f = mean([a, b, c]);
            assert!(dot(n, sub(f, centre)) > 0.0, "inward face {t:?}");
        }
    }

    #[test]
    fn primitives_are_wound_outward() {
        assert_outward(&box_mesh([0.1, 0.2, 0.3], [0.5, 0.2, 0.1]), [0.1, 0.2, 0.3]);
        let s = icosphere([0.0; 3], 0.1, 2);
        assert_eq!(s.triangles.len(), 320);
        assert_outward(&s, [0.0; 3]);
    }
}
