//! The sections of a scenario file as plain data: the fluid side ([`fluid`]), grains and
//! coupling ([`grains`]) and the soil job ([`soil`]).

pub mod fluid;
pub mod grains;
pub mod soil;
