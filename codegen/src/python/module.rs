//! The PyO3 module of a model's Python package (`python/src/lib.rs`): its parameters class, one
//! function per generated function, and the runtime every model's bindings share.

use super::{REGRESSOR_CONSTANTS, is_road, shapes_doc};
use crate::{Argument, FunctionReport, Generated, Sizes};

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
const RUNTIME: &str = include_str!("runtime.rs.in");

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
