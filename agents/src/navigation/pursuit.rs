//! Following a path: pure pursuit towards a point [`LOOKAHEAD`] ahead on it.

/// How far ahead on the path the follower steers, metres.
pub const LOOKAHEAD: f64 = 0.35;

/// Pure pursuit: normalized `(v, ω)` in [-1, 1] steering from `pose` towards `target`.
pub fn steer(pose: [f64; 3], target: [f64; 2]) -> [f64; 2] {
    let error = wrap_angle((target[1] - pose[1]).atan2(target[0] - pose[0]) - pose[2]);
    let w = (2.0 * error).clamp(-1.0, 1.0);
    let v = if error.abs() < std::f64::consts::FRAC_PI_3 { error.cos().powi(2) } else { 0.0 };
    [v, w]
}

/// Turn in place towards `target` (normalized `(0, ω)`): how a robot that stands at its goal
/// faces the frontier without driving into what lies beyond it.
pub fn face(pose: [f64; 3], target: [f64; 2]) -> [f64; 2] {
    [0.0, steer(pose, target)[1]]
}

/// Pure pursuit along `path` (start first): steer at the first point [`LOOKAHEAD`] away.
pub fn follow(pose: [f64; 3], path: &[[f64; 2]]) -> [f64; 2] {
    pursuit_target(pose, path).map_or([0.0, 0.0], |target| steer(pose, target))
}

/// The point of `path` pure pursuit steers at from `pose`: the first [`LOOKAHEAD`] away, else
/// its end (`None` for an empty path).
pub fn pursuit_target(pose: [f64; 3], path: &[[f64; 2]]) -> Option<[f64; 2]> {
    let &last = path.last()?;
    Some(
        path.iter()
            .find(|p| (p[0] - pose[0]).hypot(p[1] - pose[1]) >= LOOKAHEAD)
            .copied()
            .unwrap_or(last),
    )
}

/// An angle wrapped to (-π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        for k in -20..=20 {
            let a = wrap_angle(f64::from(k) * 0.7);
            assert!(a > -std::f64::consts::PI && a <= std::f64::consts::PI, "{a}");
        }
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn steer_turns_towards_the_target_side() {
        let [v, w] = steer([0.0, 0.0, 0.0], [0.0, 1.0]);
        assert!(w > 0.0 && v == 0.0, "target to the left: turn left in place, got {v} {w}");
        let [v, w] = steer([0.0, 0.0, 0.0], [1.0, -0.05]);
        assert!(w < 0.0 && v > 0.9, "slightly right: drive and turn right, got {v} {w}");
    }
}
