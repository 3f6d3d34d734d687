//! [`ChildGuard`]: a process this one started (the node, the benchmark's peer), killed
//! and reaped when dropped, so that no exit path leaves it running.

use std::process::Child;

/// A child process, killed (if still running) and reaped when dropped.
pub struct ChildGuard(pub Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}
