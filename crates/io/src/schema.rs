//! The scenario schema as data: every key with its type, unit, default and allowed range.
//!
//! `quicksand check` walks a scenario against this schema to report every problem at once (serde
//! stops at the first), and `docs/scenario.md` is generated from it ([`reference_markdown`]). A
//! test serialises a fully populated [`crate::scenario::Scenario`] and requires every key it
//! produces to be listed here, and another parses a document containing every key listed here,
//! so the schema, the reader and the reference cannot drift apart.

use std::fmt::Write as _;

/// What values a numeric key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// A finite number > 0.
    Positive,
    /// A finite number >= 0.
    NonNegative,
    /// A finite number strictly above the bound.
    Above(f64),
}

impl Range {
    /// `true` if `v` is allowed.
    pub fn allows(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Finite => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Above(b) => v > b,
            }
    }

    /// The range in words, as printed in messages and the reference.
    pub fn describe(self) -> String {
        match self {
            Range::Finite => "any finite number".into(),
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Above(b) => format!("> {b}"),
        }
    }
}

/// The type of a key's value.
#[derive(Debug, Clone)]
pub enum Kind {
    /// A whole number >= `min`.
    Integer {
        /// Smallest allowed value.
        min: u64,
    },
    /// A number (TOML integer or float).
    Number(Range),
    /// Three numbers `[x, y, z]`, each in the range.
    Vector3(Range),
    /// Any number of numbers `[a, b, ..]`, each in the range.
    NumberList(Range),
    /// Three whole numbers `[nx, ny, nz]`, each >= `min`.
    Integer3 {
        /// Smallest allowed value of each.
        min: u64,
    },
    /// A table (section or inline table) of named keys.
    Table(Vec<Field>),
    /// A table whose `tag` key (a string) selects which other keys it takes.
    Tagged {
        /// The selecting key, e.g. `kind`.
        tag: &'static str,
        /// The possible values of the tag.
        variants: Vec<Variant>,
    },
    /// An array of tables (`[[obstacle]]`), each of the inner kind.
    TableArray(Box<Kind>),
    /// A string (e.g. a file path).
    Text,
    /// `true` or `false`.
    Boolean,
    /// One of a fixed list of strings.
    Choice(&'static [&'static str]),
}

impl Kind {
    /// The type in words.
    pub fn describe(&self) -> String {
        match self {
            Kind::Integer { .. } => "integer".into(),
            Kind::Number(_) => "number".into(),
            Kind::Vector3(_) => "array of 3 numbers".into(),
            Kind::NumberList(_) => "array of numbers".into(),
            Kind::Integer3 { .. } => "array of 3 integers".into(),
            Kind::Table(_) => "table".into(),
            Kind::Tagged { tag, .. } => format!("table selected by `{tag}`"),
            Kind::TableArray(_) => "array of tables".into(),
            Kind::Text => "string".into(),
            Kind::Boolean => "boolean".into(),
            Kind::Choice(_) => "string".into(),
        }
    }

    /// The allowed range in words, for leaves.
    pub fn allowed(&self) -> String {
        match self {
            Kind::Integer { min } | Kind::Integer3 { min } => format!(">= {min}"),
            Kind::Number(r) | Kind::Vector3(r) | Kind::NumberList(r) => r.describe(),
            Kind::Tagged { variants, .. } => variants
                .iter()
                .map(|v| format!("\"{}\"", v.name))
                .collect::<Vec<_>>()
                .join(", "),
            Kind::Table(_) | Kind::TableArray(_) | Kind::Text => String::new(),
            Kind::Boolean => "true, false".into(),
            Kind::Choice(c) => c
                .iter()
                .map(|v| format!("\"{v}\""))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}

/// One value of a tagged table's tag, and the keys it takes.
#[derive(Debug, Clone)]
pub struct Variant {
    /// The tag's value, e.g. `no_slip`.
    pub name: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// The other keys of the table.
    pub fields: Vec<Field>,
}

/// Whether a key must be given.
#[derive(Debug, Clone, PartialEq)]
pub enum Presence {
    /// Must be given.
    Required,
    /// May be left out; the text is the default (as shown in the reference).
    Default(&'static str),
    /// Exactly one key of the named group must be given.
    OneOf(&'static str),
}

/// One key.
#[derive(Debug, Clone)]
pub struct Field {
    /// The key's name inside its table.
    pub name: &'static str,
    /// Its type.
    pub kind: Kind,
    /// SI unit ("-" for dimensionless, "" for tables).
    pub unit: &'static str,
    /// Required, defaulted or one of a group.
    pub presence: Presence,
    /// What it means (and, for defaults, why the default is what it is).
    pub doc: &'static str,
}

fn field(
    name: &'static str,
    kind: Kind,
    unit: &'static str,
    presence: Presence,
    doc: &'static str,
) -> Field {
    Field {
        name,
        kind,
        unit,
        presence,
        doc,
    }
}

/// The group of `fluid.dx_m` and `fluid.cells_per_length`.
pub const GROUP_RESOLUTION: &str = "resolution";
/// The group of `fluid.tau`, `fluid.dt_s` and `fluid.sound_speed_m_s`.
pub const GROUP_TIME: &str = "time scale";

fn face(which: &'static str) -> Field {
    Field {
        name: which,
        kind: Kind::Tagged {
            tag: "kind",
            variants: vec![
                Variant {
                    name: "periodic",
                    doc: "wraps onto the opposite face; set both faces of an axis",
                    fields: vec![],
                },
                Variant {
                    name: "no_slip",
                    doc: "resting wall (half-way bounce-back)",
                    fields: vec![],
                },
                Variant {
                    name: "moving_wall",
                    doc: "wall moving in its own plane (bounce-back with Ladd's correction)",
                    fields: vec![field(
                        "velocity_m_s",
                        Kind::Vector3(Range::Finite),
                        "m/s",
                        Presence::Required,
                        "wall velocity; the component normal to the face must be 0",
                    )],
                },
                Variant {
                    name: "pressure",
                    doc: "open face at a fixed pressure (a drained surface)",
                    fields: vec![field(
                        "excess_pressure_pa",
                        Kind::Number(Range::Finite),
                        "Pa",
                        Presence::Required,
                        "pressure above the reference pressure; 0 keeps the reference",
                    )],
                },
            ],
        },
        unit: "",
        presence: Presence::Default("{ kind = \"periodic\" }"),
        doc: "boundary of the face; default periodic, the usual choice for the lateral faces \
              of a deposit",
    }
}

/// The whole scenario schema: the top-level sections.
pub fn scenario_schema() -> Vec<Field> {
    vec![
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
        ),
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
        ),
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
        ),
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
        ),
        field(
            "grains",
            Kind::Table(vec![
                field(
                    "file",
                    Kind::Text,
                    "",
                    Presence::Default("none"),
                    "CSV file of grains, relative to the scenario's folder: columns x,y,z,radius \
                     (m) and optional density (kg/m^3), fixed (0/1 or true/false), vx,vy,vz \
                     (m/s), wx,wy,wz (rad/s); [[grain]] entries add more",
                ),
                field(
                    "density_kg_m3",
                    Kind::Number(Range::Positive),
                    "kg/m^3",
                    Presence::Required,
                    "density of grains without their own, e.g. 2650 for quartz",
                ),
                field(
                    "youngs_modulus_pa",
                    Kind::Number(Range::Positive),
                    "Pa",
                    Presence::Required,
                    "Young's modulus of the grains (Hertz-Mindlin); 7e10 for quartz, DEM models \
                     of sand often use 1e7-1e8 for a larger time step",
                ),
                field(
                    "poisson_ratio",
                    Kind::Number(Range::Above(-1.0)),
                    "-",
                    Presence::Default("0.25"),
                    "Poisson's ratio, below 0.5; 0.25 is quartz",
                ),
                field(
                    "restitution",
                    Kind::Number(Range::Positive),
                    "-",
                    Presence::Default("0.5"),
                    "normal coefficient of restitution, at most 1; 0.5 is common for sand",
                ),
                field(
                    "friction",
                    Kind::Number(Range::NonNegative),
                    "-",
                    Presence::Default("0.5"),
                    "Coulomb friction coefficient; 0.5 is quartz on quartz",
                ),
                field(
                    "gravity_m_s2",
                    Kind::Vector3(Range::Finite),
                    "m/s^2",
                    Presence::Default("[0, 0, -9.81]"),
                    "gravity on the grains only (the fluid carries no hydrostatic pressure; \
                     grains get buoyancy)",
                ),
                field(
                    "time_step_s",
                    Kind::Number(Range::Positive),
                    "s",
                    Presence::Default("0.2 x the DEM critical step"),
                    "largest DEM time step; the step used divides two fluid steps into whole \
                     sub-steps",
                ),
            ]),
            "",
            Presence::Default("none (fluid only)"),
            "grains: present = a coupled fluid-grain run",
        ),
        field(
            "grain",
            Kind::TableArray(Box::new(Kind::Table(vec![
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
                field(
                    "density_kg_m3",
                    Kind::Number(Range::Positive),
                    "kg/m^3",
                    Presence::Default("grains.density_kg_m3"),
                    "density of this grain",
                ),
                field(
                    "fixed",
                    Kind::Boolean,
                    "",
                    Presence::Default("false"),
                    "ignores forces and moves with its given velocity and spin",
                ),
                field(
                    "velocity_m_s",
                    Kind::Vector3(Range::Finite),
                    "m/s",
                    Presence::Default("[0, 0, 0]"),
                    "initial (or, if fixed, prescribed) velocity",
                ),
                field(
                    "angular_velocity_rad_s",
                    Kind::Vector3(Range::Finite),
                    "rad/s",
                    Presence::Default("[0, 0, 0]"),
                    "initial (or, if fixed, prescribed) angular velocity",
                ),
            ]))),
            "",
            Presence::Default("none"),
            "grains given one by one (with [grains])",
        ),
        field(
            "coupling",
            Kind::Table(vec![
                field(
                    "method",
                    Kind::Choice(&["momentum_exchange", "partially_saturated_cells"]),
                    "",
                    Presence::Default("\"momentum_exchange\""),
                    "momentum_exchange: moving-boundary bounce-back (the seed paper's method); \
                     partially_saturated_cells: Noble-Torczynski, smoother forces, drag a few \
                     per cent low at 8 cells per radius",
                ),
                field(
                    "buoyancy",
                    Kind::Boolean,
                    "",
                    Presence::Default("true"),
                    "add -rho_f V g to every grain; true because gravity is kept out of the fluid",
                ),
                field(
                    "cover_impulse",
                    Kind::Boolean,
                    "",
                    Presence::Default("false"),
                    "give grains the momentum of nodes they cover and uncover (Aidun et al. \
                     1998); off as in Wen et al. 2014, whose force needs no such term and is \
                     smoother without it",
                ),
                field(
                    "lubrication",
                    Kind::Table(vec![
                        field(
                            "cutoff_cells",
                            Kind::Number(Range::Positive),
                            "dx",
                            Presence::Required,
                            "gap below which the normal lubrication correction acts; 2/3 is \
                             what sphere_wall_lubrication calibrates for TRT at 6 cells per \
                             radius, check it for other resolutions",
                        ),
                        field(
                            "min_gap_cells",
                            Kind::Number(Range::Positive),
                            "dx",
                            Presence::Default("0.05"),
                            "smallest gap used in the correction (its cap), below cutoff_cells",
                        ),
                    ]),
                    "",
                    Presence::Default("none"),
                    "normal lubrication correction for close contacts (Nguyen and Ladd 2002)",
                ),
            ]),
            "",
            Presence::Default("momentum exchange with buoyancy"),
            "how fluid and grains exchange momentum",
        ),
        field(
            "deposit",
            Kind::Table(vec![
                field(
                    "grains",
                    Kind::Integer { min: 1 },
                    "-",
                    Presence::Required,
                    "number of free grains",
                ),
                field(
                    "gradation",
                    Kind::Tagged {
                        tag: "kind",
                        variants: vec![
                            Variant {
                                name: "uniform",
                                doc: "diameters uniform by number in [min, max]",
                                fields: vec![
                                    field(
                                        "min_diameter_m",
                                        Kind::Number(Range::Positive),
                                        "m",
                                        Presence::Required,
                                        "smallest diameter",
                                    ),
                                    field(
                                        "max_diameter_m",
                                        Kind::Number(Range::Positive),
                                        "m",
                                        Presence::Required,
                                        "largest diameter, >= min_diameter_m",
                                    ),
                                ],
                            },
                            Variant {
                                name: "sieve",
                                doc: "a sieve curve, interpolated linearly in log d",
                                fields: vec![
                                    field(
                                        "points",
                                        Kind::TableArray(Box::new(Kind::Table(vec![
                                            field(
                                                "diameter_m",
                                                Kind::Number(Range::Positive),
                                                "m",
                                                Presence::Required,
                                                "sieve opening",
                                            ),
                                            field(
                                                "percent_passing",
                                                Kind::Number(Range::NonNegative),
                                                "%",
                                                Presence::Required,
                                                "percent passing, 0 at the first point, 100 at \
                                                 the last",
                                            ),
                                        ]))),
                                        "",
                                        Presence::Required,
                                        "the curve, diameters increasing",
                                    ),
                                    field(
                                        "basis",
                                        Kind::Choice(&["mass", "number"]),
                                        "",
                                        Presence::Default("\"mass\""),
                                        "percentages by mass (a sieve analysis) or by number",
                                    ),
                                ],
                            },
                        ],
                    },
                    "",
                    Presence::Required,
                    "grain-size distribution",
                ),
                field(
                    "seed",
                    Kind::Integer { min: 0 },
                    "-",
                    Presence::Default("1"),
                    "seed of the random sizes and positions",
                ),
                field(
                    "friction",
                    Kind::Number(Range::NonNegative),
                    "-",
                    Presence::Default("0.5"),
                    "Coulomb friction during deposition: 0 gives the densest packing (porosity \
                     ~0.36), 0.5 a loose, contractive one (~0.43), the kind that liquefies",
                ),
                field(
                    "settling",
                    Kind::Choice(&["submerged", "dry"]),
                    "",
                    Presence::Default("\"submerged\""),
                    "settle under the buoyant weight (sand pluviated into water) or the full weight",
                ),
                field(
                    "rough_base",
                    Kind::Boolean,
                    "",
                    Presence::Default("true"),
                    "a layer of fixed grains on the base wall; a smooth base lets the deposit slide",
                ),
                field(
                    "level_height_m",
                    Kind::Number(Range::Positive),
                    "m",
                    Presence::Default("none"),
                    "remove the free grains whose centre lies above this height",
                ),
                field(
                    "max_void_ratio",
                    Kind::Number(Range::Positive),
                    "-",
                    Presence::Default("unknown"),
                    "e_max of the sand, for the relative density (give with min_void_ratio)",
                ),
                field(
                    "min_void_ratio",
                    Kind::Number(Range::Positive),
                    "-",
                    Presence::Default("unknown"),
                    "e_min of the sand, for the relative density (give with max_void_ratio)",
                ),
            ]),
            "",
            Presence::Default("none"),
            "grains prepared at the start of the run with the material of [grains], written \
             as deposit.csv (reuse it in other runs as grains.file)",
        ),
        field(
            "shaking",
            Kind::Table(vec![
                field(
                    "excitation",
                    Kind::Tagged {
                        tag: "kind",
                        variants: vec![
                            Variant {
                                name: "sine",
                                doc: "a sine with linear ramps",
                                fields: vec![
                                    field(
                                        "amplitude_g",
                                        Kind::Number(Range::Finite),
                                        "g",
                                        Presence::Required,
                                        "acceleration amplitude in standard gravities",
                                    ),
                                    field(
                                        "frequency_hz",
                                        Kind::Number(Range::Positive),
                                        "Hz",
                                        Presence::Required,
                                        "frequency",
                                    ),
                                    field(
                                        "cycles",
                                        Kind::Number(Range::Positive),
                                        "-",
                                        Presence::Required,
                                        "number of cycles, ramps included",
                                    ),
                                    field(
                                        "ramp_up_cycles",
                                        Kind::Number(Range::NonNegative),
                                        "-",
                                        Presence::Default("1"),
                                        "cycles of linear ramp-up; avoids the velocity jump of \
                                         an abrupt start",
                                    ),
                                    field(
                                        "ramp_down_cycles",
                                        Kind::Number(Range::NonNegative),
                                        "-",
                                        Presence::Default("1"),
                                        "cycles of linear ramp-down",
                                    ),
                                ],
                            },
                            Variant {
                                name: "sines",
                                doc: "a sum of sines under a trapezoidal envelope",
                                fields: vec![
                                    field(
                                        "components",
                                        Kind::TableArray(Box::new(Kind::Table(vec![
                                            field(
                                                "amplitude_g",
                                                Kind::Number(Range::Finite),
                                                "g",
                                                Presence::Required,
                                                "amplitude",
                                            ),
                                            field(
                                                "frequency_hz",
                                                Kind::Number(Range::Positive),
                                                "Hz",
                                                Presence::Required,
                                                "frequency",
                                            ),
                                            field(
                                                "phase_rad",
                                                Kind::Number(Range::Finite),
                                                "rad",
                                                Presence::Required,
                                                "phase",
                                            ),
                                        ]))),
                                        "",
                                        Presence::Required,
                                        "the sines",
                                    ),
                                    field(
                                        "duration_s",
                                        Kind::Number(Range::Positive),
                                        "s",
                                        Presence::Required,
                                        "duration",
                                    ),
                                    field(
                                        "ramp_up_s",
                                        Kind::Number(Range::NonNegative),
                                        "s",
                                        Presence::Default("0"),
                                        "linear ramp-up",
                                    ),
                                    field(
                                        "ramp_down_s",
                                        Kind::Number(Range::NonNegative),
                                        "s",
                                        Presence::Default("0"),
                                        "linear ramp-down",
                                    ),
                                ],
                            },
                            Variant {
                                name: "ricker",
                                doc: "a Ricker wavelet, a broadband pulse (spectrum peaking at \
                                      peak_frequency_hz, about 0.3 to 2.5 times it) for the \
                                      elastic site response",
                                fields: vec![
                                    field(
                                        "amplitude_g",
                                        Kind::Number(Range::Finite),
                                        "g",
                                        Presence::Required,
                                        "peak acceleration",
                                    ),
                                    field(
                                        "peak_frequency_hz",
                                        Kind::Number(Range::Positive),
                                        "Hz",
                                        Presence::Required,
                                        "frequency of the spectrum's peak; the pulse lasts 3 / \
                                         peak_frequency_hz",
                                    ),
                                ],
                            },
                            Variant {
                                name: "record",
                                doc: "a recorded acceleration history",
                                fields: vec![
                                    field(
                                        "file",
                                        Kind::Text,
                                        "",
                                        Presence::Required,
                                        "PEER NGA .AT2 file or two-column CSV (time_s, \
                                         acceleration_m_s2 or acceleration_g), relative to the \
                                         scenario's folder",
                                    ),
                                    field(
                                        "format",
                                        Kind::Choice(&["at2", "csv"]),
                                        "",
                                        Presence::Required,
                                        "the file's format",
                                    ),
                                    field(
                                        "scale",
                                        Kind::Number(Range::Finite),
                                        "-",
                                        Presence::Default("1"),
                                        "factor on the accelerations",
                                    ),
                                    field(
                                        "baseline_correction",
                                        Kind::Boolean,
                                        "",
                                        Presence::Default("true"),
                                        "remove the mean and linear drift of the velocity \
                                         (Boore 2001), so that the base ends at rest",
                                    ),
                                ],
                            },
                        ],
                    },
                    "",
                    Presence::Required,
                    "base acceleration along x (in prototype units with [centrifuge])",
                ),
                field(
                    "rest_s",
                    Kind::Number(Range::NonNegative),
                    "s",
                    Presence::Required,
                    "rest after saturation before the shaking, for the transients to die out; \
                     run.steps beyond rest and shaking is the dissipation phase",
                ),
                field(
                    "layer_thickness_m",
                    Kind::Number(Range::Positive),
                    "m",
                    Presence::Required,
                    "thickness of the measurement layers, a few grain diameters",
                ),
                field(
                    "record_every_steps",
                    Kind::Integer { min: 1 },
                    "-",
                    Presence::Default("20"),
                    "fluid steps between layer records; 20 resolves shaking periods of a few \
                     thousand steps with 100+ records per cycle",
                ),
                field(
                    "profile_times_s",
                    Kind::NumberList(Range::NonNegative),
                    "s",
                    Presence::Default("start, end of shaking, end of run"),
                    "times after the start of the shaking of the depth profiles",
                ),
                field(
                    "pore_pressure_window_s",
                    Kind::Number(Range::Positive),
                    "s",
                    Presence::Default("the column's acoustic period"),
                    "window of the filter on the layer pore pressures and effective stresses \
                     (layers_smoothed.csv, summary, plots): the compressible lattice fluid \
                     rings at the column's first acoustic mode, which one period removes",
                ),
            ]),
            "",
            Presence::Default("none"),
            "base shaking of the saturated column, solved in the base frame; the grains, a \
             deposit, are first settled again without fluid under their buoyant weight so that \
             their contacts carry it as before they were saved (docs/soil.md, section 5)",
        ),
        field(
            "centrifuge",
            Kind::Table(vec![field(
                "g_level",
                Kind::Number(Range::Positive),
                "-",
                Presence::Required,
                "g-level N >= 1; the excitation is in prototype units and grains.gravity_m_s2 \
                 is the model's (N g)",
            )]),
            "",
            Presence::Default("none"),
            "an N-g centrifuge model",
        ),
        field(
            "probe",
            Kind::TableArray(Box::new(Kind::Tagged {
                tag: "kind",
                variants: vec![Variant {
                    name: "pressure_slab",
                    doc: "mean excess pressure of the fluid cells whose centres lie in a \
                          horizontal slab, a column of coupled_summary.csv",
                    fields: vec![
                        field(
                            "z_min_m",
                            Kind::Number(Range::Finite),
                            "m",
                            Presence::Required,
                            "lower bound of the slab",
                        ),
                        field(
                            "z_max_m",
                            Kind::Number(Range::Finite),
                            "m",
                            Presence::Required,
                            "upper bound of the slab",
                        ),
                    ],
                }],
            })),
            "",
            Presence::Default("none"),
            "extra measurements of a coupled run",
        ),
    ]
}

/// One row of the flattened reference: a key path with what it accepts.
#[derive(Debug, Clone)]
pub struct KeyRow {
    /// Dotted path, e.g. `fluid.collision.magic`; `[]` marks an array of tables.
    pub path: String,
    /// Only when the enclosing tag has this value, e.g. `kind = "moving_wall"`.
    pub when: Option<String>,
    /// Type in words.
    pub kind: String,
    /// Unit.
    pub unit: &'static str,
    /// Default, "required" or "one of ...".
    pub default: String,
    /// Allowed values.
    pub allowed: String,
    /// Meaning.
    pub doc: &'static str,
}

/// Every key path of the schema, in document order.
pub fn key_rows() -> Vec<KeyRow> {
    let mut rows = Vec::new();
    let schema = scenario_schema();
    flatten(&schema, "", None, &mut rows);
    rows
}

fn presence_text(f: &Field, siblings: &[Field]) -> String {
    match &f.presence {
        Presence::Required => "required".into(),
        Presence::Default(d) => d.to_string(),
        Presence::OneOf(g) => {
            let names: Vec<&str> = siblings
                .iter()
                .filter(|s| s.presence == Presence::OneOf(g))
                .map(|s| s.name)
                .collect();
            format!("exactly one of {}", names.join(", "))
        }
    }
}

fn flatten(fields: &[Field], prefix: &str, when: Option<String>, rows: &mut Vec<KeyRow>) {
    for f in fields {
        let path = format!("{prefix}{}", f.name);
        rows.push(KeyRow {
            path: path.clone(),
            when: when.clone(),
            kind: f.kind.describe(),
            unit: f.unit,
            default: presence_text(f, fields),
            allowed: f.kind.allowed(),
            doc: f.doc,
        });
        flatten_kind(&f.kind, &path, when.clone(), rows);
    }
}

fn flatten_kind(kind: &Kind, path: &str, when: Option<String>, rows: &mut Vec<KeyRow>) {
    match kind {
        Kind::Table(inner) => flatten(inner, &format!("{path}."), when, rows),
        Kind::Tagged { tag, variants } => {
            for v in variants {
                let w = format!("{tag} = \"{}\"", v.name);
                flatten(&v.fields, &format!("{path}."), Some(w), rows);
            }
        }
        Kind::TableArray(inner) => flatten_kind(inner, &format!("{path}[]"), when, rows),
        _ => {}
    }
}

/// The scenario reference page (`docs/scenario.md`), generated from the schema.
pub fn reference_markdown() -> String {
    let mut s = String::new();
    s.push_str(
        "# Scenario reference\n\n\
         <!-- Generated from crates/io/src/schema.rs by `quicksand check --reference`; a test \
         fails when this file differs from the schema. -->\n\n\
         A scenario is one TOML file. Every quantity is in SI units with the unit in the key's \
         name; unknown keys are refused (with the nearest valid key suggested). \
         `quicksand check FILE` validates a file and prints what it derives.\n\n\
         Rules across keys:\n\n\
         - exactly one of `fluid.dx_m` and `fluid.cells_per_length`;\n\
         - exactly one of `fluid.tau`, `fluid.dt_s` and `fluid.sound_speed_m_s`;\n\
         - the derived tau must be > 0.5 and the Mach number `max_velocity_m_s / c_s` at most \
         0.3 (warned above 0.1; with BGK, tau below 0.51 is warned);\n\
         - a periodic face needs the opposite face periodic too;\n\
         - a moving wall moves in its own plane (the normal velocity component is 0);\n\
         - a box obstacle has `max_m >= min_m` along every axis.\n\n",
    );
    let schema = scenario_schema();
    for section in &schema {
        let header = match section.kind {
            Kind::TableArray(_) => format!("[[{}]]", section.name),
            _ => format!("[{}]", section.name),
        };
        let _ = writeln!(s, "## `{header}`\n\n{}.\n", capitalise(section.doc));
        let _ = writeln!(
            s,
            "| key | when | type | unit | default | allowed | meaning |\n|---|---|---|---|---|---|---|"
        );
        let mut rows = Vec::new();
        flatten_kind(&section.kind, section.name, None, &mut rows);
        for r in rows {
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {} | {} | {} | {} |",
                r.path,
                r.when
                    .as_deref()
                    .map(|w| format!("`{w}`"))
                    .unwrap_or_default(),
                r.kind,
                r.unit,
                if r.default.starts_with('{') || r.default.starts_with('[') {
                    format!("`{}`", r.default)
                } else {
                    r.default
                },
                r.allowed.replace('|', "/"),
                r.doc
            );
        }
        s.push('\n');
    }
    s
}

fn capitalise(t: &str) -> String {
    let mut c = t.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}
