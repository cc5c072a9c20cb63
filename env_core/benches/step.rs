//! The step against its floor: the bare beam traversal, on the S case and a 4× larger map.
//!
//! - `step/S`: the full `Sim::step` on `office` (20 × 20 m at 0.05 m = 160 k cells, 1 robot,
//!   360 beams, 8 m), a fixed driving pattern, resets excluded from the timing.
//! - `floor/S`: the same poses, only the traversal of every beam over the ground truth up to
//!   the first wall (beams × cells per beam, each touched once): what no lidar can undercut.
//! - `step/4x`: `office` at 40 × 40 m (640 k cells), same sensor: a stage that grows with the
//!   map shows here.
//! - `step/S-naive`, `step/S-wfd`, `step/S-wfd_inc`, `step/S-local`: the S case with each other
//!   frontier detector (the default is `ffd`).
//! - `step/M`: the M case, `hotel` (30 × 24 m at 0.05 m = 288 k cells, 2 robots, 360 beams,
//!   8 m), both robots driving the same pattern out of phase: the multi-robot bookkeeping
//!   (overlap between the robots' scans) shows here.
//! - `robots/R`: `hotel` with R = 1, 2, 4, 8 robots at random spawns, same pattern out of
//!   phase: the step should grow linearly in R (one scan per robot; planning is not part of
//!   the step in the velocity mode).
//! - `reset/office`, `reset/hotel`, `reset/warehouse`: `Sim::reset` with a new seed each time,
//!   so a new generated world: the world, the spawn, the explorable area (the reachable poses
//!   and the lines of sight from their edge), the first scan and frontiers.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use env_core::sensor::traverse;
use env_core::sim::Action;
use env_core::{Config, Sim};

fn config(size: f64, detector: Option<&str>) -> Config {
    let detector =
        detector.map(|d| format!("[frontier]\ndetector = \"{d}\"\n")).unwrap_or_default();
    let extra = format!(
        "[world]\nwidth = {size}\nheight = {size}\n[episode]\nmax_steps = 100000\n{detector}"
    );
    Config::builtin("office", Some(extra.parse().unwrap())).unwrap()
}

fn action(t: u32) -> Action {
    let t = f64::from(t);
    Action::Velocity([0.9, (t * 0.07).sin()])
}

/// The driving pattern of robot `i`: the same as robot 0's, shifted by `i` radians of phase.
fn team_action(t: u32, i: usize) -> Action {
    let (t, i) = (f64::from(t), f64::from(u32::try_from(i).unwrap_or(u32::MAX)));
    Action::Velocity([0.9, (t * 0.07 + i).sin()])
}

/// Time `iters` steps, resetting (untimed) whenever an episode ends or every 400 steps.
fn time_steps(sim: &mut Sim, iters: u64, t: &mut u32) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..iters {
        if sim.is_done() || *t % 400 == 0 {
            sim.reset(u64::from(*t)).unwrap();
        }
        let actions: Vec<Action> = (0..sim.poses().len()).map(|i| team_action(*t, i)).collect();
        let start = Instant::now();
        black_box(sim.step(&actions).unwrap());
        total += start.elapsed();
        *t += 1;
    }
    total
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(30).measurement_time(Duration::from_secs(6));
    for (label, size, detector) in [
        ("S", 20.0, None),
        ("4x", 40.0, None),
        ("S-naive", 20.0, Some("naive")),
        ("S-wfd", 20.0, Some("wfd")),
        ("S-wfd_inc", 20.0, Some("wfd_inc")),
        ("S-local", 20.0, Some("local")),
    ] {
        let mut sim = Sim::new(config(size, detector)).unwrap();
        let mut t = 0;
        group.bench_function(label, |b| b.iter_custom(|iters| time_steps(&mut sim, iters, &mut t)));
    }
    let hotel = "[episode]\nmax_steps = 100000\n".parse().unwrap();
    let mut sim = Sim::new(Config::builtin("hotel", Some(hotel)).unwrap()).unwrap();
    let mut t = 0;
    group.bench_function("M", |b| b.iter_custom(|iters| time_steps(&mut sim, iters, &mut t)));
    group.finish();

    let mut group = c.benchmark_group("robots");
    group.sample_size(20).measurement_time(Duration::from_secs(6));
    for robots in [1, 2, 4, 8] {
        let extra = format!(
            "[robot]\ncount = {robots}\nspawn = [\"random\"]\n[episode]\nmax_steps = 100000\n"
        );
        let config = Config::builtin("hotel", Some(extra.parse().unwrap())).unwrap();
        let mut sim = Sim::new(config).unwrap();
        let mut t = 0;
        group.bench_function(robots.to_string(), |b| {
            b.iter_custom(|iters| time_steps(&mut sim, iters, &mut t));
        });
    }
    group.finish();
}

fn bench_floor(c: &mut Criterion) {
    // Record the poses of a driven episode, then time only the traversals from them.
    let mut sim = Sim::new(config(20.0, None)).unwrap();
    sim.reset(0).unwrap();
    let mut poses = Vec::new();
    for t in 0..400 {
        if sim.is_done() {
            break;
        }
        sim.step(&[action(t)]).unwrap();
        poses.push(sim.poses()[0]);
    }
    let truth = sim.truth().clone();
    let spec = truth.spec();
    let occupied = truth.occupied();
    let offsets = sim.lidar_offsets();
    let range = sim.config().lidar.max_range;
    let mut group = c.benchmark_group("floor");
    group.sample_size(30).measurement_time(Duration::from_secs(6));
    let mut k = 0usize;
    group.bench_function("S", |b| {
        b.iter(|| {
            let p = poses[k % poses.len()];
            k += 1;
            let mut touched = 0usize;
            for &o in &offsets {
                let a = p[2] + o;
                traverse(&spec, [p[0], p[1]], [a.cos(), a.sin()], range, |i, _| {
                    touched += 1;
                    !occupied[i]
                });
            }
            black_box(touched)
        });
    });
    group.finish();
}

fn bench_reset(c: &mut Criterion) {
    let mut group = c.benchmark_group("reset");
    group.sample_size(20).measurement_time(Duration::from_secs(8));
    for scenario in ["office", "hotel", "warehouse"] {
        let mut sim = Sim::new(Config::builtin(scenario, None).unwrap()).unwrap();
        let mut seed = 0u64;
        group.bench_function(scenario, |b| {
            b.iter(|| {
                seed += 1;
                sim.reset(black_box(seed)).unwrap();
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step, bench_floor, bench_reset);
criterion_main!(benches);
