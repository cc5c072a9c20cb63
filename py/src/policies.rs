//! The baselines as Python classes: `NearestFrontierPolicy` (one robot) and `TeamPolicy`.

use env_core::sim::Action;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{grid, Int};
use crate::errors::guard;
use crate::simulator::PySim;

/// The nearest-frontier baseline (Yamauchi) for one robot: the team policy's nearest choice,
/// re-planned every step.
#[pyclass(module = "frontier_gym._core", name = "NearestFrontierPolicy")]
pub struct PyNearestFrontier {
    inner: agents::NearestFrontier,
}

#[pymethods]
impl PyNearestFrontier {
    #[new]
    fn new() -> Self {
        Self { inner: agents::NearestFrontier::new() }
    }

    /// The action for `robot` in `sim`'s action mode: float64 `(2,)` for velocity and
    /// waypoint, an int for discrete and frontier.
    #[pyo3(signature = (sim, robot = Int(0)), text_signature = "($self, sim, robot = 0)")]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        sim: &PySim,
        robot: Int,
    ) -> PyResult<Bound<'py, PyAny>> {
        let robot = sim.robot(robot)?;
        match self.inner.act(&sim.sim()?.view(), robot) {
            Action::Velocity(v) | Action::Waypoint(v) => Ok(v.to_vec().into_pyarray(py).into_any()),
            Action::Discrete(i) | Action::Frontier(i) => Ok(i.into_pyobject(py)?.into_any()),
        }
    }

    /// The path of the last decision, float64 `(n, 2)` block centres in metres.
    fn last_path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p = self.inner.last_path();
        grid(py, p.len(), 2, p.iter().flatten().copied().collect())
    }

    /// Goals given up in this episode: reached without the frontier going away, or no
    /// progress towards them for a bounded number of steps.
    #[getter]
    fn given_up(&self) -> usize {
        self.inner.given_up()
    }
}

/// Team baselines: every step, frontier clusters assigned to robots and followed along planned
/// paths. `choice`: `"utility"` (Visser & Slamet's Algorithm 1 with `A/d^n`), `"exponential"`
/// (`A·e^(−λd)`), `"nearest"` (Yamauchi) or `"random"` (seeded); `reassign`: `"every_step"`
/// (default) or `"on_arrival"` (a robot keeps its frontier until it reaches it or it vanishes);
/// `hysteresis`: re-assigning every step, keep the current frontier unless another one's
/// utility is more than this fraction higher; `gain`: `"estimate"` (each cluster's A(f),
/// default) or `"revealed"` (privileged: the area a visit to its goal would truly reveal,
/// `Simulator.revealed_area`, read from the ground truth; a teacher, not a baseline);
/// `share_frontiers`: with the utility choices, robots left without a frontier (more robots
/// than frontiers) are assigned again among all of them (default), not left idle as
/// Algorithm 1 is published; `record_costs`: each decision also records every robot's route
/// cost to every cluster, for `path_costs` (it changes no decision).
#[pyclass(module = "frontier_gym._core", name = "TeamPolicy")]
pub struct PyTeamPolicy {
    inner: agents::FrontierTeam,
    revealed: bool,
}

#[pymethods]
impl PyTeamPolicy {
    #[new]
    #[pyo3(signature = (choice = "utility", n = 1.0, lam = 0.5, seed = Int(0), reassign = "every_step", hysteresis = 0.0, gain = "estimate", share_frontiers = true, record_costs = false), text_signature = "(choice = \"utility\", n = 1.0, lam = 0.5, seed = 0, reassign = \"every_step\", hysteresis = 0.0, gain = \"estimate\", share_frontiers = True, record_costs = False)")]
    #[allow(clippy::too_many_arguments)] // the keyword arguments of the Python constructor
    fn new(
        choice: &str,
        n: f64,
        lam: f64,
        seed: Int,
        reassign: &str,
        hysteresis: f64,
        gain: &str,
        share_frontiers: bool,
        record_costs: bool,
    ) -> PyResult<Self> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(PyValueError::new_err(format!("{name} must be a finite number ≥ 0, got {v}")))
            }
        };
        let seed = seed.within("seed", 0, u64::MAX)?;
        let choice = match choice {
            "utility" => agents::Choice::Utility(agents::Utility::Power { n: finite("n", n)? }),
            "exponential" => agents::Choice::Utility(agents::Utility::Exponential { lambda: finite("lam", lam)? }),
            "nearest" => agents::Choice::Nearest,
            "random" => agents::Choice::Random(seed),
            other => {
                return Err(PyValueError::new_err(format!(
                    "choice must be one of 'utility', 'exponential', 'nearest', 'random', got {other:?}"
                )))
            }
        };
        let mut inner = agents::FrontierTeam::new(choice);
        inner.hysteresis = finite("hysteresis", hysteresis)?;
        inner.share_frontiers = share_frontiers;
        inner.record_costs = record_costs;
        inner.on_arrival = match reassign {
            "every_step" => false,
            "on_arrival" => true,
            other => {
                return Err(PyValueError::new_err(format!(
                    "reassign must be 'every_step' or 'on_arrival', got {other:?}"
                )))
            }
        };
        let revealed = match gain {
            "estimate" => false,
            "revealed" => true,
            other => {
                return Err(PyValueError::new_err(format!(
                    "gain must be 'estimate' (the clusters' A(f)) or 'revealed' (the truth's), got {other:?}"
                )))
            }
        };
        Ok(Self { inner, revealed })
    }

    /// One action per robot in `sim`'s action mode: float64 `(robots, 2)` for velocity and
    /// waypoint, int64 `(robots,)` for discrete and frontier.
    ///
    /// `gains`: one value per frontier cluster of the team map (`sim.frontier_clusters()`, in
    /// its order), replacing each cluster's A(f) in the utility (a learned gain, or a
    /// privileged teacher's `sim.revealed_area` of the goals); None: the clusters' own.
    #[pyo3(signature = (sim, gains = None))]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        sim: &PySim,
        gains: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        sim.robot(Int(0))?;
        if let Some(g) = &gains {
            let view = sim.sim()?.view();
            if view.map_count() != 1 {
                return Err(PyValueError::new_err(
                    "gains replace the clusters' A(f) of one team map: not with map.sharing = \"individual\" or \"comm_range\"",
                ));
            }
            let clusters = view.clusters_of(0).as_slice().len();
            if g.len() != clusters {
                return Err(PyValueError::new_err(format!(
                    "gains must hold one value per frontier cluster ({clusters}), got {}",
                    g.len()
                )));
            }
            if let Some(bad) = g.iter().find(|v| !v.is_finite() || **v < 0.0) {
                return Err(PyValueError::new_err(format!(
                    "gains must be finite areas ≥ 0 (m²), got {bad}"
                )));
            }
        }
        let gains = match gains {
            Some(g) => Some(g),
            None if self.revealed => {
                let view = sim.sim()?.view();
                if view.map_count() != 1 {
                    return Err(PyValueError::new_err(
                        "gain = 'revealed' scores the clusters of one team map: not with map.sharing = \"individual\" or \"comm_range\"",
                    ));
                }
                let goals: Vec<[f64; 2]> =
                    view.clusters_of(0).as_slice().iter().map(|c| c.goal).collect();
                let sim = sim.sim()?;
                Some(guard(|| sim.revealed_area(0, &goals))?)
            }
            None => None,
        };
        self.inner.gains = gains;
        let actions = self.inner.act(&sim.sim()?.view());
        if matches!(actions.first(), Some(Action::Discrete(_) | Action::Frontier(_))) {
            let v: Vec<i64> = actions
                .iter()
                .map(|a| match a {
                    Action::Discrete(i) | Action::Frontier(i) => *i,
                    Action::Velocity(_) | Action::Waypoint(_) => 0,
                })
                .collect();
            return Ok(v.into_pyarray(py).into_any());
        }
        let v: Vec<f64> = actions
            .iter()
            .flat_map(|a| match a {
                Action::Velocity(v) | Action::Waypoint(v) => *v,
                Action::Discrete(_) | Action::Frontier(_) => [0.0; 2],
            })
            .collect();
        Ok(grid(py, actions.len(), 2, v).into_any())
    }

    /// The cluster index (into `Simulator.frontier_clusters()`) of each robot at the last
    /// decision, or None.
    fn last_assignment(&self) -> Vec<Option<usize>> {
        self.inner.last_assignment.clone()
    }

    /// Goals given up in this episode: no progress towards them for a bounded number of steps.
    #[getter]
    fn given_up(&self) -> usize {
        self.inner.given_up()
    }

    /// With `record_costs = True`: the route cost (m, the utility's d) from `robot` to each frontier
    /// cluster of its map at the last decision, in `Simulator.frontier_clusters(robot)`
    /// order; None where it reaches none. Empty before a recorded decision.
    #[pyo3(signature = (robot = Int(0)), text_signature = "($self, robot = 0)")]
    fn path_costs(&self, robot: Int) -> PyResult<Vec<Option<f64>>> {
        let r = usize::from(robot.within("robot", 0u16, u16::MAX)?);
        Ok(self.inner.last_costs.get(r).cloned().unwrap_or_default())
    }
}
