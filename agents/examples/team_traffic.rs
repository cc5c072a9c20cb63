//! Team traffic measurements: collisions, steps to 99 % and the explored fraction at the
//! budget for `FrontierTeam` on the corridor world (2 and 4 robots), `hotel` (2) and
//! `warehouse` (4), over seeds. `cargo run --release -p agents --example team_traffic --
//! [world ...]` prints one tab-separated row per episode.

#[path = "../tests/common/mod.rs"]
mod common;

use agents::FrontierTeam;
use env_core::{Config, Sim};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let worlds: Vec<&str> = if args.is_empty() {
        vec!["corridor2", "corridor4", "hotel", "warehouse"]
    } else {
        args.iter().map(String::as_str).collect()
    };
    let seeds: Vec<u64> = std::env::var("SEEDS")
        .map_or_else(|_| vec![1, 2, 3], |s| s.split(',').map(|v| v.parse().unwrap()).collect());
    let mode = std::env::var("MODE").unwrap_or_else(|_| "velocity".into());
    println!("world\tpolicy\tseed\tsteps\texplored\tsteps_to_99\tcollisions\trobot_contacts\tlongest_close\tgiven_up");
    for world in worlds {
        let extra = format!("[action]\nmode = {mode:?}\n");
        let (cfg, policies): (Config, &[&str]) = match world {
            "corridor2" => {
                (common::corridor_config(2, 3000, &extra), &["utility_n1", "utility_n2", "nearest"])
            }
            "corridor4" => {
                (common::corridor_config(4, 3000, &extra), &["utility_n1", "utility_n2", "nearest"])
            }
            "hotel" | "warehouse" => {
                let text =
                    format!("[episode]\nmax_steps = 3000\nexplored_threshold = 0.99\n{extra}");
                (
                    Config::builtin(world, Some(text.parse().unwrap())).unwrap(),
                    &["utility_n1", "nearest"],
                )
            }
            other => panic!("unknown world {other}"),
        };
        for policy in policies {
            for &seed in &seeds {
                let mut sim = Sim::new(cfg.clone()).unwrap();
                let mut team = FrontierTeam::new(common::choice(policy));
                let r = common::run(&mut sim, &mut team, seed);
                let to99 = r.steps_to_99.map_or("-".into(), |s| s.to_string());
                println!(
                    "{world}\t{policy}\t{seed}\t{}\t{:.3}\t{to99}\t{}\t{}\t{}\t{}",
                    r.steps,
                    r.explored,
                    r.collisions,
                    r.robot_contacts,
                    r.longest_close.0,
                    team.given_up()
                );
            }
        }
    }
}
