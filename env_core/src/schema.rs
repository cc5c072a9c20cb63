//! Building blocks of the scenario schema, shared by `config` and the world generators' own
//! parameter tables: the range check every numeric field goes through, string-valued enums
//! whose strings are written once, and tables whose keys are declared once ([`Field`], the
//! schema's row of a key, is built from the same declaration that validates it).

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

        impl $crate::schema::SchemaType for $name {
            const KIND: $crate::schema::Kind = $crate::schema::Kind::Choice(Self::NAMES);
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

// ---------------------------------------------------------------------------------------------
// The schema of a scenario: one row per key, from the tables that also validate the keys.

/// The value type of a scenario key, as the schema lists it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A TOML integer.
    Integer,
    /// A TOML float (integers are accepted too).
    Float,
    /// `true` or `false`.
    Bool,
    /// Free text.
    String,
    /// A file or folder path, relative to the scenario file's folder.
    Path,
    /// An array (its elements are described by the key's doc).
    List,
    /// One of the listed strings (a `config_enum!` value).
    Choice(&'static [&'static str]),
}

impl Kind {
    /// The name of the type: `integer`, `float`, `bool`, `string`, `path`, `list`, `enum`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Integer => "integer",
            Kind::Float => "float",
            Kind::Bool => "bool",
            Kind::String => "string",
            Kind::Path => "path",
            Kind::List => "list",
            Kind::Choice(_) => "enum",
        }
    }

    /// The allowed strings of an enum; empty for other kinds.
    pub fn choices(self) -> &'static [&'static str] {
        match self {
            Kind::Choice(names) => names,
            _ => &[],
        }
    }
}

/// One end of a numeric range as the schema lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct End {
    /// The bound; for a bound that depends on other keys, its value in the default
    /// configuration.
    pub value: f64,
    /// Whether the bound itself is allowed.
    pub inclusive: bool,
    /// The keys the bound depends on, in words (`map.p_miss`), or `None` for a constant.
    pub depends_on: Option<String>,
}

/// One key of a scenario file: its dotted path, type, default, allowed range and unit, and
/// what it means. The range is the one validation checks (both are read from the same table).
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Dotted path of the key: `lidar.beams`, `world.rooms.door_width`.
    pub path: String,
    /// Value type (and the allowed strings of an enum).
    pub kind: Kind,
    /// The value used when the key is not given; `None` when the key has no default (unset).
    pub default: Option<toml::Value>,
    /// The allowed values in interval notation (`[1, 8192]`, `(0, 5]`, `[1, ∞)`), bounds that
    /// depend on other keys named by them (`[0.001, map.p_miss]`), followed by rules across
    /// keys in words; empty when any value of the type is allowed.
    pub range: String,
    /// The lower end of the numeric range, if any.
    pub min: Option<End>,
    /// The upper end of the numeric range, if any.
    pub max: Option<End>,
    /// Unit of the value (`m`, `m/s`, `rad/s`, `deg`, `s`, `steps`, `cells`), or empty.
    pub unit: &'static str,
    /// What the key means, on one line.
    pub doc: String,
}

/// A key's type as the schema lists it.
pub(crate) trait SchemaType {
    /// The kind of the key.
    const KIND: Kind;
}

macro_rules! schema_types {
    ($($t:ty => $kind:ident),+ $(,)?) => {
        $(impl SchemaType for $t { const KIND: Kind = Kind::$kind; })+
    };
}
schema_types! {
    usize => Integer, u32 => Integer, u64 => Integer, f64 => Float, bool => Bool,
    String => String, std::path::PathBuf => Path,
}

impl<T: SchemaType> SchemaType for Option<T> {
    const KIND: Kind = T::KIND;
}

impl<T> SchemaType for Vec<T> {
    const KIND: Kind = Kind::List;
}

/// A number a range can bound.
pub(crate) trait Number: PartialOrd + Display + Copy {
    /// The number as the schema lists bounds.
    fn to_f64(self) -> f64;
}

impl Number for f64 {
    fn to_f64(self) -> f64 {
        self
    }
}

impl Number for u32 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

macro_rules! integer_numbers {
    ($($t:ty),+) => {
        $(impl Number for $t {
            // Bounds are small integers (at most a few thousand), exact in f64.
            #[allow(clippy::cast_precision_loss)]
            fn to_f64(self) -> f64 {
                self as f64
            }
        })+
    };
}
integer_numbers!(usize, u64);

/// The number type of a key without a range.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub(crate) enum NoRange {}

impl Display for NoRange {
    fn fmt(&self, _: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {}
    }
}

impl Number for NoRange {
    fn to_f64(self) -> f64 {
        match self {}
    }
}

/// The number a field of type `Self` holds for a range over `T` (`None`: nothing to check,
/// such as an unset optional key).
pub(crate) trait Value<T> {
    /// The number to check.
    fn get(&self) -> Option<T>;
}

macro_rules! values {
    ($($t:ty),+) => {
        $(
            impl Value<$t> for $t {
                fn get(&self) -> Option<$t> {
                    Some(*self)
                }
            }
            impl Value<$t> for Option<$t> {
                fn get(&self) -> Option<$t> {
                    *self
                }
            }
        )+
    };
}
values!(f64, usize, u32, u64);

impl<V> Value<NoRange> for V {
    fn get(&self) -> Option<NoRange> {
        None
    }
}

/// A bound of a range: a number, and the keys it comes from when it depends on them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limit<T> {
    value: T,
    name: Option<&'static str>,
}

impl<T> From<T> for Limit<T> {
    fn from(value: T) -> Self {
        Limit { value, name: None }
    }
}

/// A bound that is the value of other keys, named in words: `of("p_miss", m.p_miss)`. Keys of
/// the same table are written bare; the schema prints them with the table's path.
pub(crate) fn of<T>(name: &'static str, value: T) -> Limit<T> {
    Limit { value, name: Some(name) }
}

/// A range of allowed values whose bounds may name the keys they come from. Validation checks
/// it ([`in_range`]) and the schema prints it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Interval<T> {
    lo: Bound<Limit<T>>,
    hi: Bound<Limit<T>>,
}

impl<T> RangeBounds<T> for Interval<T> {
    fn start_bound(&self) -> Bound<&T> {
        self.lo.as_ref().map(|l| &l.value)
    }

    fn end_bound(&self) -> Bound<&T> {
        self.hi.as_ref().map(|l| &l.value)
    }
}

impl<T> From<std::ops::RangeInclusive<T>> for Interval<T> {
    fn from(r: std::ops::RangeInclusive<T>) -> Self {
        let (lo, hi) = r.into_inner();
        closed(lo, hi)
    }
}

impl<T> From<std::ops::RangeFrom<T>> for Interval<T> {
    fn from(r: std::ops::RangeFrom<T>) -> Self {
        Interval { lo: Bound::Included(r.start.into()), hi: Bound::Unbounded }
    }
}

/// `[lo, hi]`.
pub(crate) fn closed<T>(lo: impl Into<Limit<T>>, hi: impl Into<Limit<T>>) -> Interval<T> {
    Interval { lo: Bound::Included(lo.into()), hi: Bound::Included(hi.into()) }
}

/// `(lo, hi]`: the range of a quantity that must exceed `lo` (a positive size: `above(0.0, hi)`).
pub(crate) fn above<T>(lo: impl Into<Limit<T>>, hi: impl Into<Limit<T>>) -> Interval<T> {
    Interval { lo: Bound::Excluded(lo.into()), hi: Bound::Included(hi.into()) }
}

/// `(lo, hi)`.
pub(crate) fn open<T>(lo: impl Into<Limit<T>>, hi: impl Into<Limit<T>>) -> Interval<T> {
    Interval { lo: Bound::Excluded(lo.into()), hi: Bound::Excluded(hi.into()) }
}

/// `text` with every word that is one of `keys` (a key of the same table) prefixed by
/// `prefix.`: `max(p_miss, p_min)` in `[map]` reads `max(map.p_miss, map.p_min)`.
fn qualified(text: &str, prefix: &str, keys: &[&str]) -> String {
    if prefix.is_empty() {
        return text.to_owned();
    }
    let word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(word) {
        out.push_str(&rest[..start]);
        let len = rest[start..].find(|c: char| !word(c)).unwrap_or(rest.len() - start);
        let w = &rest[start..start + len];
        if keys.contains(&w) && !out.ends_with('.') && !out.ends_with('`') {
            out.push_str(prefix);
            out.push('.');
        }
        out.push_str(w);
        rest = &rest[start + len..];
    }
    out.push_str(rest);
    out
}

impl<T: Number> Interval<T> {
    fn end(bound: &Bound<Limit<T>>, prefix: &str, keys: &[&str]) -> Option<End> {
        let (limit, inclusive) = match bound {
            Bound::Included(l) => (l, true),
            Bound::Excluded(l) => (l, false),
            Bound::Unbounded => return None,
        };
        Some(End {
            value: limit.value.to_f64(),
            inclusive,
            depends_on: limit.name.map(|n| qualified(n, prefix, keys)),
        })
    }

    /// The range in interval notation, dependent bounds by name.
    fn text(&self, prefix: &str, keys: &[&str]) -> String {
        let show = |l: &Limit<T>| match l.name {
            Some(n) => qualified(n, prefix, keys),
            None => shown(l.value),
        };
        let lo = match &self.lo {
            Bound::Included(l) => format!("[{}", show(l)),
            Bound::Excluded(l) => format!("({}", show(l)),
            Bound::Unbounded => "(-∞".to_owned(),
        };
        let hi = match &self.hi {
            Bound::Included(l) => format!("{}]", show(l)),
            Bound::Excluded(l) => format!("{})", show(l)),
            Bound::Unbounded => "∞)".to_owned(),
        };
        format!("{lo}, {hi}")
    }
}

/// What a table declares about one of its keys besides its type, doc and default: the range
/// validation checks and the schema prints, the unit, and rules across keys. Built by
/// [`range`] or [`plain`] and the methods below, in the key's line of a [`config_table!`].
pub(crate) struct Rule<T> {
    range: Option<Interval<T>>,
    unit: &'static str,
    says: &'static str,
    when: bool,
    note: Option<String>,
    also: Option<String>,
    then: Result<()>,
}

/// A key whose value must lie in `range`.
pub(crate) fn range<T>(range: impl Into<Interval<T>>) -> Rule<T> {
    Rule { range: Some(range.into()), ..plain_rule() }
}

/// `rule`, for a key of type `V`: the number type of the range is the key's (an integer
/// literal in the range takes the key's integer type).
pub(crate) fn typed<V: Value<T>, T>(rule: Rule<T>) -> Rule<T> {
    rule
}

/// A key without a range (a unit or a rule in words may follow).
pub(crate) fn plain() -> Rule<NoRange> {
    plain_rule()
}

fn plain_rule<T>() -> Rule<T> {
    Rule { range: None, unit: "", says: "", when: true, note: None, also: None, then: Ok(()) }
}

impl<T: Number> Rule<T> {
    /// The unit the schema lists (`m`, `m/s`, …).
    pub(crate) fn unit(self, unit: &'static str) -> Self {
        Rule { unit, ..self }
    }

    /// A length: unit `m`, and range errors say `metres`.
    pub(crate) fn metres(self) -> Self {
        Rule { unit: "m", says: " metres", ..self }
    }

    /// What a range error prints after the range (`" metres"`); empty by default.
    pub(crate) fn says(self, says: &'static str) -> Self {
        Rule { says, ..self }
    }

    /// Checked only when `when` holds (the key is read only then).
    pub(crate) fn when(self, when: bool) -> Self {
        Rule { when, ..self }
    }

    /// Appended to a range error's message.
    pub(crate) fn note(self, note: String) -> Self {
        Rule { note: Some(note), ..self }
    }

    /// A rule across keys, in words, that the schema prints after the range (checked by
    /// [`Rule::then`] or by the table's `validate`).
    pub(crate) fn also(self, also: impl Into<String>) -> Self {
        Rule { also: Some(also.into()), ..self }
    }

    /// A check across keys, run after the range check passes.
    pub(crate) fn then(self, then: Result<()>) -> Self {
        Rule { then, ..self }
    }

    /// Checks `value`, the key `key` of the table at `prefix`: the range (errors as
    /// [`in_range`] words them), then the [`Rule::then`] check.
    pub(crate) fn check<V: Value<T>>(self, prefix: &str, key: &str, value: &V) -> Result<()> {
        if !self.when {
            return Ok(());
        }
        if let (Some(range), Some(v)) = (self.range, value.get()) {
            if !range.contains(&v) {
                let e = in_range(&dotted(prefix, key), v, range, self.says).unwrap_err();
                return Err(match self.note {
                    Some(note) => with_note(e, &note),
                    None => e,
                });
            }
        }
        self.then
    }

    /// The schema row of the key `key` (of a table at `prefix` whose keys are `keys`), whose
    /// doc comment lines are `doc` and whose default is `default`.
    pub(crate) fn row<V: SchemaType + serde::Serialize>(
        self,
        prefix: &str,
        keys: &[&str],
        key: &str,
        doc: &[&str],
        default: &V,
    ) -> Field {
        let mut range = self.range.map(|r| r.text(prefix, keys)).unwrap_or_default();
        if let Some(also) = &self.also {
            if !range.is_empty() {
                range.push_str("; ");
            }
            range.push_str(&qualified(also, prefix, keys));
        }
        let ends = |b: fn(&Interval<T>) -> &Bound<Limit<T>>| {
            self.range.as_ref().and_then(|r| Interval::end(b(r), prefix, keys))
        };
        Field {
            path: dotted(prefix, key),
            kind: V::KIND,
            default: toml::Value::try_from(default).ok(),
            range,
            min: ends(|r| &r.lo),
            max: ends(|r| &r.hi),
            unit: self.unit,
            doc: one_line(doc),
        }
    }
}

/// `prefix.key`, or `key` at the top level.
pub(crate) fn dotted(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_owned()
    } else {
        format!("{prefix}.{key}")
    }
}

/// Doc comment lines as one line, intra-doc links as plain code.
pub(crate) fn one_line(doc: &[&str]) -> String {
    let words: Vec<&str> = doc.iter().map(|l| l.trim()).filter(|l| !l.is_empty()).collect();
    words.join(" ").replace("[`", "`").replace("`]", "`")
}

/// Appends a note to a config error's message.
pub(crate) fn with_note(e: CoreError, note: &str) -> CoreError {
    match e {
        CoreError::Config { field, message } => {
            CoreError::Config { field, message: format!("{message} {note}") }
        }
        other => other,
    }
}

/// Declares a configuration table once: each key with its doc comment, type, default and
/// [`Rule`] (range, unit, rules across keys). The macro makes the struct (every field `pub`),
/// its `Default`, `check_fields(prefix, …)` (every range and `then` check, in declaration
/// order or the `check` order given; errors name `{prefix}.{key}`) and
/// `schema_rows(prefix, …)` (one [`Field`] per key, in declaration order), so the range
/// validation applies is the range the schema prints.
///
/// ```text
/// config_table! {
///     /// `[lidar]`
///     #[derive(…, Deserialize, Serialize)]
///     pub struct LidarConfig(l) {          // `l`: the table in rules (`of("p_miss", m.p_miss)`)
///         /// Number of beams.
///         beams: usize = 360, range(1..=8192);
///         …
///     }
/// }
/// ```
///
/// After the binding, `, c: &Config` gives the checks a context (passed to both methods);
/// `extra { … }` before the keys declares fields that are not keys of the table (with their
/// defaults); `check [a, b, …]` after the keys orders the checks (every key once).
macro_rules! config_table {
    (@rule $ty:ty;) => { $crate::schema::plain() };
    (@rule $ty:ty; $rule:expr) => { $crate::schema::typed::<$ty, _>($rule) };
    (@run [] [$($field:ident)+]) => { $( $field()?; )+ };
    (@run [$($order:ident)+] [$($field:ident)+]) => { $( $order()?; )+ };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident ($this:ident $(, $ctx:ident : $cty:ty)?) {
            $( extra {
                $( $(#[doc = $xdoc:literal])+ $xfield:ident : $xty:ty = $xdefault:expr; )*
            } )?
            $( $(#[doc = $doc:literal])+ $field:ident : $ty:ty = $default:expr $(, $rule:expr)?; )+
        }
        $( check [$($order:ident),+ $(,)?] )?
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($( $(#[doc = $xdoc])+ pub $xfield: $xty, )*)?
            $( $(#[doc = $doc])+ pub $field: $ty, )+
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $($( $xfield: $xdefault, )*)?
                    $( $field: $default, )+
                }
            }
        }

        impl $name {
            /// Checks every key's range and rules; the first violation is returned, naming
            /// `{prefix}.{key}`.
            #[allow(clippy::used_underscore_binding)]
            pub(crate) fn check_fields(
                &self,
                prefix: &str
                $(, $ctx: $cty)?
            ) -> $crate::error::Result<()> {
                let $this = self;
                $(
                    let $field = || {
                        $crate::schema::config_table!(@rule $ty; $($rule)?)
                            .check(prefix, stringify!($field), &$this.$field)
                    };
                )+
                $crate::schema::config_table!(@run [$($($order)+)?] [$($field)+]);
                Ok(())
            }

            /// One schema row per key, `{prefix}.{key}`, in declaration order.
            pub(crate) fn schema_rows(
                prefix: &str
                $(, $ctx: $cty)?
            ) -> Vec<$crate::schema::Field> {
                const KEYS: &[&str] = &[$(stringify!($field)),+];
                let default = Self::default();
                let $this = &default;
                vec![$(
                    $crate::schema::config_table!(@rule $ty; $($rule)?).row(
                        prefix,
                        KEYS,
                        stringify!($field),
                        &[$($doc),+],
                        &$this.$field,
                    ),
                )+]
            }
        }
    };
}
pub(crate) use config_table;
