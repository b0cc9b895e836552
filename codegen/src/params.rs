//! The model's numeric values as parameters of the generated code.
//!
//! Every non-zero value becomes a field of the generated `Params` struct (its `Default` holds the
//! model file's value), or a constant when the model bakes its parameters in. A value that is
//! exactly zero is a structural zero: it becomes the constant 0 and folds away.

use crate::expr::{Arena, Id, Symbol};
use crate::vector::{Matrix, Vector};

/// One named parameter of the generated code.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Field name in `Params`, a snake_case identifier.
    pub name: String,
    /// The model file's value, the field's default.
    pub value: f64,
    /// What the parameter is, with its unit, for the field's documentation.
    pub doc: String,
}

/// The table of parameters, in the order the derivation asked for them.
#[derive(Clone, Debug, Default)]
pub struct Parameters {
    list: Vec<Parameter>,
    /// Index in `list` by name: a value asked for twice (a frame's position, which a payload
    /// fixed to the frame uses too) is one field.
    by_name: std::collections::HashMap<String, usize>,
    bake: bool,
}

impl Parameters {
    /// An empty table; with `bake`, values become constants instead of fields.
    pub fn new(bake: bool) -> Self {
        Self {
            list: Vec::new(),
            by_name: std::collections::HashMap::new(),
            bake,
        }
    }

    /// Every parameter that became a field, in order.
    pub fn list(&self) -> &[Parameter] {
        &self.list
    }

    /// The expression for a model value: 0, a constant (baked), or the parameter's symbol.
    pub fn scalar(&mut self, arena: &mut Arena, name: &str, value: f64, doc: &str) -> Id {
        if value == 0.0 {
            return arena.zero();
        }
        if self.bake {
            return arena.constant(value);
        }
        if let Some(&index) = self.by_name.get(name) {
            debug_assert_eq!(
                self.list[index].value, value,
                "parameter `{name}` asked for twice"
            );
            return arena.symbol(Symbol::Param(index));
        }
        let index = self.list.len();
        self.by_name.insert(name.to_string(), index);
        self.list.push(Parameter {
            name: name.to_string(),
            value,
            doc: doc.to_string(),
        });
        arena.symbol(Symbol::Param(index))
    }

    /// A vector of values named `<name>_x`, `<name>_y`, `<name>_z`.
    pub fn vector(&mut self, arena: &mut Arena, name: &str, value: [f64; 3], doc: &str) -> Vector {
        let axes = ["x", "y", "z"];
        [0, 1, 2].map(|i| {
            self.scalar(
                arena,
                &format!("{name}_{}", axes[i]),
                value[i],
                &format!("{doc}, {} component", axes[i]),
            )
        })
    }

    /// A symmetric inertia matrix, one parameter per distinct entry (`<name>_xx`, `<name>_xy`, ...).
    pub fn inertia(
        &mut self,
        arena: &mut Arena,
        name: &str,
        value: [[f64; 3]; 3],
        doc: &str,
    ) -> Matrix {
        let axes = ["x", "y", "z"];
        let zero = arena.zero();
        let mut m = [[zero; 3]; 3];
        for i in 0..3 {
            for j in i..3 {
                let entry = format!("{name}_{}{}", axes[i], axes[j]);
                let id = self.scalar(
                    arena,
                    &entry,
                    value[i][j],
                    &format!("{doc}, entry {}{}", axes[i], axes[j]),
                );
                m[i][j] = id;
                m[j][i] = id;
            }
        }
        m
    }
}

/// What is wrong with `value` for the parameter field `name`; the rules are the generated
/// crate's (`generated/src/values.rs`), one source for the model file, scenarios and the
/// bindings.
pub use crate::values::value_problem;

/// For a field of an inertia matrix (`<body>_inertia_xy`): the matrix's name (`<body>_inertia`)
/// and the entry's row and column.
pub fn inertia_entry(name: &str) -> Option<(&str, usize, usize)> {
    let (matrix, entry) = name.rsplit_once('_')?;
    if !matrix.ends_with("_inertia") {
        return None;
    }
    let axis = |c: u8| match c {
        b'x' => Some(0),
        b'y' => Some(1),
        b'z' => Some(2),
        _ => None,
    };
    match entry.as_bytes() {
        &[a, b] => Some((matrix, axis(a)?, axis(b)?)),
        _ => None,
    }
}

/// The inertia matrix `matrix` (`<body>_inertia`) as the fields give it, each entry from
/// `value` (a field that does not exist is a structural zero).
pub fn inertia_matrix(matrix: &str, value: impl Fn(&str) -> Option<f64>) -> [[f64; 3]; 3] {
    let axes = ["x", "y", "z"];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let (a, b) = (i.min(j), i.max(j));
            value(&format!("{matrix}_{}{}", axes[a], axes[b])).unwrap_or(0.0)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_obey_the_rules_of_their_kind() {
        assert_eq!(value_problem("a1_q1_mass", 0.0), Some("must be positive"));
        assert_eq!(
            value_problem("a1_q1_friction", -1.0),
            Some("must not be negative")
        );
        assert_eq!(
            value_problem("a1_q1_armature", -0.1),
            Some("must not be negative")
        );
        assert_eq!(
            value_problem("a1_q1_inertia_xy", -0.1),
            None,
            "off-diagonal"
        );
        assert_eq!(value_problem("gravity_z", -9.81), None);
        assert!(value_problem("object_mass", 1e300).is_some());
        assert!(value_problem("object_mass", f64::NAN).is_some());
    }

    #[test]
    fn inertia_fields_name_their_matrix_and_entry() {
        assert_eq!(
            inertia_entry("a1_q2_inertia_xz"),
            Some(("a1_q2_inertia", 0, 2))
        );
        assert_eq!(inertia_entry("a1_q2_inertia"), None);
        assert_eq!(inertia_entry("a1_q2_mass"), None);
        let m = inertia_matrix("b_inertia", |n| (n == "b_inertia_xy").then_some(2.0));
        assert_eq!(m[0][1], 2.0);
        assert_eq!(m[1][0], 2.0);
        assert_eq!(m[2][2], 0.0);
    }
}
