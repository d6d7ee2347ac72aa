//! Models built from a scenario: the fluid model ([`fluid`]), the coupled fluid-grain model
//! ([`coupled`]) and the soil crate's deposit, excitation and centrifuge types ([`soil`]).

pub mod coupled;
pub mod fluid;
pub mod soil;

pub use coupled::BuiltCoupled;
pub use fluid::Built;
