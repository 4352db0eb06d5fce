//! Serde helpers for attribute values spelled the way the XML Schema types spell them.
//!
//! `xs:double` has `INF`, `-INF` and `NaN`, where Rust's `Display` gives `inf` and `NaN`; finite
//! values are written with Rust's shortest representation that reads back to the same bits.
//! `xs:list` attributes (`dependencies`, `dependenciesKind`) are whitespace-separated.

use std::fmt::Display;
use std::str::FromStr;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serializer};

/// Formats a double as an `xs:double` literal that parses back to exactly the same value.
pub fn format_double(value: f64) -> String {
    format_ieee(value)
}

/// Parses an `xs:double` literal (`INF`, `-INF`, `+INF`, `NaN`, decimal or exponent form).
pub fn parse_double(text: &str) -> Result<f64, String> {
    parse_ieee(text, "xs:double")
}

/// Formats a single-precision value as an `xs:float` literal that parses back to exactly the
/// same value (the shortest such literal, as for [`format_double`]).
pub fn format_float(value: f32) -> String {
    format_ieee(value)
}

/// Parses an `xs:float` literal, rounding to the nearest `f32` (spellings as [`parse_double`]).
pub fn parse_float(text: &str) -> Result<f32, String> {
    parse_ieee(text, "xs:float")
}

/// What `xs:double` and `xs:float` share: the two binary floating-point widths.
trait Ieee:
    Copy + PartialEq + std::fmt::Display + std::fmt::LowerExp + FromStr<Err = std::num::ParseFloatError>
{
    const INFINITY: Self;
    const NEG_INFINITY: Self;
    const NAN: Self;
    fn is_nan(self) -> bool;
    fn magnitude(self) -> f64;
}

impl Ieee for f64 {
    const INFINITY: Self = f64::INFINITY;
    const NEG_INFINITY: Self = f64::NEG_INFINITY;
    const NAN: Self = f64::NAN;
    fn is_nan(self) -> bool {
        self.is_nan()
    }
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl Ieee for f32 {
    const INFINITY: Self = f32::INFINITY;
    const NEG_INFINITY: Self = f32::NEG_INFINITY;
    const NAN: Self = f32::NAN;
    fn is_nan(self) -> bool {
        self.is_nan()
    }
    fn magnitude(self) -> f64 {
        f64::from(self.abs())
    }
}

fn format_ieee<T: Ieee>(value: T) -> String {
    if value.is_nan() {
        "NaN".to_owned()
    } else if value == T::INFINITY {
        "INF".to_owned()
    } else if value == T::NEG_INFINITY {
        "-INF".to_owned()
    } else {
        let magnitude = value.magnitude();
        // Both forms are shortest-round-trip; the exponent form keeps very large and very
        // small values short (`1e300` rather than 301 digits).
        if magnitude != 0.0 && !(1e-5..1e16).contains(&magnitude) {
            format!("{value:e}")
        } else {
            format!("{value}")
        }
    }
}

fn parse_ieee<T: Ieee>(text: &str, type_name: &str) -> Result<T, String> {
    let text = text.trim();
    match text {
        "INF" | "+INF" => Ok(T::INFINITY),
        "-INF" => Ok(T::NEG_INFINITY),
        "NaN" => Ok(T::NAN),
        _ => {
            // Rust also accepts "inf", "infinity" and "nan" in any case; xs:double does not, but
            // a lenient reader is what a master wants for third-party files.
            text.parse::<T>()
                .map_err(|e| format!("`{text}` is not an {type_name}: {e}"))
        }
    }
}

/// A value spelled as an XML Schema literal: the FMI 3.0 value types (`xs:double`, `xs:float`,
/// the eight integer types, `xs:boolean`, `xs:string`, `xs:hexBinary` bytes). The FMI 3.0 model
/// parses its start values and its type-dependent bounds through it.
pub(crate) trait Literal: Sized {
    fn to_literal(&self) -> String;
    fn from_literal(text: &str) -> Result<Self, String>;
}

impl Literal for f64 {
    fn to_literal(&self) -> String {
        format_double(*self)
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        parse_double(text)
    }
}

impl Literal for f32 {
    fn to_literal(&self) -> String {
        format_float(*self)
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        parse_float(text)
    }
}

impl Literal for bool {
    fn to_literal(&self) -> String {
        self.to_string()
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        match text.trim() {
            "true" | "1" => Ok(true),
            "false" | "0" => Ok(false),
            other => Err(format!("`{other}` is not an xs:boolean")),
        }
    }
}

impl Literal for String {
    fn to_literal(&self) -> String {
        self.clone()
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        Ok(text.to_owned())
    }
}

/// `xs:hexBinary`: two hexadecimal digits a byte, either case; written in lower case.
impl Literal for Vec<u8> {
    fn to_literal(&self) -> String {
        self.iter().map(|b| format!("{b:02x}")).collect()
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let digits = text.as_bytes();
        if !digits.iter().all(u8::is_ascii_hexdigit) {
            return Err(format!(
                "`{text}` is not an xs:hexBinary: not all hexadecimal digits"
            ));
        }
        if !digits.len().is_multiple_of(2) {
            return Err(format!(
                "`{text}` is not an xs:hexBinary: an odd number of digits"
            ));
        }
        let value = |digit: u8| (digit as char).to_digit(16).unwrap_or(0) as u8;
        Ok(digits
            .chunks_exact(2)
            .map(|pair| value(pair[0]) << 4 | value(pair[1]))
            .collect())
    }
}

macro_rules! integer_literal {
    ($($ty:ty => $xsd:literal),* $(,)?) => {
        $(
            impl Literal for $ty {
                fn to_literal(&self) -> String {
                    self.to_string()
                }
                fn from_literal(text: &str) -> Result<Self, String> {
                    let text = text.trim();
                    text.parse()
                        .map_err(|e| format!("`{text}` is not an {}: {e}", $xsd))
                }
            }
        )*
    };
}

integer_literal!(
    i8 => "xs:byte",
    u8 => "xs:unsignedByte",
    i16 => "xs:short",
    u16 => "xs:unsignedShort",
    i32 => "xs:int",
    u32 => "xs:unsignedInt",
    i64 => "xs:long",
    u64 => "xs:unsignedLong",
);

/// An `xs:list` of literals, space-separated.
pub(crate) fn format_list<T: Literal>(items: &[T]) -> String {
    items
        .iter()
        .map(Literal::to_literal)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Reads an `xs:list` of literals (any XML whitespace between them).
pub(crate) fn parse_list<T: Literal>(text: &str) -> Result<Vec<T>, String> {
    text.split_whitespace().map(T::from_literal).collect()
}

pub mod double {
    use super::*;

    pub fn serialize<S: Serializer>(value: &f64, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&format_double(*value))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<f64, D::Error> {
        let text = String::deserialize(deserializer)?;
        parse_double(&text).map_err(D::Error::custom)
    }
}

pub mod opt_double {
    use super::*;

    pub fn serialize<S: Serializer>(value: &Option<f64>, serializer: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(v) => serializer.serialize_str(&format_double(*v)),
            None => serializer.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<Option<f64>, D::Error> {
        let text = String::deserialize(deserializer)?;
        parse_double(&text).map(Some).map_err(D::Error::custom)
    }
}

/// An optional `xs:list` attribute: `None` when absent, `Some(vec![])` for `attr=""`.
pub mod opt_list {
    use super::*;

    pub fn serialize<S: Serializer, T: Display>(
        value: &Option<Vec<T>>,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        match value {
            Some(items) => {
                let joined = items
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(" ");
                serializer.serialize_str(&joined)
            }
            None => serializer.serialize_none(),
        }
    }

    pub fn deserialize<'de, D, T>(deserializer: D) -> Result<Option<Vec<T>>, D::Error>
    where
        D: Deserializer<'de>,
        T: FromStr,
        T::Err: Display,
    {
        let text = String::deserialize(deserializer)?;
        text.split_whitespace()
            .map(|item| {
                item.parse::<T>()
                    .map_err(|e| D::Error::custom(format!("bad list item `{item}`: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_round_trip_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1e-3,
            0.1 + 0.2,
            57.29577951308232,
            std::f64::consts::PI,
            1e300,
            -2.5e-300,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            123456789.125,
        ];
        for v in values {
            let text = format_double(v);
            let back = parse_double(&text).unwrap();
            assert_eq!(v.to_bits(), back.to_bits(), "{v} -> {text} -> {back}");
            assert!(!text.contains("inf"), "{text}");
        }
    }

    #[test]
    fn infinities_use_the_xsd_spelling() {
        assert_eq!(format_double(f64::INFINITY), "INF");
        assert_eq!(format_double(f64::NEG_INFINITY), "-INF");
        assert_eq!(format_double(f64::NAN), "NaN");
        assert_eq!(parse_double("INF").unwrap(), f64::INFINITY);
        assert_eq!(parse_double("-INF").unwrap(), f64::NEG_INFINITY);
        assert!(parse_double("NaN").unwrap().is_nan());
        assert!(parse_double("1.0.0").is_err());
    }

    #[test]
    fn floats_round_trip_bit_for_bit_in_single_precision() {
        let values = [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            1e-45,
            16777217.0,
            -3.4e38,
        ];
        for v in values {
            let text = format_float(v);
            let back = parse_float(&text).unwrap();
            assert_eq!(v.to_bits(), back.to_bits(), "{v} -> {text} -> {back}");
        }
        assert_eq!(
            format_float(0.1),
            "0.1",
            "shortest for f32, not the f64 widening"
        );
        assert_eq!(format_float(f32::NEG_INFINITY), "-INF");
        assert_eq!(format_float(f32::NAN), "NaN");
        assert_eq!(parse_float("+INF").unwrap(), f32::INFINITY);
        let err = parse_float("one").unwrap_err();
        assert!(err.contains("xs:float"), "{err}");
    }

    #[test]
    fn literals_read_what_the_schema_types_allow() {
        assert_eq!(
            parse_list::<bool>(" true 0\n1\tfalse ").unwrap(),
            [true, false, true, false]
        );
        assert!(bool::from_literal("yes").is_err());
        assert_eq!(u8::from_literal(" +7 ").unwrap(), 7);
        assert!(
            u8::from_literal("256")
                .unwrap_err()
                .contains("xs:unsignedByte")
        );
        assert!(i8::from_literal("-129").is_err());
        assert_eq!(u64::from_literal("18446744073709551615").unwrap(), u64::MAX);
        assert_eq!(Vec::<u8>::from_literal("666F6f").unwrap(), b"foo");
        assert_eq!(b"\x00\xff".to_vec().to_literal(), "00ff");
        for bad in ["6", "6g", "\u{e9}\u{e9}", "+1"] {
            assert!(Vec::<u8>::from_literal(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_list::<f64>("").unwrap(), Vec::<f64>::new());
        assert_eq!(format_list(&[1.5, f64::INFINITY]), "1.5 INF");
        assert!(parse_list::<f32>("1 x").is_err());
    }

    #[test]
    fn exponent_form_only_for_extreme_magnitudes() {
        assert_eq!(format_double(1e300), "1e300");
        assert_eq!(format_double(1e-7), "1e-7");
        assert_eq!(format_double(0.001), "0.001");
        assert_eq!(format_double(20.0), "20");
    }
}
