//! The scenario file (TOML): what `quicksand run SCENARIO.toml` reads. Every key is in SI units
//! with the unit in its name; unknown keys are refused.
//!
//! The document is the list of its sections: the fluid side in [`crate::sections::fluid`], the
//! grain, coupling and probe sections in [`crate::sections::grains`], the soil sections
//! (deposit, shaking, centrifuge) in [`crate::sections::soil`].

use serde::{Deserialize, Serialize};

use crate::sections::fluid::{DomainSpec, FluidSection, Obstacle, RunSpec};
use crate::sections::grains::{CouplingSection, GrainEntry, GrainsSection, Probe};
use crate::sections::soil::{CentrifugeSection, DepositSection, ShakingSection};
use crate::ScenarioError;

/// The embedded default scenario run by `quicksand run` without arguments: a small loose
/// deposit in a 50-g centrifuge model, saturated and shaken until it liquefies
/// (docs/soil.md, "The default run").
pub const DEFAULT_SCENARIO: &str = include_str!("default_scenario.toml");

/// A fluid-only scenario (water through a periodic array of fixed grains, also
/// `examples/sc_array_permeability.toml`), the document the parser and checker tests mutate.
pub const FLUID_EXAMPLE: &str = include_str!("fluid_example.toml");

/// A whole scenario.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run control.
    pub run: RunSpec,
    /// Lattice extent and face boundaries.
    pub domain: DomainSpec,
    /// Pore-fluid properties.
    pub fluid: FluidSection,
    /// Fixed solid obstacles (resting grains, walls inside the box).
    #[serde(default)]
    pub obstacle: Vec<Obstacle>,
    /// Grains: material, contact law and source. Present = a coupled fluid-grain run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grains: Option<GrainsSection>,
    /// Grains given one by one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grain: Vec<GrainEntry>,
    /// Coupling method and options.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingSection>,
    /// Extra measurements of a coupled run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probe: Vec<Probe>,
    /// Grains prepared before the run (a soil deposit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deposit: Option<DepositSection>,
    /// Base shaking of the saturated column. Present = a shaking run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shaking: Option<ShakingSection>,
    /// Centrifuge scaling of the shaking.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centrifuge: Option<CentrifugeSection>,
}

impl Scenario {
    /// Parses TOML text; `origin` names the file in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|source| ScenarioError::Parse {
            path: origin.to_string(),
            source: Box::new(source),
        })
    }

    /// Reads and parses a scenario file.
    pub fn read(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::File {
            action: "cannot read scenario",
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scenario_parses_and_derives() {
        let s = Scenario::parse(FLUID_EXAMPLE, "<default>").unwrap();
        let (d, w) = s.derive("<default>").unwrap();
        assert!(w.is_empty(), "{w:?}");
        assert!(d.mach < 0.1);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused_with_their_names() {
        let bad = FLUID_EXAMPLE.replace("kinematic_viscosity_m2_s", "kinematic_viscosity");
        let e = Scenario::parse(&bad, "s.toml").unwrap_err().to_string();
        assert!(
            e.contains("s.toml") && e.contains("kinematic_viscosity"),
            "{e}"
        );
        let mut s = Scenario::parse(FLUID_EXAMPLE, "s.toml").unwrap();
        s.fluid.tau = Some(0.5);
        let e = s.derive("s.toml").unwrap_err().to_string();
        assert!(e.contains("fluid.tau") && e.contains("0.5"), "{e}");
    }
}
