//! Long native work watched from Python: run on a worker thread with the GIL released, while
//! the calling thread looks at Ctrl-C, at interrupts asked for from any thread, and reports
//! progress every 20 ms.

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::cell::Cell;
use std::ffi::{c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

use crate::errors::SuspensionError;

/// How often the calling thread looks at signals and progress.
const LOOK_EVERY: Duration = Duration::from_millis(20);

/// How many interrupts were asked for (`interrupt()`, called by the library's SIGINT handler
/// in the main thread): a call that began before the count moved stops at its next look,
/// whichever thread it runs in.
static INTERRUPTS: AtomicU64 = AtomicU64::new(0);

/// Stops every long native call under way in any thread at its next look (within 20 ms):
/// it raises KeyboardInterrupt. Calls that begin afterwards run.
#[pyfunction]
pub(crate) fn interrupt() {
    INTERRUPTS.fetch_add(1, Ordering::SeqCst);
}

thread_local! {
    /// (depth, interrupt count at the outermost `begin_call`) of the library calls under way
    /// in this thread: a native call inside one is interrupted by any interrupt since the
    /// library call began, not only since the native call did.
    static CALL: Cell<(u64, u64)> = const { Cell::new((0, 0)) };
}

/// A library call begins in this thread (its Python preparation included): interrupts from
/// now on stop the native calls it makes. Calls nest; the outermost one counts.
#[pyfunction]
pub(crate) fn begin_call() {
    CALL.with(|call| {
        let (depth, since) = call.get();
        let since = if depth == 0 {
            INTERRUPTS.load(Ordering::SeqCst)
        } else {
            since
        };
        call.set((depth + 1, since));
    });
}

/// The library call begun by the matching `begin_call` ends.
#[pyfunction]
pub(crate) fn end_call() {
    CALL.with(|call| {
        let (depth, since) = call.get();
        call.set((depth.saturating_sub(1), since));
    });
}

/// KeyboardInterrupt if an interrupt was asked for since the library call under way in this
/// thread began: for a long call's own loop between native calls.
#[pyfunction]
pub(crate) fn check_interrupted() -> PyResult<()> {
    Interrupts::now().check()
}

/// Installs the library's SIGINT handler (`suspension.interrupts.install`) from the main
/// thread at its next look at pending calls: for a library imported first from another thread,
/// where no signal handler can be set.
#[pyfunction]
pub(crate) fn install_in_main_thread() -> PyResult<()> {
    // SAFETY: Py_AddPendingCall may be called from any thread, with or without the GIL; the
    // function is 'static and its argument unused.
    let status =
        unsafe { pyo3::ffi::Py_AddPendingCall(Some(install_handler), std::ptr::null_mut()) };
    if status != 0 {
        return Err(SuspensionError::new_err(
            "could not schedule the SIGINT handler's installation in the main thread",
        ));
    }
    Ok(())
}

/// The pending call of [`install_in_main_thread`], run by the main thread with the GIL held.
extern "C" fn install_handler(_: *mut c_void) -> c_int {
    Python::attach(|py| {
        let installed = py
            .import("suspension.interrupts")
            .and_then(|m| m.call_method0("install"));
        if let Err(e) = installed {
            e.print(py);
        }
    });
    0
}

/// The interrupt count when a call began: the call is interrupted once it moves.
pub(crate) struct Interrupts {
    seen: u64,
}

impl Interrupts {
    /// The count when the library call under way in this thread began, else the count now.
    pub(crate) fn now() -> Self {
        let (depth, since) = CALL.with(Cell::get);
        Interrupts {
            seen: if depth > 0 {
                since
            } else {
                INTERRUPTS.load(Ordering::SeqCst)
            },
        }
    }

    /// Whether the count moved since [`Interrupts::now`].
    pub(crate) fn moved(&self) -> bool {
        INTERRUPTS.load(Ordering::SeqCst) != self.seen
    }

    /// KeyboardInterrupt if an interrupt was asked for since [`Interrupts::now`].
    pub(crate) fn check(&self) -> PyResult<()> {
        if !self.moved() {
            return Ok(());
        }
        Err(PyKeyboardInterrupt::new_err(
            "interrupted: KeyboardInterrupt in the main thread (or suspension.interrupt())",
        ))
    }
}

/// The counters a watched job shares with its watcher.
pub(crate) struct Progress {
    /// Units of work finished so far.
    pub finished: AtomicUsize,
    /// Set by the watcher on Ctrl-C or a failing callback; the job stops at its next check.
    pub cancel: AtomicBool,
}

impl Progress {
    pub(crate) fn new() -> Self {
        Progress {
            finished: AtomicUsize::new(0),
            cancel: AtomicBool::new(false),
        }
    }
}

/// Runs `work(&progress)` on a worker thread with the GIL released, calling
/// `callback(done, total)` when the finished count moves and `total, total` at the end. A
/// signal (KeyboardInterrupt), an interrupt asked for from any thread (`interrupt()`) or a
/// callback's exception cancels the work and is raised; a panic in the work is a
/// SuspensionError.
pub(crate) fn watched<T: Send>(
    py: Python<'_>,
    total: usize,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Progress) -> T + Send,
) -> PyResult<T> {
    let progress = Progress::new();
    let interrupts = Interrupts::now();
    let callback = callback.map(|c| c.clone().unbind());
    let mut raised: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            // the worker says when it ends, so a short job returns at once
            let (ended, end) = channel::<()>();
            let shared = &progress;
            let worker = scope.spawn(move || {
                let out = catch_unwind(AssertUnwindSafe(|| work(shared)));
                drop(ended);
                out
            });
            let mut reported = usize::MAX;
            while end.recv_timeout(LOOK_EVERY) == Err(RecvTimeoutError::Timeout) {
                let done = progress.finished.load(Ordering::Relaxed);
                let report = (done != reported).then_some(done);
                if let Err(e) = look(&interrupts, callback.as_ref(), report, total) {
                    progress.cancel.store(true, Ordering::Relaxed);
                    raised.get_or_insert(e);
                }
                reported = done;
            }
            worker.join()
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let Ok(Ok(out)) = outcome else {
        return Err(SuspensionError::new_err(
            "internal error in the native core: a worker panicked",
        ));
    };
    if let Some(cb) = &callback {
        cb.call1(py, (total, total))?;
    }
    Ok(out)
}

/// One look from the watcher: pending signals and interrupts, then the progress callback if
/// `done` moved.
fn look(
    interrupts: &Interrupts,
    callback: Option<&Py<PyAny>>,
    done: Option<usize>,
    total: usize,
) -> PyResult<()> {
    Python::attach(|py| {
        py.check_signals()?;
        interrupts.check()?;
        if let (Some(cb), Some(done)) = (callback, done) {
            cb.call1(py, (done, total))?;
        }
        Ok(())
    })
}
