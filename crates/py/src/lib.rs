//! Python bindings: the `tiltsim._tiltsim` extension module.
use pyo3::prelude::*;

/// The extension module.
#[pymodule]
fn _tiltsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
