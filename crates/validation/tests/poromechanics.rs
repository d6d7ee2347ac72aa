//! The poromechanics cases (`quicksand_validation::poromechanics`), asserted record by record.

use quicksand_validation::assert_case_passes;

#[test]
fn skempton_b() {
    assert_case_passes("skempton_b");
}
