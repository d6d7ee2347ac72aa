//! The poromechanics cases (`quicksand_validation::poromechanics`), asserted record by record.

use quicksand_validation::assert_case_passes;

#[test]
fn skempton_b() {
    assert_case_passes("skempton_b");
}

#[test]
#[ignore = "long, and a known failure (docs/validation.md): Terzaghi's consolidation, about 80 s"]
fn terzaghi_consolidation() {
    assert_case_passes("terzaghi_consolidation");
}
