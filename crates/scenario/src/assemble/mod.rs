//! Models built from a scenario: the fluid model ([`fluid`]), the coupled fluid-grain model
//! ([`coupled`]), the soil crate's deposit, excitation and centrifuge types ([`soil`]) and its
//! element tests ([`element_test`]).

pub mod coupled;
pub mod element_test;
pub mod fluid;
pub mod soil;

pub use coupled::BuiltCoupled;
pub use fluid::Built;
