//! Sensor simulation: depth rendering of a mesh with a depth-camera noise model, camera rigs
//! (opposing pair, ring), back-projection to a fused world cloud, and the two clouds the object
//! protocol evaluates on ([`setup`]: mesh samples and a simulated two-view capture).
pub mod render;
pub mod setup;
pub mod single_view;
pub mod stereo_render;

pub use render::{
    depth_to_world_cloud, look_at, opposing_cameras, render_depth, render_depth_noisy,
    render_fused, ring_cameras, Camera, NoiseModel,
};
pub use setup::{mesh_cloud, rendered_cloud, CloudKind, SensorSetup};
