//! The transport under a link: [`Wire`], one end that sends one message type and
//! receives the other, and [`Wait`], how a receiver waits for the next message.
//!
//! Two transports implement it: the iceoryx2 endpoint (`iceoryx::services::Endpoint`,
//! shared memory and an event to wake a blocked receiver) and the Unix-domain stream
//! socket (`socket::SocketWire`, the messages' byte images). The node's loop
//! (`serve::serve`) and the benchmark's measurements run over either, and the node's fault
//! injection (`inject::Injector`) wraps either.

use std::time::{Duration, Instant};

/// Longest single block in a wait: the peer's liveness is checked at least this often.
pub const SLICE: Duration = Duration::from_millis(10);

/// How long to wait for the next message, and how.
#[derive(Debug, Clone, Copy)]
pub struct Wait {
    /// Sleep until then (not woken by a message: it is not expected before).
    pub sleep_until: Option<Instant>,
    /// Then poll without blocking until then (the fast path: no system call).
    pub spin_until: Instant,
    /// Then block in slices until then; `None` is returned if nothing came.
    pub deadline: Instant,
    /// Poll with `sched_yield` (lets a peer sharing this CPU run: lockstep) rather than
    /// a pure spin (keeps the CPU: a real-time wait that expects its message soon).
    pub yield_cpu: bool,
}

impl Wait {
    /// Spin for `spin` from now, then block until `timeout` from now.
    pub fn spin_then_block(spin: Duration, timeout: Duration) -> Self {
        let now = Instant::now();
        Self { sleep_until: None, spin_until: now + spin, deadline: now + timeout, yield_cpu: true }
    }
}

/// One end of a transport: sends `Tx`, receives `Rx` (fixed-size `vip-msgs` types).
pub trait Wire<Tx, Rx> {
    /// Sends `m` and wakes the receiver.
    fn send(&mut self, m: &Tx) -> anyhow::Result<()>;

    /// The next message, waiting as `plan` says; `None` if none came by its deadline.
    /// `alive` is called after every sleep or block (at least every [`SLICE`]); its
    /// error ends the wait (the peer is gone).
    fn recv(&mut self, plan: Wait, alive: &mut dyn FnMut() -> anyhow::Result<()>) -> anyhow::Result<Option<Rx>>;
}

/// A liveness check that never fails (the measuring side of the benchmark).
pub fn always_alive() -> anyhow::Result<()> {
    Ok(())
}
