//! Params declared once: [`params!`](crate::params) turns one struct definition (fields,
//! defaults, ranges, docs) into the struct, its `Default`, the descriptor's [`ParamDecl`]s
//! and the reader from a node's parameter map.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::descriptor::{ParamDecl, ParamType};

/// A Rust type a param can have, with the graph-file type it is declared as.
pub trait ParamValue: Serialize + DeserializeOwned {
    /// The declared type.
    const TYPE: ParamType;
}

macro_rules! param_value {
    ($ty:ident => $($t:ty),*) => {
        $(impl ParamValue for $t {
            const TYPE: ParamType = ParamType::$ty;
        })*
    };
}
param_value!(Float => f64, f32);
param_value!(Int => i64, i32, u64, u32, u16, usize);
param_value!(Bool => bool);
param_value!(String => String);

/// The declaration of one param (used by [`params!`](crate::params)).
pub fn decl<T: ParamValue>(
    name: &str,
    default: &T,
    range: Option<(f64, f64)>,
    choices: &[&str],
    doc: &str,
) -> ParamDecl {
    ParamDecl {
        name: name.into(),
        ty: T::TYPE,
        default: serde_json::to_value(default).unwrap_or(serde_json::Value::Null),
        min: range.map(|r| r.0),
        max: range.map(|r| r.1),
        choices: choices.iter().map(|c| c.to_string()).collect(),
        doc: doc.trim().into(),
    }
}

/// Declares a plugin's params once. Each field has one doc line (the descriptor's doc: meaning
/// and unit), a default of the field's type, and optionally an inclusive `range(min, max)`
/// (numbers) or `choices["a", "b"]` (strings). The struct gets `Default`, `decls()` (the
/// [`ParamDecl`]s for the descriptor, defaults taken from `Default`) and
/// `from_params(&Params)` (every field by its name; the launcher has filled in defaults and
/// checked types and ranges).
///
/// ```
/// vtt_node::params! {
///     /// A planner's own params.
///     pub struct MyParams {
///         /// probability that the objective point is the goal
///         pub mixing_factor: f64 = 0.1, range(0.0, 1.0);
///         /// how the oracle is asked
///         pub mode: String = String::from("exact"), choices["exact", "fast"];
///     }
/// }
/// let d = MyParams::decls();
/// assert_eq!(d[0].name, "mixing_factor");
/// assert_eq!(d[1].choices, ["exact", "fast"]);
/// assert_eq!(MyParams::default().mixing_factor, 0.1);
/// ```
#[macro_export]
macro_rules! params {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $(
                #[doc = $doc:literal]
                $fvis:vis $field:ident : $ty:ty = $default:expr
                $(, range($min:expr, $max:expr))?
                $(, choices[$($choice:literal),* $(,)?])?
                ;
            )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        $vis struct $name {
            $(
                #[doc = $doc]
                $fvis $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }

        impl $name {
            /// The params' declarations, for the plugin's descriptor.
            pub fn decls() -> Vec<$crate::ParamDecl> {
                let d = Self::default();
                vec![$(
                    $crate::params::decl::<$ty>(
                        stringify!($field),
                        &d.$field,
                        None$(.or(Some(($min as f64, $max as f64))))?,
                        &[$($($choice),*)?],
                        $doc,
                    ),
                )*]
            }

            /// The params from a node's parameter map (defaults filled in by the launcher).
            pub fn from_params(p: &$crate::Params) -> Result<Self, $crate::SdkError> {
                Ok(Self { $($field: $crate::param_from(p, stringify!($field))?,)* })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use crate::{ParamType, Params};

    crate::params! {
        /// Test params.
        struct Demo {
            /// a length, m
            length: f64 = 0.25, range(0.0, 2.0);
            /// a count
            count: u32 = 3, range(1, 10);
            /// a switch
            on: bool = true;
            /// a mode
            mode: String = String::from("a"), choices["a", "b"];
        }
    }

    #[test]
    fn declarations_come_from_the_one_definition() {
        let d = Demo::decls();
        let names: Vec<&str> = d.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["length", "count", "on", "mode"]);
        let types: Vec<ParamType> = d.iter().map(|p| p.ty).collect();
        use ParamType::*;
        assert_eq!(types, [Float, Int, Bool, String]);
        assert_eq!(d[0].default, serde_json::json!(0.25));
        assert_eq!((d[1].min, d[1].max), (Some(1.0), Some(10.0)));
        assert_eq!((d[2].min, d[2].choices.len()), (None, 0));
        assert_eq!(d[3].choices, ["a", "b"]);
        assert_eq!(d[0].doc, "a length, m");
    }

    #[test]
    fn a_map_of_the_defaults_reads_back_as_the_default() {
        let map: Params = Demo::decls()
            .into_iter()
            .map(|p| (p.name, p.default))
            .collect();
        assert_eq!(Demo::from_params(&map).unwrap(), Demo::default());
        let mut bad = map.clone();
        bad.insert("count".into(), serde_json::json!("three"));
        let e = Demo::from_params(&bad).unwrap_err().to_string();
        assert!(e.contains("count"), "{e}");
        bad.remove("count");
        assert!(Demo::from_params(&bad).is_err());
    }
}
