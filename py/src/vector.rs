//! `VectorSimulator`: many single-robot worlds stepped in one call into numpy buffers.

use env_core::batch::{BatchBuffers, Command, SimBatch, MAX_THREADS};
use env_core::render::RenderOptions;
use env_core::sim::{Dtype, FieldSpec, INFO};
use env_core::Config;
use numpy::ndarray::Dimension;
use numpy::{
    Element, PyArray, PyArray1, PyArray2, PyArray3, PyArray4, PyArrayDyn, PyArrayMethods,
    PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use agents::navigation::GridNavigator;

use crate::convert::{grid, Int};
use crate::errors::{guard, ConfigError};
use crate::layout::layout_list;
use crate::lending::{self, detached, Held};
use crate::render::image_array;
use crate::{actions, pickling, scenarios};

/// Many single-robot worlds stepped in parallel in Rust, with the GIL released, into numpy
/// buffers allocated once (`buffers()` returns the same arrays every call).
#[pyclass(module = "frontier_gym._core", name = "VectorSimulator")]
pub struct PyVecSim {
    inner: Held<SimBatch>,
    map: Py<PyArray4<u8>>,
    global_map: Py<PyArray4<u8>>,
    frontiers: Py<PyArray3<f32>>,
    state: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    /// The `float64` info fields of the layout, in order: `(n,)` or `(n, robots)`.
    info_floats: Vec<(&'static str, Py<PyArrayDyn<f64>>)>,
    /// The `int64` info fields of the layout, in order: `(n,)`.
    info_ints: Vec<(&'static str, Py<PyArrayDyn<i64>>)>,
}

/// The shape of a batch's buffer for an info field: `(n,)` plus the field's own shape.
fn info_shape(n: usize, field: &FieldSpec) -> Vec<usize> {
    std::iter::once(n).chain(field.shape.iter().copied()).collect()
}

#[pymethods]
impl PyVecSim {
    /// `num_envs` worlds of one scenario (name or path, with overrides), stepped on `threads`
    /// threads (0: one per core).
    #[new]
    #[pyo3(signature = (config = "office", num_envs = Int(1), threads = Int(0), overrides = None), text_signature = "(config = \"office\", num_envs = 1, threads = 0, overrides = None)")]
    fn new(
        py: Python<'_>,
        config: &str,
        num_envs: Int,
        threads: Int,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (num_envs, threads) =
            (num_envs.at_least("num_envs", 1)?, threads.within("threads", 0, MAX_THREADS as u64));
        // The core's kind of error for a thread count out of range.
        let threads = threads.map_err(|e| ConfigError::new_err(e.value(py).to_string()))?;
        // At most MAX_THREADS: it fits.
        let threads = usize::try_from(threads).unwrap_or(MAX_THREADS);
        Self::build(py, &scenarios::load_config(config, overrides)?, num_envs, threads)
    }

    /// Pickling: the configuration, the number of worlds and threads. A copy is a fresh
    /// `VectorSimulator` of the same worlds (reset it); unlike `Simulator`, running episodes are
    /// not carried over.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let state = pickling::batch_state(slf.py(), lending::borrow(slf)?.batch()?)?;
        Ok((slf.getattr("_from_state")?, (state,)))
    }

    /// The `VectorSimulator` a pickled state describes (see `__reduce__`).
    #[staticmethod]
    fn _from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let (config, num_envs, threads) = pickling::batch_parts(state)?;
        Self::build(py, &config, num_envs, threads)
    }

    /// The output arrays: `map`, `global_map`, `frontiers`, `state`, `reward`, `terminated`,
    /// `truncated`, and `info`, a dict of one array per info field of `layout()` (`(n,)`, or
    /// `(n, robots)` for per-robot fields). Overwritten by every call.
    fn buffers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("map", self.map.bind(py))?;
        d.set_item("global_map", self.global_map.bind(py))?;
        d.set_item("frontiers", self.frontiers.bind(py))?;
        d.set_item("state", self.state.bind(py))?;
        d.set_item("reward", self.reward.bind(py))?;
        d.set_item("terminated", self.terminated.bind(py))?;
        d.set_item("truncated", self.truncated.bind(py))?;
        // In layout order, whatever the dtype.
        let info = PyDict::new(py);
        let (mut floats, mut ints) = (self.info_floats.iter(), self.info_ints.iter());
        for field in &INFO {
            let array = if field.dtype == Dtype::I64 {
                ints.next().map(|(_, a)| a.bind(py).clone().into_any())
            } else {
                floats.next().map(|(_, a)| a.bind(py).clone().into_any())
            };
            if let Some(array) = array {
                info.set_item(field.name, array)?;
            }
        }
        d.set_item("info", info)?;
        Ok(d)
    }

    /// The action, observation arrays and info fields of one world (see `Simulator.layout`).
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        layout_list(py, &self.first()?.layout())
    }

    /// The maps of the dataset folder any world skipped because they did not load
    /// (`world.skip_bad_maps`): `(path, error)` pairs, each map once, by world then in the
    /// order met (see `Simulator.skipped_maps`).
    fn skipped_maps(&self) -> PyResult<Vec<(std::path::PathBuf, String)>> {
        let mut all: Vec<(std::path::PathBuf, String)> = Vec::new();
        for (path, error) in self.batch()?.sims().iter().flat_map(env_core::Sim::skipped_maps) {
            if !all.iter().any(|(p, _)| p == path) {
                all.push((path.clone(), error.clone()));
            }
        }
        Ok(all)
    }

    /// Number of worlds.
    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.batch()?.len())
    }
    /// Threads the worlds are stepped on.
    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(self.batch()?.threads())
    }
    /// `"velocity"`, `"discrete"`, `"frontier"` or `"waypoint"`.
    #[getter]
    fn action_mode(&self) -> PyResult<&'static str> {
        Ok(scenarios::action_mode(self.first()?.config()))
    }
    /// Rows K of the frontier table: the size of the `frontier` action space.
    #[getter]
    fn max_frontiers(&self) -> PyResult<usize> {
        Ok(scenarios::max_frontiers(self.first()?.config()))
    }
    /// Names of the discrete actions, in index order.
    #[getter]
    #[allow(clippy::unused_self)] // a property of the environment, like the others
    fn discrete_actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, scenarios::discrete_actions())
    }

    /// The `frontier` action masks of every world: bool `(n, K)` (see
    /// `Simulator.action_mask`); all false for a world that needs a reset.
    fn action_masks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let k = scenarios::max_frontiers(self.first()?.config());
        let v: Vec<bool> = self
            .batch()?
            .sims()
            .iter()
            .flat_map(|s| s.action_mask(0).unwrap_or_else(|_| vec![false; k]))
            .collect();
        Ok(grid(py, self.batch()?.len(), k, v))
    }

    /// One call for all worlds: world `i` steps with `actions[i]` (one action per world in
    /// the action mode, as `Simulator.step` takes per robot), except where `reset_mask[i]`
    /// (then it starts an episode from `reset_seeds[i]`, uint64, and its action is ignored)
    /// or `skip_mask[i]` (left alone, its rows not written). Masks are bool `(n,)`.
    #[pyo3(signature = (actions, reset_seeds = None, reset_mask = None, skip_mask = None))]
    fn step(
        slf: &Bound<'_, Self>,
        actions: &Bound<'_, PyAny>,
        reset_seeds: Option<PyReadonlyArray1<'_, u64>>,
        reset_mask: Option<PyReadonlyArray1<'_, bool>>,
        skip_mask: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        // No borrow is held while the actions are read: reading them may run Python code,
        // and so other threads.
        let (n, mode, max_frontiers) = {
            let this = lending::borrow(slf)?;
            let config = this.first()?.config();
            (this.batch()?.len(), config.action.mode, config.observation.max_frontiers)
        };
        let rows = actions::Rows::Each(n, "world");
        let acts = actions::actions_from(actions, mode, rows, max_frontiers)?;
        let resets = lending::borrow(slf)?.resets(reset_seeds.as_ref(), reset_mask.as_ref())?;
        let skip = mask_of("skip_mask", skip_mask.as_ref(), n)?;
        let mut commands = Vec::with_capacity(n);
        for (i, &a) in acts.iter().enumerate() {
            commands.push(match (resets[i], skip.as_ref().is_some_and(|m| m[i])) {
                (Some(_), true) => {
                    return Err(PyValueError::new_err(format!(
                        "world {i} is in both reset_mask and skip_mask; choose one"
                    )))
                }
                (Some(seed), false) => Command::Reset(seed),
                (None, true) => Command::Skip,
                (None, false) => Command::Step(a),
            });
        }
        // Release the arguments: one of them may be a view of a buffer the step writes.
        drop((reset_seeds, reset_mask, skip_mask));
        Self::run(slf, &commands)
    }

    /// Start new episodes: world `i` from `seeds[i]` (uint64 `(n,)`, any value in
    /// [0, 2**64)) where `mask[i]` (bool `(n,)`; default: every world); the others are left
    /// alone.
    #[pyo3(signature = (seeds, mask = None))]
    fn reset(
        slf: &Bound<'_, Self>,
        seeds: PyReadonlyArray1<'_, u64>,
        mask: Option<PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<()> {
        let resets = lending::borrow(slf)?.resets(Some(&seeds), mask.as_ref())?;
        let commands: Vec<Command> =
            resets.into_iter().map(|r| r.map_or(Command::Skip, Command::Reset)).collect();
        drop((seeds, mask));
        Self::run(slf, &commands)
    }

    /// RGB image uint8 `(h, w, 3)` of world `i`, north up.
    #[pyo3(signature = (i, show_truth = false))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        show_truth: bool,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let sim = self
            .batch()?
            .sims()
            .get(i)
            .ok_or_else(|| PyValueError::new_err(format!("world index {i} out of range")))?;
        image_array(py, sim.render(RenderOptions { show_truth, ..RenderOptions::default() }))
    }
}

/// A bool `(n,)` mask's values, checked for length.
fn mask_of(
    name: &str,
    mask: Option<&PyReadonlyArray1<'_, bool>>,
    n: usize,
) -> PyResult<Option<Vec<bool>>> {
    let Some(mask) = mask else { return Ok(None) };
    if mask.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name} must be a bool array of shape ({n},), got shape {}",
            actions::shape_text(mask.shape())
        )));
    }
    Ok(Some(mask.as_array().to_vec()))
}

/// The worlds a `VectorSimulator` holds.
fn held(sim: &mut PyVecSim) -> &mut Held<SimBatch> {
    &mut sim.inner
}

impl PyVecSim {
    /// World 0, whose configuration and layout every world shares.
    fn first(&self) -> PyResult<&env_core::Sim> {
        Ok(&self.batch()?.sims()[0])
    }

    /// The worlds, or a `StateError` while another thread's call works on them.
    fn batch(&self) -> PyResult<&SimBatch> {
        self.inner.get()
    }

    fn build(py: Python<'_>, config: &Config, num_envs: usize, threads: usize) -> PyResult<Self> {
        let mut inner = py.detach(|| guard(|| SimBatch::new(config, num_envs, threads)))?;
        inner.set_navigators(|| Box::new(GridNavigator::new()));
        let s = inner.shape();
        let n = num_envs;
        let layout = inner.sims()[0].layout();
        let (mut info_floats, mut info_ints) = (Vec::new(), Vec::new());
        for f in &layout.info {
            let shape = info_shape(n, f);
            if f.dtype == Dtype::I64 {
                info_ints.push((f.name, zeros::<i64, _>(py, &shape)?.unbind()));
            } else {
                info_floats.push((f.name, zeros::<f64, _>(py, &shape)?.unbind()));
            }
        }
        Ok(Self {
            map: zeros(py, &[n, s.map[0], s.map[1], s.map[2]])?.unbind(),
            global_map: zeros(py, &[n, s.global_map[0], s.global_map[1], s.global_map[2]])?
                .unbind(),
            frontiers: zeros(py, &[n, s.frontiers[0], s.frontiers[1]])?.unbind(),
            state: zeros(py, &[n, s.state])?.unbind(),
            reward: zeros(py, &[n])?.unbind(),
            terminated: zeros(py, &[n])?.unbind(),
            truncated: zeros(py, &[n])?.unbind(),
            info_floats,
            info_ints,
            inner: Held::new(inner, "VectorSimulator"),
        })
    }

    /// The seed each world resets with, if it does: `seeds[i]` where `mask[i]` (every world
    /// when no mask is given but seeds are).
    fn resets(
        &self,
        seeds: Option<&PyReadonlyArray1<'_, u64>>,
        mask: Option<&PyReadonlyArray1<'_, bool>>,
    ) -> PyResult<Vec<Option<u64>>> {
        let n = self.batch()?.len();
        let mask = mask_of("reset_mask", mask, n)?;
        let Some(seeds) = seeds else {
            if mask.is_some_and(|m| m.contains(&true)) {
                return Err(PyValueError::new_err(
                    "reset_mask selects worlds to reset but no reset_seeds were given",
                ));
            }
            return Ok(vec![None; n]);
        };
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset seeds must be a uint64 array of shape ({n},), got shape {}",
                actions::shape_text(seeds.shape())
            )));
        }
        let seeds = seeds.as_array();
        Ok((0..n).map(|i| mask.as_ref().is_none_or(|m| m[i]).then_some(seeds[i])).collect())
    }

    fn run(slf: &Bound<'_, Self>, commands: &[Command]) -> PyResult<()> {
        let py = slf.py();
        // The buffers' handles, so that no borrow of `self` is held while the worlds step.
        let this = lending::borrow(slf)?;
        let (map, global, frontiers, state) = (
            this.map.clone_ref(py),
            this.global_map.clone_ref(py),
            this.frontiers.clone_ref(py),
            this.state.clone_ref(py),
        );
        let (reward, terminated, truncated) = (
            this.reward.clone_ref(py),
            this.terminated.clone_ref(py),
            this.truncated.clone_ref(py),
        );
        let floats: Vec<_> = this.info_floats.iter().map(|(_, a)| a.clone_ref(py)).collect();
        let ints: Vec<_> = this.info_ints.iter().map(|(_, a)| a.clone_ref(py)).collect();
        drop(this);
        // `try_readwrite`: a buffer still borrowed (passed back in as an argument) is an
        // error, not a panic.
        let mut map = map.bind(py).try_readwrite()?;
        let mut global = global.bind(py).try_readwrite()?;
        let mut frontiers = frontiers.bind(py).try_readwrite()?;
        let mut state = state.bind(py).try_readwrite()?;
        let mut reward = reward.bind(py).try_readwrite()?;
        let mut terminated = terminated.bind(py).try_readwrite()?;
        let mut truncated = truncated.bind(py).try_readwrite()?;
        let mut floats =
            floats.iter().map(|a| a.bind(py).try_readwrite()).collect::<Result<Vec<_>, _>>()?;
        let mut ints =
            ints.iter().map(|a| a.bind(py).try_readwrite()).collect::<Result<Vec<_>, _>>()?;
        let mut out = BatchBuffers {
            map: map.as_slice_mut()?,
            global_map: global.as_slice_mut()?,
            frontiers: frontiers.as_slice_mut()?,
            state: state.as_slice_mut()?,
            reward: reward.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            info_floats: floats.iter_mut().map(|a| a.as_slice_mut()).collect::<Result<_, _>>()?,
            info_ints: ints.iter_mut().map(|a| a.as_slice_mut()).collect::<Result<_, _>>()?,
        };
        detached(slf, held, |batch| batch.step(commands, &mut out))
    }
}

/// A zero-filled array of `shape` made by `numpy.zeros`, so that an allocation that fails is
/// numpy's `MemoryError` (numpy's C allocation from Rust would end in a panic).
fn zeros<'py, T: Element, D: Dimension>(
    py: Python<'py>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArray<T, D>>> {
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("zeros", (PyTuple::new(py, shape)?, numpy::dtype::<T>(py)))?;
    Ok(array.cast_into::<PyArray<T, D>>()?)
}
