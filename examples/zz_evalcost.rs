use pneumatic_robot::physics::dynamics::{accelerations, friction_torque, gravity_torque};
use pneumatic_robot::physics::kinematics::Rotation;
use pneumatic_robot::physics::plant::Plant;
use pneumatic_robot::physics::pneumatics::{effective_flow, pressure_gain};
use pneumatic_robot::physics::PlantParameters;
#[inline(never)]
fn stage(model: &Plant, x: &[f64; 7], mdot: &[f64; 3]) -> [f64; 7] {
    model.evaluate(x, mdot).derivative
}
#[inline(never)]
fn p_rot(x: &[f64; 7]) -> Rotation { Rotation::new([x[0], x[1]]) }
#[inline(never)]
fn p_kin(model: &Plant, r: &Rotation) -> [f64; 9] { let k = model.kinematics_at(r); [k.length[0], k.contraction[1], k.dlength_dphi[2][1], k.dlength_dphi[0][0], k.dlength_dphi[1][1], k.contraction[0], k.contraction[2], k.dlength_dphi[0][1], k.dlength_dphi[2][0]] }
#[inline(never)]
fn p_force(model: &Plant, x: &[f64; 7]) -> f64 { let f = &model.params.force; f.force(0.01 * x[0], x[4]) + f.force(0.02 * x[1], x[5]) + f.force(0.015, x[6]) }
#[inline(never)]
fn p_flow(model: &Plant, x: &[f64; 7], mdot: &[f64; 3]) -> f64 { let p = &model.params; (0..3).map(|i| effective_flow(&p.valve, &p.gas, x[4 + i], mdot[i])).sum() }
#[inline(never)]
fn p_vol(model: &Plant, x: &[f64; 7]) -> f64 { let p = &model.params; (0..3).map(|i| { let v = p.volume.evaluate(0.01 * x[0] + 0.01 * i as f64, x[4 + i], p.force.p_atm); pressure_gain(&p.gas, &v, x[4 + i]) * v.dv_ddl }).sum() }
#[inline(never)]
fn p_dyn(model: &Plant, x: &[f64; 7], r: &Rotation) -> [f64; 2] { let p = &model.params; let g = gravity_torque(&p.body, r); let q = [g[0] - friction_torque(&p.friction, x[2]), g[1] - friction_torque(&p.friction, x[3])]; accelerations(&p.body, r, [x[2], x[3]], q) }
fn main() {
    let model = Plant::new(PlantParameters::default());
    let mut acc = 0.0;
    for k in 0..10000 {
        let s = k as f64 * 1e-3;
        let x = [0.2 * s.sin(), 0.15 * s.cos(), 1.0 * s.cos(), -0.5, 3e5 + 1e4 * s.sin(), 4e5, 3.5e5];
        let mdot = [1e-3 * s.cos(), -5e-4, 2e-4];
        let d = stage(&model, &x, &mdot);
        let r = p_rot(&x);
        acc += d[2] + d[5] + p_kin(&model, &r)[2] + p_force(&model, &x) + p_flow(&model, &x, &mdot) + p_vol(&model, &x) + p_dyn(&model, &x, &r)[1];
    }
    println!("{acc}");
}
