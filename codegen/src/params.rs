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
