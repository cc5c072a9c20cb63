//! The navigator of the goal-directed action modes, over whole episodes: the incrementally
//! updated planning grid equals a rebuild after every step, A* costs equal Dijkstra's, and
//! frontier and waypoint actions drive robots where they are sent.

use agents::navigation::{GridNavigator, PlanningGrid, Search, SyncedGrid, MARGIN};
use agents::FrontierTeam;
use env_core::map::BlockLevel;
use env_core::sim::Action;
use env_core::{Config, Sim};

fn config(name: &str, extra: &str) -> Config {
    Config::builtin(name, Some(extra.parse().unwrap())).unwrap()
}

/// The planning grid of robot `robot`'s map built from scratch.
fn fresh_grid(sim: &Sim, robot: usize) -> PlanningGrid {
    let b = sim.belief_of(robot);
    PlanningGrid::new(b.blocks(BlockLevel::Plan), b.spec(), sim.config().robot.radius, MARGIN)
}

/// Steps `sim` with the nearest-frontier team for up to `steps` steps, checking before every
/// step that the synced grid of every map equals a rebuild; returns the grids' full builds.
fn track_grids(sim: &mut Sim, steps: u32, label: &str) -> u64 {
    let mut synced = SyncedGrid::default();
    let mut team = FrontierTeam::new(agents::Choice::Nearest);
    for t in 0..steps {
        for r in 0..sim.map_count() {
            assert_eq!(
                synced.get(&sim.view(), r).penalties(),
                fresh_grid(sim, r).penalties(),
                "{label}: map {r}'s planning grid differs from a rebuild at step {t}"
            );
        }
        let actions = team.act(&sim.view());
        if sim.step(&actions).unwrap().terminated {
            break;
        }
    }
    synced.rebuilds
}

#[test]
fn incremental_planning_grid_equals_a_rebuild_after_every_step() {
    for (name, extra) in [
        ("office", "[world]\nwidth = 12.0\nheight = 12.0\n"),
        ("cave", "[world]\nwidth = 12.0\nheight = 12.0\n"),
        ("hotel", ""),
    ] {
        let mut sim = Sim::new(config(name, extra)).unwrap();
        sim.reset(3).unwrap();
        let rebuilds = track_grids(&mut sim, 150, name);
        assert_eq!(rebuilds, 1, "{name}: the grid was rebuilt instead of updated");
    }
}

#[test]
fn skipped_steps_and_new_episodes_rebuild_the_grid() {
    let mut sim = Sim::new(config("office", "[world]\nwidth = 10.0\nheight = 10.0\n")).unwrap();
    sim.reset(1).unwrap();
    let mut synced = SyncedGrid::default();
    synced.get(&sim.view(), 0);
    for _ in 0..2 {
        sim.step(&[Action::Velocity([1.0, 0.3])]).unwrap();
    }
    assert_eq!(synced.get(&sim.view(), 0).penalties(), fresh_grid(&sim, 0).penalties());
    assert_eq!(synced.rebuilds, 2, "a skipped step must rebuild");
    sim.reset(2).unwrap();
    assert_eq!(synced.get(&sim.view(), 0).penalties(), fresh_grid(&sim, 0).penalties());
    assert_eq!(synced.rebuilds, 3, "a new episode must rebuild");
}

#[test]
fn astar_costs_equal_dijkstra_costs() {
    let mut sim = Sim::new(config("office", "[world]\nwidth = 14.0\nheight = 14.0\n")).unwrap();
    sim.reset(5).unwrap();
    let mut team = FrontierTeam::new(agents::Choice::Utility(agents::Utility::Power { n: 1.0 }));
    for _ in 0..120 {
        let a = team.act(&sim.view());
        sim.step(&a).unwrap();
    }
    let grid = fresh_grid(&sim, 0);
    let (bx, by) = grid.dims();
    let p = sim.poses()[0];
    let start = grid.block_of([p[0], p[1]]).unwrap();
    let s = start.1 * bx + start.0;
    let costs = grid.costs_from(start, Search::default());
    let mut search = Search::default();
    let (mut reachable, mut unreachable) = (0, 0);
    // Every 37th block (a stride prime to the row length, so the goals spread over the map):
    // reachable and unreachable goals, near and far. Each unreachable goal makes A* exhaust
    // the robot's component, so this stays a sample.
    for goal in (0..bx * by).step_by(37) {
        let route = grid.astar(&mut search, s, goal, None, false);
        match (costs.cost_to(goal), route) {
            (Some(c), Some(r)) => {
                reachable += 1;
                assert!((c - r.cost).abs() < 1e-9, "goal {goal}: Dijkstra {c} vs A* {}", r.cost);
                assert!(r.reached);
                assert_eq!(r.points.first(), Some(&grid.center(start)));
                assert_eq!(r.points.last(), Some(&grid.center_of(goal)));
            }
            (None, None) => unreachable += 1,
            (d, a) => panic!("goal {goal}: Dijkstra {d:?} but A* {a:?}"),
        }
    }
    assert!(reachable > 50 && unreachable > 50, "{reachable} reachable, {unreachable} not");
}

fn goal_directed(mode: &str, extra: &str) -> Sim {
    let text = format!("[action]\nmode = \"{mode}\"\n{extra}");
    let mut sim = Sim::new(config("office", &text)).unwrap();
    sim.set_navigator(Box::new(GridNavigator::new()));
    sim
}

#[test]
fn always_choosing_the_nearest_frontier_row_explores_the_office() {
    let mut sim = goal_directed("frontier", "[episode]\nmax_steps = 1500\n");
    sim.reset(0).unwrap();
    let mut last = None;
    for _ in 0..1500 {
        let r = sim.step(&[Action::Frontier(0)]).unwrap();
        last = Some(r.info.explored_fraction);
        if r.terminated || r.truncated {
            break;
        }
    }
    let explored = last.unwrap();
    assert!(explored > 0.8, "row 0 every step explored only {explored:.3} of the office");
}

#[test]
fn a_waypoint_ahead_moves_the_robot_towards_it() {
    let mut sim = goal_directed("waypoint", "");
    sim.reset(4).unwrap();
    let start = sim.poses()[0];
    // Straight ahead, a quarter of the lidar range: ends near that point or short of a wall.
    let range = sim.config().lidar.max_range;
    let target =
        [start[0] + 0.25 * range * start[2].cos(), start[1] + 0.25 * range * start[2].sin()];
    let d0 = (target[0] - start[0]).hypot(target[1] - start[1]);
    let mut d = d0;
    for t in 0..60 {
        let p = sim.poses()[0];
        let (sin, cos) = p[2].sin_cos();
        let (dx, dy) = (target[0] - p[0], target[1] - p[1]);
        let local = [(cos * dx + sin * dy) / range, (-sin * dx + cos * dy) / range];
        sim.step(&[Action::Waypoint(local)]).unwrap();
        let q = sim.poses()[0];
        d = (target[0] - q[0]).hypot(target[1] - q[1]);
        assert!(q[0].is_finite() && q[1].is_finite(), "pose not finite at step {t}");
    }
    assert!(d < 0.5 * d0, "60 steps towards a waypoint {d0:.2} m away left it {d:.2} m away");
}

#[test]
fn goal_directed_modes_need_a_navigator_and_check_their_actions() {
    // More rows than the first scan has clusters, so that some row is empty.
    let text = "[action]\nmode = \"frontier\"\n[observation]\nmax_frontiers = 48\n";
    let mut sim = Sim::new(config("office", text)).unwrap();
    sim.reset(0).unwrap();
    let err = sim.step(&[Action::Frontier(0)]).unwrap_err().to_string();
    assert!(err.contains("navigator"), "{err}");
    sim.set_navigator(Box::new(GridNavigator::new()));
    let k = sim.config().observation.max_frontiers;
    let err = sim.step(&[Action::Frontier(i64::try_from(k).unwrap())]).unwrap_err().to_string();
    assert!(err.contains(&format!("[0, {k})")), "{err}");
    let err = sim.step(&[Action::Frontier(-1)]).unwrap_err().to_string();
    assert!(err.contains("out of range"), "{err}");
    let err = sim.step(&[Action::Velocity([0.0, 0.0])]).unwrap_err().to_string();
    assert!(err.contains("`frontier`"), "{err}");
    // Nothing moved: the episode is still at step 0.
    assert_eq!(sim.info().step, 0);

    let mask = sim.action_mask(0).unwrap();
    assert_eq!(mask.len(), k);
    let rows = sim.frontier_rows(0);
    assert!(!rows.is_empty(), "the first scan leaves frontiers");
    assert!(mask.iter().take(rows.len()).all(|&m| m) && mask.iter().skip(rows.len()).all(|&m| !m));
    // An empty row is not an error: the robot turns in place.
    assert!(rows.len() < k, "the first scan fills all {k} rows: no empty row to test");
    let empty = i64::try_from(k - 1).unwrap();
    let before = sim.poses()[0];
    sim.step(&[Action::Frontier(empty)]).unwrap();
    let after = sim.poses()[0];
    assert!((after[0] - before[0]).hypot(after[1] - before[1]) < 0.02, "moved on an empty row");
    assert!((after[2] - before[2]).abs() > 1e-3, "did not turn on an empty row");
}

#[test]
fn frontier_rows_follow_the_observation_table() {
    let mut sim = goal_directed("frontier", "");
    sim.reset(9).unwrap();
    for _ in 0..40 {
        sim.step(&[Action::Frontier(0)]).unwrap();
    }
    let mut obs = env_core::sim::Observation::default();
    sim.observe(0, &mut obs).unwrap();
    let f = env_core::sim::FRONTIER_FEATURES;
    let pose = sim.poses()[0];
    let range = sim.config().lidar.max_range;
    let rows = sim.frontier_rows(0);
    assert!(!rows.is_empty(), "after 40 steps of the office some frontier is left");
    for (row, &j) in rows.iter().enumerate() {
        let c = &sim.clusters().as_slice()[j];
        let d = (c.goal[0] - pose[0]).hypot(c.goal[1] - pose[1]) / range;
        #[allow(clippy::cast_possible_truncation)]
        let shown = f64::from(obs.frontiers[row * f + 3]);
        assert!((shown - d).abs() < 1e-4, "row {row}: distance {shown} vs cluster {j} at {d}");
        assert!((obs.frontiers[row * f] - 1.0).abs() < f32::EPSILON, "row {row} not valid");
    }
}

#[test]
fn team_baseline_acts_in_every_mode() {
    for mode in ["velocity", "discrete", "frontier", "waypoint"] {
        let text = format!(
            "[action]\nmode = \"{mode}\"\n[robot]\ncount = 2\n[world]\nwidth = 12.0\nheight = 12.0\n"
        );
        let mut sim = Sim::new(config("office", &text)).unwrap();
        sim.set_navigator(Box::new(GridNavigator::new()));
        sim.reset(2).unwrap();
        let mut team =
            FrontierTeam::new(agents::Choice::Utility(agents::Utility::Power { n: 1.0 }));
        let mut explored = 0.0;
        for _ in 0..200 {
            let a = team.act(&sim.view());
            let r = sim.step(&a).unwrap();
            explored = r.info.explored_fraction;
            if r.terminated {
                break;
            }
        }
        assert!(explored > 0.3, "{mode}: two robots explored only {explored:.3} in 200 steps");
    }
}

#[test]
fn planning_grids_follow_each_robots_own_map() {
    for sharing in ["individual", "comm_range"] {
        let text = format!(
            "[robot]\ncount = 2\n[world]\nwidth = 12.0\nheight = 12.0\n[map]\nsharing = \"{sharing}\"\n"
        );
        let mut sim = Sim::new(config("office", &text)).unwrap();
        sim.reset(3).unwrap();
        assert_eq!(sim.map_count(), 2, "{sharing}: a map per robot");
        let rebuilds = track_grids(&mut sim, 120, sharing);
        assert_eq!(rebuilds, 2, "{sharing}: one build per robot map, then updates");
    }
}

#[test]
fn team_baseline_explores_with_a_map_per_robot() {
    for (sharing, mode) in
        [("individual", "velocity"), ("individual", "frontier"), ("comm_range", "velocity")]
    {
        let text = format!(
            "[action]\nmode = \"{mode}\"\n[robot]\ncount = 2\n[world]\nwidth = 12.0\n\
             height = 12.0\n[map]\nsharing = \"{sharing}\"\ncomm_range = 3.0\n"
        );
        let mut sim = Sim::new(config("office", &text)).unwrap();
        sim.set_navigator(Box::new(GridNavigator::new()));
        sim.reset(2).unwrap();
        let mut team =
            FrontierTeam::new(agents::Choice::Utility(agents::Utility::Power { n: 1.0 }));
        let mut explored = 0.0;
        for _ in 0..300 {
            let a = team.act(&sim.view());
            // Each robot's assignment indexes its own map's clusters.
            for (i, j) in team.last_assignment.iter().enumerate() {
                if let Some(j) = j {
                    let n = sim.clusters_of(i).as_slice().len();
                    assert!(*j < n, "{sharing}/{mode}: robot {i} assigned cluster {j} of {n}");
                }
            }
            let r = sim.step(&a).unwrap();
            explored = r.info.explored_fraction;
            if r.terminated {
                break;
            }
        }
        assert!(explored > 0.5, "{sharing}/{mode}: explored only {explored:.3} in 300 steps");
    }
}
