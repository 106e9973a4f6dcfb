//! Object-level simulation and analytic grasp checks on meshes: depth rendering with sensor
//! noise, jaw contacts, force closure, gripper collision, the antipodal baseline sampler, and
//! ACRONYM labels. All queries go through a [`MeshIndex`] (parry3d BVH).
pub mod acronym;
pub mod antipodal;
pub mod contacts;
pub mod force_closure;
pub mod gripper_collision;
pub mod mesh_index;
pub mod primitives;
pub mod render;

pub use acronym::{acronym_grasp_to_contacts, load_acronym_npy};
pub use antipodal::antipodal_candidates;
pub use contacts::{cast_closing_line, Contacts};
pub use force_closure::{antipodal_angle_deg, force_closure};
pub use gripper_collision::collides_with_mesh;
pub use mesh_index::MeshIndex;
pub use render::{
    depth_to_world_cloud, look_at, opposing_cameras, render_depth, render_depth_noisy,
    render_fused, ring_cameras, Camera, NoiseModel,
};
