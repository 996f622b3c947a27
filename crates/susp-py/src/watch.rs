//! Long native work watched from Python: run on a worker thread with the GIL released, while
//! the calling thread looks at Ctrl-C and reports progress every 20 ms.

use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

use crate::errors::SuspensionError;

/// How often the calling thread looks at signals and progress.
const LOOK_EVERY: Duration = Duration::from_millis(20);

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
/// signal (KeyboardInterrupt) or a callback's exception cancels the work and is raised; a
/// panic in the work is a SuspensionError.
pub(crate) fn watched<T: Send>(
    py: Python<'_>,
    total: usize,
    callback: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Progress) -> T + Send,
) -> PyResult<T> {
    let progress = Progress::new();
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
                if let Err(e) = look(callback.as_ref(), report, total) {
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

/// One look from the watcher: pending signals, then the progress callback if `done` moved.
fn look(callback: Option<&Py<PyAny>>, done: Option<usize>, total: usize) -> PyResult<()> {
    Python::attach(|py| {
        py.check_signals()?;
        if let (Some(cb), Some(done)) = (callback, done) {
            cb.call1(py, (done, total))?;
        }
        Ok(())
    })
}
