//! The cyclic simple shear cases (`quicksand_validation::cyclic_simple_shear`), asserted record
//! by record. The quick case shears 400 grains; the long one (`--ignored`) 2,000.

use quicksand_validation::assert_case_passes;

#[test]
fn css_constant_volume() {
    assert_case_passes("css_constant_volume");
}

#[test]
#[ignore = "long: 2,000 grains sheared to liquefaction at CSR 0.07"]
fn css_seed_curve() {
    assert_case_passes("css_seed_curve");
}

#[test]
#[ignore = "long: six 1,000-grain tests at three CSRs and two seeds"]
fn css_csr_curve() {
    assert_case_passes("css_csr_curve");
}

#[test]
#[ignore = "long: six 1,000-grain tests at three porosities and two seeds"]
fn css_density_series() {
    assert_case_passes("css_density_series");
}
