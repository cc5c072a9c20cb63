//! Exact grid traversal of a ray (Amanatides & Woo, 1987), correct in every octant.

use crate::geometry::GridSpec;

/// Why a traversal stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TraversalEnd {
    /// The visitor asked to stop at the cell entered at this distance.
    Stopped(f64),
    /// The ray reached its length without being stopped.
    Length,
    /// The ray left the grid at this distance.
    OffMap(f64),
}

/// Visit, in order, every cell the ray `origin + t·dir`, `0 ≤ t ≤ length`, passes through;
/// `visit(index, t_in)` gets each cell's flat index and the distance at which the ray enters
/// it (0 for the first) and returns `false` to stop. `dir` must be a unit vector.
///
/// A ray through a cell corner steps x first, then y: it visits one of the two diagonal
/// neighbours as well, so no cell the ray touches is skipped.
#[inline]
pub fn traverse(
    spec: &GridSpec,
    origin: [f64; 2],
    dir: [f64; 2],
    length: f64,
    mut visit: impl FnMut(usize, f64) -> bool,
) -> TraversalEnd {
    let res = spec.resolution();
    let o = spec.origin();
    let (mut ix, mut iy) = spec.world_to_cell_signed(origin[0], origin[1]);
    let (w, h) = (
        i64::try_from(spec.width()).unwrap_or(i64::MAX),
        i64::try_from(spec.height()).unwrap_or(i64::MAX),
    );
    let axis = |p: f64, o: f64, i: i64, d: f64| -> (i64, f64, f64) {
        if d > 0.0 {
            #[allow(clippy::cast_precision_loss)]
            let boundary = o + (i + 1) as f64 * res;
            (1, (boundary - p) / d, res / d)
        } else if d < 0.0 {
            #[allow(clippy::cast_precision_loss)]
            let boundary = o + i as f64 * res;
            (-1, (boundary - p) / d, -res / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (step_x, mut t_max_x, dt_x) = axis(origin[0], o[0], ix, dir[0]);
    let (step_y, mut t_max_y, dt_y) = axis(origin[1], o[1], iy, dir[1]);
    let mut t_in = 0.0;
    loop {
        if ix < 0 || iy < 0 || ix >= w || iy >= h {
            return TraversalEnd::OffMap(t_in);
        }
        // In range: both non-negative and below the grid size.
        #[allow(clippy::cast_sign_loss, clippy::cast_possible_truncation)]
        let index = iy as usize * spec.width() + ix as usize;
        if !visit(index, t_in) {
            return TraversalEnd::Stopped(t_in);
        }
        if t_max_x <= t_max_y {
            t_in = t_max_x;
            t_max_x += dt_x;
            ix += step_x;
        } else {
            t_in = t_max_y;
            t_max_y += dt_y;
            iy += step_y;
        }
        if t_in > length {
            return TraversalEnd::Length;
        }
    }
}

/// Distance along the unit ray `origin + t·dir` at which it enters the disc (`None`: misses,
/// or the origin is inside the disc).
#[inline]
pub fn ray_disc(origin: [f64; 2], dir: [f64; 2], center: [f64; 2], radius: f64) -> Option<f64> {
    let (fx, fy) = (origin[0] - center[0], origin[1] - center[1]);
    let b = fx * dir[0] + fy * dir[1];
    let c = fx * fx + fy * fy - radius * radius;
    if c <= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spec() -> GridSpec {
        GridSpec::new(50, 40, 0.1, [-2.0, -1.0]).unwrap()
    }

    fn cells(origin: [f64; 2], angle: f64, length: f64) -> Vec<(usize, f64)> {
        let mut v = Vec::new();
        traverse(&spec(), origin, [angle.cos(), angle.sin()], length, |i, t| {
            v.push((i, t));
            true
        });
        v
    }

    #[test]
    fn axis_aligned_rays_visit_a_straight_row() {
        let g = spec();
        let v = cells([0.05, 0.05], 0.0, 0.9);
        let (x0, y0) = g.world_to_cell(0.05, 0.05).unwrap();
        let expected: Vec<usize> = (0..10).map(|k| g.index(x0 + k, y0)).collect();
        assert_eq!(v.iter().map(|c| c.0).collect::<Vec<_>>(), expected);
        let v = cells([0.05, 0.05], -std::f64::consts::FRAC_PI_2, 0.9);
        let expected: Vec<usize> = (0..10).map(|k| g.index(x0, y0 - k)).collect();
        assert_eq!(v.iter().map(|c| c.0).collect::<Vec<_>>(), expected);
    }

    #[test]
    fn leaving_the_map_reports_off_map() {
        let end = traverse(&spec(), [0.0, 0.0], [1.0, 0.0], 100.0, |_, _| true);
        match end {
            TraversalEnd::OffMap(t) => assert!((t - 3.0).abs() < 1e-9, "left at x = 3.0, t = {t}"),
            other => panic!("expected OffMap, got {other:?}"),
        }
    }

    #[test]
    fn ray_disc_hits_front_and_misses_behind() {
        let t = ray_disc([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], 0.5).unwrap();
        assert!((t - 1.5).abs() < 1e-12);
        assert_eq!(ray_disc([0.0, 0.0], [-1.0, 0.0], [2.0, 0.0], 0.5), None);
        assert_eq!(ray_disc([0.0, 0.0], [0.0, 1.0], [2.0, 0.0], 0.5), None);
    }

    proptest! {
        /// In every octant: consecutive cells are 4-neighbours, entry distances increase, and
        /// every sampled point of the ray lies in a visited cell.
        #[test]
        fn traversal_is_connected_ordered_and_complete(
            ox in -1.9f64..2.9, oy in -0.9f64..2.9, angle in -3.2f64..3.2, len in 0.0f64..3.0
        ) {
            let g = spec();
            let v = cells([ox, oy], angle, len);
            prop_assert!(!v.is_empty());
            prop_assert_eq!(Some(v[0].0), g.world_to_cell(ox, oy).map(|(x, y)| g.index(x, y)));
            for w in v.windows(2) {
                let (a, b) = (g.cell(w[0].0), g.cell(w[1].0));
                let manhattan = a.0.abs_diff(b.0) + a.1.abs_diff(b.1);
                prop_assert_eq!(manhattan, 1, "cells {:?} → {:?} are not 4-neighbours", a, b);
                prop_assert!(w[1].1 >= w[0].1);
            }
            let visited: std::collections::HashSet<usize> = v.iter().map(|c| c.0).collect();
            let (dx, dy) = (angle.cos(), angle.sin());
            for k in 0..=200 {
                let t = len * f64::from(k) / 200.0;
                if let Some((x, y)) = g.world_to_cell(ox + t * dx, oy + t * dy) {
                    // Points within a hair of a cell edge may round into the neighbour.
                    let near_edge = {
                        let fx = (ox + t * dx + 2.0) / 0.1;
                        let fy = (oy + t * dy + 1.0) / 0.1;
                        (fx - fx.round()).abs() < 1e-6 || (fy - fy.round()).abs() < 1e-6
                    };
                    prop_assert!(near_edge || visited.contains(&g.index(x, y)),
                        "point at t = {} in cell ({}, {}) not visited", t, x, y);
                }
            }
        }
    }
}
