//! Declared types shared by every unit, so that a tool sees one `Angle` type across the system.

use fmi_runtime::RealType;

/// The Real types of the arm and its controllers (TypeDefinitions of every unit).
pub fn real_types() -> Vec<RealType> {
    vec![
        RealType {
            name: "Angle",
            quantity: "Angle",
            unit: "rad",
            display_unit: Some("deg"),
        },
        RealType {
            name: "AngularVelocity",
            quantity: "AngularVelocity",
            unit: "rad/s",
            display_unit: None,
        },
        RealType {
            name: "AngularAcceleration",
            quantity: "AngularAcceleration",
            unit: "rad/s2",
            display_unit: None,
        },
        RealType {
            name: "Torque",
            quantity: "Torque",
            unit: "N.m",
            display_unit: None,
        },
        RealType {
            name: "Mass",
            quantity: "Mass",
            unit: "kg",
            display_unit: None,
        },
        RealType {
            name: "Length",
            quantity: "Length",
            unit: "m",
            display_unit: None,
        },
        RealType {
            name: "MomentOfInertia",
            quantity: "MomentOfInertia",
            unit: "kg.m2",
            display_unit: None,
        },
        RealType {
            name: "Time",
            quantity: "Time",
            unit: "s",
            display_unit: None,
        },
    ]
}
