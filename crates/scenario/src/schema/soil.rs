//! The soil sections: `[deposit]`, `[shaking]` and `[centrifuge]`.

use super::{field, Field, Kind, Presence, Range, Variant};

/// `[deposit]`: grains prepared at the start of the run.
pub(super) fn deposit() -> Field {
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
    )
}

/// `[shaking]`: base shaking of the saturated column.
pub(super) fn shaking() -> Field {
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
                "times after the start of the shaking of the depth profiles; by default the end \
                 of the run is left out when the run ends with the shaking (less than 5 % of \
                 its duration later)",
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
            field(
                "stop_at_dissipated_fraction",
                Kind::Number(Range::Between(0.0, 1.0)),
                "-",
                Presence::Default("none: run.steps"),
                "end the run once this fraction of the excess pore pressure has dissipated after \
                 the shaking (0.9: Terzaghi's U = 90 %), run.steps the upper bound: 1 - u / \
                 u_peak of the filtered depth-mean excess pore pressure against its peak after \
                 the shaking, at every layer record; check compares Terzaghi's time to it, \
                 T_v H^2 / c_v (docs/soil.md, section 11)",
            ),
        ]),
        "",
        Presence::Default("none"),
        "base shaking of the saturated column, solved in the base frame; the grains, a \
         deposit, are first settled again without fluid under their buoyant weight so that \
         their contacts carry it as before they were saved (docs/soil.md, section 5)",
    )
}

/// `[centrifuge]`: centrifuge scaling of the shaking.
pub(super) fn centrifuge() -> Field {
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
    )
}
