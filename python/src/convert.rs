//! Values between Python and cbdem: scene values as TOML, the library's errors as Python
//! exceptions, rows and events as columns.

use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyMemoryError, PyOSError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use cbdem::base::error::Error;
use cbdem::output::events::contact_name;
use cbdem::model::records::{Event, EventKind, Row};
use cbdem::scene::WALL_NAMES;

/// The library's error as the Python exception a caller would catch for it: a value out of
/// range is a `ValueError`, a missing file a `FileNotFoundError`, and so on; the message is
/// the command line's, which names the field, flag or file.
pub fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match &e {
        Error::Flag { .. }
        | Error::Toml { .. }
        | Error::Missing { .. }
        | Error::Invalid { .. }
        | Error::Unstable { .. }
        | Error::TwinOnly { .. }
        | Error::TooLarge { .. }
        | Error::SweepScene { .. }
        | Error::DuplicateName { .. } => PyValueError::new_err(message),
        Error::Io { source, .. } | Error::Read { source, .. } | Error::Output { source, .. } => {
            if source.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(message)
            } else {
                PyOSError::new_err(message)
            }
        }
        Error::FolderInUse { .. } => PyFileExistsError::new_err(message),
        Error::Memory { .. } => PyMemoryError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// A Python value as the TOML value a scene file would hold; `key` (dotted) names it in the
/// error for a value TOML has no type for.
pub fn to_toml(key: &str, obj: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    // bool before int: Python's bool is an int.
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(to_table(key, d)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            items.push(to_toml(&format!("{key}[{i}]"), &x?)?);
        }
        return Ok(toml::Value::Array(items));
    }
    // NumPy's scalars and arrays become Python's own values and lists this way.
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return to_toml(key, &plain);
        }
    }
    Err(PyValueError::new_err(format!(
        "scene field `{key}`: a {} is no scene value (bool, int, float, str, list or dict)",
        obj.get_type().name()?
    )))
}

/// A Python dict as a TOML table; keys must be strings.
pub fn to_table(key: &str, d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "scene table `{}`: its keys must be strings, not {}",
                if key.is_empty() { "(top)" } else { key },
                k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        })?;
        let path = if key.is_empty() {
            k.clone()
        } else {
            format!("{key}.{k}")
        };
        t.insert(k, to_toml(&path, &v)?);
    }
    Ok(t)
}

/// A TOML value as Python's (dates as their text).
pub fn to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}

/// The column names of a header line of cbdem's CSV files.
fn names(header: &str) -> impl Iterator<Item = &str> {
    header.trim_end().split(',')
}

/// Rows as stress_strain.csv's columns, named as its header names them, at full precision.
pub fn rows_dict<'py>(py: Python<'py>, rows: &[Row]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut n = names(cbdem::output::stress_strain::HEADER);
    let mut col = |values: Bound<'py, PyList>| -> PyResult<()> {
        d.set_item(n.next().expect("a name for each column"), values)
    };
    col(PyList::new(py, rows.iter().map(|r| r.compressive_step))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.eps_yy))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.eps_xx))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.sigma_yy))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.sigma_xx))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.compacted))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.compactions))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.broken_bonds))?)?;
    col(PyList::new(py, rows.iter().map(|r| r.kinetic))?)?;
    Ok(d)
}

/// Events as events.csv's columns, named as its header names them; what the file leaves empty
/// is NaN (numbers) or "" (names), as the file's reader reads it.
pub fn events_dict<'py>(py: Python<'py>, events: &[Event]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut n = names(cbdem::output::events::HEADER);
    let mut col = |values: Bound<'py, PyList>| -> PyResult<()> {
        d.set_item(n.next().expect("a name for each column"), values)
    };
    let compaction = |e: &Event| e.kind == EventKind::Compaction;
    col(PyList::new(py, events.iter().map(|e| e.step))?)?;
    col(PyList::new(py, events.iter().map(|e| e.kind.name()))?)?;
    col(PyList::new(py, events.iter().map(|e| e.index))?)?;
    col(PyList::new(py, events.iter().map(|e| e.number))?)?;
    col(PyList::new(py, events.iter().map(|e| e.fn_))?)?;
    col(PyList::new(py, events.iter().map(|e| e.fs))?)?;
    col(PyList::new(
        py,
        events
            .iter()
            .map(|e| e.wall.map_or("", |w| WALL_NAMES[w as usize])),
    )?)?;
    col(PyList::new(py, events.iter().map(|e| e.sigma_yy))?)?;
    col(PyList::new(
        py,
        events.iter().map(|e| contact_name(e.trigger)),
    )?)?;
    col(PyList::new(
        py,
        events.iter().map(|e| contact_name(e.runner)),
    )?)?;
    col(PyList::new(
        py,
        events
            .iter()
            .map(|e| if compaction(e) { e.runner_r } else { f64::NAN }),
    )?)?;
    col(PyList::new(py, events.iter().map(|e| e.settled_fn))?)?;
    Ok(d)
}

/// JSON text as Python's values, through Python's own `json` (NaN and infinities included).
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
