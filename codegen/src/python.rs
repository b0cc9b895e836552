//! The Python package of a model (`python = true`), beside a crate of its own: a PyO3 module
//! built by maturin (`pip install DIR/python`), whose functions take and return numpy arrays.
//!
//! Written from the generated functions' signatures ([`crate::FunctionReport`]), as the C
//! interface is. Every function takes each input as an array of its shape, `(n,)` for one state,
//! or `(M, n)` for `M` states at once (an input of one state is shared by all); it returns an
//! array of the output's shape, with `M` in front for a batch, or a tuple of them. A batch is
//! evaluated in one call with the interpreter's lock released: no Python work per state. Inputs
//! must be real numbers, finite, of the documented shapes; anything else is a `TypeError` or
//! `ValueError` that names the argument and the shape expected.

use crate::{Argument, FunctionReport, Generated, Sizes};

/// The pinned versions of the Python bindings' Rust dependencies.
const PYO3: &str = "0.30";
const NUMPY: &str = "0.30";

/// `python/Cargo.toml`: the extension module's package, depending on the model's crate.
pub fn cargo_toml(model: &str, package: &str) -> String {
    format!(
        r#"[package]
name = "{model}_python"
version = "0.1.0"
edition = "2024"
description = "Python bindings of {package} (numpy arrays in and out)"
publish = false

[lib]
name = "_{model}"
crate-type = ["cdylib"]

[features]
# The copy of the module compiled for AVX2 and FMA (x86-64-v3's), which build.rs builds beside
# the baseline one; `{model}/__init__.py` imports the one the CPU runs.
v3 = []

[dependencies]
{package} = {{ path = ".." }}
numpy = "{NUMPY}"
# abi3: one wheel for every CPython from 3.9 on.
pyo3 = {{ version = "{PYO3}", features = ["extension-module", "abi3-py39"] }}

[profile.release]
codegen-units = 1
"#
    )
}

/// `python/pyproject.toml`: how pip builds it (maturin from PyPI).
pub fn pyproject(model: &str, package: &str) -> String {
    format!(
        r#"[build-system]
requires = ["maturin>=1.9,<2"]
build-backend = "maturin"

[project]
name = "{model}"
version = "0.1.0"
description = "The explicit dynamics of the model `{model}` ({package}), numpy arrays in and out"
requires-python = ">=3.9"
dependencies = ["numpy>=1.21"]

[tool.maturin]
# The compiled module inside the package `{model}/`, whose `__init__.py` chooses between it and
# the copy for AVX2 and FMA that build.rs puts beside it.
module-name = "{model}._{model}"
include = [{{ path = "{model}/_{model}_v3.abi3.so", format = "wheel" }}]
"#
    )
}

/// What turns a flat slice of `a`'s numbers into its nested arrays, innermost first:
/// `.as_chunks_mut::<{ model::DOF }>().0` for `[[f64; DOF]; DOF]` (then `try_into`).
fn chunks(a: &Argument) -> String {
    let mut sizes = Vec::new();
    let mut ty = a.ty.as_str();
    while let Some(inner) = ty.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
        let Some((element, count)) = inner.rsplit_once("; ") else {
            break;
        };
        sizes.push(
            qualified(&format!("; {count}"))
                .trim_start_matches("; ")
                .to_string(),
        );
        ty = element;
    }
    sizes
        .iter()
        .skip(1)
        .rev()
        .map(|n| {
            if n.starts_with(|c: char| c.is_ascii_digit()) {
                format!(".as_chunks_mut::<{n}>().0")
            } else {
                format!(".as_chunks_mut::<{{ {n} }}>().0")
            }
        })
        .collect()
}

/// The shape of one state's value of `a`, as Rust code: `[DOF, DOF]`.
fn shape_code(a: &Argument) -> String {
    let mut dims = Vec::new();
    let mut ty = a.ty.as_str();
    while let Some(inner) = ty.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
        let Some((element, count)) = inner.rsplit_once("; ") else {
            break;
        };
        dims.push(if count.chars().all(|c| c.is_ascii_digit()) {
            count.to_string()
        } else {
            format!("model::{count}")
        });
        ty = element;
    }
    format!("[{}]", dims.join(", "))
}

/// A type or value of the generated code with its sizes named from the model's crate:
/// `[[f64; DOF]; 6]` as `[[f64; model::DOF]; 6]`.
fn qualified(code: &str) -> String {
    let mut out = String::with_capacity(code.len() + 16);
    for (i, part) in code.split("; ").enumerate() {
        if i > 0 {
            out.push_str("; ");
            if part.starts_with(|c: char| c.is_ascii_uppercase()) {
                out.push_str("model::");
            }
        }
        out.push_str(part);
    }
    out
}

fn is_road(a: &Argument) -> bool {
    a.name == "road" || a.name == "road_rate"
}

/// `python/src/lib.rs`, after the banner.
pub fn module(generated: &Generated, package: &str) -> String {
    let model = &generated.model.name;
    let sizes = &generated.sizes;
    let mut out = format!(
        "//! Python bindings of the model `{model}`: `import {model}`. Each function takes numpy\n\
         //! arrays, `(n,)` for one state or `(M, n)` for M states in one call, and returns arrays\n\
         //! (a tuple of them when it has several outputs).\n\n\
         use {package} as model;\n\
         use model::Parameters as _;\n\
         use numpy::{{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods}};\n\
         use pyo3::exceptions::{{PyAttributeError, PyTypeError, PyValueError}};\n\
         use pyo3::prelude::*;\n\
         use pyo3::types::{{PyDict, PyTuple}};\n\n"
    );
    out.push_str(RUNTIME);
    out.push_str(&params_class(model));
    let floating = generated.model.platform.is_some();
    let mut registered = Vec::new();
    for f in &generated.functions {
        out.push('\n');
        out.push_str(&function(f, sizes, floating));
        registered.push(f.name);
    }
    out.push('\n');
    out.push_str(MARGIN_FUNCTION);
    registered.push("euler_singularity_margin");
    out.push_str(&module_init(generated, &registered));
    out
}

/// `euler_singularity_margin(q)`: the model's function of that name (it takes no parameters).
const MARGIN_FUNCTION: &str = r#"/// How far the platform's Euler angles are from their singularity: |cos| (Tait-Bryan) or |sin|
/// (proper Euler) of the middle angle, 1 for a fixed base. Below 1e-3 `H` is too ill-conditioned
/// to solve with, and the forward dynamics give NaN.
///
/// Shapes (one state; a batch of M states adds M in front):
/// takes q: (DOF,)
/// returns a float (an array of M for a batch)
///
/// out: the array to write into, float64 and C-contiguous of shape (M,) (or () for one state),
/// returned; by default a new one.
#[pyfunction]
#[pyo3(signature = (q, *, out=None))]
fn euler_singularity_margin<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let q = Input::new("q", q, model::DOF)?;
    let states = states(&[("q", &q)])?;
    let mut out_value = Output::new(py, states, &[], "the margin", out.cloned())?;
    let q = q.view();
    let values = out_value.values();
    for (k, value) in values.iter_mut().enumerate() {
        *value = model::euler_singularity_margin(q.state(k));
    }
    results(py, vec![out_value])
}
"#;

/// What every model's bindings share: reading inputs, writing outputs.
const RUNTIME: &str = r#"/// One input: one state's value `(n,)` or `(1, n)`, shared by every state of a batch, or one
/// per state `(M, n)`; its numbers borrowed from the array when each row's are contiguous and
/// aligned (a broadcast batch, `numpy.broadcast_to(q, (M, n))`, is read without a copy), copied
/// by numpy otherwise.
struct Input<'py> {
    numbers: Numbers<'py>,
    n: usize,
    /// The number of rows, `None` for an input of shape `(n,)`.
    rows: Option<usize>,
    /// How many numbers apart two rows are (0 for one state, or a broadcast).
    row_stride: usize,
}

enum Numbers<'py> {
    Borrowed(numpy::PyReadonlyArrayDyn<'py, f64>),
    Owned(Vec<f64>),
}

/// An input's numbers as the evaluation reads them, without the interpreter.
#[derive(Clone, Copy)]
struct View<'a> {
    values: &'a [f64],
    row_stride: usize,
}

impl<'py> Input<'py> {
    /// `object` as an input `name` of `n` numbers per state: a float64 array (or anything numpy
    /// turns into one without loss), of shape `(n,)` or `(M, n)`, every number finite.
    fn new(name: &str, object: &Bound<'py, PyAny>, n: usize) -> PyResult<Input<'py>> {
        let expected = || format!("`{name}` must be a real array of shape ({n},) or (M, {n})");
        // numpy itself, only when it has work to do (an import costs a call's time).
        let numpy = || object.py().import("numpy");
        let array = match object.cast::<PyArrayDyn<f64>>() {
            Ok(array) => array.clone(),
            Err(_) => {
                let converted = numpy()?
                    .call_method1("asarray", (object,))
                    .and_then(|a| {
                        let kwargs = PyDict::new(object.py());
                        kwargs.set_item("casting", "safe")?;
                        a.call_method("astype", ("float64",), Some(&kwargs))
                    })
                    .map_err(|e| PyTypeError::new_err(format!("{}: {e}", expected())))?;
                converted
                    .cast::<PyArrayDyn<f64>>()
                    .map_err(|e| PyTypeError::new_err(format!("{}: {e}", expected())))?
                    .clone()
            }
        };
        let rows = match array.shape() {
            [k] if *k == n => None,
            [m, k] if *k == n => Some(*m),
            other => {
                return Err(PyValueError::new_err(format!(
                    "{}, got shape {other:?}",
                    expected()
                )));
            }
        };
        // Rows read in place need their numbers aligned and side by side, and rows a whole
        // number of doubles apart going forward; anything else (a field of a structured array,
        // an unaligned buffer, a transposed or reversed array) numpy copies, raising
        // MemoryError itself when the copy does not fit.
        let array = match row_stride(&array, n) {
            Some(_) => array,
            None => numpy()?
                .call_method1("require", (&array, "float64", ["C", "A"]))?
                .cast_into::<PyArrayDyn<f64>>()?,
        };
        let row_stride = match rows {
            Some(m) if m > 1 && n > 0 => row_stride(&array, n).unwrap_or(n),
            _ => 0,
        };
        let numbers = match rows {
            // One state is copied at once, with the interpreter's lock held: nothing can change
            // it meanwhile, and it saves the cost of a tracked borrow.
            // SAFETY: the lock is held, and the numbers are copied before it is released; the
            // first row's `n` numbers are aligned and side by side (`row_stride` saw to it).
            None | Some(1) => Numbers::Owned(unsafe { numbers(array.data(), n, 0, 1) }.to_vec()),
            Some(_) => Numbers::Borrowed(array.readonly()),
        };
        let input = Input {
            numbers,
            n,
            rows,
            row_stride,
        };
        input.check_finite(name)?;
        Ok(input)
    }

    /// Refuses a NaN or an infinity, naming where it is (each row of a broadcast is one row).
    fn check_finite(&self, name: &str) -> PyResult<()> {
        let view = self.view();
        let rows = match self.rows {
            Some(m) if self.row_stride > 0 => m,
            Some(m) => m.min(1),
            None => 1,
        };
        for row in 0..rows {
            let values = &view.values[row * view.row_stride..][..self.n];
            if let Some(column) = values.iter().position(|v| !v.is_finite()) {
                let place = match self.rows {
                    Some(_) => format!("row {row}, column {column}"),
                    None => format!("index {column}"),
                };
                return Err(PyValueError::new_err(format!(
                    "`{name}` holds {} at {place}: inputs must be finite",
                    values[column]
                )));
            }
        }
        Ok(())
    }

    /// An input of zeros, for a road left out.
    fn zeros(n: usize) -> Input<'py> {
        Input {
            numbers: Numbers::Owned(vec![0.0; n]),
            n,
            rows: None,
            row_stride: 0,
        }
    }

    fn view(&self) -> View<'_> {
        let values = match &self.numbers {
            Numbers::Borrowed(array) => {
                let rows = self.rows.unwrap_or(1);
                // SAFETY: `row_stride` accepted the array's layout, and the read-only borrow
                // keeps Rust from writing its numbers while the view lives.
                unsafe { numbers(array.data(), self.n, self.row_stride, rows) }
            }
            Numbers::Owned(values) => values,
        };
        View {
            values,
            row_stride: self.row_stride,
        }
    }
}

/// How many numbers apart the rows of `array` (of `n` numbers each) are, when they can be read
/// in place: aligned, each row's numbers side by side, rows a non-negative whole number of
/// doubles apart.
fn row_stride(array: &Bound<'_, PyArrayDyn<f64>>, n: usize) -> Option<usize> {
    let size = std::mem::size_of::<f64>() as isize;
    if !array.is_aligned() {
        return None;
    }
    let strides = array.strides();
    let (row, column) = match (array.shape(), strides) {
        ([_], [column]) => (0, *column),
        ([_, _], [row, column]) => (*row, *column),
        _ => return None,
    };
    let columns_ok = n <= 1 || column == size;
    let rows_ok = row >= 0 && row % size == 0;
    (columns_ok && rows_ok).then_some((row / size) as usize)
}

/// The numbers of `rows` rows of `n`, `row_stride` apart, from `data` on: from the first number
/// to the last row's last.
///
/// # Safety
///
/// `data` is the first number of an array [`row_stride`] accepted, which lives and is not
/// written while the slice does.
unsafe fn numbers<'a>(data: *const f64, n: usize, row_stride: usize, rows: usize) -> &'a [f64] {
    let len = match rows {
        0 => 0,
        m => (m - 1) * row_stride + n,
    };
    if len == 0 {
        return &[];
    }
    // SAFETY: the array's rows of `n` side-by-side aligned numbers lie `row_stride` apart from
    // its first number on, so the `len` numbers from `data` are its own (the caller's contract).
    unsafe { std::slice::from_raw_parts(data, len) }
}

impl View<'_> {
    /// The value of state `k` (the shared one for one state or a broadcast).
    fn state<const N: usize>(&self, k: usize) -> &[f64; N] {
        self.values[k * self.row_stride..][..N]
            .try_into()
            .expect("the shape was checked")
    }
}

/// The number of states of a call: `None` for one, `Some(M)` when an input has `M` rows (every
/// input with rows has as many, or one row, shared by all as numpy broadcasts it).
fn states(inputs: &[(&str, &Input<'_>)]) -> PyResult<Option<usize>> {
    let mut found: Option<(&str, usize)> = None;
    for (name, input) in inputs {
        let Some(m) = input.rows else { continue };
        match found {
            Some((first, count)) if count != m && count != 1 && m != 1 => {
                return Err(PyValueError::new_err(format!(
                    "`{first}` has {count} states (rows) and `{name}` has {m}: a batch has one count (an input of one row is shared by all)"
                )));
            }
            Some((_, count)) if m == 1 || count == m => {}
            _ => found = Some((name, m)),
        }
    }
    Ok(found.map(|(_, m)| m))
}

/// An output: a new float64 array of `M` (for a batch) times `shape` numbers, or the caller's
/// (`out=`).
struct Output<'py> {
    array: Bound<'py, PyArrayDyn<f64>>,
    /// A float is returned for a value of one state (unless the caller gave the array).
    scalar: bool,
    /// The caller's array, borrowed for writing: numpy's borrow tracking refuses one that
    /// shares memory with an input read in place or with another output.
    given: Option<numpy::PyReadwriteArrayDyn<'py, f64>>,
}

/// The arrays of `out=`, one per output (a tuple of them for several), or none.
fn given_outputs<'py>(
    out: Option<&Bound<'py, PyAny>>,
    count: usize,
) -> PyResult<Vec<Option<Bound<'py, PyAny>>>> {
    let Some(out) = out else {
        return Ok(vec![None; count]);
    };
    if count == 1 {
        return Ok(vec![Some(out.clone())]);
    }
    let wanted = || format!("`out` must be a tuple of {count} arrays, one per output");
    let tuple = out.cast::<PyTuple>().map_err(|_| PyTypeError::new_err(wanted()))?;
    if tuple.len() != count {
        return Err(PyValueError::new_err(format!("{}, got {}", wanted(), tuple.len())));
    }
    Ok(tuple.iter().map(Some).collect())
}

impl<'py> Output<'py> {
    /// The array of the output `name` of a call: the caller's `given` one (checked), or a new
    /// one, a batch's made by numpy, which raises MemoryError when it does not fit.
    fn new(
        py: Python<'py>,
        states: Option<usize>,
        shape: &[usize],
        name: &str,
        given: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Output<'py>> {
        let mut full = Vec::with_capacity(shape.len() + 1);
        full.extend(states);
        full.extend_from_slice(shape);
        if let Some(given) = given {
            return Self::given(given, full, name);
        }
        let scalar = full.is_empty();
        if scalar {
            full.push(1);
        }
        let array = match states {
            None => PyArrayDyn::zeros(py, full, false),
            Some(_) => py
                .import("numpy")?
                .call_method1("zeros", (PyTuple::new(py, full)?,))?
                .cast_into::<PyArrayDyn<f64>>()?,
        };
        Ok(Output {
            array,
            scalar,
            given: None,
        })
    }

    /// The caller's array for an output of shape `full`: float64, C-contiguous, aligned,
    /// writeable, of that shape, and sharing no memory with what the call reads in place or
    /// writes elsewhere.
    fn given(given: Bound<'py, PyAny>, full: Vec<usize>, name: &str) -> PyResult<Output<'py>> {
        let wanted = || {
            format!("`out` for {name} must be a writeable, C-contiguous float64 array of shape {full:?}")
        };
        let array = given
            .cast_into::<PyArrayDyn<f64>>()
            .map_err(|_| PyTypeError::new_err(wanted()))?;
        if array.shape() != full.as_slice() || !array.is_c_contiguous() || !array.is_aligned() {
            return Err(PyValueError::new_err(format!(
                "{}, got shape {:?}{}",
                wanted(),
                array.shape(),
                if array.is_c_contiguous() { "" } else { ", not C-contiguous" }
            )));
        }
        let mut borrowed = array.try_readwrite().map_err(|e| {
            PyValueError::new_err(format!(
                "{}: it cannot be written ({e}: read-only, or sharing memory with an input or another output)",
                wanted()
            ))
        })?;
        // Every number is written; zeros first, as a new array has them.
        borrowed.as_slice_mut().map_err(|e| PyValueError::new_err(format!("{}: {e}", wanted())))?.fill(0.0);
        Ok(Output {
            array,
            scalar: false,
            given: Some(borrowed),
        })
    }

    /// Its numbers, to be written.
    fn values(&mut self) -> &mut [f64] {
        match &mut self.given {
            // Checked contiguous when it was given.
            Some(given) => given.as_slice_mut().unwrap_or(&mut []),
            // SAFETY: the array was just made, contiguous, and nothing else holds it yet.
            None => unsafe { self.array.as_slice_mut() }.expect("a new array is contiguous"),
        }
    }

    /// The array (a float for a scalar of one state).
    fn into_python(self) -> PyResult<Bound<'py, PyAny>> {
        if self.scalar {
            return self.array.get_item(0);
        }
        drop(self.given);
        Ok(self.array.into_any())
    }
}

/// One output as an array, several as a tuple.
fn results<'py>(py: Python<'py>, outputs: Vec<Output<'py>>) -> PyResult<Bound<'py, PyAny>> {
    let mut arrays = Vec::with_capacity(outputs.len());
    for output in outputs {
        arrays.push(output.into_python()?);
    }
    if arrays.len() == 1 {
        return Ok(arrays.remove(0));
    }
    Ok(PyTuple::new(py, arrays)?.into_any())
}

/// Evaluates `work` without the interpreter's lock when it is a batch (one state is too quick
/// for releasing the lock to pay).
fn evaluate<F: FnOnce() + Send>(py: Python<'_>, batched: bool, work: F) {
    if batched { py.detach(work) } else { work() }
}

/// The parameters of a call: the given ones, or the model file's.
fn parameters(params: Option<PyRef<'_, Params>>) -> model::Params {
    params.map_or_else(model::Params::default, |p| p.inner)
}

"#;

fn params_class(model: &str) -> String {
    format!(
        r#"/// The model's parameters (`Params` of the Rust crate): one float attribute per field,
/// the model file's values by default. `Params(a1_q3_mass=60.0)` sets some; `to_dict()` and
/// `Params.from_dict(d)` convert; `Params.names()` lists the fields.
#[pyclass(name = "Params", module = "{model}", from_py_object)]
#[derive(Clone)]
struct Params {{
    inner: model::Params,
}}

#[pymethods]
impl Params {{
    #[new]
    #[pyo3(signature = (**values), text_signature = "(**values)")]
    fn new(values: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {{
        let mut params = Params {{
            inner: model::Params::default(),
        }};
        if let Some(values) = values {{
            params.update(values)?;
        }}
        Ok(params)
    }}

    /// A `Params` with the fields of `values` set (the others the model file's).
    #[staticmethod]
    fn from_dict(values: &Bound<'_, PyDict>) -> PyResult<Self> {{
        Self::new(Some(values))
    }}

    /// Every field and its value.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {{
        let out = PyDict::new(py);
        for name in <model::Params as model::Parameters>::NAMES {{
            out.set_item(name, self.inner.get(name))?;
        }}
        Ok(out)
    }}

    /// The names of the fields, in order.
    #[staticmethod]
    fn names() -> Vec<&'static str> {{
        <model::Params as model::Parameters>::NAMES.to_vec()
    }}

    fn __getattr__(&self, name: &str) -> PyResult<f64> {{
        self.inner
            .get(name)
            .ok_or_else(|| PyAttributeError::new_err(format!("Params has no field `{{name}}`")))
    }}

    /// Sets a field, by the model file's rules for its kind of value (a mass positive, a
    /// damping not negative, every value finite and within 1e-300..1e12 in magnitude).
    fn __setattr__(&mut self, name: &str, value: f64) -> PyResult<()> {{
        if self.inner.get(name).is_none() {{
            return Err(PyAttributeError::new_err(format!("Params has no field `{{name}}`")));
        }}
        if let Some(rule) = model::values::value_problem(name, value) {{
            return Err(PyValueError::new_err(format!("`{{name}}` {{rule}}, got {{value}}")));
        }}
        self.inner.set(name, value);
        Ok(())
    }}

    /// The fields and the methods.
    fn __dir__(&self) -> Vec<&'static str> {{
        let mut names = Self::names();
        names.extend(["from_dict", "names", "to_dict"]);
        names
    }}

    /// Whether every field has the same value.
    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {{
        <model::Params as model::Parameters>::NAMES
            .iter()
            .all(|n| self.inner.get(n) == other.inner.get(n))
    }}

    fn __copy__(&self) -> Self {{
        self.clone()
    }}

    fn __deepcopy__(&self, memo: &Bound<'_, PyAny>) -> Self {{
        let _ = memo; // nothing of a Params is shared
        self.clone()
    }}

    /// Pickling (and so `multiprocessing`, joblib, Dask): the class and its fields by name, so
    /// that a pickle stays readable when fields are added.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>, Bound<'py, PyDict>)> {{
        let state = slf.borrow().to_dict(slf.py())?;
        Ok((slf.get_type().into_any(), PyTuple::empty(slf.py()), state))
    }}

    /// Restores the fields a pickle holds.
    fn __setstate__(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {{
        self.update(state)
    }}

    fn __repr__(&self) -> String {{
        let fields: Vec<String> = <model::Params as model::Parameters>::NAMES
            .iter()
            .map(|n| format!("{{n}}={{:?}}", self.inner.get(n).unwrap_or(f64::NAN)))
            .collect();
        format!("Params({{}})", fields.join(", "))
    }}
}}

impl Params {{
    fn update(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {{
        for (key, value) in values.iter() {{
            let name: String = key.extract()?;
            let value: f64 = value.extract()?;
            self.__setattr__(&name, value)?;
        }}
        Ok(())
    }}
}}
"#
    )
}

/// The `#[pyfunction]` over one generated function.
fn function(f: &FunctionReport, sizes: &Sizes, floating: bool) -> String {
    let inputs: Vec<&Argument> = f.arguments.iter().filter(|a| !a.output).collect();
    let outputs: Vec<&Argument> = f.arguments.iter().filter(|a| a.output).collect();
    let mut signature: Vec<String> = inputs
        .iter()
        .map(|a| {
            if is_road(a) {
                format!("{}=None", a.name)
            } else {
                a.name.clone()
            }
        })
        .collect();
    signature.push("*".to_string());
    signature.push("params=None".to_string());
    signature.push("out=None".to_string());
    let mut arguments = vec!["py: Python<'py>".to_string()];
    for a in &inputs {
        if is_road(a) {
            arguments.push(format!("{}: Option<&Bound<'py, PyAny>>", a.name));
        } else {
            arguments.push(format!("{}: &Bound<'py, PyAny>", a.name));
        }
    }
    arguments.push("params: Option<PyRef<'py, Params>>".to_string());
    arguments.push("out: Option<&Bound<'py, PyAny>>".to_string());
    let mut body = String::from("    let p = parameters(params);\n");
    for a in &inputs {
        let n = shape_code(a)
            .trim_start_matches('[')
            .trim_end_matches(']')
            .to_string();
        if is_road(a) {
            body.push_str(&format!(
                "    let {0} = match {0} {{\n        Some(x) => Input::new(\"{0}\", x, {n})?,\n        None => Input::zeros({n}),\n    }};\n",
                a.name
            ));
        } else {
            body.push_str(&format!(
                "    let {0} = Input::new(\"{0}\", {0}, {n})?;\n",
                a.name
            ));
        }
    }
    let listed: Vec<String> = inputs
        .iter()
        .map(|a| format!("(\"{0}\", &{0})", a.name))
        .collect();
    body.push_str(&format!(
        "    let states = states(&[{}])?;\n",
        listed.join(", ")
    ));
    let mut results = Vec::new();
    let count = outputs.len() + usize::from(f.returns_scalar);
    body.push_str(&format!(
        "    let mut given = given_outputs(out, {count})?.into_iter();\n"
    ));
    for a in &outputs {
        body.push_str(&format!(
            "    let mut out_{0} = Output::new(py, states, &{1}, \"{0}\", given.next().flatten())?;\n",
            a.name,
            shape_code(a)
        ));
        results.push(format!("out_{}", a.name));
    }
    if f.returns_scalar {
        body.push_str(
            "    let mut out_value = Output::new(py, states, &[], \"the value\", given.next().flatten())?;\n",
        );
        results.push("out_value".to_string());
    }
    for a in &inputs {
        body.push_str(&format!("    let {0} = {0}.view();\n", a.name));
    }
    for r in &results {
        body.push_str(&format!("    let {r}_values = {r}.values();\n"));
    }
    // The loop over the states, without the interpreter's lock for a batch; each output
    // written in place, its state's numbers seen as the Rust array.
    let mut step = String::new();
    let singular = floating && crate::emit::SOLVES_WITH_H.contains(&f.name);
    if singular {
        // At the platform's Euler singularity H loses rank: NaN, not a solve's finite garbage.
        let fills: String = outputs
            .iter()
            .map(|a| {
                let size: usize = a.dimensions(&|n| sizes.size(n)).iter().product();
                format!(
                    "                out_{}_values[k * {size}..(k + 1) * {size}].fill(f64::NAN);\n",
                    a.name
                )
            })
            .collect();
        step.push_str(&format!(
            "            if model::euler_singularity_margin(q.state(k)) < model::SINGULARITY_MARGIN {{\n{fills}                continue;\n            }}\n"
        ));
    }
    for a in &outputs {
        let size: usize = a.dimensions(&|n| sizes.size(n)).iter().product();
        let slice = format!("out_{}_values[k * {size}..(k + 1) * {size}]", a.name);
        // A flat array is the slice itself; a nested one is its chunks (which borrow it).
        let state = match chunks(a) {
            c if c.is_empty() => format!("(&mut {slice})"),
            c => format!("{slice}{c}"),
        };
        step.push_str(&format!(
            "            let {}: &mut {} = {state}\n                .try_into()\n                .expect(\"the shape is the type's\");\n",
            a.name,
            qualified(&a.ty),
        ));
    }
    let mut call_args = vec!["&p".to_string()];
    for a in &f.arguments {
        if a.output {
            call_args.push(a.name.clone());
        } else {
            call_args.push(format!("{}.state(k)", a.name));
        }
    }
    let call = format!("model::{}({})", f.name, call_args.join(", "));
    if f.returns_scalar {
        step.push_str(&format!("            out_value_values[k] = {call};\n"));
    } else {
        step.push_str(&format!("            {call};\n"));
    }
    body.push_str(&format!(
        "    evaluate(py, states.is_some(), || {{\n        for k in 0..states.unwrap_or(1) {{\n{step}        }}\n    }});\n"
    ));
    body.push_str(&format!("    results(py, vec![{}])\n", results.join(", ")));
    let doc: String = format!("{}\n{}", f.doc, shapes_doc(f, sizes, singular))
        .lines()
        .map(|l| format!("/// {l}").trim_end().to_string() + "\n")
        .collect();
    format!(
        "{doc}#[pyfunction]\n#[pyo3(signature = ({}))]\n#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]\nfn {}<'py>(\n{}) -> PyResult<Bound<'py, PyAny>> {{\n{body}}}\n",
        signature.join(", "),
        f.name,
        arguments
            .iter()
            .map(|a| format!("    {a},\n"))
            .collect::<String>()
    )
}

fn module_init(generated: &Generated, functions: &[&str]) -> String {
    let model = &generated.model.name;
    let mut out = format!(
        "\n/// The module `{model}._{model}`, compiled for the target's baseline CPU.\n\
         #[cfg(not(feature = \"v3\"))]\n#[pymodule]\nfn _{model}(m: &Bound<'_, PyModule>) -> PyResult<()> {{\n    register(m)\n}}\n\n\
         /// The module `{model}._{model}_v3`, compiled for AVX2 and FMA (by build.rs).\n\
         #[cfg(feature = \"v3\")]\n#[pymodule]\nfn _{model}_v3(m: &Bound<'_, PyModule>) -> PyResult<()> {{\n    register(m)\n}}\n\n\
         /// Everything the module holds.\nfn register(m: &Bound<'_, PyModule>) -> PyResult<()> {{\n"
    );
    out.push_str("    m.add_class::<Params>()?;\n");
    for f in functions {
        out.push_str(&format!(
            "    m.add_function(wrap_pyfunction!({f}, m)?)?;\n"
        ));
    }
    out.push_str("    m.add(\"__version__\", env!(\"CARGO_PKG_VERSION\"))?;\n");
    out.push_str("    m.add(\"DOF\", model::DOF)?;\n");
    out.push_str("    m.add(\"CORNERS\", model::CORNERS)?;\n");
    out.push_str("    m.add(\"FRAMES\", model::FRAMES)?;\n");
    out.push_str("    m.add(\"COORDINATES\", model::COORDINATES.to_vec())?;\n");
    out.push_str("    m.add(\"CORNER_NAMES\", model::CORNER_NAMES.to_vec())?;\n");
    out.push_str("    m.add(\"FRAME_NAMES\", model::FRAME_NAMES.to_vec())?;\n");
    if generated.sizes.parameters.is_some() {
        for constant in REGRESSOR_CONSTANTS {
            out.push_str(&format!(
                "    m.add(\"{constant}\", model::{constant}.to_vec())?;\n"
            ));
        }
    }
    out.push_str("    Ok(())\n}\n");
    out
}

/// What a function's docstring (at run time and in the stub) says after its first lines: each
/// argument's shape, the batch's M, the units.
fn shapes_doc(f: &FunctionReport, sizes: &Sizes, singular: bool) -> String {
    let mut doc = String::from("\nShapes (one state; a batch of M states adds M in front):");
    for a in &f.arguments {
        doc.push_str(&format!(
            "\n{} {}: {}",
            if a.output { "returns" } else { "takes" },
            a.name,
            python_shape(a, sizes)
        ));
    }
    if f.returns_scalar {
        doc.push_str("\nreturns a float (an array of M for a batch)");
    }
    doc.push_str(
        "\n\nout: the array(s) to write into (a tuple, one per output, when there are several),\n\
         float64 and C-contiguous of the shapes above, returned; by default new ones.",
    );
    if singular {
        doc.push_str(
            "\n\nA state within 1e-3 of the platform's Euler singularity (euler_singularity_margin(q)\n\
             below 1e-3), where H loses rank, gives NaN in every output.",
        );
    }
    doc.push_str(
        "\n\nSI units: lengths in m, angles in rad, their rates in m/s and rad/s, forces in N,\n\
         torques in N m, energies in J.",
    );
    doc
}

/// `python/build.rs`: on x86-64, builds the second copy of the module, compiled for AVX2 and
/// FMA, and puts it in the package beside the baseline one, so that one wheel (or one `pip
/// install`) runs at the speed of this CPU's own build where the CPU has them and still runs
/// everywhere else.
pub fn build_rs(model: &str) -> String {
    format!(
        r#"
//! Builds `{model}/_{model}_v3.abi3.so`: the module again, compiled for AVX2 and FMA (the part
//! of x86-64-v3 the generated code gains from: one instruction per multiply-add), by a Cargo of
//! its own into this build's output folder. `{model}/__init__.py` imports it where the CPU has
//! both and the baseline module elsewhere. Nothing is built for other targets, for debug
//! builds, or when cross compiling.

use std::path::PathBuf;
use std::process::Command;

/// What Cargo tells a build script about this build, which the inner Cargo must not take for
/// its own.
const BUILD_SCRIPT_VARIABLES: [&str; 13] = [
    "CARGO_ENCODED_RUSTFLAGS",
    "CARGO_MAKEFLAGS",
    "CARGO_PRIMARY_PACKAGE",
    "CARGO_CRATE_NAME",
    "CARGO_TARGET_DIR",
    "OUT_DIR",
    "TARGET",
    "HOST",
    "PROFILE",
    "DEBUG",
    "OPT_LEVEL",
    "NUM_JOBS",
    "RUSTFLAGS",
];

fn main() {{
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=../src");
    println!("cargo:rerun-if-changed={model}/_{model}_v3.abi3.so");
    let variable = |name: &str| std::env::var(name).unwrap_or_default();
    let wanted = variable("CARGO_FEATURE_V3").is_empty()
        && variable("CARGO_CFG_TARGET_ARCH") == "x86_64"
        && variable("PROFILE") == "release"
        && variable("TARGET") == variable("HOST");
    if !wanted {{
        return;
    }}
    if let Err(why) = build_v3() {{
        println!("cargo:warning=the AVX2 and FMA copy of the module was not built ({{why}}): the package runs the baseline one everywhere");
    }}
}}

fn build_v3() -> Result<(), String> {{
    let folder = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").ok_or("no CARGO_MANIFEST_DIR")?);
    let out = PathBuf::from(std::env::var_os("OUT_DIR").ok_or("no OUT_DIR")?).join("v3");
    let target = std::env::var("TARGET").map_err(|e| e.to_string())?;
    let mut cargo = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    for (key, _) in std::env::vars_os() {{
        let name = key.to_string_lossy();
        let ours = ["CARGO_FEATURE_", "CARGO_CFG_", "CARGO_PKG_", "CARGO_MANIFEST_"]
            .iter()
            .any(|prefix| name.starts_with(prefix))
            || BUILD_SCRIPT_VARIABLES.contains(&name.as_ref());
        if ours {{
            cargo.env_remove(&key);
        }}
    }}
    let status = cargo
        .args(["rustc", "--release", "--lib", "--features", "v3", "--manifest-path"])
        .arg(folder.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&out)
        .args(["--target", &target])
        .env("CARGO_ENCODED_RUSTFLAGS", "-Ctarget-feature=+avx2,+fma")
        .status()
        .map_err(|e| format!("cargo: {{e}}"))?;
    if !status.success() {{
        return Err(format!("cargo exited with {{status}}"));
    }}
    let built = out.join(&target).join("release/lib_{model}.so");
    let placed = folder.join("{model}/_{model}_v3.abi3.so");
    std::fs::copy(&built, &placed).map_err(|e| format!("{{}}: {{e}}", placed.display()))?;
    Ok(())
}}
"#
    )
}

/// `python/<model>/__init__.py`: the package, importing the copy of the compiled module the CPU
/// runs fastest.
pub fn init_py(model: &str) -> String {
    let upper = model.to_uppercase();
    format!(
        r#"
"""The explicit dynamics of the model `{model}`, numpy arrays in and out.

The compiled module comes in two copies: `_{model}_v3`, compiled for AVX2 and FMA, imported where
the CPU has both, and `_{model}`, for any CPU of the platform. `CPU` says which one runs;
`{upper}_CPU=baseline` in the environment makes it the baseline one.
"""

import os as _os


def _cpu():
    if _os.environ.get("{upper}_CPU", "") == "baseline":
        return "baseline"
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:
        try:
            from numpy.core._multiarray_umath import __cpu_features__ as features
        except ImportError:
            features = {{}}
    if features.get("AVX2") and features.get("FMA3"):
        try:
            from . import _{model}_v3  # noqa: F401
        except ImportError:
            return "baseline"
        return "avx2-fma"
    return "baseline"


CPU = _cpu()
"""Which copy of the compiled module runs: "avx2-fma" or "baseline"."""

if CPU == "avx2-fma":
    from ._{model}_v3 import *  # noqa: F401,F403
    from ._{model}_v3 import __all__, __version__  # noqa: F401
else:
    from ._{model} import *  # noqa: F401,F403
    from ._{model} import __all__, __version__  # noqa: F401
"#
    )
}

/// `python/.gitignore`: what a build leaves in the package's folder.
pub fn gitignore(model: &str) -> String {
    format!("/{model}/_{model}_v3.abi3.so\n/target/\n")
}

/// The names the module exports (its `__all__`), in the order the module adds them.
fn module_names(generated: &Generated) -> Vec<&str> {
    let mut names = vec!["Params"];
    names.extend(generated.functions.iter().map(|f| f.name));
    names.push("euler_singularity_margin");
    names.push("__version__");
    names.extend(CONSTANTS);
    if generated.sizes.parameters.is_some() {
        names.extend(REGRESSOR_CONSTANTS);
    }
    names
}

/// The module's constants, every model's.
const CONSTANTS: [&str; 6] = [
    "DOF",
    "CORNERS",
    "FRAMES",
    "COORDINATES",
    "CORNER_NAMES",
    "FRAME_NAMES",
];

/// The regressor's constants, of a model with `regressor = true`.
const REGRESSOR_CONSTANTS: [&str; 4] = [
    "PARAMETER_NAMES",
    "BASE_PARAMETER_NAMES",
    "BASE_PARAMETER_COMBINATIONS",
    "BASE_REGRESSOR_GEOMETRY",
];

/// The Python shape of `a` for the stub's documentation: `(12, 12)`.
fn python_shape(a: &Argument, sizes: &Sizes) -> String {
    let dims: Vec<String> = a
        .dimensions(&|n| sizes.size(n))
        .iter()
        .map(usize::to_string)
        .collect();
    match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    }
}

/// `python/<model>.pyi`, after the banner: what editors complete.
pub fn stub(generated: &Generated) -> String {
    let sizes = &generated.sizes;
    let mut out = String::from(
        "\"\"\"Type stubs of the model's Python bindings (numpy arrays in and out).\"\"\"\n\n\
         from typing import Any, Optional, final\n\nimport numpy as np\nimport numpy.typing as npt\n\
\n\
         _Array = npt.NDArray[np.float64]\n_ArrayLike = npt.ArrayLike\n\n",
    );
    out.push_str(&format!(
        "__all__ = [{}]\n\n",
        module_names(generated)
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    out.push_str("__version__: str\nCPU: str\n");
    out.push_str(&format!(
        "DOF: int  # {}\nCORNERS: int  # {}\nFRAMES: int  # {}\nCOORDINATES: list[str]\nCORNER_NAMES: list[str]\nFRAME_NAMES: list[str]\n",
        sizes.dof, sizes.corners, sizes.frames
    ));
    if sizes.parameters.is_some() {
        out.push_str("PARAMETER_NAMES: list[str]\nBASE_PARAMETER_NAMES: list[str]\nBASE_PARAMETER_COMBINATIONS: list[str]\nBASE_REGRESSOR_GEOMETRY: list[str]\n");
    }
    out.push_str("\n@final\nclass Params:\n    \"\"\"The model's parameters; the model file's values by default.\"\"\"\n\n");
    for p in &generated.params {
        out.push_str(&format!(
            "    {}: float\n    \"\"\"{}\"\"\"\n",
            p.name,
            p.doc.replace('"', "'")
        ));
    }
    out.push_str(
        "    def __new__(cls, **values: float) -> \"Params\": ...\n    @staticmethod\n    def from_dict(values: dict[str, float]) -> \"Params\": ...\n    def to_dict(self) -> dict[str, float]: ...\n    @staticmethod\n    def names() -> list[str]: ...\n\
         \x20   def __eq__(self, other: object, /) -> bool: ...\n    def __copy__(self) -> \"Params\": ...\n\
         \x20   def __deepcopy__(self, memo: Any) -> \"Params\": ...\n\
         \x20   def __reduce__(self) -> tuple[type, tuple[()], dict[str, float]]: ...\n\
         \x20   def __setstate__(self, state: dict[str, float]) -> None: ...\n",
    );
    for f in &generated.functions {
        let inputs: Vec<&Argument> = f.arguments.iter().filter(|a| !a.output).collect();
        let outputs: Vec<&Argument> = f.arguments.iter().filter(|a| a.output).collect();
        let mut args: Vec<String> = inputs
            .iter()
            .map(|a| {
                if is_road(a) {
                    format!("{}: Optional[_ArrayLike] = None", a.name)
                } else {
                    format!("{}: _ArrayLike", a.name)
                }
            })
            .collect();
        args.push("*".into());
        args.push("params: Optional[Params] = None".into());
        let returns = match (outputs.len(), f.returns_scalar) {
            (0, true) => "Any".to_string(),
            (1, false) => "_Array".to_string(),
            (n, _) => format!("tuple[{}]", vec!["_Array"; n].join(", ")),
        };
        let given = match (outputs.len(), f.returns_scalar) {
            (0, true) | (1, false) => "_Array".to_string(),
            (n, _) => format!("tuple[{}]", vec!["_Array"; n].join(", ")),
        };
        args.push(format!("out: Optional[{given}] = None"));
        let singular =
            generated.model.platform.is_some() && crate::emit::SOLVES_WITH_H.contains(&f.name);
        let mut doc = f.doc.replace('\\', "\\\\").replace('"', "'");
        for line in shapes_doc(f, sizes, singular).lines() {
            doc.push('\n');
            if !line.is_empty() {
                doc.push_str(&format!("        {line}"));
            }
        }
        out.push_str(&format!(
            "\ndef {}({}) -> {returns}:\n    \"\"\"{doc}\n    \"\"\"\n",
            f.name,
            args.join(", ")
        ));
    }
    out.push_str(&format!(
        "\ndef euler_singularity_margin(q: _ArrayLike, *, out: Optional[_Array] = None) -> Any:\n    \"\"\"How far the platform's Euler angles are from their singularity (1 for a fixed base);\n        below 1e-3 the forward dynamics give NaN.\n\n        takes q: ({},); returns a float (an array of M for a batch)\n    \"\"\"\n",
        sizes.dof
    ));
    out
}
