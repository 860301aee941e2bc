//! Checked conversions between Python objects and Rust buffers: float64 arrays (or sequences
//! of floats) in, freshly allocated or caller-provided (`out=`) float64 arrays out.
//!
//! Every error is a Python exception with the argument's name: `TypeError` for the wrong
//! kind of object or dtype, `ValueError` for the wrong shape, NaN/inf or an unknown name.
use ambf_spatial::{Mat3, Se3, Vec3};
use nalgebra::{DMatrix, Matrix4};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Checks that all entries are finite.
pub fn check_finite(name: &str, v: &[f64]) -> PyResult<()> {
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{k}] is {}; {name} must be finite",
            v[k]
        )));
    }
    Ok(())
}

/// Checks that a scalar argument is finite.
pub fn check_scalar(name: &str, x: f64) -> PyResult<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "{name} is {x}; {name} must be finite"
        )))
    }
}

/// The fields of `obj` when it is an ndarray of native-endian float64 (no copy, no
/// rust-numpy machinery): the fast path of every array argument.
#[inline]
fn raw_f64_fields<'a>(
    obj: &'a Bound<'_, PyAny>,
) -> Option<&'a numpy::npyffi::PyArrayObject_fields> {
    use numpy::npyffi::{PyArrayObject, PyArray_Check, NPY_TYPES};
    let ptr = obj.as_ptr();
    // SAFETY: the type check comes first; the fields of a live ndarray (kept alive by
    // `obj`) are read while the GIL is held.
    unsafe {
        if PyArray_Check(obj.py(), ptr) == 0 {
            return None;
        }
        let f = &(*(ptr as *mut PyArrayObject)).fields;
        if f.descr.is_null() {
            return None;
        }
        let d = &(*f.descr).fields;
        let native = matches!(d.byteorder as u8, b'=' | b'|')
            || (cfg!(target_endian = "little") && d.byteorder as u8 == b'<');
        (d.type_num == NPY_TYPES::NPY_DOUBLE as i32 && native).then_some(f)
    }
}

/// The fast path of [`read_vec`]: a 1-D float64 ndarray of length `n` with unit stride.
#[inline]
fn fast_f64_slice<'a>(obj: &'a Bound<'_, PyAny>, n: usize) -> Option<&'a [f64]> {
    let f = raw_f64_fields(obj)?;
    // SAFETY: as above; the data is copied out by the caller before any Python code runs.
    unsafe {
        if f.nd != 1
            || *f.dimensions as usize != n
            || (n > 1 && *f.strides != 8)
            || !(f.data as *const f64).is_aligned()
        {
            return None;
        }
        if n == 0 {
            return Some(&[]);
        }
        Some(std::slice::from_raw_parts(f.data as *const f64, n))
    }
}

/// Reads a 1-D float64 array (or a sequence of floats) of length `buf.len()` into `buf`.
/// `finite`: reject NaN and ±inf.
pub fn read_vec(obj: &Bound<'_, PyAny>, name: &str, buf: &mut [f64], finite: bool) -> PyResult<()> {
    let n = buf.len();
    if let Some(s) = fast_f64_slice(obj, n) {
        buf.copy_from_slice(s);
        if finite {
            check_finite(name, buf)?;
        }
        return Ok(());
    }
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let len = a.len();
        if len != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {len} entries, expected {n}"
            )));
        }
        // SAFETY: the GIL is held and the slice is copied at once, before any Python code
        // can run; inputs are copied so that `out=` may alias them.
        match unsafe { a.as_slice() } {
            Ok(s) => buf.copy_from_slice(s),
            Err(_) => {
                let ro = a
                    .try_readonly()
                    .map_err(|e| PyValueError::new_err(format!("{name} cannot be read: {e}")))?;
                for (b, x) in buf.iter_mut().zip(ro.as_array().iter()) {
                    *b = *x;
                }
            }
        }
    } else if let Ok(u) = obj.cast::<PyUntypedArray>() {
        if u.ndim() != 1 {
            return Err(PyValueError::new_err(format!(
                "{name} must be a 1-D array of {n} entries, got shape {}",
                shape_text(u.shape())
            )));
        }
        return Err(PyTypeError::new_err(format!(
            "{name} must be a float64 array, got dtype {}",
            u.dtype()
        )));
    } else {
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a float64 array or a sequence of {n} floats, got {}",
                type_name(obj)
            )));
        }
        let v: Vec<f64> = obj.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a float64 array or a sequence of {n} floats, got {}",
                type_name(obj)
            ))
        })?;
        if v.len() != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {} entries, expected {n}",
                v.len()
            )));
        }
        buf.copy_from_slice(&v);
    }
    if finite {
        check_finite(name, buf)?;
    }
    Ok(())
}

/// A 1-D vector of length `n` as a `Vec`.
pub fn vec_of(obj: &Bound<'_, PyAny>, name: &str, n: usize, finite: bool) -> PyResult<Vec<f64>> {
    let mut v = vec![0.0; n];
    read_vec(obj, name, &mut v, finite)?;
    Ok(v)
}

/// A 1-D vector of any length.
pub fn vec_any(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let n = if let Ok(u) = obj.cast::<PyUntypedArray>() {
        if u.ndim() != 1 {
            return Err(PyValueError::new_err(format!(
                "{name} must be a 1-D array, got shape {}",
                shape_text(u.shape())
            )));
        }
        u.len()
    } else {
        obj.len().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a float64 array or a sequence of floats, got {}",
                type_name(obj)
            ))
        })?
    };
    vec_of(obj, name, n, true)
}

pub fn vec3_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    let mut b = [0.0; 3];
    read_vec(obj, name, &mut b, true)?;
    Ok(Vec3::new(b[0], b[1], b[2]))
}

pub fn vec6_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<nalgebra::Vector6<f64>> {
    let mut b = [0.0; 6];
    read_vec(obj, name, &mut b, true)?;
    Ok(nalgebra::Vector6::from_column_slice(&b))
}

/// A 4×4 homogeneous transform (float64 array or nested sequences); the rotation block must
/// be orthonormal to 1e-6 and the last row (0, 0, 0, 1).
pub fn se3_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Se3> {
    let rows: Vec<Vec<f64>> = if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        let ro = a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("{name} cannot be read: {e}")))?;
        let v = ro.as_array();
        v.rows().into_iter().map(|r| r.to_vec()).collect()
    } else if let Ok(u) = obj.cast::<PyUntypedArray>() {
        if u.ndim() != 2 {
            return Err(PyValueError::new_err(format!(
                "{name} must be a 4x4 array, got shape {}",
                shape_text(u.shape())
            )));
        }
        return Err(PyTypeError::new_err(format!(
            "{name} must be a float64 array, got dtype {}",
            u.dtype()
        )));
    } else {
        obj.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{name} must be a 4x4 float64 array, got {}",
                type_name(obj)
            ))
        })?
    };
    if rows.len() != 4 || rows.iter().any(|r| r.len() != 4) {
        return Err(PyValueError::new_err(format!(
            "{name} must be a 4x4 homogeneous transform, got {} rows of lengths {:?}",
            rows.len(),
            rows.iter().map(|r| r.len()).collect::<Vec<_>>()
        )));
    }
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    check_finite(name, &flat)?;
    let m = Matrix4::from_row_slice(&flat);
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(PyValueError::new_err(format!(
            "{name}: the last row of a homogeneous transform must be (0, 0, 0, 1), got {last:?}"
        )));
    }
    let r: Mat3 = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (r.transpose() * r - Mat3::identity()).amax();
    if err > 1e-6 || r.determinant() < 0.0 {
        return Err(PyValueError::new_err(format!(
            "{name}: the rotation block is not a rotation (|RᵀR − I| = {err:.2e}, det = {:.3})",
            r.determinant()
        )));
    }
    Ok(Se3::from_homogeneous(&m))
}

fn out_type_error(out: &Bound<'_, PyAny>, shape: &[usize]) -> PyErr {
    if let Ok(u) = out.cast::<PyUntypedArray>() {
        if u.shape() != shape {
            return PyValueError::new_err(format!(
                "out must have shape {}, got {}",
                shape_text(shape),
                shape_text(u.shape())
            ));
        }
        return PyTypeError::new_err(format!(
            "out must be a float64 array, got dtype {}",
            u.dtype()
        ));
    }
    PyTypeError::new_err(format!(
        "out must be a float64 numpy array of shape {}, got {}",
        shape_text(shape),
        type_name(out)
    ))
}

/// Copies `data` (row-major, `shape`) into `out` (checked: float64, that shape, C-contiguous,
/// writable) or into a new array.
fn fill_out<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    shape: &[usize],
    write: impl FnOnce(&mut [f64]),
) -> PyResult<Bound<'py, PyUntypedArray>> {
    match out {
        None => {
            // SAFETY: a new uninitialized C-contiguous array that nothing else references;
            // every `write` closure of this module writes all of its elements.
            macro_rules! fresh {
                ($a:expr) => {{
                    let a = unsafe { $a };
                    write(unsafe { a.as_slice_mut() }.expect("a new array is contiguous"));
                    a.into_any().cast_into::<PyUntypedArray>()?
                }};
            }
            Ok(match shape.len() {
                1 => fresh!(PyArray1::<f64>::new(py, shape[0], false)),
                2 => fresh!(PyArray2::<f64>::new(py, [shape[0], shape[1]], false)),
                _ => fresh!(PyArray3::<f64>::new(
                    py,
                    [shape[0], shape[1], shape[2]],
                    false
                )),
            })
        }
        Some(o) => {
            let Some(f) = raw_f64_fields(o) else {
                return Err(out_type_error(o, shape));
            };
            // SAFETY: `f` describes a live float64 ndarray; `dimensions` has `nd` entries.
            let dims = unsafe { std::slice::from_raw_parts(f.dimensions, f.nd.max(0) as usize) };
            if dims.len() != shape.len() || dims.iter().zip(shape).any(|(d, s)| *d as usize != *s) {
                return Err(PyValueError::new_err(format!(
                    "out must have shape {}, got {}",
                    shape_text(shape),
                    shape_text(&dims.iter().map(|d| *d as usize).collect::<Vec<_>>())
                )));
            }
            if f.flags & numpy::npyffi::NPY_ARRAY_WRITEABLE == 0 {
                return Err(PyValueError::new_err(
                    "out is not writable (read-only array)",
                ));
            }
            if f.flags & numpy::npyffi::NPY_ARRAY_C_CONTIGUOUS == 0
                || !(f.data as *const f64).is_aligned()
            {
                return Err(PyValueError::new_err(
                    "out must be C-contiguous (and aligned)",
                ));
            }
            let size: usize = shape.iter().product();
            // SAFETY: float64, C-contiguous, aligned, writable, exactly `size` elements
            // (checked above); the inputs were copied before, so `out` may alias an input;
            // no Python code runs while the slice lives.
            let s = unsafe { std::slice::from_raw_parts_mut(f.data as *mut f64, size) };
            write(s);
            // SAFETY: `o` passed PyArray_Check.
            Ok(unsafe { o.clone().cast_into_unchecked::<PyUntypedArray>() })
        }
    }
}

pub fn out_vec<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    v: &[f64],
) -> PyResult<Bound<'py, PyUntypedArray>> {
    fill_out(py, out, &[v.len()], |s| s.copy_from_slice(v))
}

/// A vector of length `n` whose entry i is `get(i)` (no intermediate buffer).
pub fn out_vec_fn<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    n: usize,
    get: impl Fn(usize) -> f64,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    fill_out(py, out, &[n], |s| {
        for (i, x) in s.iter_mut().enumerate() {
            *x = get(i);
        }
    })
}

/// A column-major nalgebra matrix view (`rows × cols`, element (r, c) at `get(r, c)`).
pub fn out_mat<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    rows: usize,
    cols: usize,
    get: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    fill_out(py, out, &[rows, cols], |s| {
        for r in 0..rows {
            for c in 0..cols {
                s[r * cols + c] = get(r, c);
            }
        }
    })
}

pub fn out_dmat<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    m: &DMatrix<f64>,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    out_mat(py, out, m.nrows(), m.ncols(), |r, c| m[(r, c)])
}

fn write_se3(x: &Se3, s: &mut [f64]) {
    for r in 0..3 {
        for c in 0..3 {
            s[r * 4 + c] = x.rot[(r, c)];
        }
        s[r * 4 + 3] = x.trans[r];
    }
    s[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

pub fn out_se3<'py>(py: Python<'py>, x: &Se3) -> PyResult<Bound<'py, PyUntypedArray>> {
    fill_out(py, None, &[4, 4], |s| write_se3(x, s))
}

pub fn out_se3_stack<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    xs: &[Se3],
) -> PyResult<Bound<'py, PyUntypedArray>> {
    fill_out(py, out, &[xs.len(), 4, 4], |s| {
        for (k, x) in xs.iter().enumerate() {
            write_se3(x, &mut s[16 * k..16 * (k + 1)]);
        }
    })
}
