//! RbfSmc's default centres and widths are the best set of the recorded tuner run shipped in the
//! unit's resources/, and the built RbfSmc.fmu carries both: the set as start values of its
//! `c[d,j]`, `b[j]` and `nodes`, and the record itself.

use model_description::{ModelDescription, VariableKind};
use robotarm::control::{CentreSet, improved_centre_set};
use std::io::Read;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn recorded_best() -> CentreSet {
    let path = root().join("units/RbfSmc/resources/pso_tuning_record.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let record: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::from_value(record["result"]["best"].clone()).unwrap()
}

#[test]
fn default_centre_set_is_the_recorded_tuner_best() {
    assert_eq!(improved_centre_set(), recorded_best());
}

#[test]
fn built_rbf_smc_fmu_ships_the_record_and_the_tuned_start_values() {
    let Some(built) = testkit::built_units() else {
        return;
    };
    let path = built.fmu("RbfSmc");
    let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut shipped = String::new();
    zip.by_name("resources/pso_tuning_record.json")
        .unwrap()
        .read_to_string(&mut shipped)
        .unwrap();
    let in_repo =
        std::fs::read_to_string(root().join("units/RbfSmc/resources/pso_tuning_record.json"))
            .unwrap();
    assert_eq!(
        shipped, in_repo,
        "the FMU ships a stale tuning record: rebuild it"
    );

    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    let md = ModelDescription::from_xml(&xml).unwrap();
    let real_start = |name: &str| match &md
        .variable(name)
        .unwrap_or_else(|| panic!("no {name}"))
        .kind
    {
        VariableKind::Real(r) => r.start.unwrap(),
        other => panic!("{name} is not Real: {other:?}"),
    };
    let best = recorded_best();
    match &md.variable("nodes").unwrap().kind {
        VariableKind::Integer(i) => assert_eq!(i.start, Some(best.nodes as i32)),
        other => panic!("nodes is not an Integer: {other:?}"),
    }
    for j in 0..best.nodes {
        for d in 0..5 {
            assert_eq!(
                real_start(&format!("c[{},{}]", d + 1, j + 1)),
                best.centres[d][j]
            );
        }
        assert_eq!(real_start(&format!("b[{}]", j + 1)), best.widths[j]);
    }
}
