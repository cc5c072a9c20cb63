//! The robots' bodies: physics, poses, last commands, contacts and odometry.

use crate::config::RobotConfig;
use crate::physics::Physics;
use crate::world::GroundTruth;

use super::action::to_command;

/// The robots of an episode and what their motion accumulates.
#[derive(Debug)]
pub(crate) struct Fleet {
    physics: Physics,
    /// Pose `[x, y, theta]` of each robot after the last step.
    pub poses: Vec<[f64; 3]>,
    /// The last normalized command `(v, ω)` of each robot.
    pub last_command: Vec<[f64; 2]>,
    /// Whether each robot touched a wall or a robot in the last step.
    pub collided: Vec<bool>,
    /// Distance travelled per robot since reset, metres.
    pub path_lengths: Vec<f64>,
    /// Robot-steps in contact since reset.
    pub total_collisions: u64,
    /// Positions `[x, y]` of each robot since reset, one per step (for pictures).
    pub trails: Vec<Vec<[f64; 2]>>,
}

impl Fleet {
    /// No robots yet, walls of `truth`.
    pub fn new(truth: &GroundTruth, dt: f64) -> Self {
        Self {
            physics: Physics::new(truth, dt),
            poses: Vec::new(),
            last_command: Vec::new(),
            collided: Vec::new(),
            path_lengths: Vec::new(),
            total_collisions: 0,
            trails: Vec::new(),
        }
    }

    /// A new physics world with the walls of `truth` and one disc robot at each pose.
    pub fn reset(&mut self, truth: &GroundTruth, dt: f64, radius: f64, poses: Vec<[f64; 3]>) {
        self.physics = Physics::new(truth, dt);
        for p in &poses {
            self.physics.add_robot(*p, radius);
        }
        let n = poses.len();
        self.trails = poses.iter().map(|p| vec![[p[0], p[1]]]).collect();
        self.poses = poses;
        self.last_command = vec![[0.0; 2]; n];
        self.collided = vec![false; n];
        self.path_lengths = vec![0.0; n];
        self.total_collisions = 0;
    }

    /// One physics step with normalized commands (one per robot); returns the robots in
    /// contact afterwards.
    pub fn drive(&mut self, normalized: &[[f64; 2]], robot: &RobotConfig) -> u32 {
        let commands: Vec<(f64, f64)> = normalized.iter().map(|&n| to_command(n, robot)).collect();
        self.last_command.copy_from_slice(normalized);
        self.physics.step(&commands);
        let mut collisions = 0;
        for i in 0..self.poses.len() {
            let p = self.physics.pose(i);
            self.path_lengths[i] += (p[0] - self.poses[i][0]).hypot(p[1] - self.poses[i][1]);
            self.poses[i] = p;
            self.trails[i].push([p[0], p[1]]);
            self.collided[i] = self.physics.contacts(i) > 0;
            collisions += u32::from(self.collided[i]);
        }
        self.total_collisions += u64::from(collisions);
        collisions
    }
}
