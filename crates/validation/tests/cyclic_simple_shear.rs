//! The cyclic simple shear cases (`quicksand_validation::cyclic_simple_shear`), asserted record
//! by record. The quick cases shear 400 grains (constant volume; undrained with the resolved
//! fluid); the long ones (`--ignored`) up to 2,000.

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

#[test]
fn css_undrained_b() {
    assert_case_passes("css_undrained_b");
}

#[test]
#[ignore = "long, a known failure (docs/validation.md): 400 grains sheared undrained with the resolved fluid"]
fn css_undrained() {
    assert_case_passes("css_undrained");
}

#[test]
#[ignore = "long, a known failure (docs/validation.md): three seeds, each sheared undrained with the resolved fluid and at constant volume"]
fn css_undrained_vs_constant_volume() {
    assert_case_passes("css_undrained_vs_constant_volume");
}
