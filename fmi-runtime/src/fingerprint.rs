//! A fingerprint of the layout of a unit's serialized state: the shape (field names, nesting,
//! kinds of value) of the state as serde writes it, hashed. A serialized FMU state carries it, so
//! a state written by a build whose state type differs is refused although its description (and
//! so its GUID) is the same, with no version number to remember to raise.

use serde::Serialize;
use serde_json::Value;

/// The layout fingerprint of `sample` (a state as serde sees it; one taken from the unit's
/// start values stands for every state of the build). 0 when serde cannot describe it.
pub(crate) fn layout<T: Serialize>(sample: &T) -> u32 {
    serde_json::to_value(sample).map_or(0, |v| crc32fast::hash(shape(&v).as_bytes()))
}

/// The shape of a value: its structure with every number, string and Boolean replaced by its
/// kind. Runs of elements of one shape in an array are written once.
fn shape(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(_) => "bool".into(),
        Value::Number(n) if n.is_f64() => "f".into(),
        Value::Number(n) if n.is_i64() && n.as_i64().is_some_and(|x| x < 0) => "i".into(),
        Value::Number(_) => "u".into(),
        Value::String(_) => "str".into(),
        Value::Array(items) => {
            let mut parts: Vec<String> = Vec::new();
            for item in items {
                let s = shape(item);
                if parts.last() != Some(&s) {
                    parts.push(s);
                }
            }
            format!("[{}]", parts.join(","))
        }
        Value::Object(fields) => {
            let parts: Vec<String> = fields
                .iter()
                .map(|(name, value)| format!("{name}:{}", shape(value)))
                .collect();
            format!("{{{}}}", parts.join(","))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct A {
        x: [f64; 3],
        n: u32,
    }

    #[derive(Serialize)]
    struct B {
        x: [f64; 3],
        n: u32,
        extra: bool,
    }

    #[derive(Serialize)]
    struct C {
        y: [f64; 3],
        n: u32,
    }

    #[test]
    fn a_field_added_or_renamed_changes_the_fingerprint_values_do_not() {
        let a = layout(&A { x: [1.0; 3], n: 2 });
        assert_eq!(a, layout(&A { x: [-3.5; 3], n: 7 }));
        assert_ne!(
            a,
            layout(&B {
                x: [1.0; 3],
                n: 2,
                extra: true
            })
        );
        assert_ne!(a, layout(&C { y: [1.0; 3], n: 2 }));
        assert_ne!(a, 0);
    }
}
