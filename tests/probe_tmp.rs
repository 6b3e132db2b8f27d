use _core::mpc::{MpcSettings, prediction::MpcState, nmpc::Nmpc, state_angle};
use _core::params::EmbParams;
#[test]
fn probe() {
    let p = EmbParams::optimised();
    let mut x: u64 = 987654321;
    let mut rnd = || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; (x >> 11) as f64 / (1u64 << 53) as f64 };
    let states: Vec<MpcState> = (0..20000).map(|_| {
        let (r, f, w, u) = (30e3 * rnd(), 30e3 * rnd(), 600.0 * rnd() - 300.0, 6.0 * rnd() - 3.0);
        MpcState { reference: r, motor_angle: state_angle(&p, f).unwrap(), motor_speed: w, previous_torque: u }
    }).collect();
    let n = Nmpc::new(p, MpcSettings::default()).unwrap();
    let t0 = std::time::Instant::now();
    let out = n.solve_batch(&states, None, 1).unwrap();
    println!("mean {:.1} us", t0.elapsed().as_secs_f64() / 20000.0 * 1e6);
    std::hint::black_box(out);
}
