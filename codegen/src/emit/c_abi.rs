//! The C interface of a model (`c_abi = true`): `extern "C"` functions over every generated
//! function, and the C header that declares them.
//!
//! Both are written from the functions' signatures as the emitter wrote them
//! ([`FunctionReport::arguments`]), so they cannot drift from the Rust code. Every array is
//! passed as a `double *` to its first element, laid out as the Rust array is: row-major, the
//! outermost index first (`h[i * N + j]`, a frame's Jacobian `j[(f * 6 + r) * N + c]`). Every
//! function returns 0, or -1 when a pointer is null or misaligned (then it wrote nothing); it
//! never panics and never allocates.

use super::{Argument, FunctionReport, Sizes};
use crate::derivation::Derivation;
use crate::model::Model;

impl Sizes {
    fn dimensions(&self, argument: &Argument) -> Vec<usize> {
        argument.dimensions(&|name| self.size(name))
    }
}

/// The C function name of a generated function: `<model>_<function>`.
pub(super) fn c_name(model: &str, function: &str) -> String {
    format!("{model}_{function}")
}

/// The layout of an argument for the header: `12 doubles` or `2 x 6 x 12 doubles, row-major`.
fn layout(sizes: &Sizes, argument: &Argument) -> String {
    let dims = sizes.dimensions(argument);
    let count: usize = dims.iter().product();
    let shape: Vec<String> = dims.iter().map(usize::to_string).collect();
    match dims.len() {
        0 => "1 double".to_string(),
        1 => format!("{count} doubles"),
        _ => format!("{} doubles, row-major ({count} in all)", shape.join(" x ")),
    }
}

/// `c_abi.rs`: the `extern "C"` functions, after the banner.
pub(super) fn rust_module(model: &Model, functions: &[FunctionReport]) -> String {
    let name = &model.name;
    let mut out = String::from(
        "//! The C interface of the model: `extern \"C\"` functions over every generated function,\n\
         //! declared in the C header beside this file. Arrays are `double *` to their first\n\
         //! element, row-major; each function returns 0, or -1 when a pointer is null or\n\
         //! misaligned (then it wrote nothing).\n\n",
    );
    let mut body = names_block(model);
    body.push_str(&format!(
        "/// C: `int32_t {name}_params_default({name}_params *out);` the model file's values.\n\
         ///\n\
         /// # Safety\n\
         ///\n\
         /// `out` is null or points to a `{name}_params` that nothing else uses meanwhile.\n\
         #[unsafe(no_mangle)]\n\
         pub unsafe extern \"C\" fn {name}_params_default(out: *mut Params) -> i32 {{\n\
         \x20   // SAFETY: `output` refuses a null or misaligned pointer; the rest is the caller's contract.\n\
         \x20   let Some(out) = (unsafe {{ output(out) }}) else {{\n\
         \x20       return INVALID_POINTER;\n\
         \x20   }};\n\
         \x20   *out = Params::default();\n\
         \x20   OK\n\
         }}\n"
    ));
    for f in functions {
        body.push('\n');
        body.push_str(&rust_function(name, f));
    }
    out.push_str(&super::module_items_used(&body));
    out.push_str("use crate::ffi::{INVALID_POINTER, OK, input, output};\n\n");
    out.push_str(&body);
    out
}

/// The name functions: coordinate, corner and frame names as C strings.
fn names_block(model: &Model) -> String {
    let name = &model.name;
    let coordinates = model.coordinate_names();
    let corners: Vec<String> = model.corners.iter().map(|c| c.name.clone()).collect();
    let frames: Vec<String> = model.frames.iter().map(|f| f.name.clone()).collect();
    let mut out = String::new();
    for (what, constant, size, list) in [
        ("coordinate", "COORDINATE_NAMES", "DOF", &coordinates),
        ("corner", "CORNER_NAMES", "CORNERS", &corners),
        ("frame", "FRAME_NAMES", "FRAMES", &frames),
    ] {
        let items: Vec<String> = list.iter().map(|n| format!("c\"{n}\"")).collect();
        out.push_str(&format!(
            "static {constant}: [&core::ffi::CStr; {size}] = [{}];\n\n",
            items.join(", ")
        ));
        out.push_str(&format!(
            "/// C: `const char *{name}_{what}_name(uint32_t index);` the name of {what} `index`\n\
             /// (NUL-terminated, static), or null past the last.\n\
             #[unsafe(no_mangle)]\n\
             pub extern \"C\" fn {name}_{what}_name(index: u32) -> *const core::ffi::c_char {{\n\
             \x20   crate::ffi::name(&{constant}, index)\n\
             }}\n\n"
        ));
    }
    out
}

fn rust_function(model: &str, f: &FunctionReport) -> String {
    let c = c_name(model, f.name);
    let mut params = vec!["p: *const Params".to_string()];
    let mut bindings = vec!["p".to_string()];
    let mut conversions = vec!["unsafe { input(p) }".to_string()];
    for a in &f.arguments {
        let (pointer, convert) = if a.output {
            (
                "*mut f64",
                format!("unsafe {{ output({}.cast::<{}>()) }}", a.name, a.ty),
            )
        } else {
            (
                "*const f64",
                format!("unsafe {{ input({}.cast::<{}>()) }}", a.name, a.ty),
            )
        };
        params.push(format!("{}: {pointer}", a.name));
        bindings.push(a.name.clone());
        conversions.push(convert);
    }
    if f.returns_scalar {
        params.push("out: *mut f64".to_string());
        bindings.push("out".to_string());
        conversions.push("unsafe { output(out) }".to_string());
    }
    let somes: Vec<String> = bindings.iter().map(|b| format!("Some({b})")).collect();
    let call_args: Vec<&str> = bindings
        .iter()
        .map(String::as_str)
        .filter(|b| *b != "out" || !f.returns_scalar)
        .collect();
    let call = format!("super::{}({})", f.name, call_args.join(", "));
    let call = if f.returns_scalar {
        format!("*out = {call};")
    } else {
        format!("{call};")
    };
    let mut out = format!(
        "/// C: `{}`\n///\n/// [`super::{}`] through the C ABI.\n///\n/// # Safety\n///\n\
         /// Each pointer is null or points to as many doubles as the header says (`p` to the\n\
         /// model's params); no output overlaps an input or another output.\n",
        c_declaration(model, f),
        f.name
    );
    out.push_str("#[unsafe(no_mangle)]\n");
    if params.len() > 7 {
        out.push_str("#[allow(clippy::too_many_arguments)]\n");
    }
    out.push_str(&format!(
        "pub unsafe extern \"C\" fn {c}(\n{}) -> i32 {{\n",
        params
            .iter()
            .map(|p| format!("    {p},\n"))
            .collect::<String>()
    ));
    out.push_str(
        "    // SAFETY: `input` and `output` refuse null and misaligned pointers; sizes and\n    // exclusivity are the caller's contract (above).\n",
    );
    out.push_str(&format!("    let ({}) = (\n", somes.join(", ")));
    for conversion in &conversions {
        out.push_str(&format!("        {conversion},\n"));
    }
    out.push_str("    ) else {\n        return INVALID_POINTER;\n    };\n");
    out.push_str(&format!("    {call}\n    OK\n}}\n"));
    out
}

/// The C declaration of a generated function.
fn c_declaration(model: &str, f: &FunctionReport) -> String {
    let mut params = vec![format!("const {model}_params *p")];
    for a in &f.arguments {
        let constness = if a.output { "" } else { "const " };
        params.push(format!("{constness}double *{}", a.name));
    }
    if f.returns_scalar {
        params.push("double *out".to_string());
    }
    format!("int32_t {}({});", c_name(model, f.name), params.join(", "))
}

/// The C header, after the banner.
pub(super) fn header(model: &Model, d: &Derivation, functions: &[FunctionReport]) -> String {
    let name = &model.name;
    let upper = name.to_uppercase();
    let sizes = Sizes::of(model, d);
    let sizes = &sizes;
    let mut out = format!(
        "/* The C interface of the model `{name}`: H(q) qdd + C(q, qd) + G(q) = Q and what else the\n\
         \x20* model file asks for. Arrays are `double *` to their first element, row-major (the\n\
         \x20* outermost index first). Each function returns {upper}_OK, or {upper}_INVALID_POINTER when\n\
         \x20* a pointer is null or misaligned (then it wrote nothing). Outputs must not overlap inputs. */\n\
         #ifndef {upper}_DYNAMICS_H\n#define {upper}_DYNAMICS_H\n\n#include <stdint.h>\n\n\
         #ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
    );
    let defines = [
        (
            "DOF",
            Some(sizes.dof),
            "Number of generalized coordinates N.",
        ),
        (
            "CORNERS",
            Some(sizes.corners),
            "Number of suspension corners R, each with a road height and rate as inputs.",
        ),
        ("FRAMES", Some(sizes.frames), "Number of named frames F."),
        (
            "PARAMETERS",
            sizes.parameters.map(|p| p.0),
            "Number of standard parameters of the regressor.",
        ),
        (
            "BASE_PARAMETERS",
            sizes.parameters.map(|p| p.1),
            "Number of base parameters of the regressor.",
        ),
    ];
    for (constant, value, doc) in defines {
        if let Some(value) = value {
            out.push_str(&format!(
                "/** {doc} */\n#define {upper}_{constant} {value}\n"
            ));
        }
    }
    out.push_str(&format!(
        "/** What a function returns when it has written its outputs. */\n#define {upper}_OK 0\n\
         /** What a function returns when a pointer is null or misaligned. */\n#define {upper}_INVALID_POINTER (-1)\n\n"
    ));
    out.push_str(&format!(
        "/** Coordinates, in order: {}. */\n",
        model.coordinate_names().join(", ")
    ));
    for what in ["coordinate", "corner", "frame"] {
        out.push_str(&format!(
            "/** The name of {what} `index` (NUL-terminated, static), or NULL past the last. */\n\
             const char *{name}_{what}_name(uint32_t index);\n"
        ));
    }
    out.push('\n');
    out.push_str(&params_struct(model, d));
    out.push_str(&format!(
        "/** Writes the model file's values into `out`. */\nint32_t {name}_params_default({name}_params *out);\n"
    ));
    for f in functions {
        out.push('\n');
        out.push_str(&format!("/** {}\n", comment(f.doc)));
        for a in &f.arguments {
            let role = if a.output { "out" } else { "in" };
            out.push_str(&format!(" *  {} ({role}): {}.\n", a.name, layout(sizes, a)));
        }
        if f.returns_scalar {
            out.push_str(" *  out (out): 1 double, the value.\n");
        }
        out.push_str(" */\n");
        out.push_str(&c_declaration(name, f));
        out.push('\n');
    }
    out.push_str(&format!(
        "\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {upper}_DYNAMICS_H */\n"
    ));
    out
}

/// `typedef struct <model>_params { double ...; } <model>_params;`, the fields of `Params` in
/// order (a baked model has none: C needs a member, which nothing reads).
fn params_struct(model: &Model, d: &Derivation) -> String {
    let name = &model.name;
    let mut out = format!(
        "/** Model parameters, the fields of the Rust `Params` in order; {name}_params_default\n\
         \x20*  writes the model file's values. */\ntypedef struct {name}_params {{\n"
    );
    let list = d.params.list();
    if list.is_empty() || model.bake_parameters {
        out.push_str("    char no_fields; /* every value is baked into the code */\n");
    }
    if !model.bake_parameters {
        for p in list {
            out.push_str(&format!(
                "    double {}; /**< {} */\n",
                p.name,
                comment(&p.doc)
            ));
        }
    }
    out.push_str(&format!("}} {name}_params;\n\n"));
    out
}

/// `text` safe inside a C comment: no `*/` that would end it.
fn comment(text: &str) -> String {
    text.replace("*/", "* /")
}
