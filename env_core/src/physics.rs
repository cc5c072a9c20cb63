//! Rigid-body motion of disc robots among wall rectangles (rapier2d).
//!
//! Robots are dynamic discs without friction, driven each step by setting the velocity a
//! differential drive commands (forward speed along the heading, turn rate); walls are fixed
//! cuboids merged from occupied cells, plus a frame around the map. Contacts stop the robot at
//! the wall; a robot touching a wall or another robot after the step counts a collision.

use rapier2d::prelude::*;

use crate::world::GroundTruth;

/// The rapier world of one episode.
pub struct Physics {
    params: IntegrationParameters,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    robots: Vec<(RigidBodyHandle, ColliderHandle)>,
    wall_colliders: usize,
    /// The map's origin: rapier works in f32 map-local coordinates (metres from the origin),
    /// so a map far from (0, 0), as ROS maps in UTM coordinates are, keeps cell precision.
    origin: [f64; 2],
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Physics")
            .field("robots", &self.robots.len())
            .field("wall_colliders", &self.wall_colliders)
            .finish_non_exhaustive()
    }
}

#[allow(clippy::cast_possible_truncation)] // map-local coordinates fit f32 at cell precision
fn f(v: f64) -> f32 {
    v as f32
}

impl Physics {
    /// Walls of `truth` as merged rectangles, a frame around the map, and control period `dt`.
    pub fn new(truth: &GroundTruth, dt: f64) -> Self {
        let params = IntegrationParameters { dt: f(dt), ..IntegrationParameters::default() };
        let bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let spec = truth.spec();
        let res = spec.resolution();
        let rects = truth.wall_rectangles();
        for r in &rects {
            #[allow(clippy::cast_precision_loss)]
            let (x0, y0, x1, y1) = (r.x0 as f64, r.y0 as f64, r.x1 as f64, r.y1 as f64);
            let hx = (x1 - x0) * res / 2.0;
            let hy = (y1 - y0) * res / 2.0;
            let cx = x0 * res + hx;
            let cy = y0 * res + hy;
            colliders.insert(
                ColliderBuilder::cuboid(f(hx), f(hy))
                    .translation(Vector::new(f(cx), f(cy)))
                    .friction(0.0),
            );
        }
        // A frame one metre thick around the map: nothing leaves it, even on maps without a
        // border of walls.
        let [w, h] = spec.extent();
        let t = 1.0;
        for (cx, cy, hx, hy) in [
            (w / 2.0, -t / 2.0, w / 2.0 + t, t / 2.0),
            (w / 2.0, h + t / 2.0, w / 2.0 + t, t / 2.0),
            (-t / 2.0, h / 2.0, t / 2.0, h / 2.0 + t),
            (w + t / 2.0, h / 2.0, t / 2.0, h / 2.0 + t),
        ] {
            colliders.insert(
                ColliderBuilder::cuboid(f(hx), f(hy))
                    .translation(Vector::new(f(cx), f(cy)))
                    .friction(0.0),
            );
        }
        Self {
            params,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::new(),
            narrow_phase: NarrowPhase::new(),
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            robots: Vec::new(),
            wall_colliders: rects.len() + 4,
            origin: spec.origin(),
        }
    }

    /// Add a disc robot at `pose = [x, y, theta]`; returns its index.
    pub fn add_robot(&mut self, pose: [f64; 3], radius: f64) -> usize {
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(f(pose[0] - self.origin[0]), f(pose[1] - self.origin[1])))
            .rotation(f(pose[2]))
            .ccd_enabled(true)
            .build();
        let handle = self.bodies.insert(body);
        let collider = self.colliders.insert_with_parent(
            ColliderBuilder::ball(f(radius)).friction(0.0).restitution(0.0),
            handle,
            &mut self.bodies,
        );
        self.robots.push((handle, collider));
        self.robots.len() - 1
    }

    /// Command each robot `(v, ω)` (m/s, rad/s) and advance one control period.
    pub fn step(&mut self, commands: &[(f64, f64)]) {
        for (&(body, _), &(v, w)) in self.robots.iter().zip(commands) {
            let rb = &mut self.bodies[body];
            let theta = rb.rotation().angle();
            rb.set_linvel(Vector::new(f(v) * theta.cos(), f(v) * theta.sin()), true);
            rb.set_angvel(f(w), true);
        }
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// `[x, y, theta]` of robot `i`, theta in (-π, π].
    pub fn pose(&self, i: usize) -> [f64; 3] {
        let rb = &self.bodies[self.robots[i].0];
        let t = rb.translation();
        [
            f64::from(t.x) + self.origin[0],
            f64::from(t.y) + self.origin[1],
            f64::from(rb.rotation().angle()),
        ]
    }

    /// Number of colliders (walls or robots) robot `i` is in contact with.
    pub fn contacts(&self, i: usize) -> usize {
        self.narrow_phase
            .contact_pairs_with(self.robots[i].1)
            .filter(|p| p.has_any_active_contact())
            .count()
    }
}
