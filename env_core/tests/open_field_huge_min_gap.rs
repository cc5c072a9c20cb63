//! `world.open_field.min_gap = 1000` aborted ("memory allocation of 4294967296 bytes failed"):
//! the sweep test walked a disc of 10⁸ cells around every wall cell, and 200–300 m took most of
//! a minute. It is two distance transforms now, O(cells) whatever the gap: a gap no obstacle
//! leaves is the clear error it always was, returned at once, and any gap in range builds.

use env_core::{Config, Sim};

fn open_field(min_gap: f64) -> Config {
    let text = format!(
        "[world]\ngenerator = \"open_field\"\nwidth = 40.0\nheight = 40.0\n\
         [world.open_field]\nobstacles = 30\nmin_gap = {min_gap}\n"
    );
    Config::builtin("open_field", Some(text.parse().unwrap())).unwrap()
}

#[test]
fn a_gap_wider_than_the_field_is_an_error_naming_the_key() {
    for gap in [1000.0, 300.0, 200.0] {
        let e = Sim::new(open_field(gap)).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("world.open_field.min_gap"), "min_gap {gap}: {e}");
        assert!(e.contains("fits nowhere"), "min_gap {gap}: {e}");
    }
}

#[test]
fn a_gap_that_fits_builds_a_field() {
    let mut sim = Sim::new(open_field(1.0)).expect("a 1 m gap fits a 40 m field");
    sim.reset(5).unwrap();
    assert!(sim.explorable().iter().filter(|&&e| e).count() > 1000, "a field to explore");
}
