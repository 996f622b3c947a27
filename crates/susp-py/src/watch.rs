//! Long native work watched from Python: run on a worker thread with the GIL released, while
//! the calling thread looks at Ctrl-C, at interrupts asked for from any thread, and reports
//! progress every 20 ms.

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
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

/// The interrupt count when a call began: the call is interrupted once it moves.
pub(crate) struct Interrupts {
    seen: u64,
}

impl Interrupts {
    /// The count now.
    pub(crate) fn now() -> Self {
        Interrupts {
            seen: INTERRUPTS.load(Ordering::SeqCst),
        }
    }

    /// KeyboardInterrupt if an interrupt was asked for since [`Interrupts::now`].
    pub(crate) fn check(&self) -> PyResult<()> {
        if INTERRUPTS.load(Ordering::SeqCst) == self.seen {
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
