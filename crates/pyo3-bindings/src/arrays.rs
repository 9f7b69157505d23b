//! Checked NumPy inputs and zero-copy NumPy outputs.
//!
//! Inputs are borrowed read-only views of float64 arrays (any strides); Python scalars and
//! sequences are turned into small arrays first. Arrays of another dtype are refused rather than
//! silently copied, so a caller never pays for a hidden conversion of a large array.

use numpy::ndarray::{ArrayD, ArrayViewD, IxDyn};
use numpy::{
    dtype, IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Borrows `obj` as a float64 array, converting scalars and sequences (not other arrays).
pub fn f64_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    let py = obj.py();
    let array = match obj.cast::<PyUntypedArray>() {
        Ok(untyped) => {
            let dt = untyped.dtype();
            if !dt.is_equiv_to(&dtype::<f64>(py)) {
                return Err(PyValueError::new_err(format!(
                    "`{name}` must be a float64 array, got dtype {dt}; convert it with .astype(numpy.float64)"
                )));
            }
            untyped.clone()
        }
        Err(_) => {
            let converted = py
                .import("numpy")?
                .call_method1("asarray", (obj, "float64"))
                .map_err(|e| {
                    PyValueError::new_err(format!(
                        "`{name}` must be a number or an array of numbers: {e}"
                    ))
                })?;
            converted.cast_into::<PyUntypedArray>()?
        }
    };
    let typed = array.cast_into::<PyArrayDyn<f64>>()?;
    typed
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be borrowed: {e}")))
}

/// Fails with a message naming the first NaN or infinite value of `view`.
pub fn check_finite(view: &ArrayViewD<'_, f64>, name: &str) -> PyResult<()> {
    if let Some(flat) = view.iter().position(|v| !v.is_finite()) {
        let index = unravel(flat, view.shape());
        return Err(PyValueError::new_err(format!(
            "`{name}` has a non-finite value at index {index:?}"
        )));
    }
    Ok(())
}

/// Fails unless `view` has the given shape; `None` entries accept any length.
pub fn check_shape(
    view: &ArrayViewD<'_, f64>,
    name: &str,
    expected: &[Option<usize>],
) -> PyResult<()> {
    let shape = view.shape();
    let ok = shape.len() == expected.len()
        && shape
            .iter()
            .zip(expected)
            .all(|(s, e)| e.is_none_or(|e| e == *s));
    if ok {
        return Ok(());
    }
    let want: Vec<String> = expected
        .iter()
        .map(|e| e.map_or("N".to_string(), |e| e.to_string()))
        .collect();
    let comma = if want.len() == 1 { "," } else { "" };
    Err(PyValueError::new_err(format!(
        "`{name}` must have shape ({}{comma}), got {shape:?}",
        want.join(", ")
    )))
}

/// The broadcast shape of two arrays, as NumPy defines it.
pub fn broadcast_shape(a: &[usize], b: &[usize], names: (&str, &str)) -> PyResult<Vec<usize>> {
    let n = a.len().max(b.len());
    let pad = |s: &[usize], i: usize| {
        let offset = n - s.len();
        if i < offset {
            1
        } else {
            s[i - offset]
        }
    };
    (0..n)
        .map(|i| match (pad(a, i), pad(b, i)) {
            (x, y) if x == y || y == 1 => Ok(x),
            (1, y) => Ok(y),
            _ => Err(PyValueError::new_err(format!(
                "`{}` with shape {a:?} and `{}` with shape {b:?} do not broadcast together",
                names.0, names.1
            ))),
        })
        .collect()
}

/// Borrows `obj` as a C-contiguous float32 `(N, 3)` point array, the layout of every cloud.
pub fn points_f32<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, f32>> {
    let want = "a C-contiguous float32 array of shape (N, 3)";
    let untyped = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!("`{name}` must be {want}, got {}", type_name(obj)))
    })?;
    let dt = untyped.dtype();
    if !dt.is_equiv_to(&dtype::<f32>(obj.py())) {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be {want}, got dtype {dt}; \
             use numpy.ascontiguousarray({name}, dtype=numpy.float32)"
        )));
    }
    if untyped.ndim() != 2 || untyped.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be {want}, got shape {:?}",
            untyped.shape()
        )));
    }
    if !untyped.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be {want}, got a strided view; use numpy.ascontiguousarray({name})"
        )));
    }
    let typed = untyped.cast::<PyArrayDyn<f32>>()?;
    typed
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("`{name}` cannot be borrowed: {e}")))
}

/// Views a borrowed contiguous `(N, 3)` float32 array as points, without copying.
pub fn as_points<'a>(array: &'a PyReadonlyArrayDyn<'_, f32>) -> PyResult<&'a [[f32; 3]]> {
    let flat = array
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("points are not contiguous: {e}")))?;
    Ok(flat.as_chunks::<3>().0)
}

/// A fixed-size vector of finite numbers (an origin, a direction, a corner).
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let a = f64_array(obj, name)?;
    let v = a.as_array();
    check_shape(&v, name, &[Some(N)])?;
    check_finite(&v, name)?;
    Ok(std::array::from_fn(|i| v[i]))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".into())
}

/// Moves a flat vector into a NumPy array of `shape` without copying.
pub fn into_numpy<'py, T: numpy::Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: Vec<usize>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let array = ArrayD::from_shape_vec(IxDyn(&shape), data)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(array.into_pyarray(py))
}

fn unravel(mut flat: usize, shape: &[usize]) -> Vec<usize> {
    let mut index = vec![0; shape.len()];
    for (i, &len) in shape.iter().enumerate().rev() {
        if len > 0 {
            index[i] = flat % len;
            flat /= len;
        }
    }
    index
}
