//! Grasp mechanics on meshes: jaw contacts along the closing line, force closure, gripper
//! collision, the antipodal baseline sampler, and closed test primitives. All queries go through a
//! [`MeshIndex`] (parry3d BVH).
pub mod antipodal;
pub mod contacts;
pub mod force_closure;
pub mod gripper_collision;
pub mod mesh_index;
pub mod primitives;

pub use antipodal::antipodal_candidates;
pub use contacts::{cast_closing_line, Contacts};
pub use force_closure::{antipodal_angle_deg, force_closure};
pub use gripper_collision::collides_with_mesh;
pub use mesh_index::MeshIndex;
