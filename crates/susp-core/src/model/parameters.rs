//! The physical parameters of the built-in cars, each declared once: its thesis symbol, the
//! value of Tables 2.1-2.3, its unit, its meaning and the range it must lie in. The table
//! drives the struct, its `Default`, its validation, the conversion from named values (the
//! bindings) and the Python classes' signatures and docstrings.

use crate::error::{non_negative, positive, Error, Kind, Result};

/// The range a parameter must lie in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// A positive finite number (masses, inertias, stiffnesses, lengths, g).
    Positive,
    /// A non-negative finite number (dampings, which may be zero).
    NonNegative,
}

impl Range {
    /// Checks `value`, naming the parameter `name` in the error.
    pub fn check(self, name: &str, value: f64) -> Result<f64> {
        match self {
            Range::Positive => positive(Kind::Model, name, value),
            Range::NonNegative => non_negative(Kind::Model, name, value),
        }
    }
}

/// One physical parameter of a built-in car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// The thesis's symbol, as the Python keyword ("m_s", "I_phi").
    pub name: &'static str,
    /// The value of the thesis's table.
    pub default: f64,
    /// The SI unit ("kg", "N/m").
    pub unit: &'static str,
    /// What it is ("Sprung mass").
    pub description: &'static str,
    /// The range it must lie in.
    pub range: Range,
    /// Whether it is a mass that may follow a schedule (and be a fuzzy premise).
    pub schedulable: bool,
}

/// The error for a parameter a car does not have.
pub(crate) fn unknown(car: &str, name: &str, table: &[Parameter]) -> Error {
    let known: Vec<&str> = table.iter().map(|p| p.name).collect();
    Error::invalid(
        Kind::Model,
        name,
        format!("{car} has no parameter '{name}'; its parameters are {known:?}"),
    )
}

/// Declares a car's parameter struct from one table: the fields (documented from the table),
/// `Default` (the thesis's values), `PARAMETERS`, `get`/`set` by symbol, `from_named` and
/// `validate`.
macro_rules! car_parameters {
    (
        $(#[$meta:meta])*
        pub struct $car:ident {
            $(
                $field:ident: $symbol:literal, $default:expr, $unit:literal, $range:ident,
                $schedulable:literal, $description:literal;
            )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $car {
            $(
                #[doc = concat!($description, ", ", $unit, " (", $symbol, ").")]
                pub $field: f64,
            )*
        }

        impl Default for $car {
            /// The thesis's values.
            fn default() -> Self {
                $car { $($field: $default,)* }
            }
        }

        impl $car {
            /// Every parameter, in the thesis's order.
            pub const PARAMETERS: &'static [$crate::model::parameters::Parameter] = &[
                $(
                    $crate::model::parameters::Parameter {
                        name: $symbol,
                        default: $default,
                        unit: $unit,
                        description: $description,
                        range: $crate::model::parameters::Range::$range,
                        schedulable: $schedulable,
                    },
                )*
            ];

            /// The value of the parameter with the thesis symbol `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $($symbol => Some(self.$field),)*
                    _ => None,
                }
            }

            /// Sets the schedulable parameters (the masses), in the table's order, to the
            /// first values of `masses` (as many as it has): a mass schedule's step, with
            /// no name to look up.
            pub fn set_masses(&mut self, masses: &[f64]) {
                let mut values = masses.iter();
                $(
                    if $schedulable {
                        if let Some(&m) = values.next() {
                            self.$field = m;
                        }
                    }
                )*
            }

            /// Sets the parameter with the thesis symbol `name`.
            pub fn set(&mut self, name: &str, value: f64) -> $crate::error::Result<()> {
                match name {
                    $($symbol => self.$field = value,)*
                    _ => {
                        return Err($crate::model::parameters::unknown(
                            stringify!($car),
                            name,
                            Self::PARAMETERS,
                        ))
                    }
                }
                Ok(())
            }

            /// The car of the values `value(symbol)` gives for every parameter (unchecked:
            /// see `validate`).
            pub fn from_named<E>(
                mut value: impl FnMut(&'static str) -> std::result::Result<f64, E>,
            ) -> std::result::Result<Self, E> {
                Ok($car { $($field: value($symbol)?,)* })
            }

            /// Checks every parameter's range.
            pub fn validate(&self) -> $crate::error::Result<()> {
                for p in Self::PARAMETERS {
                    p.range.check(p.name, self.get(p.name).unwrap_or(f64::NAN))?;
                }
                Ok(())
            }
        }
    };
}

pub(crate) use car_parameters;
