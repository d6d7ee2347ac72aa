//! The fluid-side sections: `[run]`, `[domain]`, `[fluid]` and `[[obstacle]]`.

use super::{face, field, Field, Kind, Presence, Range, Variant, GROUP_RESOLUTION, GROUP_TIME};

/// `[run]`: how long the run is and how often it writes.
pub(super) fn run() -> Field {
    field(
        "run",
        Kind::Table(vec![
            field(
                "steps",
                Kind::Integer { min: 1 },
                "-",
                Presence::Required,
                "fluid time steps to run",
            ),
            field(
                "csv_every_steps",
                Kind::Integer { min: 1 },
                "-",
                Presence::Default("100"),
                "steps between records of fluid_summary.csv; 100 is cheap and fine enough \
                 to see transients",
            ),
            field(
                "vtk_every_steps",
                Kind::Integer { min: 0 },
                "-",
                Presence::Default("0"),
                "steps between VTK field files; 0 writes only the final state (field \
                 files are large)",
            ),
            field(
                "guard_every_steps",
                Kind::Integer { min: 1 },
                "-",
                Presence::Default("100"),
                "steps between stability checks; a scan costs about one step, so 100 adds \
                 ~1 % and stops a blow-up within 100 steps",
            ),
            field(
                "checkpoint_every_steps",
                Kind::Integer { min: 0 },
                "-",
                Presence::Default("0"),
                "steps between checkpoints (checkpoint.qsc, the previous kept as \
                 checkpoint.prev.qsc) for `quicksand run --resume`; 0 writes none, except \
                 when the run is interrupted (SIGINT, SIGTERM)",
            ),
            field(
                "checkpoint_every_minutes",
                Kind::Number(Range::NonNegative),
                "min",
                Presence::Default("0"),
                "wall-clock minutes between checkpoints, besides checkpoint_every_steps; 0 \
                 writes none (a day-long run with 30 loses at most half an hour)",
            ),
            field(
                "stop_after",
                Kind::Choice(&["end", "deposition"]),
                "",
                Presence::Default("\"end\""),
                "\"deposition\" ends the run once the [deposit] is prepared (deposit.csv, \
                 deposit.json, deposit.vtu; steps and the fluid are not used), for a deposit \
                 that several shaking runs share through grains.file",
            ),
        ]),
        "",
        Presence::Required,
        "run control: how long and how often to write",
    )
}

/// `[domain]`: the box in lattice cells and its six faces.
pub(super) fn domain() -> Field {
    field(
        "domain",
        Kind::Table(vec![
            field(
                "cells",
                Kind::Integer3 { min: 1 },
                "cells",
                Presence::Required,
                "lattice cells along x, y, z; the box is cells * dx_m",
            ),
            face("x_min"),
            face("x_max"),
            face("y_min"),
            face("y_max"),
            face("z_min"),
            face("z_max"),
        ]),
        "",
        Presence::Required,
        "the box in lattice cells and its six faces (z_min is the base)",
    )
}

/// `[fluid]`: the pore fluid, its resolution and collision operator.
pub(super) fn fluid() -> Field {
    field(
        "fluid",
        Kind::Table(vec![
            field(
                "density_kg_m3",
                Kind::Number(Range::Positive),
                "kg/m^3",
                Presence::Required,
                "fluid density; water 1000",
            ),
            field(
                "kinematic_viscosity_m2_s",
                Kind::Number(Range::Positive),
                "m^2/s",
                Presence::Required,
                "kinematic viscosity; water at 20 C 1.0e-6",
            ),
            field(
                "dx_m",
                Kind::Number(Range::Positive),
                "m",
                Presence::OneOf(GROUP_RESOLUTION),
                "lattice spacing",
            ),
            field(
                "cells_per_length",
                Kind::Table(vec![
                    field(
                        "length_m",
                        Kind::Number(Range::Positive),
                        "m",
                        Presence::Required,
                        "reference length, e.g. a grain diameter",
                    ),
                    field(
                        "cells",
                        Kind::Number(Range::Positive),
                        "cells",
                        Presence::Required,
                        "cells across it (may be fractional)",
                    ),
                ]),
                "",
                Presence::OneOf(GROUP_RESOLUTION),
                "lattice spacing as cells across a length: dx = length_m / cells",
            ),
            field(
                "tau",
                Kind::Number(Range::Above(0.5)),
                "-",
                Presence::OneOf(GROUP_TIME),
                "viscous relaxation time; nu = (tau - 1/2) dx^2 / (3 dt); 0.5 < tau <= 2 \
                 is the useful range",
            ),
            field(
                "dt_s",
                Kind::Number(Range::Positive),
                "s",
                Presence::OneOf(GROUP_TIME),
                "fluid time step",
            ),
            field(
                "sound_speed_m_s",
                Kind::Number(Range::Positive),
                "m/s",
                Presence::OneOf(GROUP_TIME),
                "lattice sound speed c_s = dx / (sqrt(3) dt)",
            ),
            field(
                "max_velocity_m_s",
                Kind::Number(Range::NonNegative),
                "m/s",
                Presence::Required,
                "largest velocity expected in the fluid; sets the reported Mach number \
                 (refused above 0.3, warned above 0.1)",
            ),
            field(
                "collision",
                Kind::Tagged {
                    tag: "kind",
                    variants: vec![
                        Variant {
                            name: "trt",
                            doc: "two relaxation times (Ginzburg et al. 2008)",
                            fields: vec![field(
                                "magic",
                                Kind::Number(Range::Positive),
                                "-",
                                Presence::Default("0.1875"),
                                "Lambda = (tau+ - 1/2)(tau- - 1/2); 3/16 puts half-way \
                                 bounce-back walls exactly mid-link for every viscosity",
                            )],
                        },
                        Variant {
                            name: "bgk",
                            doc: "single relaxation time, the seed paper's Eq. 1",
                            fields: vec![],
                        },
                    ],
                },
                "",
                Presence::Default("{ kind = \"trt\", magic = 0.1875 }"),
                "collision operator; TRT by default because BGK's wall position, and so \
                 permeability and drag, move with tau",
            ),
            field(
                "body_force_n_m3",
                Kind::Vector3(Range::Finite),
                "N/m^3",
                Presence::Default("[0, 0, 0]"),
                "uniform body-force density on the fluid, e.g. a driving pressure \
                 gradient; zero by default (nothing drives the flow unless asked)",
            ),
        ]),
        "",
        Presence::Required,
        "the pore fluid in SI units",
    )
}

/// `[[obstacle]]`: fixed solid regions.
pub(super) fn obstacle() -> Field {
    field(
        "obstacle",
        Kind::TableArray(Box::new(Kind::Tagged {
            tag: "shape",
            variants: vec![
                Variant {
                    name: "sphere",
                    doc: "a fixed sphere (a resting grain)",
                    fields: vec![
                        field(
                            "center_m",
                            Kind::Vector3(Range::Finite),
                            "m",
                            Presence::Required,
                            "centre, measured from the corner of cell (0, 0, 0)",
                        ),
                        field(
                            "radius_m",
                            Kind::Number(Range::Positive),
                            "m",
                            Presence::Required,
                            "radius",
                        ),
                    ],
                },
                Variant {
                    name: "box",
                    doc: "a fixed axis-aligned box",
                    fields: vec![
                        field(
                            "min_m",
                            Kind::Vector3(Range::Finite),
                            "m",
                            Presence::Required,
                            "lower corner",
                        ),
                        field(
                            "max_m",
                            Kind::Vector3(Range::Finite),
                            "m",
                            Presence::Required,
                            "upper corner (each coordinate >= min_m's)",
                        ),
                    ],
                },
            ],
        })),
        "",
        Presence::Default("none"),
        "fixed solid regions: cells whose centre lies inside are solid; none by default",
    )
}
