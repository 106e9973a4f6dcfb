//! Loaders for external grasp datasets: ACRONYM's simulated parallel-jaw labels (`.npy` exports),
//! turned into jaw contacts on the object's mesh. (Not to be confused with [`crate::dataset`], the
//! store of generated training pairs.)
pub mod acronym;
pub mod acronym_h5;

pub use acronym::{acronym_grasp_to_contacts, load_acronym_npy};
pub use acronym_h5::{load_acronym_h5, AcronymFile};
