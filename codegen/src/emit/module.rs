//! The module around the functions: constants, `Params`, the model type and its trait impl.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::{Context, doc, index, signed_literal};
use crate::derivation::Derivation;
use crate::model::Model;
use crate::naming::camel_case;

impl Context<'_> {
    /// The items before the functions: documentation, the imports of `crate::math` named in
    /// `imports`, constants, `Params`, the model type.
    pub(super) fn head(&self, model: &Model, d: &Derivation, imports: &[&str]) -> TokenStream {
        let model_type = format_ident!("{}", camel_case(&model.name));
        let module_doc = format!(
            " Explicit dynamics `H(q) qdd + C(q, qd) + G(q) = Q` of the model `{}` (paper eq. 33), generated from its model file.",
            model.name
        );
        let dof = index(d.dof);
        let corner_count = index(d.corners);
        let coordinates = &self.coordinates;
        let corners = &self.corners;
        let contacts = model.corners.iter().map(|c| match c.contact {
            crate::model::Contact::Linear => quote!(crate::Contact::Linear),
            crate::model::Contact::Unilateral => quote!(crate::Contact::Unilateral),
        });
        let frame_count = index(model.frames.len());
        let frames: Vec<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
        let params = self.params_struct(model);
        let regressor = match &d.regressor {
            Some(r) => {
                let count = index(r.names.len());
                let names = &r.names;
                let docs = &r.docs;
                let base_count = index(r.base.kept.len());
                let base_names: Vec<&String> = r.base.kept.iter().map(|&k| &r.names[k]).collect();
                let combinations: Vec<String> = (0..r.base.kept.len())
                    .map(|b| r.combination_text(b))
                    .collect();
                let unidentifiable: Vec<&String> =
                    r.base.zero.iter().map(|&k| &r.names[k]).collect();
                let unidentifiable_count = index(unidentifiable.len());
                let (kept_residual, dropped_residual) = r.base.gap;
                let geometry = &r.geometry;
                let geometry_count = index(geometry.len());
                let base_doc = doc(&format!(
                    "Number of base parameters: the combinations of the standard parameters that the motion determines (found at generation from the regressor at random states; the smallest relative residual of a kept column was {kept_residual:.1e}, the largest of a dropped one {dropped_residual:.1e}, the threshold {:.0e}).",
                    crate::base_parameters::RANK_TOLERANCE
                ));
                quote! {
                    /// Number of standard parameters `π` of the regressor.
                    pub const PARAMETERS: usize = #count;
                    /// Names of the standard parameters, in the regressor's column order.
                    pub const PARAMETER_NAMES: [&str; PARAMETERS] = [#(#names),*];
                    /// What each standard parameter is, with its unit.
                    pub const PARAMETER_DESCRIPTIONS: [&str; PARAMETERS] = [#(#docs),*];
                    #base_doc
                    pub const BASE_PARAMETERS: usize = #base_count;
                    /// Each base parameter named after the standard parameter it is built on.
                    pub const BASE_PARAMETER_NAMES: [&str; BASE_PARAMETERS] = [#(#base_names),*];
                    /// Each base parameter written out as its combination of standard parameters
                    /// (coefficients at this model's geometry).
                    pub const BASE_PARAMETER_COMBINATIONS: [&str; BASE_PARAMETERS] = [#(#combinations),*];
                    /// The standard parameters that have no effect on the dynamics at all (their
                    /// columns of the regressor are zero).
                    pub const UNIDENTIFIABLE_PARAMETERS: [&str; #unidentifiable_count] = [#(#unidentifiable),*];
                    /// The fields of `Params` that `base_regressor` takes at their `Default`
                    /// (the model file's values) whatever `p` holds: the geometry the
                    /// coefficients of `BASE_PARAMETER_COMBINATIONS` were found at. Changing one
                    /// changes the dynamics but not `Y_base β`; with another geometry, identify
                    /// with `inverse_dynamics_regressor` and `standard_parameters` instead.
                    pub const BASE_REGRESSOR_GEOMETRY: [&str; #geometry_count] = [#(#geometry),*];
                }
            }
            None => quote!(),
        };
        let mut coordinates_doc = "Names of the generalized coordinates, in order.".to_string();
        for note in super::urdf_notes(model) {
            coordinates_doc.push_str(&format!(" {note}."));
        }
        let coordinates_doc = doc(&coordinates_doc);
        let imports: Vec<_> = imports.iter().map(|name| format_ident!("{name}")).collect();
        let trig_import = if imports.is_empty() {
            quote!()
        } else {
            quote!(
                use crate::math::{#(#imports),*};
            )
        };
        // Numbers come from the model and URDF files as written (`1.5708` for a right angle):
        // clippy's approx_constant would ask to replace them by constants they only approximate.
        quote! {
            #![doc = #module_doc]
            #![allow(clippy::approx_constant)]
            #trig_import

            /// Number of generalized coordinates N.
            pub const DOF: usize = #dof;
            /// Number of suspension corners, each with a road height and rate as inputs.
            pub const CORNERS: usize = #corner_count;
            #coordinates_doc
            pub const COORDINATES: [&str; DOF] = [#(#coordinates),*];
            /// Names of the suspension corners, in the order of the road inputs.
            pub const CORNER_NAMES: [&str; CORNERS] = [#(#corners),*];
            /// How each corner's wheel touches the road (the model file's `contact`).
            pub const CORNER_CONTACT: [crate::Contact; CORNERS] = [#(#contacts),*];
            /// Number of named frames (the model file's `[[frame]]` tables).
            pub const FRAMES: usize = #frame_count;
            /// Names of the named frames, in the order of the task-space outputs.
            pub const FRAME_NAMES: [&str; FRAMES] = [#(#frames),*];
            #regressor

            #params

            /// The model as a type, for code generic over [`crate::Dynamics`].
            #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
            pub struct #model_type;
        }
    }

    /// The items after the functions: the singularity margin and the trait impls.
    pub(super) fn tail(&self, model: &Model) -> TokenStream {
        let model_type = format_ident!("{}", camel_case(&model.name));
        let singularity = euler_singularity(model);
        let linearization = if model.derivatives {
            linearization(&model_type)
        } else {
            quote!()
        };
        let name = &model.name;
        let kinematics = if model.closed_chains {
            quote!(crate::impl_kinematics!(#model_type, closed_chains);)
        } else {
            quote!(crate::impl_kinematics!(#model_type);)
        };
        quote! {
            #singularity

            crate::impl_dynamics!(#model_type, #name);

            #kinematics

            #linearization
        }
    }

    fn params_struct(&self, model: &Model) -> TokenStream {
        let list = self.derivation.params.list();
        let fields: Vec<_> = list.iter().map(|p| format_ident!("{}", p.name)).collect();
        let docs: Vec<_> = list.iter().map(|p| doc(&p.doc)).collect();
        let values: Vec<_> = list.iter().map(|p| signed_literal(p.value)).collect();
        let names: Vec<&str> = list.iter().map(|p| p.name.as_str()).collect();
        let parameters_impl = if names.is_empty() {
            quote! {
                impl crate::Parameters for Params {
                    const NAMES: &'static [&'static str] = &[];

                    fn get(&self, _name: &str) -> Option<f64> {
                        None
                    }

                    fn set(&mut self, _name: &str, _value: f64) -> bool {
                        false
                    }
                }
            }
        } else {
            quote! {
            impl crate::Parameters for Params {
                    const NAMES: &'static [&'static str] = &[#(#names),*];

                    fn get(&self, name: &str) -> Option<f64> {
                        match name {
                            #(#names => Some(self.#fields),)*
                            _ => None,
                        }
                    }

                    fn set(&mut self, name: &str, value: f64) -> bool {
                        match name {
                            #(#names => self.#fields = value,)*
                            _ => return false,
                        }
                        true
                    }
                }

            }
        };
        let struct_doc = doc(if model.bake_parameters {
            "Model parameters: none at run time, every value is baked into the code (`bake_parameters = true`)."
        } else {
            if model.regressor {
                "Model parameters; `Default` holds the model file's values. Values that are exactly zero in the model are structural zeros, folded away, and have no field. `base_regressor` does not read the geometry fields (`BASE_REGRESSOR_GEOMETRY`): the base parameters hold at the model file's geometry."
            } else {
                "Model parameters; `Default` holds the model file's values. Values that are exactly zero in the model are structural zeros, folded away, and have no field."
            }
        });
        // With no field, `Default` is derived (clippy asks for it); otherwise it holds the values.
        let (derive_default, default_impl) = if fields.is_empty() {
            (quote!(Default,), quote!())
        } else {
            let default_impl = quote! {
                impl Default for Params {
                    fn default() -> Self {
                        Params { #(#fields: #values,)* }
                    }
                }
            };
            (quote!(), default_impl)
        };
        // The C interface passes `Params` by pointer, as the header's struct of doubles.
        let repr = if model.c_abi {
            quote!(#[repr(C)])
        } else {
            quote!()
        };
        quote! {
            #struct_doc
            #[derive(Clone, Copy, Debug, #derive_default PartialEq)]
            #repr
            pub struct Params {
                #(#docs pub #fields: f64,)*
            }

            #default_impl

            #parameters_impl
        }
    }
}

/// `euler_singularity_margin`: how far the platform's Euler angles are from their singularity.
fn euler_singularity(model: &Model) -> TokenStream {
    let (body, doc_text) = match &model.platform {
        None => (
            quote!(1.0),
            "Always 1: a fixed base has no Euler angles.".to_string(),
        ),
        Some(p) => {
            let [a, _, c] = p.euler_order.0;
            let middle = &p.coordinate_names[4];
            if a == c {
                (
                    quote!(sin(q[4]).abs()),
                    format!(
                        "`|sin({middle})|`: the order is a proper Euler sequence, singular where the middle angle `{middle}` is 0 or π; there the Euler rates cannot describe every angular velocity and `H` loses rank."
                    ),
                )
            } else {
                (
                    quote!(cos(q[4]).abs()),
                    format!(
                        "`|cos({middle})|`: the order is a Tait-Bryan sequence, singular where the middle angle `{middle}` is ±π/2; there the Euler rates cannot describe every angular velocity and `H` loses rank."
                    ),
                )
            }
        }
    };
    let doc = doc(&doc_text);
    let q = if model.platform.is_some() {
        quote!(q)
    } else {
        quote!(_q)
    };
    quote! {
        #doc
        #[inline]
        pub fn euler_singularity_margin(#q: &[f64; DOF]) -> f64 {
            #body
        }
    }
}

/// `STATES`, `discrete_linearization` and the `Linearization` impl of a model with derivatives,
/// all written once in the generated crate's `impl_linearization!`.
fn linearization(model_type: &proc_macro2::Ident) -> TokenStream {
    quote! {
        crate::impl_linearization!(#model_type);
    }
}
