//! `rcvgrasp._native`: the Rust side of the Python package (python/rcvgrasp wraps it). Arrays
//! cross as native-endian float32 `bytes` (the abi3 limited API has no buffer protocol before
//! Python 3.11); the wrapper checks dtypes and shapes, this side checks values with the library's
//! messages and runs the library's one detection call with the GIL released.
use pyo3::prelude::*;

mod arrays;
mod detect;
mod errors;
mod gripper;
mod load;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<gripper::PyGripper>()?;
    m.add_function(wrap_pyfunction!(detect::detect, m)?)?;
    m.add_function(wrap_pyfunction!(load::load, m)?)?;
    Ok(())
}
