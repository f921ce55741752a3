//! Peak contact force of the reference flat (100 mm new flat, R = 0.495 m, 100 kN, R65 track)
//! at 40, 60, 80 and 100 km/h under each contact model (MODEL.md §6), over the first passage
//! of the flat. `cargo run --release -p vtrack-core --example contact_models`
//! (optional argument: the time step, default 2e-6 s).

use std::f64::consts::PI;
use vtrack_core::config::ContactModel;
use vtrack_core::{observer::Silent, presets, simulate, RunOptions};

fn main() {
    let dt: f64 = std::env::args()
        .nth(1)
        .map_or(2e-6, |s| s.parse().expect("time step in s"));
    let models = [
        ("winkler", ContactModel::Winkler),
        ("seed-literal", ContactModel::SeedLiteral),
        ("hertz-trajectory", ContactModel::HertzTrajectory),
        ("hertz-profile", ContactModel::HertzProfile),
    ];
    let speeds = [40.0, 60.0, 80.0, 100.0];
    println!("peak contact force, kN (dt = {dt:e} s, NP = 1001, first passage of the flat)");
    print!("{:>18}", "model \\ speed");
    for v in speeds {
        print!("{:>12}", format!("{v} km/h"));
    }
    println!();
    for (name, model) in models {
        print!("{name:>18}");
        for v in speeds {
            let mut c = presets::zygiene2015();
            c.vehicle.speed_kmh = v;
            c.contact.model = model;
            c.simulation.time_step = dt;
            // The flat starts at the top: it reaches the rail after half a revolution.
            c.simulation.duration = PI * c.wheel.nominal_radius / c.vehicle.speed() + 0.015;
            c.simulation.output_interval = 1e-4;
            c.validate().expect("valid");
            let s = simulate(
                &c.validate().expect("valid"),
                &RunOptions::default(),
                &mut Silent,
            )
            .expect("run")
            .summary;
            print!("{:>12.1}", s.peak_contact_force_n / 1e3);
        }
        println!();
    }
}
