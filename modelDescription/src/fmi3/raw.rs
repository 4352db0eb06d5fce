//! The one raw shape every variable and every type definition is read into and written from.
//!
//! FMI 3.0 has fifteen variable elements (`<Float64>`, `<Int8>`, ..., `<Clock>`) and fifteen
//! type-definition elements (`<Float64Type>`, ...), mixed in any order. quick-xml reads such a
//! list as a `$value` sequence of an enum whose variants are the element names; each variant
//! here holds the same [`RawElement`], the union of the attributes and children of them all,
//! with the type-dependent attributes (`min`, `max`, `nominal`, `start`) as text. The typed
//! public model is made from it by [`Element::from_raw`], which parses that text as the
//! element's type and names the element and attribute when it does not parse. An element no
//! variant names is read as `Other` and dropped.

use serde::de::{DeserializeOwned, Error as _, IntoDeserializer};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{Alias, Causality, Initial, IntervalVariability, Item, Variability};
use super::{DependencyKind, Unknown, VariableType};
use crate::xsd_types::{Literal, format_list, parse_list};

/// The attributes and children of any variable or type-definition element. Attributes are
/// written in this order, then `<Dimension>`, `<Start>`, `<Alias>` and `<Item>` children.
/// Numbers and booleans are kept as text and enumerated values as [`Keyword`]s, so that what
/// does not parse is reported naming the element (quick-xml's own errors name none).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct RawElement {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(
        rename = "@valueReference",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub value_reference: Option<String>,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(
        rename = "@causality",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub causality: Option<Keyword<Causality>>,
    #[serde(
        rename = "@variability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variability: Option<Keyword<Variability>>,
    #[serde(
        rename = "@canHandleMultipleSetPerTimeInstant",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_handle_multiple_set_per_time_instant: Option<String>,
    #[serde(rename = "@clocks", default, skip_serializing_if = "Option::is_none")]
    pub clocks: Option<String>,
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Keyword<Initial>>,
    #[serde(
        rename = "@intermediateUpdate",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub intermediate_update: Option<String>,
    #[serde(rename = "@previous", default, skip_serializing_if = "Option::is_none")]
    pub previous: Option<String>,
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    #[serde(
        rename = "@relativeQuantity",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub relative_quantity: Option<String>,
    #[serde(
        rename = "@unbounded",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unbounded: Option<String>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<String>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<String>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<String>,
    #[serde(rename = "@reinit", default, skip_serializing_if = "Option::is_none")]
    pub reinit: Option<String>,
    #[serde(rename = "@mimeType", default, skip_serializing_if = "Option::is_none")]
    pub mime_type: Option<String>,
    #[serde(rename = "@maxSize", default, skip_serializing_if = "Option::is_none")]
    pub max_size: Option<String>,
    #[serde(
        rename = "@canBeDeactivated",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub can_be_deactivated: Option<String>,
    #[serde(rename = "@priority", default, skip_serializing_if = "Option::is_none")]
    pub priority: Option<String>,
    #[serde(
        rename = "@intervalVariability",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_variability: Option<Keyword<IntervalVariability>>,
    #[serde(
        rename = "@intervalDecimal",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_decimal: Option<String>,
    #[serde(
        rename = "@shiftDecimal",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub shift_decimal: Option<String>,
    #[serde(
        rename = "@supportsFraction",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub supports_fraction: Option<String>,
    #[serde(
        rename = "@resolution",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub resolution: Option<String>,
    #[serde(
        rename = "@intervalCounter",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub interval_counter: Option<String>,
    #[serde(
        rename = "@shiftCounter",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub shift_counter: Option<String>,
    #[serde(rename = "Dimension", default, skip_serializing_if = "Vec::is_empty")]
    pub dimensions: Vec<RawDimension>,
    #[serde(rename = "Start", default, skip_serializing_if = "Vec::is_empty")]
    pub starts: Vec<RawStart>,
    #[serde(rename = "Alias", default, skip_serializing_if = "Vec::is_empty")]
    pub aliases: Vec<Alias>,
    #[serde(rename = "Item", default, skip_serializing_if = "Vec::is_empty")]
    pub items: Vec<Item>,
    // <Annotations> and anything else are skipped by the deserializer and never written.
}

/// `<Dimension>` as read: both attributes optional, numbers as text.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct RawDimension {
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    #[serde(
        rename = "@valueReference",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub value_reference: Option<String>,
}

/// An enumerated attribute (`causality`, ...) read as text first: a value outside the
/// enumeration is kept with serde's message, which [`keyword`] reports naming the element.
#[derive(Clone, Debug)]
pub(super) enum Keyword<T> {
    Known(T),
    Unknown(String),
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Keyword<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        let parsed: Result<T, serde::de::value::Error> =
            T::deserialize(text.trim().into_deserializer());
        Ok(match parsed {
            Ok(value) => Keyword::Known(value),
            Err(e) => Keyword::Unknown(e.to_string()),
        })
    }
}

impl<T: Serialize> Serialize for Keyword<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            Keyword::Known(value) => value.serialize(serializer),
            Keyword::Unknown(text) => serializer.serialize_str(text),
        }
    }
}

/// The value of an enumerated attribute, or an error naming `attribute`.
pub(super) fn keyword<T>(attribute: &str, value: Option<Keyword<T>>) -> Result<Option<T>, String> {
    match value {
        None => Ok(None),
        Some(Keyword::Known(v)) => Ok(Some(v)),
        Some(Keyword::Unknown(message)) => Err(format!("{attribute}: {message}")),
    }
}

/// `<Start value="..."/>` of a String or Binary variable (an absent value is the empty text).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct RawStart {
    #[serde(rename = "@value", default)]
    pub value: String,
}

/// An unknown of `<ModelStructure>` as read, numbers as text.
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct RawUnknown {
    #[serde(rename = "@valueReference", default)]
    value_reference: Option<String>,
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    dependencies: Option<String>,
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    dependencies_kind: Option<String>,
}

impl TryFrom<RawUnknown> for Unknown {
    type Error = String;

    fn try_from(raw: RawUnknown) -> Result<Self, String> {
        let at = |e: String| format!("a ModelStructure unknown: {e}");
        let value_reference = scalar("valueReference", raw.value_reference)
            .map_err(at)?
            .ok_or_else(|| at("it has no valueReference".into()))?;
        let at = |e: String| format!("ModelStructure unknown {value_reference}: {e}");
        Ok(Unknown {
            value_reference,
            dependencies: list("dependencies", raw.dependencies).map_err(at)?,
            dependencies_kind: list("dependenciesKind", raw.dependencies_kind).map_err(at)?,
        })
    }
}

impl From<Unknown> for RawUnknown {
    fn from(u: Unknown) -> Self {
        RawUnknown {
            value_reference: text(&Some(u.value_reference)),
            dependencies: list_text(&u.dependencies),
            dependencies_kind: list_text(&u.dependencies_kind),
        }
    }
}

impl Literal for DependencyKind {
    fn to_literal(&self) -> String {
        self.as_str().to_owned()
    }
    fn from_literal(text: &str) -> Result<Self, String> {
        text.trim().parse()
    }
}

/// An attribute whose type is the element's: `attribute: text` parsed as `T`.
pub(super) fn scalar<T: Literal>(
    attribute: &str,
    text: Option<String>,
) -> Result<Option<T>, String> {
    text.map(|t| T::from_literal(&t).map_err(|e| format!("{attribute}: {e}")))
        .transpose()
}

/// A list attribute (`start`) whose items are of the element's type.
pub(super) fn list<T: Literal>(
    attribute: &str,
    text: Option<String>,
) -> Result<Option<Vec<T>>, String> {
    text.map(|t| parse_list(&t).map_err(|e| format!("{attribute}: {e}")))
        .transpose()
}

/// The `<Start>` children of a String or Binary variable.
pub(super) fn start_children<T: Literal>(starts: Vec<RawStart>) -> Result<Vec<T>, String> {
    starts
        .iter()
        .map(|s| T::from_literal(&s.value).map_err(|e| format!("<Start value>: {e}")))
        .collect()
}

/// What [`scalar`] reads, as text.
pub(super) fn text<T: Literal>(value: &Option<T>) -> Option<String> {
    value.as_ref().map(Literal::to_literal)
}

/// What [`list`] reads, as text.
pub(super) fn list_text<T: Literal>(values: &Option<Vec<T>>) -> Option<String> {
    values.as_deref().map(format_list)
}

/// What [`start_children`] reads, as children.
pub(super) fn start_elements<T: Literal>(values: &[T]) -> Vec<RawStart> {
    values
        .iter()
        .map(|v| RawStart {
            value: v.to_literal(),
        })
        .collect()
}

/// A typed part of the model made from, and written into, a [`RawElement`]: `read` takes the
/// fields it owns out of `raw`.
pub(super) trait Attributes: Sized {
    fn read(raw: &mut RawElement) -> Result<Self, String>;
    fn write(&self, raw: &mut RawElement);
}

/// An element of a mixed list (a variable, a type definition): its element type and raw form.
pub(super) trait Element: Sized {
    type Entry: Entry;
    fn to_raw(&self) -> (VariableType, RawElement);
    fn from_raw(element_type: VariableType, raw: RawElement) -> Result<Self, String>;
}

/// One entry of a mixed list as quick-xml reads it: a named element, or one this model does
/// not know.
pub(super) trait Entry: Serialize + for<'de> Deserialize<'de> {
    fn split(self) -> Option<(VariableType, RawElement)>;
    fn join(element_type: VariableType, raw: RawElement) -> Self;
}

macro_rules! entry_enum {
    ($(#[$doc:meta])* $name:ident { $($tag:ident = $element:tt,)* }) => {
        $(#[$doc])*
        #[derive(Serialize, Deserialize)]
        pub(super) enum $name {
            $(
                #[serde(rename = $element)]
                $tag(RawElement),
            )*
            /// An element this model does not know (or text between elements): skipped.
            #[serde(other, skip_serializing)]
            Other,
        }

        impl Entry for $name {
            fn split(self) -> Option<(VariableType, RawElement)> {
                match self {
                    $(Self::$tag(raw) => Some((VariableType::$tag, raw)),)*
                    Self::Other => None,
                }
            }

            fn join(element_type: VariableType, raw: RawElement) -> Self {
                match element_type {
                    $(VariableType::$tag => Self::$tag(raw),)*
                }
            }
        }
    };
}

entry_enum!(
    /// A child of `<ModelVariables>`.
    VariableEntry {
        Float32 = "Float32",
        Float64 = "Float64",
        Int8 = "Int8",
        UInt8 = "UInt8",
        Int16 = "Int16",
        UInt16 = "UInt16",
        Int32 = "Int32",
        UInt32 = "UInt32",
        Int64 = "Int64",
        UInt64 = "UInt64",
        Boolean = "Boolean",
        String = "String",
        Binary = "Binary",
        Enumeration = "Enumeration",
        Clock = "Clock",
    }
);

entry_enum!(
    /// A child of `<TypeDefinitions>`.
    TypeEntry {
        Float32 = "Float32Type",
        Float64 = "Float64Type",
        Int8 = "Int8Type",
        UInt8 = "UInt8Type",
        Int16 = "Int16Type",
        UInt16 = "UInt16Type",
        Int32 = "Int32Type",
        UInt32 = "UInt32Type",
        Int64 = "Int64Type",
        UInt64 = "UInt64Type",
        Boolean = "BooleanType",
        String = "StringType",
        Binary = "BinaryType",
        Enumeration = "EnumerationType",
        Clock = "ClockType",
    }
);

/// (De)serializes a `Vec` of [`Element`]s as the mixed children of a wrapper element, in order.
pub(super) mod element_list {
    use super::*;

    pub fn serialize<S: Serializer, T: Element>(
        items: &[T],
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Out<E> {
            #[serde(rename = "$value")]
            items: Vec<E>,
        }
        let items = items
            .iter()
            .map(|item| {
                let (element_type, raw) = item.to_raw();
                T::Entry::join(element_type, raw)
            })
            .collect();
        Out { items }.serialize(serializer)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Element>(
        deserializer: D,
    ) -> Result<Vec<T>, D::Error> {
        #[derive(Deserialize)]
        #[serde(bound = "E: Entry")]
        struct In<E> {
            #[serde(rename = "$value", default = "Vec::new")]
            items: Vec<E>,
        }
        In::<T::Entry>::deserialize(deserializer)?
            .items
            .into_iter()
            .filter_map(Entry::split)
            .map(|(element_type, raw)| T::from_raw(element_type, raw).map_err(D::Error::custom))
            .collect()
    }
}
