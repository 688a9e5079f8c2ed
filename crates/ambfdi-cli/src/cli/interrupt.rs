//! SIGINT, SIGTERM and SIGHUP: remove the temporary files being written, then end as the signal
//! would have ended the process.
//!
//! The three signals are blocked in every thread (the mask is set before any other thread starts,
//! and threads inherit it), and one thread waits for them with `sigwait`. It runs ordinary code,
//! not a signal handler, so it may take the lock of the library's registry of temporaries
//! ([`ambfdi::record::remove_pending`]). SIGKILL cannot be caught: the temporary it leaves
//! (`.NAME.PID-N.partial`) is removed by the next write of the same output.

/// What a long-running command does on the first signal instead of ending (a fleet instance
/// releases its leases and returns); a second signal ends the process as usual.
static ON_FIRST: std::sync::OnceLock<Box<dyn Fn() + Send + Sync>> = std::sync::OnceLock::new();

/// Handle the first SIGINT / SIGTERM / SIGHUP with `f` (once per process).
#[cfg_attr(not(feature = "nats"), allow(dead_code))]
pub fn on_first_signal(f: Box<dyn Fn() + Send + Sync>) {
    let _ = ON_FIRST.set(f);
}

/// Start the thread that waits for the signals (once, before any other thread starts).
#[cfg(unix)]
pub fn install() {
    // SAFETY: plain libc calls on a local signal set; the mask is changed before any other thread
    // of the process exists (first thing in `main`).
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, s);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        let spawned = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || wait_for(set));
        if spawned.is_err() {
            // No thread: take the signals back as they were.
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}

/// Elsewhere: nothing to do.
#[cfg(not(unix))]
pub fn install() {}

#[cfg(unix)]
fn wait_for(set: libc::sigset_t) {
    let mut first = true;
    loop {
        let mut sig: libc::c_int = 0;
        // SAFETY: `set` is a valid signal set; `sig` a valid out-pointer.
        if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
            continue;
        }
        if let (true, Some(f)) = (first, ON_FIRST.get()) {
            first = false;
            f();
            continue;
        }
        ambfdi::record::remove_pending();
        // SAFETY: restore the default action of the signal, unblock it in this thread and raise
        // it there: the process ends by that signal (its parent sees the usual status).
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            let mut one: libc::sigset_t = std::mem::zeroed();
            libc::sigemptyset(&mut one);
            libc::sigaddset(&mut one, sig);
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &one, std::ptr::null_mut());
            libc::raise(sig);
            libc::_exit(128 + sig);
        }
    }
}
