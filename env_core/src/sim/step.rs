//! The step, stage by stage. [`Sim::step`] runs the stages in order, each a call with the
//! parts it needs, timed into [`StageTimes`]:
//!
//! 1. navigation: goal-directed actions → motion, from a [`BeliefView`] only;
//! 2. physics: the fleet moves, contacts counted;
//! 3. lidar: every robot scans into its map; maps in range merge;
//! 4. coverage: explorable cells made known, from the changed cells;
//! 5. frontier and clusters: each map's detector and clusters;
//! 6. reward and episode end.

use std::time::Instant;

use crate::error::{CoreError, Result};

use super::action::Action;
use super::maps::DetectParams;
use super::navigate::Goal;
use super::state::{EndReason, Phase, Sim, StepInfo, StepResult};
use super::timing::{elapsed, timed, StageTimes};
use super::view::BeliefView;

impl Sim {
    /// Advance one control period with one action per robot.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult> {
        let checked = self.accept(actions)?;
        let t0 = Instant::now();
        let mut times = StageTimes::default();
        let motion = timed(&mut times.navigation, || self.navigate(&checked));
        let collisions = timed(&mut times.physics, || {
            let collisions = self.fleet.drive(&motion, &self.config.robot);
            self.pose_noise.advance(&self.fleet.poses);
            collisions
        });
        let entropy_before = self.maps.maps[0].belief.entropy_fixed();
        self.sense_and_detect(&mut times);
        self.steps += 1;
        let (reward, robot_rewards, gain) = self.reward(entropy_before);
        times.total = elapsed(t0);
        self.info = self.make_info(gain, collisions, times);
        let (terminated, truncated) = self.episode_end();
        Ok(StepResult { reward, robot_rewards, terminated, truncated, info: self.info.clone() })
    }

    /// Before any stage: the step is allowed now and `actions` are one valid action per robot
    /// (all checked before any robot moves); they join the episode's log.
    fn accept(&mut self, actions: &[Action]) -> Result<Vec<Action>> {
        match self.phase {
            Phase::NeedsReset => {
                return Err(CoreError::State("step() called before reset()".into()));
            }
            Phase::Done => {
                return Err(CoreError::State(
                    "step() called after the episode ended; call reset() first".into(),
                ));
            }
            Phase::Running => {}
        }
        if actions.len() != self.fleet.poses.len() {
            return Err(CoreError::Action(format!(
                "expected one action per robot ({}), got {}",
                self.fleet.poses.len(),
                actions.len()
            )));
        }
        let checked = actions.iter().map(|&a| self.check_action(a)).collect::<Result<Vec<_>>>()?;
        if let Some(log) = &mut self.log {
            log.actions.extend_from_slice(actions);
        }
        Ok(checked)
    }

    /// The episode-end stage, after the step's info: `(terminated, truncated)`; either ends
    /// the episode, and `info.end_reason` says why (no frontier left before the explored
    /// threshold, both before the budget; see [`EndReason`]). A frontier cluster whose unknown
    /// neighbours are all outside the explorable area (no reachable pose observes them) is no
    /// frontier left. An `episode.explored_threshold` of 0 is off.
    fn episode_end(&mut self) -> (bool, bool) {
        let e = &self.config.episode;
        let no_frontier = e.end_without_frontiers
            && !self.maps.maps.iter().any(|m| {
                self.coverage.any_observable(m.exact_clusters().as_slice(), m.belief.logodds())
            });
        let threshold =
            e.explored_threshold > 0.0 && self.info.explored_fraction >= e.explored_threshold;
        let reason = if no_frontier {
            EndReason::NoFrontierLeft
        } else if threshold {
            EndReason::ExploredThreshold
        } else if self.steps >= e.max_steps {
            EndReason::Budget
        } else {
            EndReason::Running
        };
        self.info.end_reason = reason;
        if reason != EndReason::Running {
            self.phase = Phase::Done;
        }
        (reason.is_termination(), reason == EndReason::Budget)
    }

    /// The navigation stage: normalized `(v, ω)` per robot; goal-directed actions go through
    /// the navigator (checked to be set), which sees only the belief view of the last step.
    fn navigate(&mut self, actions: &[Action]) -> Vec<[f64; 2]> {
        let motion: Vec<[f64; 2]> = actions.iter().filter_map(|a| a.motion()).collect();
        self.goals = vec![None; actions.len()];
        if motion.len() == actions.len() {
            return motion;
        }
        let Some(mut navigator) = self.navigator.take() else { return motion };
        let view = self.view();
        let mut goals = vec![None; actions.len()];
        let motion = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let goal = goal_of(&view, i, a);
                goals[i] = match goal {
                    Goal::Frontier { goal, .. } => Some(goal),
                    Goal::Point(p) => Some(p),
                    Goal::None => None,
                };
                let [v, w] = navigator.drive(&view, i, goal);
                // A navigator's output is clipped like a velocity action; NaN stops.
                let clip = |x: f64| if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 };
                [clip(v), clip(w)]
            })
            .collect();
        self.navigator = Some(navigator);
        self.goals = goals;
        motion
    }

    /// The lidar, coverage, frontier and cluster stages (also the initial scan of a reset).
    pub(super) fn sense_and_detect(&mut self, times: &mut StageTimes) {
        timed(&mut times.lidar, || {
            self.maps.sense(
                &self.world.truth,
                &self.fleet.poses,
                self.pose_noise.estimates(),
                self.config.robot.radius,
                self.config.map.comm_range,
                &mut self.lidar,
                &mut self.rng,
                &mut self.scans,
            );
        });
        timed(&mut times.coverage, || self.coverage.update(&self.maps));
        let params = DetectParams {
            detector: self.config.frontier.detector,
            beam_offsets: self.lidar.offsets(),
            max_range: self.lidar.max_range(),
            gain_radius: self.config.gain_radius(),
            min_cluster_cells: self.config.frontier.min_cluster_cells,
            global_size: self.config.observation.global_size,
        };
        (times.frontier, times.clusters) = self.maps.detect(&self.scans, &params);
    }

    /// The reward stage: the team's reward, each robot's, and the information gain (m²).
    /// Entropy can rise in a step (a free cell hit turns uncertain): a signed difference.
    fn reward(&self, entropy_before: u64) -> (f64, Vec<f64>, f64) {
        let gain = if self.maps.is_team() {
            crate::map::entropy_difference_bits(entropy_before, self.maps.entropy_fixed())
                * self.world.truth.spec().cell_area()
        } else {
            self.maps.robot_gains.iter().sum()
        };
        let r = &self.config.reward;
        let collided = &self.fleet.collided;
        let reward = gain
            - r.time_penalty
            - r.collision_penalty * f64::from(u32::from(collided.iter().any(|&c| c)));
        let robot_rewards = self
            .maps
            .robot_gains
            .iter()
            .zip(collided)
            .map(|(g, &c)| g - r.time_penalty - r.collision_penalty * f64::from(u8::from(c)))
            .collect();
        (reward, robot_rewards, gain)
    }

    pub(super) fn make_info(&self, gain: f64, collisions: u32, times: StageTimes) -> StepInfo {
        let known = self.coverage.known_cells(&self.maps);
        let shared = self.maps.observers.shared_cells();
        #[allow(clippy::cast_precision_loss)] // cell counts < 2²⁶
        let (overlap_area, overlap_fraction) = (
            shared as f64 * self.world.truth.spec().cell_area(),
            if known == 0 { 0.0 } else { shared as f64 / known as f64 },
        );
        let maps = &self.maps.maps;
        StepInfo {
            explored_fraction: self.coverage.explored_fraction(),
            entropy: maps.iter().map(|m| m.belief.entropy_bits()).sum(),
            information_gain: gain,
            robot_gains: if self.steps == 0 {
                vec![0.0; self.fleet.poses.len()]
            } else {
                self.maps.robot_gains.clone()
            },
            collisions,
            total_collisions: self.fleet.total_collisions,
            robot_path_lengths: self.fleet.path_lengths.clone(),
            overlap_area,
            overlap_fraction,
            frontier_cells: maps.iter().map(|m| m.frontier.len()).sum(),
            frontier_clusters: maps.iter().map(|m| m.table().as_slice().len()).sum(),
            changed_cells: maps.iter().map(|m| m.belief.changed().len()).sum(),
            merged_cells: self.maps.merged_cells,
            step: self.steps,
            end_reason: EndReason::Running,
            times,
        }
    }
}

/// Where a checked goal-directed action sends `robot`.
fn goal_of(view: &BeliefView<'_>, robot: usize, action: Action) -> Goal {
    match action {
        Action::Frontier(k) => usize::try_from(k)
            .ok()
            .and_then(|k| view.frontier_rows(robot).get(k).copied())
            .map_or(Goal::None, |j| {
                let c = &view.clusters_of(robot).as_slice()[j];
                Goal::Frontier { cluster: j, goal: c.goal, centroid: c.centroid }
            }),
        Action::Waypoint([x, y]) => {
            let p = view.poses()[robot];
            let r = view.lidar_range();
            let (sin, cos) = p[2].sin_cos();
            Goal::Point([p[0] + r * (cos * x - sin * y), p[1] + r * (sin * x + cos * y)])
        }
        Action::Velocity(_) | Action::Discrete(_) => Goal::None,
    }
}
