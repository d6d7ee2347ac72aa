//! The element-test document: `[element_test]`, with `[grains]` and `[deposit]`.

use super::{field, grains, soil, Field, Kind, Presence, Range, Variant};

/// The sections of an element-test scenario, in the order of the reference.
pub fn element_test_schema() -> Vec<Field> {
    vec![element_test(), grains::grains(), soil::deposit()]
}

/// `[element_test]`.
pub(super) fn element_test() -> Field {
    let number =
        |name, range, unit, presence, doc| field(name, Kind::Number(range), unit, presence, doc);
    field(
        "element_test",
        Kind::Tagged {
            tag: "kind",
            variants: vec![Variant {
                name: "cyclic_simple_shear",
                doc: "stress-controlled cyclic simple shear of a laterally periodic cell between \
                      rough glued platens (docs/soil.md, \"Cyclic simple shear\")",
                fields: vec![
                    field(
                        "drainage",
                        Kind::Choice(&["constant_volume", "undrained"]),
                        "",
                        Presence::Default("\"constant_volume\""),
                        "\"constant_volume\": the height is held and the vertical stress change \
                         read as the excess pore pressure (Dyvik et al. 1987), DEM only; \
                         \"undrained\": the cell saturated with the resolved pore fluid in a \
                         closed lattice box whose lid follows the platen, the total vertical \
                         stress held by a servo and r_u = (1 - a_c) u / sigma'_v0 read from the \
                         lattice (docs/soil.md, \"The undrained test with the resolved fluid\")",
                    ),
                    field(
                        "cell_length_m",
                        Kind::NumberList(Range::Positive),
                        "m",
                        Presence::Required,
                        "lateral size [L_x, L_y] of the periodic cell; at least about 5 grain \
                         diameters",
                    ),
                    number(
                        "csr",
                        Range::Positive,
                        "-",
                        Presence::Required,
                        "cyclic stress ratio tau_cyc / sigma'_v0, below 1",
                    ),
                    number(
                        "sigma_v0_pa",
                        Range::Positive,
                        "Pa",
                        Presence::Required,
                        "vertical effective consolidation stress, reached by a servo on the \
                         top platen with gravity off",
                    ),
                    number(
                        "period_s",
                        Range::Positive,
                        "s",
                        Presence::Required,
                        "loading period; at least 50 servo time constants (the run says the \
                         shortest allowed once the specimen's stiffness is measured)",
                    ),
                    number(
                        "max_cycles",
                        Range::Positive,
                        "-",
                        Presence::Required,
                        "most loading cycles",
                    ),
                    number(
                        "pore_pressure_ratio_limit",
                        Range::Positive,
                        "-",
                        Presence::Default("0.95"),
                        "r_u of initial liquefaction, at most 1",
                    ),
                    number(
                        "double_amplitude_strain_limit",
                        Range::Positive,
                        "-",
                        Presence::Default("0.075"),
                        "double-amplitude shear strain of liquefaction, at most 0.5 (5 % is \
                         the other usual choice)",
                    ),
                    field(
                        "stop_after_both",
                        Kind::Boolean,
                        "",
                        Presence::Default("false"),
                        "shear until both criteria are reached instead of the first",
                    ),
                    field(
                        "samples_per_cycle",
                        Kind::Integer { min: 8 },
                        "-",
                        Presence::Default("100"),
                        "records per cycle, even",
                    ),
                    number(
                        "consolidation_strain_rate_per_s",
                        Range::Positive,
                        "1/s",
                        Presence::Default("2"),
                        "vertical strain rate of the consolidation servo at a stress error \
                         equal to the target",
                    ),
                    number(
                        "stress_tolerance",
                        Range::Positive,
                        "-",
                        Presence::Default("0.005"),
                        "relative tolerance of the consolidation stress, at most 0.2",
                    ),
                    number(
                        "platen_layer_d50",
                        Range::Positive,
                        "-",
                        Presence::Default("1"),
                        "thickness of each glued boundary layer in median diameters, in \
                         [0.5, 3]",
                    ),
                    number(
                        "servo_wave_times",
                        Range::Positive,
                        "-",
                        Presence::Default("2"),
                        "time constant of the shear-stress servo in shear-wave transit times \
                         of the specimen, in [1, 100]",
                    ),
                    number(
                        "local_damping",
                        Range::NonNegative,
                        "-",
                        Presence::Default("0.1"),
                        "Cundall local damping while shearing, below 1",
                    ),
                    number(
                        "fluid_sound_speed_m_s",
                        Range::Positive,
                        "m/s",
                        Presence::Default("80"),
                        "undrained: lattice sound speed c_s; K_f = rho_f c_s^2 sets Skempton's \
                         B = 1 / (1 + n M / K_f) (check estimates it; at least 0.95 wanted) and \
                         the lattice time step dx / (sqrt(3) c_s)",
                    ),
                    number(
                        "fluid_kinematic_viscosity_m2_s",
                        Range::Positive,
                        "m^2/s",
                        Presence::Default("1.44e-3"),
                        "undrained: the pore fluid's kinematic viscosity (the default column's \
                         scaled fluid)",
                    ),
                    number(
                        "fluid_density_kg_m3",
                        Range::Positive,
                        "kg/m^3",
                        Presence::Default("1000"),
                        "undrained: the pore fluid's density",
                    ),
                    number(
                        "fluid_cells_per_d50",
                        Range::Positive,
                        "-",
                        Presence::Default("5"),
                        "undrained: lattice cells per median grain diameter, in [3, 20]; the \
                         smallest grain needs a radius of at least two cells",
                    ),
                ],
            }],
        },
        "",
        Presence::Required,
        "a laboratory element test of the prepared sand, DEM only: the scenario then has \
         [element_test], [grains] and [deposit] and no fluid sections",
    )
}
