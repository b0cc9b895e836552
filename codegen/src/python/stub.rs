//! The type stub of a model's Python package (`python/<model>/_<model>.pyi`).

use super::{is_road, module_names, shapes_doc};
use crate::{Argument, Generated};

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
