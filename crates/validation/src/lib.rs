//! Built-in verification cases: each compares a computed metric with a published or analytic
//! reference and a tolerance justified by the literature.

pub mod closure;
pub mod coupled;
pub mod cyclic_simple_shear;
pub mod dem;
pub mod error;
pub mod fluid;
pub mod oedometer;
pub mod poromechanics;
pub mod report;
pub mod soil;

pub use error::ValidationError;
pub use report::{Case, CaseResult, TABLE_HEADER};

/// Every built-in case, fluid first, then grains, then the coupling, then the soil element
/// tests.
pub fn all_cases() -> Vec<Case> {
    let mut cases = fluid::cases();
    cases.extend(dem::cases());
    cases.extend(coupled::cases());
    cases.extend(oedometer::cases());
    cases.extend(cyclic_simple_shear::cases());
    cases.extend(poromechanics::cases());
    cases
}

/// Runs the case called `name`, prints its rows and panics if it is unknown, produced no record
/// or any record failed. The test suite calls this for every case, so the tests and
/// `quicksand validate` share one code path.
pub fn assert_case_passes(name: &str) {
    let case = all_cases()
        .into_iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no verification case {name}"));
    let results = (case.run)();
    assert!(!results.is_empty(), "{name} produced no records");
    println!("{TABLE_HEADER}");
    for r in &results {
        println!("{r}");
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.quantity.as_str())
        .collect();
    assert!(failed.is_empty(), "{name}: failed records {failed:?}");
}
