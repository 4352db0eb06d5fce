//! Declared types shared by every unit, so that a tool sees one `Angle` type across the system.

use fmi_runtime::RealType;

/// A declared type whose quantity is its name.
const fn real(name: &'static str, unit: &'static str) -> RealType {
    RealType {
        name,
        quantity: name,
        unit,
        display_unit: None,
    }
}

/// The Real types of the arm and its controllers (TypeDefinitions of every unit).
pub fn real_types() -> Vec<RealType> {
    vec![
        RealType {
            display_unit: Some("deg"),
            ..real("Angle", "rad")
        },
        real("AngularVelocity", "rad/s"),
        real("AngularAcceleration", "rad/s2"),
        real("Torque", "N.m"),
        real("Mass", "kg"),
        real("Length", "m"),
        real("MomentOfInertia", "kg.m2"),
        real("Time", "s"),
    ]
}
