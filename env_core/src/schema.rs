//! Building blocks of the scenario schema, shared by `config` and the world generators' own
//! parameter tables: the range check every numeric field goes through, and string-valued
//! enums whose strings are written once.

use std::fmt::Display;
use std::ops::{Bound, RangeBounds};

use crate::error::{CoreError, Result};

/// A string-valued configuration enum whose value strings are written once: the macro makes
/// the enum and `ALL` (every value, in declaration order), `NAMES` (their strings, same order),
/// `name()`, `Display`, `FromStr` (an error naming `$field` and listing `NAMES`) and the serde
/// (de)serialization as those strings (an unknown string lists `NAMES`, as serde's derive did).
///
/// ```text
/// config_enum! {
///     /// What the field chooses.
///     pub enum MapSharing in "map.sharing" {
///         /// What this value means.
///         Team = "team",
///         …
///     }
/// }
/// ```
macro_rules! config_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident in $field:literal {
            $( $(#[$vmeta:meta])* $variant:ident = $value:expr, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        $vis enum $name {
            $( $(#[$vmeta])* $variant, )+
        }

        impl $name {
            /// Every value, in declaration order (the order errors and listings use).
            pub const ALL: &'static [$name] = &[$($name::$variant),+];
            /// The configuration strings of [`Self::ALL`], in the same order.
            pub const NAMES: &'static [&'static str] = &[$($value),+];

            #[doc = concat!("The configuration value (`", $field, " = \"…\"`).")]
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $value,)+
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::error::CoreError;

            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                $crate::schema::find_name(s, Self::ALL, Self::NAMES)
                    .ok_or_else(|| $crate::schema::unknown_name($field, s, Self::NAMES))
            }
        }

        impl ::serde::Serialize for $name {
            fn serialize<S: ::serde::Serializer>(
                &self,
                serializer: S,
            ) -> ::std::result::Result<S::Ok, S::Error> {
                serializer.serialize_str(self.name())
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $name {
            fn deserialize<D: ::serde::Deserializer<'de>>(
                deserializer: D,
            ) -> ::std::result::Result<Self, D::Error> {
                deserializer.deserialize_str($crate::schema::NameVisitor {
                    all: Self::ALL,
                    names: Self::NAMES,
                })
            }
        }
    };
}
pub(crate) use config_enum;

/// The value of `all` whose string in `names` (same order) is `s`.
pub(crate) fn find_name<T: Copy>(s: &str, all: &[T], names: &[&str]) -> Option<T> {
    names.iter().position(|n| *n == s).map(|i| all[i])
}

/// `names` as error messages list them: `` `a`, `b` ``.
fn listed(names: &[&str]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
}

/// The error of a string that is none of `names`.
pub(crate) fn unknown_name(field: &str, got: &str, names: &[&str]) -> CoreError {
    CoreError::config(field, format!("unknown value `{got}`, expected one of {}", listed(names)))
}

/// Deserializes a [`config_enum!`] from its string.
pub(crate) struct NameVisitor<T: 'static> {
    pub(crate) all: &'static [T],
    pub(crate) names: &'static [&'static str],
}

impl<T: Copy> serde::de::Visitor<'_> for NameVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "one of {}", listed(self.names))
    }

    fn visit_str<E: serde::de::Error>(self, s: &str) -> std::result::Result<T, E> {
        find_name(s, self.all, self.names).ok_or_else(|| E::unknown_variant(s, self.names))
    }
}

/// `value` as an error message prints it: numbers whose plain form is long (`1e300` has 301
/// digits) in scientific notation.
pub(crate) fn shown(value: impl Display) -> String {
    let text = value.to_string();
    match text.parse::<f64>() {
        Ok(x) if text.len() > 24 => format!("{x:e}"),
        _ => text,
    }
}

/// `Ok` when `ok`, else an error on `field`: "must be {allowed}, got {got}".
pub(crate) fn check(field: &str, ok: bool, allowed: &str, got: impl Display) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(CoreError::config(field, format!("must be {allowed}, got {}", shown(got))))
    }
}

/// The range check of every numeric field, configuration tables and generator parameters
/// alike: `Ok` when `value` lies in `range`, else an error on `field` that prints the range in
/// interval notation (`[lo, hi]`, `(lo, hi]`, `at least lo`, `at most hi`) followed by `unit`
/// (`" metres"`, or empty) and the value given. NaN lies in no range.
pub(crate) fn in_range<T: PartialOrd + Display + Copy>(
    field: &str,
    value: T,
    range: impl RangeBounds<T>,
    unit: &str,
) -> Result<()> {
    if range.contains(&value) {
        return Ok(());
    }
    let lo = match range.start_bound() {
        Bound::Included(v) => Some(('[', shown(v))),
        Bound::Excluded(v) => Some(('(', shown(v))),
        Bound::Unbounded => None,
    };
    let hi = match range.end_bound() {
        Bound::Included(v) => Some((shown(v), ']')),
        Bound::Excluded(v) => Some((shown(v), ')')),
        Bound::Unbounded => None,
    };
    let allowed = match (lo, hi) {
        (Some((open, lo)), Some((hi, close))) => format!("in {open}{lo}, {hi}{close}"),
        (Some(('[', lo)), None) => format!("at least {lo}"),
        (Some((_, lo)), None) => format!("more than {lo}"),
        (None, Some((hi, ']'))) => format!("at most {hi}"),
        (None, Some((hi, _))) => format!("less than {hi}"),
        (None, None) => "any value".to_owned(),
    };
    Err(CoreError::config(field, format!("must be {allowed}{unit}, got {}", shown(value))))
}

/// `(lo, hi]`: the range of a quantity that must exceed `lo` (a positive size: `above(0.0, hi)`).
pub(crate) fn above<T>(lo: T, hi: T) -> (Bound<T>, Bound<T>) {
    (Bound::Excluded(lo), Bound::Included(hi))
}
