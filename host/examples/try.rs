use polypack_host::packing::{setup, Numerics};
use polypack_host::scene::Physics;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let alpha: f64 = args[1].parse().unwrap();
    let n: usize = args[2].parse().unwrap();
    let steps: u64 = args[3].parse().unwrap();
    let mut num = Numerics::default();
    if let Some(w) = args.get(4) {
        num.wall_mass_ratio = w.parse().unwrap();
    }
    if let Some(z) = args.get(6) {
        num.damping_ratio_cap = z.parse().unwrap();
    }
    let mut phys = Physics::default();
    if let Some(c) = args.get(5) {
        phys.damping = c.parse().unwrap();
    }
    let mut p = setup(&phys, alpha, n, 1, &num).unwrap();
    eprintln!(
        "c_red {} sigma_red {} dt {} side {:?} h {}",
        p.reduced.damping, p.reduced.stress, p.dt, p.box_len, p.sim.wall.z
    );
    let t = std::time::Instant::now();
    let chunk = 2000;
    let mut done = 0;
    while done < steps {
        p.sim.run(chunk).unwrap();
        done += chunk;
        let (ke, kw) = p.sim.kinetic_energy(&p.masses, p.wall_mass);
        let c = p.sim.census().unwrap();
        let z = (2 * c.totals.pairs + c.totals.bottom + c.totals.top) as f64 / n as f64;
        let maxo = c
            .contacts
            .iter()
            .map(|c| c.overlap.to_num::<f64>())
            .fold(0.0, f64::max);
        eprintln!("{done} phi {:.5} ke/sv {:.3e} kw {:.3e} Z {:.3} topF/load {:.4} maxov/dmax {:.2e} builds {} {:.1}s",
          p.phi(), ke / p.stress_volume(), kw / p.stress_volume(), z,
          c.totals.top_force_bits as f64 / 2f64.powi(40) / (p.reduced.stress * p.box_len[0]*p.box_len[1]), maxo / alpha, p.sim.builds(), t.elapsed().as_secs_f64());
    }
    eprintln!(
        "{:.3e} particle-steps/s",
        (n as f64 * steps as f64) / t.elapsed().as_secs_f64()
    );
}
