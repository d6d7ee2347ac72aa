use quicksand_soil::poromechanics::*;
use quicksand_validation::poromechanics::*;
#[test]
fn debug_t() {
    let mut fluid = PoreFluidSpec::default_column();
    fluid.kinematic_viscosity_m2_s /= 10.0;
    let r = terzaghi_run(&fluid).unwrap();
    println!("ref {:.1}", r.reference_stress_pa);
    println!(
        "k {:.3e} M {:.3e} n {:.3} cv {:.3e} H {:.4e} u0 {:.1} T1 {:.4e}",
        r.permeability_m2,
        r.constrained_modulus_pa,
        r.porosity,
        r.cv_m2_s,
        r.height_m,
        r.u0_pa,
        r.height_m * r.height_m / r.cv_m2_s
    );
    for rec in r.test.records.iter().step_by(3) {
        let p: Vec<String> = rec
            .pore_pressure_pa
            .iter()
            .map(|v| format!("{:.0}", v))
            .collect();
        println!(
            "{:.5} {:.1} {:.3e} [{}]",
            rec.time_s,
            rec.platen_stress_pa,
            rec.settlement_m,
            p.join(" ")
        );
    }
}
