//! Decision time of the team baselines on the `hotel` arena (30 × 24 m at 0.05 m; route grid of
//! 0.4 m blocks, fine grid of 0.1 m) after 300 steps of exploration by the same policy, both
//! grids already in step with the map:
//!
//! - `decision/utility-n1/R`: the assignment (`FrontierTeam::decide`) of Visser & Slamet's
//!   Algorithm 1 with `A/d`, R = 1, 2, 4 robots spawned in the lobby: what a step costs in the
//!   `frontier` action mode, where the simulator's navigator plans the paths.
//! - `decision/utility-n3/4`, `decision/nearest/4`: the other exponent, nearest frontier.
//! - `decision/follow-utility-n1/R`: the assignment plus every robot's fine path to its goal
//!   (`FrontierTeam::velocities`): what a step costs in the velocity mode.
//!
//! The number of frontier clusters at the measured state is printed with each case.

use std::hint::black_box;

use agents::{Choice, FrontierTeam, Utility};
use criterion::{criterion_group, criterion_main, Criterion};
use env_core::{Config, Sim};

const SPAWNS: [[f64; 3]; 4] = [[1.5, 2.0, 0.0], [2.5, 2.0, 0.0], [1.5, 3.0, 0.0], [2.5, 3.0, 0.0]];

fn explored_hotel(robots: usize, choice: Choice, steps: u32) -> (Sim, FrontierTeam) {
    let spawn: Vec<String> =
        SPAWNS[..robots].iter().map(|p| format!("[{}, {}, {}]", p[0], p[1], p[2])).collect();
    let extra = format!("[robot]\ncount = {robots}\nspawn = [{}]\n", spawn.join(", "));
    let config = Config::builtin("hotel", Some(extra.parse().unwrap())).unwrap();
    let mut sim = Sim::new(config).unwrap();
    sim.reset(0).unwrap();
    let mut team = FrontierTeam::new(choice);
    for _ in 0..steps {
        let actions = team.act(&sim.view());
        sim.step(&actions).unwrap();
    }
    (sim, team)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("decision");
    let utility = |n| Choice::Utility(Utility::Power { n });
    let cases = [
        ("utility-n1", 1, utility(1.0)),
        ("utility-n1", 2, utility(1.0)),
        ("utility-n1", 4, utility(1.0)),
        ("utility-n3", 4, utility(3.0)),
        ("nearest", 4, Choice::Nearest),
    ];
    for (name, robots, choice) in cases {
        let (sim, mut team) = explored_hotel(robots, choice, 300);
        println!(
            "decision/{name}/{robots}: {} frontier clusters, explored {:.2}",
            sim.clusters().as_slice().len(),
            sim.info().explored_fraction
        );
        group.bench_function(format!("{name}/{robots}"), |b| {
            b.iter(|| black_box(team.decide(black_box(&sim.view()))));
        });
        if name == "utility-n1" {
            group.bench_function(format!("follow-{name}/{robots}"), |b| {
                b.iter(|| black_box(team.velocities(black_box(&sim.view()))));
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
