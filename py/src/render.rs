//! Images: `render`'s output as arrays, its palette, and PNG files.

use env_core::render::Image;
use numpy::ndarray::Array;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::guard;

/// Largest image side `render` draws (an 8192² RGB image is 192 MiB).
pub const MAX_RENDER_SIDE: usize = 8192;

/// A rendered image as an RGB uint8 `(h, w, 3)` array.
pub fn image_array(py: Python<'_>, img: Image) -> PyResult<Bound<'_, PyArray3<u8>>> {
    Array::from_shape_vec((img.height, img.width, 3), img.rgb)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The colours of `render`: `{"legend": [(name, (r, g, b)), ...], "robots": [(r, g, b), ...]}`
/// (robot `i` has `robots[i % len(robots)]`).
#[pyfunction]
pub fn render_palette(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let legend: Vec<(&str, (u8, u8, u8))> =
        env_core::render::LEGEND.iter().map(|&(n, [r, g, b])| (n, (r, g, b))).collect();
    let robots: Vec<(u8, u8, u8)> =
        env_core::render::ROBOT_COLOURS.iter().map(|&[r, g, b]| (r, g, b)).collect();
    d.set_item("legend", legend)?;
    d.set_item("robots", robots)?;
    Ok(d)
}

/// Write an RGB uint8 `(h, w, 3)` array as PNG.
#[pyfunction]
pub fn save_png(
    py: Python<'_>,
    path: std::path::PathBuf,
    image: PyReadonlyArray3<'_, u8>,
) -> PyResult<()> {
    let shape = image.shape().to_vec();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(PyValueError::new_err(format!(
            "image must have shape (h, w, 3) with h, w > 0, got {shape:?}"
        )));
    }
    // A broadcast array holds a huge image in a few bytes: bound what is copied out of it.
    if shape[0] > MAX_RENDER_SIDE || shape[1] > MAX_RENDER_SIDE {
        return Err(PyValueError::new_err(format!(
            "image must be at most {MAX_RENDER_SIDE} × {MAX_RENDER_SIDE} pixels (h, w), got {shape:?}"
        )));
    }
    let rgb: Vec<u8> = image.as_array().iter().copied().collect();
    let img = Image { width: shape[1], height: shape[0], rgb };
    py.detach(|| guard(|| img.write_png(&path)))
}
