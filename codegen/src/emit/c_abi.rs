//! The C interface of a model (`c_abi = true`): `extern "C"` functions over every generated
//! function, and the C header that declares them.
//!
//! Both are written from the functions' signatures as the emitter wrote them
//! ([`FunctionReport::arguments`]), so they cannot drift from the Rust code. Every array is
//! passed as a `double *` to its first element, laid out as the Rust array is: row-major, the
//! outermost index first (`h[i * N + j]`, a frame's Jacobian `j[(f * 6 + r) * N + c]`). Every
//! function returns 0; or -1 when a pointer is null or misaligned, -2 when an output overlaps an
//! input or another output, -3 when an input number is not finite, -4 when the forward dynamics
//! meet the Euler singularity (then it wrote nothing); it never panics and never allocates.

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
pub(super) fn rust_module(model: &Model, functions: &[FunctionReport], layout: &str) -> String {
    let name = &model.name;
    let mut out = String::from(
        "//! The C interface of the model: `extern \"C\"` functions over every generated function,\n\
         //! declared in the C header beside this file. Arrays are `double *` to their first\n\
         //! element, row-major; each function returns 0, or -1 when a pointer is null or\n\
         //! misaligned, -2 when an output overlaps an input or another output, -3 when an input\n\
         //! number is not finite, -4 when the forward dynamics meet the Euler singularity (then it\n\
         //! wrote nothing).\n\n",
    );
    let mut body = names_block(model);
    body.push_str(&layout_items(name, layout));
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
    body.push('\n');
    body.push_str(&margin_function(name));
    let floating = model.platform.is_some();
    for f in functions {
        body.push('\n');
        body.push_str(&rust_function(name, f, floating));
    }
    out.push_str(&super::module_items_used(&body));
    out.push_str(&ffi_items_used(&body));
    out.push_str(&body);
    out
}

/// The library's side of the layout check (see [`layout_block`]): the layout as a constant and
/// a function, and the symbol a program compiled against the header refers to.
fn layout_items(name: &str, layout: &str) -> String {
    format!(
        "/// The layout of the declarations this library was built from (`{upper}_LAYOUT` in the\n\
         /// header): the first 64 bits of the SHA-256 of the header's declarations.\n\
         pub const LAYOUT: u64 = 0x{layout};\n\n\
         /// C: `uint64_t {name}_layout(void);` the layout this library was built from.\n\
         #[unsafe(no_mangle)]\n\
         pub extern \"C\" fn {name}_layout() -> u64 {{\n\
         \x20   LAYOUT\n\
         }}\n\n\
         /// The symbol every program compiled against the header refers to: only a library built\n\
         /// from the same declarations defines it, so a program linked against another version's\n\
         /// library fails to link instead of computing with mismatched layouts.\n\
         #[unsafe(no_mangle)]\n\
         #[allow(non_upper_case_globals)]\n\
         pub static {name}_layout_{layout}: u64 = LAYOUT;\n\n",
        upper = name.to_uppercase()
    )
}

/// The header's side of the layout check, placed after the return codes.
fn layout_block(name: &str, layout: &str) -> String {
    let upper = name.to_uppercase();
    format!(
        "/** The layout this header describes: the first 64 bits of the SHA-256 of its declarations\n\
         \x20*  (the sizes, the params struct, the functions). {name}_layout() returns the library's. */\n\
         #define {upper}_LAYOUT 0x{layout}ULL\n\
         /** The layout the library was built from; equal to {upper}_LAYOUT when it matches this header. */\n\
         uint64_t {name}_layout(void);\n\n\
         /* Every program compiled against this header refers to the symbol below, which only a\n\
         \x20* library built from the same declarations defines: linked against the library of another\n\
         \x20* version of the model it fails to link (an undefined reference to `{name}_layout_{layout}`)\n\
         \x20* instead of computing with mismatched layouts. */\n\
         #if defined(__GNUC__) || defined(__clang__)\n\
         extern const uint64_t {name}_layout_{layout};\n\
         static const uint64_t *const {name}_layout_reference __attribute__((used, unused)) =\n\
         \x20   &{name}_layout_{layout};\n\
         #endif\n\n"
    )
}

/// The layout of a header's declarations: the first 16 hex digits of their SHA-256.
fn layout_of(declarations: &str) -> String {
    crate::workspace::sha256_hex(declarations)[..16].to_string()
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

/// The `use` of the `crate::ffi` items `body` names (the trait `Doubles` by its method).
fn ffi_items_used(body: &str) -> String {
    let code = super::code_of(body);
    let used: Vec<&str> = [
        "Doubles",
        "INVALID_POINTER",
        "NOT_FINITE",
        "OK",
        "OVERLAPPING",
        "SINGULAR",
        "bytes",
        "finite",
        "input",
        "output",
        "overlapping",
    ]
    .into_iter()
    .filter(|item| match *item {
        "Doubles" => super::mentions(&code, "doubles"),
        _ => super::mentions(&code, item),
    })
    .collect();
    let mut line = super::use_line("crate::ffi", &used);
    line.push('\n');
    line
}

/// `<model>_euler_singularity_margin(q, out)`: the Rust function of that name through the C ABI.
fn margin_function(model: &str) -> String {
    format!(
        "/// C: `int32_t {model}_euler_singularity_margin(const double *q, double *out);`\n\
         ///\n\
         /// [`super::euler_singularity_margin`] through the C ABI.\n\
         ///\n\
         /// # Safety\n\
         ///\n\
         /// Each pointer is null or points to as many doubles as the header says.\n\
         #[unsafe(no_mangle)]\n\
         pub unsafe extern \"C\" fn {model}_euler_singularity_margin(q: *const f64, out: *mut f64) -> i32 {{\n\
         \x20   if overlapping(&[bytes(q.cast::<[f64; DOF]>())], &[bytes(out.cast_const())]) {{\n\
         \x20       return OVERLAPPING;\n\
         \x20   }}\n\
         \x20   // SAFETY: `input` and `output` refuse null and misaligned pointers, the output\n\
         \x20   // overlaps nothing (above); the sizes are the caller's contract.\n\
         \x20   let (Some(q), Some(out)) = (unsafe {{ input(q.cast::<[f64; DOF]>()) }}, unsafe {{ output(out) }}) else {{\n\
         \x20       return INVALID_POINTER;\n\
         \x20   }};\n\
         \x20   if !finite(&[q.doubles()]) {{\n\
         \x20       return NOT_FINITE;\n\
         \x20   }}\n\
         \x20   *out = super::euler_singularity_margin(q);\n\
         \x20   OK\n\
         }}\n"
    )
}

fn rust_function(model: &str, f: &FunctionReport, floating: bool) -> String {
    let c = c_name(model, f.name);
    let mut params = vec!["p: *const Params".to_string()];
    let mut bindings = vec!["p".to_string()];
    let mut conversions = vec!["unsafe { input(p) }".to_string()];
    // The bytes of the inputs and of the outputs, for the overlap check; the arrays whose
    // numbers must be finite.
    let mut read = vec!["bytes(p)".to_string()];
    let mut written = Vec::new();
    let mut numbers = Vec::new();
    for a in &f.arguments {
        let (pointer, convert) = if a.output {
            written.push(format!("bytes({}.cast_const().cast::<{}>())", a.name, a.ty));
            (
                "*mut f64",
                format!("unsafe {{ output({}.cast::<{}>()) }}", a.name, a.ty),
            )
        } else {
            read.push(format!("bytes({}.cast::<{}>())", a.name, a.ty));
            numbers.push(format!("{}.doubles()", a.name));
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
        written.push("bytes(out.cast_const())".to_string());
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
         /// model's params).\n",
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
    let list = |items: &[String]| {
        items
            .iter()
            .map(|item| format!("            {item},\n"))
            .collect::<String>()
    };
    out.push_str(&format!(
        "    // An output that shares memory with an input or another output would be read while\n    // it is written: refused before any reference to it is made.\n    if overlapping(\n        &[\n{}        ],\n        &[\n{}        ],\n    ) {{\n        return OVERLAPPING;\n    }}\n",
        list(&read),
        list(&written)
    ));
    out.push_str(
        "    // SAFETY: `input` and `output` refuse null and misaligned pointers, no output overlaps\n    // (above); the sizes are the caller's contract.\n",
    );
    out.push_str(&format!("    let ({}) = (\n", somes.join(", ")));
    for conversion in &conversions {
        out.push_str(&format!("        {conversion},\n"));
    }
    out.push_str("    ) else {\n        return INVALID_POINTER;\n    };\n");
    let singular_check = if floating && super::SOLVES_WITH_H.contains(&f.name) {
        "    // At the platform's Euler singularity H loses rank: the solve would give finite garbage.\n    if super::euler_singularity_margin(q) < crate::SINGULARITY_MARGIN {\n        return SINGULAR;\n    }\n"
    } else {
        ""
    };
    if !numbers.is_empty() {
        out.push_str(&format!(
            "    if !finite(&[\n{}    ]) {{\n        return NOT_FINITE;\n    }}\n",
            numbers
                .iter()
                .map(|n| format!("        {n},\n"))
                .collect::<String>()
        ));
    }
    out.push_str(singular_check);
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

/// Where the layout block goes in the header while the declarations are hashed.
const LAYOUT_MARK: &str = "\u{0}layout\u{0}";

/// The C header, after the banner, and its layout (see [`layout_block`]).
pub(super) fn header(
    model: &Model,
    d: &Derivation,
    functions: &[FunctionReport],
) -> (String, String) {
    let declarations = declarations(model, d, functions);
    let layout = layout_of(&declarations.replace(LAYOUT_MARK, ""));
    let text = declarations.replace(LAYOUT_MARK, &layout_block(&model.name, &layout));
    (text, layout)
}

/// The header's text with [`LAYOUT_MARK`] where the layout block goes.
fn declarations(model: &Model, d: &Derivation, functions: &[FunctionReport]) -> String {
    let name = &model.name;
    let upper = name.to_uppercase();
    let sizes = Sizes::of(model, d);
    let sizes = &sizes;
    let mut out = format!(
        "/* The C interface of the model `{name}`: H(q) qdd + C(q, qd) + G(q) = Q and what else the\n\
         \x20* model file asks for. Arrays are `double *` to their first element, row-major (the\n\
         \x20* outermost index first). Each function returns {upper}_OK; or, having written nothing,\n\
         \x20* {upper}_INVALID_POINTER when a pointer is null or misaligned, {upper}_OVERLAPPING when an\n\
         \x20* output shares memory with an input or another output, {upper}_NOT_FINITE when an input\n\
         \x20* array holds a NaN or an infinity, {upper}_SINGULAR when the forward dynamics meet the\n\
         \x20* platform's Euler singularity. */\n\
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
         /** What a function returns when a pointer is null or misaligned. */\n#define {upper}_INVALID_POINTER (-1)\n\
         /** What a function returns when an output shares memory with an input or another output. */\n#define {upper}_OVERLAPPING (-2)\n\
         /** What a function returns when an input array holds a NaN or an infinity. */\n#define {upper}_NOT_FINITE (-3)\n\
         /** What the forward dynamics return within 1e-3 of the platform's Euler singularity\n\
         \x20*  ({name}_euler_singularity_margin below 1e-3), where H loses rank. */\n#define {upper}_SINGULAR (-4)\n\n"
    ));
    out.push_str(LAYOUT_MARK);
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
        "/** Writes the model file's values into `out`. */\nint32_t {name}_params_default({name}_params *out);\n\n\
         /** How far the platform's Euler angles are from their singularity: |cos| (Tait-Bryan) or\n\
         \x20*  |sin| (proper Euler) of the middle angle, 1 for a fixed base; below 1e-3 the forward\n\
         \x20*  dynamics return {upper}_SINGULAR.\n\
         \x20*  q (in): {dof} doubles.\n\
         \x20*  out (out): 1 double, the margin.\n\
         \x20*/\nint32_t {name}_euler_singularity_margin(const double *q, double *out);\n",
        dof = sizes.dof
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
        if model.platform.is_some() && super::SOLVES_WITH_H.contains(&f.name) {
            out.push_str(&format!(
                " *  Returns {upper}_SINGULAR, having written nothing, where\n *  {name}_euler_singularity_margin(q) is below 1e-3.\n"
            ));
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
