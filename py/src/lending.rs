//! The Rust value a Python object holds, lent out of it while a call works without the GIL.
//!
//! A call that releases the GIL (`step`, `reset`, …) takes the value out of its object first
//! and puts it back after, so no borrow of the object is held while other threads run. A
//! second thread calling the object meanwhile finds the value away and gets a `StateError`
//! saying the object is in use by another thread, where pyo3's borrow check would give a bare
//! `RuntimeError: Already borrowed`. The objects are, like Gymnasium environments, for one
//! thread at a time; nothing waits for the value (a lock would also make a forgotten
//! cross-thread use slow instead of visible).

use env_core::CoreError;
use pyo3::prelude::*;
use pyo3::pyclass::boolean_struct::False;
use pyo3::{PyClass, PyTypeInfo};

use crate::errors::{guard, StateError};

/// A value owned by a Python object, absent while a call that released the GIL works on it.
pub struct Held<T> {
    value: Option<T>,
    /// The Python class name, for the message.
    class: &'static str,
}

impl<T> Held<T> {
    /// `value`, held by an object of the Python class `class`.
    pub fn new(value: T, class: &'static str) -> Self {
        Self { value: Some(value), class }
    }

    /// The value, or a `StateError` while another thread's call works on it.
    pub fn get(&self) -> PyResult<&T> {
        self.value.as_ref().ok_or_else(|| self.in_use())
    }

    fn in_use(&self) -> PyErr {
        in_use(self.class)
    }
}

/// The error of a call on an object of class `class` while another thread's call works on it.
fn in_use(class: &str) -> PyErr {
    StateError::new_err(format!(
        "this {class} is in use by another thread (a call on it, such as step() or \
             reset(), is running there): a {class} is for one thread at a time; give each \
             thread its own, or hold a lock around every call"
    ))
}

/// Run `work` on the value `field` selects in `object`, with the GIL released and no borrow
/// of `object` held (see the module docs); a panic in `work` becomes an `InternalError`, and
/// the value is put back whatever `work` returns.
pub fn detached<C, T, R, F>(
    object: &Bound<'_, C>,
    field: fn(&mut C) -> &mut Held<T>,
    work: F,
) -> PyResult<R>
where
    C: PyClass<Frozen = False> + PyTypeInfo,
    T: Send,
    R: Send,
    F: FnOnce(&mut T) -> Result<R, CoreError> + Send,
{
    let mut value = {
        // A borrow held by another thread is as much "in use" as a value lent out.
        let Ok(mut borrowed) = object.try_borrow_mut() else {
            return Err(in_use(C::NAME));
        };
        let held = field(&mut borrowed);
        held.value.take().ok_or_else(|| held.in_use())?
    };
    let result = object.py().detach(|| guard(|| work(&mut value)));
    // Only this call can put the value back (every other finds it away), but another thread
    // may hold a short borrow of the object right now: wait for it, without the GIL.
    loop {
        if let Ok(mut borrowed) = object.try_borrow_mut() {
            field(&mut borrowed).value = Some(value);
            break;
        }
        object.py().detach(std::thread::yield_now);
    }
    result
}

/// A shared borrow of `object`, or the in-use error while another thread holds a mutable one.
pub fn borrow<'py, C: PyClass + PyTypeInfo>(object: &Bound<'py, C>) -> PyResult<PyRef<'py, C>> {
    object.try_borrow().map_err(|_| in_use(C::NAME))
}
