//! Actions from Python values: one conversion for every action mode and both simulator
//! classes, with one-line messages that say what was wrong and what is allowed. Ranges and
//! finiteness are checked by the core (`Action::checked`), once, for the rows that step.

use env_core::config::ActionMode;
use env_core::sim::{Action, DISCRETE_ACTIONS};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::ActionError;

/// How many actions a call takes: one per robot or world, or one robot's action alone.
#[derive(Debug, Clone, Copy)]
pub enum Rows<'a> {
    /// `n` actions, one per `unit` ("robot" or "world"), along a leading axis.
    Each(usize, &'a str),
    /// One robot's action, without the leading axis.
    One,
}

impl Rows<'_> {
    fn count(self) -> usize {
        match self {
            Rows::Each(n, _) => n,
            Rows::One => 1,
        }
    }
}

/// What the actions of `mode` look like.
fn expected(mode: ActionMode, rows: Rows<'_>, frontier_rows: usize) -> String {
    let pair = |meaning: &str| match rows {
        Rows::Each(n, unit) => {
            format!("two numbers in [-1, 1] ({meaning}), one action per {unit}: shape ({n}, 2)")
        }
        Rows::One => format!("two numbers in [-1, 1] ({meaning}): shape (2,)"),
    };
    let index = |len: usize, meaning: &str| match rows {
        Rows::Each(n, unit) => {
            format!("integers in [0, {len}) ({meaning}), one action per {unit}: shape ({n},)")
        }
        Rows::One => format!("an integer in [0, {len}) ({meaning})"),
    };
    match mode {
        ActionMode::Velocity => pair("forward speed and turn rate as fractions of the limits"),
        ActionMode::Waypoint => {
            pair("a point in the robot's frame as fractions of the lidar range")
        }
        ActionMode::Discrete => {
            let names: Vec<_> = DISCRETE_ACTIONS.iter().map(|(n, _)| *n).collect();
            index(DISCRETE_ACTIONS.len(), &names.join(", "))
        }
        ActionMode::Frontier => index(frontier_rows, "rows of the frontier table"),
    }
}

/// A short description of a rejected value.
fn describe(value: &Bound<'_, PyAny>) -> String {
    let text = value.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string());
    // One line: array reprs wrap.
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    if text.chars().count() > 60 {
        format!("{}…", text.chars().take(60).collect::<String>())
    } else {
        text
    }
}

/// `value` as actions of `mode`: float64 `(n, 2)` for `velocity` and `waypoint`, integers
/// `(n,)` for `discrete` and `frontier` (`(2,)` and `()` for [`Rows::One`]). Array-likes
/// are converted by numpy; a value it cannot convert, a wrong shape or a non-integer dtype
/// is an `ActionError`.
pub fn actions_from(
    value: &Bound<'_, PyAny>,
    mode: ActionMode,
    rows: Rows<'_>,
    frontier_rows: usize,
) -> PyResult<Vec<Action>> {
    let py = value.py();
    let fail = |got: String| {
        let (what, be) = match rows {
            Rows::Each(..) => ("actions", "must be"),
            Rows::One => ("action", "must be"),
        };
        ActionError::new_err(format!(
            "{} {what} {be} {}; got {got}",
            mode.name(),
            expected(mode, rows, frontier_rows)
        ))
    };
    let n = rows.count();
    let (pair_shape, index_shape): (&[usize], &[usize]) = match rows {
        Rows::Each(..) => (&[n, 2], &[n]),
        Rows::One => (&[2], &[]),
    };
    let np = py.import("numpy")?;
    // numpy converts bools, complex numbers, strings and masked arrays without complaint
    // (dropping imaginary parts and masks): only real numbers are actions.
    if value.is_instance(&np.getattr("ma")?.getattr("MaskedArray")?)? {
        return Err(fail(format!("a masked array {}", describe(value))));
    }
    let array = np.call_method1("asarray", (value,)).map_err(|_| fail(describe(value)))?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    match mode {
        ActionMode::Velocity | ActionMode::Waypoint => {
            if !matches!(kind.as_str(), "f" | "i" | "u") {
                return Err(fail(format!("{dtype} {}", describe(value))));
            }
            if shape != pair_shape {
                return Err(fail(format!("shape {}", shape_text(&shape))));
            }
            let array = array.call_method1("astype", ("float64",))?;
            let array = array.cast_into::<PyArrayDyn<f64>>()?.readonly();
            let make =
                if mode == ActionMode::Velocity { Action::Velocity } else { Action::Waypoint };
            // Row-major values, two per action, whatever the leading axis (checked above).
            let values: Vec<f64> = array.as_array().iter().copied().collect();
            Ok(values.chunks_exact(2).map(|p| make([p[0], p[1]])).collect())
        }
        ActionMode::Discrete | ActionMode::Frontier => {
            if !matches!(kind.as_str(), "i" | "u") {
                return Err(fail(format!("{dtype} {}", describe(value))));
            }
            if shape != index_shape {
                return Err(fail(format!("shape {}", shape_text(&shape))));
            }
            let make =
                if mode == ActionMode::Discrete { Action::Discrete } else { Action::Frontier };
            let indices: Vec<i64> = if kind == "u" {
                let v = array.call_method1("astype", ("uint64",))?;
                let v = v.cast_into::<PyArrayDyn<u64>>()?.readonly();
                let v = v.as_array();
                // Beyond i64 is out of every range; name the value given, not a saturated one.
                if let Some(big) = v.iter().find(|&&u| i64::try_from(u).is_err()) {
                    return Err(fail(big.to_string()));
                }
                v.iter().map(|&u| i64::try_from(u).unwrap_or(i64::MAX)).collect()
            } else {
                let v = array.call_method1("astype", ("int64",))?;
                let v = v.cast_into::<PyArrayDyn<i64>>()?.readonly();
                v.as_array().iter().copied().collect()
            };
            Ok(indices.into_iter().map(make).collect())
        }
    }
}

/// A shape as Python prints it: `(3,)`, `(2, 2)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!("({})", shape.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")),
    }
}
