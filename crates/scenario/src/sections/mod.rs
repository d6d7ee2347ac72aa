//! The sections of a scenario file as plain data: the fluid side ([`fluid`]), grains and
//! coupling ([`grains`]), the soil job ([`soil`]) and the element tests ([`element_test`]).

pub mod element_test;
pub mod fluid;
pub mod grains;
pub mod soil;
