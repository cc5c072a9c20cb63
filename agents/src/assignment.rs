//! Multi-robot frontier assignment: Visser & Slamet's Algorithm 1 and two baselines.
//!
//! Pure functions over robot positions, frontier targets and a path-cost callback, with no
//! dependency on the simulator: the caller plans on its own map (a
//! [`PlanningGrid`](crate::navigation::PlanningGrid), say) and reports the length of the
//! planned path from robot `i` to frontier `j`, or `None` when there is no path.
//!
//! - [`assign`]: the utility matrix `u_ij = A(f_j) / d(r_i, f_j)ⁿ` (or A·e^(−λd)), filled with
//!   Euclidean distances, of which only the maxima are recomputed with path-planned distances
//!   (Algorithm 1 of Visser & Slamet, *Balancing the information gain against the movement
//!   cost for multi-robot frontier exploration*, §1.2.2).
//! - [`nearest`]: each robot its nearest frontier by path cost (Yamauchi); frontiers may be
//!   shared.
//! - [`random_choice`]: each robot a uniformly random reachable frontier (a seeded PCG stream).
//!
//! Sanitizing, the same in all three: a gain that is negative or not finite counts as 0; a
//! path cost that is `None`, NaN or infinite means unreachable; a negative path cost counts
//! as 0; every distance is raised to at least [`MIN_DISTANCE`] before it enters a utility, so
//! a robot standing on a frontier (d = 0) gets a large but finite utility. Frontiers with zero
//! gain (the safe-region model gives A(f) = 0 to a frontier with no free space seen beyond it)
//! rank below every frontier with a gain, among themselves by distance alone
//! ([`Utility::score`]).

use rand::RngExt;

/// Smallest distance, metres, used in a utility: distances below it (a robot on its frontier's
/// goal, d = 0) are raised to it, so A/dⁿ stays finite. One millimetre: far below any cell.
pub const MIN_DISTANCE: f64 = 1e-3;

/// Where [`Utility::score`] puts frontiers of zero gain: below any score of a positive gain
/// (ln A > −691 for any A ≥ 1e-300 m², and the distance terms n·ln d and λ·d stay far below
/// 10⁸ for any exponent and map used here), so they come last, ordered by distance among
/// themselves.
const ZERO_GAIN_SCORE: f64 = -1e9;

/// A frontier as the assignment sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Goal position, metres (a cluster's `goal`).
    pub goal: [f64; 2],
    /// Expected information gain A(f), m² (a cluster's `gain`).
    pub gain: f64,
}

impl Target {
    /// The target of a frontier cluster: its goal and gain.
    pub fn from_cluster(c: &env_core::frontier::FrontierCluster) -> Self {
        Self { goal: c.goal, gain: c.gain }
    }
}

/// How a frontier's gain A and distance d combine into a utility.
///
/// Both forms decrease with d for `n ≥ 0` and `λ ≥ 0`, which makes the Euclidean entries of
/// the utility matrix upper bounds of the path-planned ones (Euclid ≤ path length); with
/// negative parameters [`assign`] still returns a valid assignment, but not necessarily the
/// greedy one over path-planned utilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Utility {
    /// U = A / dⁿ (the seed's Eq. 1.3; n = 1, 2, 3 in its experiments).
    Power {
        /// Exponent n: larger values favour nearer frontiers, 0 ignores distance.
        n: f64,
    },
    /// U = A·e^(−λd) (González-Baños & Latombe, the seed's Eq. 1.4).
    Exponential {
        /// Rate λ per metre: larger values favour nearer frontiers, 0 ignores distance.
        lambda: f64,
    },
}

impl Utility {
    /// The utility of a frontier with gain `gain` at distance `distance`, after the module's
    /// sanitizing (gain ≥ 0, distance ≥ [`MIN_DISTANCE`]). May overflow to +∞ for extreme
    /// exponents; [`assign`] compares [`Utility::score`]s instead, which do not.
    pub fn value(self, gain: f64, distance: f64) -> f64 {
        let a = sanitize_gain(gain);
        let d = sanitize_distance(distance);
        match self {
            Utility::Power { n } => a / d.powf(n),
            Utility::Exponential { lambda } => a * (-lambda * d).exp(),
        }
    }

    /// ln of [`Utility::value`] for a positive gain: the same order without overflow. A zero
    /// gain (where `value` is 0 at any distance) scores [`ZERO_GAIN_SCORE`] minus the distance
    /// term instead, so zero-gain frontiers rank after every positive gain, nearer first;
    /// parameters that make the value undefined score −∞.
    pub fn score(self, gain: f64, distance: f64) -> f64 {
        let a = sanitize_gain(gain);
        let d = sanitize_distance(distance);
        let ln_a = if a > 0.0 { a.ln() } else { ZERO_GAIN_SCORE };
        let s = match self {
            Utility::Power { n } => ln_a - n * d.ln(),
            Utility::Exponential { lambda } => ln_a - lambda * d,
        };
        if s.is_nan() {
            f64::NEG_INFINITY
        } else {
            s
        }
    }
}

/// A gain as used here: negative or non-finite gains count as 0.
fn sanitize_gain(gain: f64) -> f64 {
    if gain.is_finite() && gain > 0.0 {
        gain
    } else {
        0.0
    }
}

/// A distance as used in a utility: at least [`MIN_DISTANCE`]; NaN also becomes it.
fn sanitize_distance(d: f64) -> f64 {
    if d >= MIN_DISTANCE {
        d
    } else {
        MIN_DISTANCE
    }
}

/// A planned path cost as used here: `None` when unreachable or not a number, at least 0.
fn sanitize_cost(cost: Option<f64>) -> Option<f64> {
    match cost {
        Some(c) if c.is_finite() => Some(c.max(0.0)),
        _ => None,
    }
}

/// One entry of the utility matrix.
#[derive(Debug, Clone, Copy)]
enum Entry {
    /// Utility score from the Euclidean distance (optimistic), not yet path-planned.
    Euclid(f64),
    /// Utility score from the path-planned distance.
    Planned(f64),
    /// Unreachable, or pruned with its row or column.
    Gone,
}

/// Frontier assignment of Visser & Slamet's Algorithm 1, for the whole team: `result[i]` is
/// the index into `frontiers` assigned to `robots[i]`, or `None`.
///
/// 1. Fill the utility matrix `u_ij` with `utility` of `frontiers[j].gain` and the Euclidean
///    distance from `robots[i]` to `frontiers[j].goal`.
/// 2. Take the maximum entry. If it was computed from a Euclidean distance, recompute it with
///    the path-planned distance `path_cost(i, j)` (`None`: no utility, the entry is removed)
///    and take the maximum again: if the same entry is still the maximum, or the maximum was
///    already path-planned, assign frontier j to robot i and prune row i and column j.
///    Otherwise go on with the new maximum.
/// 3. Repeat until no entry is left: every robot that can be assigned a distinct reachable
///    frontier is, the others (more robots than frontiers, or nothing reachable) get `None`.
///
/// Entries are ordered by utility, ties to the lowest robot index, then the lowest frontier
/// index. `path_cost` is called at most once per (robot, frontier) pair, and only for pairs
/// that reached the top of the matrix (typically about one per robot). The paper stops once
/// the current robot `r_c` is assigned; running to the end gives every robot's assignment, and
/// that of `r_c` is the same.
///
/// When every path cost is at least the Euclidean distance and the utility decreases with
/// distance (`n ≥ 0`, `λ ≥ 0`), the Euclidean entries are upper bounds and the result is
/// exactly the greedy assignment over the fully path-planned matrix. Frontiers with zero
/// gain are still assigned, after every positive-utility choice.
pub fn assign(
    robots: &[[f64; 2]],
    frontiers: &[Target],
    utility: Utility,
    path_cost: &mut dyn FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    assign_with_bonus(robots, frontiers, utility, &|_, _| 0.0, path_cost)
}

/// [`assign`] with `bonus(i, j)` added to the score (ln of the utility) of robot `i` for
/// frontier `j`, in the Euclidean and the path-planned entries alike: `ln(1 + m)` for the
/// frontier a robot already heads for makes it switch only to a frontier more than `m` better
/// (hysteresis against turning back and forth between near-equal frontiers). A bonus that is
/// not finite counts as 0.
pub fn assign_with_bonus(
    robots: &[[f64; 2]],
    frontiers: &[Target],
    utility: Utility,
    bonus: &dyn Fn(usize, usize) -> f64,
    path_cost: &mut dyn FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    let bonus = |i: usize, j: usize| {
        let b = bonus(i, j);
        if b.is_finite() {
            b
        } else {
            0.0
        }
    };
    let (nr, nf) = (robots.len(), frontiers.len());
    let mut result = vec![None; nr];
    let mut matrix: Vec<Entry> = Vec::with_capacity(nr * nf);
    for (i, r) in robots.iter().enumerate() {
        for (j, f) in frontiers.iter().enumerate() {
            let d = (f.goal[0] - r[0]).hypot(f.goal[1] - r[1]);
            matrix.push(Entry::Euclid(utility.score(f.gain, d) + bonus(i, j)));
        }
    }
    // Row-major scan with a strict `>` keeps the first of equal maxima: the lowest robot,
    // then the lowest frontier.
    let argmax = |matrix: &[Entry]| -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for (k, e) in matrix.iter().enumerate() {
            let s = match *e {
                Entry::Euclid(s) | Entry::Planned(s) => s,
                Entry::Gone => continue,
            };
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((k, s));
            }
        }
        best.map(|(k, _)| k)
    };
    while let Some(k) = argmax(&matrix) {
        let (i, j) = (k / nf, k % nf);
        match matrix[k] {
            Entry::Euclid(_) => {
                // Recompute with the path-planned distance; the next pass checks whether it
                // is still the maximum (then it is assigned as a `Planned` maximum).
                matrix[k] = match sanitize_cost(path_cost(i, j)) {
                    Some(d) => Entry::Planned(utility.score(frontiers[j].gain, d) + bonus(i, j)),
                    None => Entry::Gone,
                };
            }
            Entry::Planned(_) => {
                result[i] = Some(j);
                for e in &mut matrix[i * nf..(i + 1) * nf] {
                    *e = Entry::Gone;
                }
                for row in 0..nr {
                    matrix[row * nf + j] = Entry::Gone;
                }
            }
            Entry::Gone => unreachable!("argmax skips removed entries"),
        }
    }
    result
}

/// Yamauchi's nearest frontier: `result[i]` is the frontier with the smallest path cost from
/// `robots[i]` (ties to the lowest index), or `None` if none is reachable. Frontiers may be
/// shared between robots; gains are ignored. `path_cost` is called once per pair.
pub fn nearest(
    robots: &[[f64; 2]],
    frontiers: &[Target],
    path_cost: &mut dyn FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    (0..robots.len())
        .map(|i| {
            let mut best: Option<(usize, f64)> = None;
            for j in 0..frontiers.len() {
                if let Some(d) = sanitize_cost(path_cost(i, j)) {
                    if best.is_none_or(|(_, b)| d < b) {
                        best = Some((j, d));
                    }
                }
            }
            best.map(|(j, _)| j)
        })
        .collect()
}

/// Random frontier: `result[i]` is drawn uniformly from the frontiers reachable from
/// `robots[i]` (`path_cost` not `None`), or `None` if none is. Frontiers may be shared.
/// Deterministic in the state of `rng` (one draw per robot with a reachable frontier).
/// `path_cost` is called once per pair.
pub fn random_choice(
    rng: &mut impl RngExt,
    robots: &[[f64; 2]],
    frontiers: &[Target],
    path_cost: &mut dyn FnMut(usize, usize) -> Option<f64>,
) -> Vec<Option<usize>> {
    let mut reachable = Vec::with_capacity(frontiers.len());
    (0..robots.len())
        .map(|i| {
            reachable.clear();
            reachable
                .extend((0..frontiers.len()).filter(|&j| sanitize_cost(path_cost(i, j)).is_some()));
            if reachable.is_empty() {
                return None;
            }
            Some(reachable[rng.random_range(0..reachable.len())])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    use super::*;

    fn t(x: f64, y: f64, gain: f64) -> Target {
        Target { goal: [x, y], gain }
    }

    fn euclid(robots: &[[f64; 2]], frontiers: &[Target], i: usize, j: usize) -> f64 {
        let (r, f) = (robots[i], frontiers[j].goal);
        (f[0] - r[0]).hypot(f[1] - r[1])
    }

    /// Assignment with path cost = Euclidean distance (free space).
    fn assign_free(robots: &[[f64; 2]], frontiers: &[Target], u: Utility) -> Vec<Option<usize>> {
        assign(robots, frontiers, u, &mut |i, j| Some(euclid(robots, frontiers, i, j)))
    }

    const N2: Utility = Utility::Power { n: 2.0 };

    #[test]
    fn zero_distance_is_finite_and_wins() {
        assert!(N2.value(1.0, 0.0).is_finite());
        assert!((N2.value(1.0, 0.0) - 1.0 / (MIN_DISTANCE * MIN_DISTANCE)).abs() < 1e-3);
        assert!(N2.score(1.0, 0.0).is_finite());
        // The robot stands on frontier 1's goal; frontier 0 has a far larger gain.
        let robots = [[2.0, 3.0]];
        let frontiers = [t(7.0, 3.0, 1000.0), t(2.0, 3.0, 1.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(1)]);
        // Two robots on the same goal: a tie, to robot 0; robot 1 gets the other frontier.
        let robots = [[2.0, 3.0], [2.0, 3.0]];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(1), Some(0)]);
        // A negative path cost counts as 0 and is finite too.
        let got =
            assign(&robots[..1], &frontiers, N2, &mut |_, j| Some(if j == 0 { -1.0 } else { 5.0 }));
        assert_eq!(got, vec![Some(0)]);
    }

    #[test]
    fn unreachable_frontiers_get_no_utility() {
        let robots = [[0.0, 0.0], [10.0, 0.0]];
        // Frontier 0 is best by Euclid for both, but unreachable from robot 0.
        let frontiers = [t(1.0, 0.0, 5.0), t(5.0, 0.0, 5.0)];
        let mut cost = |i: usize, j: usize| {
            if (i, j) == (0, 0) {
                None
            } else {
                Some(euclid(&robots, &frontiers, i, j))
            }
        };
        let got = assign(&robots, &frontiers, N2, &mut cost);
        assert_eq!(got, vec![Some(1), Some(0)]);
        // Nothing reachable at all; NaN and infinite costs are unreachable too.
        let mut calls = 0;
        let got = assign(&robots, &frontiers, N2, &mut |i, _| {
            calls += 1;
            [Some(f64::NAN), Some(f64::INFINITY)][i]
        });
        assert_eq!(got, vec![None, None]);
        assert_eq!(calls, 4);
        // A robot whose only reachable frontier another robot took stays unassigned.
        let got = assign(&robots, &frontiers[..1], N2, &mut |_, _| Some(1.0));
        assert_eq!(got, vec![Some(0), None]);
    }

    #[test]
    fn more_robots_than_frontiers() {
        let robots = [[0.0, 0.0], [3.0, 0.0], [6.0, 0.0]];
        let frontiers = [t(5.0, 0.0, 1.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![None, None, Some(0)]);
        assert_eq!(assign_free(&robots, &[], N2), vec![None, None, None]);
        assert!(assign_free(&[], &frontiers, N2).is_empty());
    }

    #[test]
    fn ties_go_to_lowest_robot_then_lowest_frontier() {
        // All four entries equal: robot 0 takes frontier 0, robot 1 frontier 1.
        let robots = [[0.0, 0.0], [0.0, 0.0]];
        let frontiers = [t(0.0, 2.0, 3.0), t(0.0, -2.0, 3.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(0), Some(1)]);
        // Swapping the robots' places changes nothing.
        let robots = [[0.0, 0.0], [0.0, 0.0]];
        let frontiers = [t(2.0, 0.0, 3.0), t(-2.0, 0.0, 3.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(0), Some(1)]);
        // One frontier, two equidistant robots: robot 0.
        let robots = [[-1.0, 0.0], [1.0, 0.0]];
        assert_eq!(assign_free(&robots, &[t(0.0, 0.0, 1.0)], N2), vec![Some(0), None]);
        // A planned value equal to a not yet planned one of a lower pair: the lower pair is
        // planned next and, equal again, wins.
        let robots = [[0.0, 0.0]];
        let frontiers = [t(1.0, 0.0, 1.0), t(0.5, 0.0, 1.0)];
        let got = assign(&robots, &frontiers, N2, &mut |_, _| Some(1.0));
        assert_eq!(got, vec![Some(0)]);
        // Zero gains: the nearer frontier, and any frontier with a gain before them.
        let frontiers = [t(1.0, 0.0, 0.0), t(0.5, 0.0, 0.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(1)]);
        let frontiers = [t(0.5, 0.0, 0.0), t(40.0, 0.0, 1e-4)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(1)]);
    }

    #[test]
    fn rows_and_columns_are_pruned() {
        // One frontier is the best for every robot; each robot gets a different one anyway.
        let robots = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]];
        let frontiers = [t(0.0, 1.0, 100.0), t(9.0, 0.0, 1.0), t(0.0, 9.0, 1.0), t(-9.0, 0.0, 1.0)];
        let got = assign_free(&robots, &frontiers, N2);
        assert!(got.iter().all(Option::is_some));
        let mut seen: Vec<usize> = got.iter().flatten().copied().collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 3, "a frontier assigned twice: {got:?}");
        assert_eq!(got[0], Some(0), "the best pair first");
        assert_eq!(got[2], Some(1), "robot 2 is nearest to frontier 1");
    }

    #[test]
    fn path_recheck_changes_the_winner() {
        // Frontier 0 is nearest by Euclid but behind a wall (path 10 m); frontier 1 is open.
        let robots = [[0.0, 0.0]];
        let frontiers = [t(1.0, 0.0, 1.0), t(2.0, 0.0, 1.0)];
        let mut calls = Vec::new();
        let got = assign(&robots, &frontiers, N2, &mut |i, j| {
            calls.push((i, j));
            Some([10.0, 2.0][j])
        });
        assert_eq!(got, vec![Some(1)]);
        assert_eq!(calls, vec![(0, 0), (0, 1)]);
        // In free space frontier 0 would have won.
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(0)]);
        // With two robots the re-check passes frontier 0 to robot 1 (open from there).
        // Euclid: u00 = 1, u01 = u10 = 1/4, u11 = 1/25; planned u00 = 1/100.
        let robots = [[0.0, 0.0], [3.0, 0.0]];
        let frontiers = [t(1.0, 0.0, 1.0), t(-2.0, 0.0, 1.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(0), Some(1)]);
        let got = assign(&robots, &frontiers, N2, &mut |i, j| {
            if (i, j) == (0, 0) {
                Some(10.0)
            } else {
                Some(euclid(&robots, &frontiers, i, j))
            }
        });
        assert_eq!(got, vec![Some(1), Some(0)]);
    }

    #[test]
    fn larger_n_prefers_nearer_smaller_n_larger_gain() {
        // Near: d = 1, A = 2. Far: d = 3, A = 10. A/d: 2 < 3.33; A/d²: 2 > 1.11.
        let robots = [[0.0, 0.0]];
        let frontiers = [t(1.0, 0.0, 2.0), t(-3.0, 0.0, 10.0)];
        let pick = |n| assign_free(&robots, &frontiers, Utility::Power { n })[0];
        assert_eq!(pick(0.0), Some(1), "n = 0 is greedy in gain");
        assert_eq!(pick(1.0), Some(1));
        assert_eq!(pick(2.0), Some(0));
        assert_eq!(pick(3.0), Some(0));
        // Extreme exponents neither overflow nor tie.
        assert_eq!(pick(500.0), Some(0));
    }

    #[test]
    fn exponential_utility() {
        let u = Utility::Exponential { lambda: 0.5 };
        assert!((u.value(3.0, 2.0) - 3.0 * (-1.0f64).exp()).abs() < 1e-12);
        assert!((u.score(3.0, 2.0) - (3.0f64.ln() - 1.0)).abs() < 1e-12);
        let robots = [[0.0, 0.0]];
        let frontiers = [t(1.0, 0.0, 2.0), t(-3.0, 0.0, 10.0)];
        let pick = |lambda| assign_free(&robots, &frontiers, Utility::Exponential { lambda })[0];
        // 2e^-0.1 = 1.81 < 10e^-0.3 = 7.41; 2e^-2 = 0.27 > 10e^-6 = 0.025.
        assert_eq!(pick(0.1), Some(1));
        assert_eq!(pick(2.0), Some(0));
        // The re-check applies too: frontier 1 behind a 20 m detour loses at λ = 0.1.
        let got = assign(&robots, &frontiers, Utility::Exponential { lambda: 0.1 }, &mut |_, j| {
            Some([1.0, 20.0][j])
        });
        assert_eq!(got, vec![Some(0)]);
    }

    #[test]
    fn bad_gains_count_as_zero() {
        let robots = [[0.0, 0.0]];
        for bad in [f64::NAN, f64::INFINITY, -5.0, f64::NEG_INFINITY] {
            let frontiers = [t(0.5, 0.0, bad), t(8.0, 0.0, 1.0)];
            assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(1)], "gain {bad}");
            assert!(N2.value(bad, 1.0).abs() < f64::MIN_POSITIVE);
        }
        // A zero-gain frontier is still assigned to a robot with nothing better.
        let robots = [[0.0, 0.0], [1.0, 0.0]];
        let frontiers = [t(0.5, 0.0, f64::NAN), t(8.0, 0.0, 1.0)];
        assert_eq!(assign_free(&robots, &frontiers, N2), vec![Some(0), Some(1)]);
    }

    #[test]
    fn path_cost_called_at_most_once_per_pair() {
        let robots = [[0.0, 0.0], [4.0, 1.0], [-3.0, 2.0], [1.0, -5.0]];
        let frontiers = [
            t(1.0, 1.0, 2.0),
            t(5.0, 5.0, 9.0),
            t(-4.0, 0.0, 3.0),
            t(0.0, -6.0, 1.0),
            t(2.0, 2.0, 4.0),
        ];
        // Free space: each assignment costs exactly one planning call.
        let mut calls: HashMap<(usize, usize), usize> = HashMap::new();
        let got = assign(&robots, &frontiers, N2, &mut |i, j| {
            *calls.entry((i, j)).or_default() += 1;
            Some(euclid(&robots, &frontiers, i, j))
        });
        assert_eq!(got.iter().flatten().count(), 4);
        assert_eq!(calls.len(), 4, "{calls:?}");
        assert!(calls.values().all(|&c| c == 1));
        // Detours everywhere: more pairs planned, still none twice.
        let mut calls: HashMap<(usize, usize), usize> = HashMap::new();
        let got = assign(&robots, &frontiers, N2, &mut |i, j| {
            *calls.entry((i, j)).or_default() += 1;
            let d = euclid(&robots, &frontiers, i, j);
            Some(d * (1.0 + f64::from(u8::try_from((i * 7 + j * 3) % 5).unwrap())))
        });
        assert_eq!(got.iter().flatten().count(), 4);
        assert!(calls.len() > 4, "detours should force extra re-checks: {calls:?}");
        assert!(calls.values().all(|&c| c == 1), "{calls:?}");
    }

    #[test]
    fn a_bonus_keeps_the_current_frontier_until_another_is_better_by_more() {
        // Robot at the origin; frontier 0 (current) gain 10 at 2 m, frontier 1 gain 12 at 2 m.
        let robots = [[0.0, 0.0]];
        let frontiers = [t(2.0, 0.0, 10.0), t(0.0, 2.0, 12.0)];
        let u = Utility::Power { n: 1.0 };
        let mut plan = |i: usize, j: usize| Some(euclid(&robots, &frontiers, i, j));
        assert_eq!(assign(&robots, &frontiers, u, &mut plan), vec![Some(1)], "without a bonus");
        let keep = |margin: f64| {
            move |_: usize, j: usize| if j == 0 { (1.0_f64 + margin).ln() } else { 0.0 }
        };
        let mut plan = |i: usize, j: usize| Some(euclid(&robots, &frontiers, i, j));
        assert_eq!(
            assign_with_bonus(&robots, &frontiers, u, &keep(0.25), &mut plan),
            vec![Some(0)],
            "12 is less than 25 % above 10: keep frontier 0"
        );
        let mut plan = |i: usize, j: usize| Some(euclid(&robots, &frontiers, i, j));
        assert_eq!(
            assign_with_bonus(&robots, &frontiers, u, &keep(0.1), &mut plan),
            vec![Some(1)],
            "12 is more than 10 % above 10: switch"
        );
        let mut plan = |i: usize, j: usize| Some(euclid(&robots, &frontiers, i, j));
        assert_eq!(
            assign_with_bonus(&robots, &frontiers, u, &|_, _| f64::NAN, &mut plan),
            vec![Some(1)],
            "a non-finite bonus counts as none"
        );
    }

    #[test]
    fn nearest_by_path_cost_shared_and_tied() {
        let robots = [[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]];
        let frontiers = [t(2.0, 0.0, 1.0), t(-1.0, 0.0, 99.0), t(3.0, 0.0, 1.0)];
        let mut calls = 0;
        let got = nearest(&robots, &frontiers, &mut |i, j| {
            calls += 1;
            match (i, j) {
                (2, _) => None,
                // Robot 0: frontier 1 is nearer by Euclid but behind a wall.
                (0, 1) => Some(9.0),
                // Robot 1: frontiers 0 and 2 tie.
                (1, 0 | 2) => Some(1.0),
                _ => Some(euclid(&robots, &frontiers, i, j)),
            }
        });
        assert_eq!(got, vec![Some(0), Some(0), None]);
        assert_eq!(calls, 9);
    }

    #[test]
    fn random_choice_is_deterministic_and_reachable() {
        let robots = [[0.0, 0.0]; 3];
        let frontiers = [t(1.0, 0.0, 1.0), t(2.0, 0.0, 1.0), t(3.0, 0.0, 1.0), t(4.0, 0.0, 1.0)];
        // Frontier 2 unreachable for all; robot 2 reaches nothing.
        let mut cost = |i: usize, j: usize| if j == 2 || i == 2 { None } else { Some(1.0) };
        let (mut s1, mut s2) = (Pcg64::seed_from_u64(42), Pcg64::seed_from_u64(42));
        let a = random_choice(&mut s1, &robots, &frontiers, &mut cost);
        let b = random_choice(&mut s2, &robots, &frontiers, &mut cost);
        assert_eq!(a, b);
        assert_eq!(s1, s2, "the same draws advance the streams alike");
        assert_ne!(s1, Pcg64::seed_from_u64(42), "two robots drew");
        assert_eq!(a[2], None);
        // Over many draws: only reachable frontiers, and each of them.
        let mut state = Pcg64::seed_from_u64(0);
        let mut hits = [0usize; 4];
        for _ in 0..400 {
            for j in random_choice(&mut state, &robots, &frontiers, &mut cost).into_iter().flatten()
            {
                hits[j] += 1;
            }
        }
        assert_eq!(hits[2], 0);
        assert!(hits[0] > 100 && hits[1] > 100 && hits[3] > 100, "{hits:?}");
        assert_eq!(hits.iter().sum::<usize>(), 800);
    }

    /// Greedy over the fully path-planned matrix (ties: lowest robot, then frontier).
    fn greedy_full(
        nr: usize,
        nf: usize,
        u: Utility,
        frontiers: &[Target],
        cost: &dyn Fn(usize, usize) -> Option<f64>,
    ) -> Vec<Option<usize>> {
        let mut m: Vec<Option<f64>> = Vec::new();
        for i in 0..nr {
            for (j, f) in frontiers.iter().enumerate().take(nf) {
                m.push(cost(i, j).map(|d| u.score(f.gain, d)));
            }
        }
        let mut out = vec![None; nr];
        loop {
            let mut best: Option<(usize, f64)> = None;
            for (k, s) in m.iter().enumerate() {
                if let Some(s) = *s {
                    if best.is_none_or(|(_, b)| s > b) {
                        best = Some((k, s));
                    }
                }
            }
            let Some((k, _)) = best else { break };
            let (i, j) = (k / nf, k % nf);
            out[i] = Some(j);
            for jj in 0..nf {
                m[i * nf + jj] = None;
            }
            for ii in 0..nr {
                m[ii * nf + j] = None;
            }
        }
        out
    }

    proptest! {
        /// The lazy re-check equals the full greedy when paths are no shorter than Euclid;
        /// the result is a matching, maximal, and plans each pair at most once.
        #[test]
        fn lazy_equals_full_greedy(
            robots in proptest::collection::vec((0u8..8, 0u8..8), 0..5),
            frontiers in proptest::collection::vec((0u8..8, 0u8..8, 0u8..5), 0..6),
            detours in proptest::collection::vec(0u8..4, 30),
            n in 0u8..4,
            exponential in any::<bool>(),
        ) {
            let robots: Vec<[f64; 2]> =
                robots.iter().map(|&(x, y)| [f64::from(x), f64::from(y)]).collect();
            let frontiers: Vec<Target> = frontiers
                .iter()
                .map(|&(x, y, g)| t(f64::from(x), f64::from(y), f64::from(g)))
                .collect();
            let (nr, nf) = (robots.len(), frontiers.len());
            let u = if exponential {
                Utility::Exponential { lambda: f64::from(n) * 0.5 }
            } else {
                Utility::Power { n: f64::from(n) }
            };
            // Detour 0: unreachable; otherwise Euclid × (1, 1.5, 2).
            let cost = |i: usize, j: usize| match detours[i * 6 + j] {
                0 => None,
                k => Some(euclid(&robots, &frontiers, i, j) * (1.0 + f64::from(k - 1) * 0.5)),
            };
            let mut calls: HashMap<(usize, usize), usize> = HashMap::new();
            let got = assign(&robots, &frontiers, u, &mut |i, j| {
                *calls.entry((i, j)).or_default() += 1;
                cost(i, j)
            });
            prop_assert_eq!(&got, &greedy_full(nr, nf, u, &frontiers, &cost));
            prop_assert!(calls.values().all(|&c| c == 1));
            let mut taken = vec![false; nf];
            for (i, a) in got.iter().enumerate() {
                if let Some(j) = *a {
                    prop_assert!(!taken[j], "frontier {} twice", j);
                    taken[j] = true;
                    prop_assert!(cost(i, j).is_some());
                }
            }
            for (i, a) in got.iter().enumerate() {
                if a.is_none() {
                    for (j, &tk) in taken.iter().enumerate() {
                        prop_assert!(tk || cost(i, j).is_none(), "robot {} could take {}", i, j);
                    }
                }
            }
        }
    }
}
