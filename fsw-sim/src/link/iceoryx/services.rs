//! The iceoryx2 services of one run and the waits on them.
//!
//! A run is isolated by its tag: every file iceoryx2 creates for it (shared memory,
//! node and service records) starts with the prefix `vip<tag>_`, and the service names
//! carry the tag too, so concurrent runs never see each other. Per run, one way each:
//!
//! ```text
//!   vip/<tag>/frame       pub/sub  SensorMsg   plant -> node   + event vip/<tag>/frame_ev
//!   vip/<tag>/reply       pub/sub  ReplyMsg    node -> plant   + event vip/<tag>/reply_ev
//!   vip/<tag>/hello/plant pub/sub  Handshake   plant -> node
//!   vip/<tag>/hello/node  pub/sub  Handshake   node -> plant
//! ```
//!
//! The plant creates the services before it starts the node (so nothing the node sends
//! is lost); the node opens them, retrying until the plant has made them. The tick
//! messages go through [`Endpoint`], which is a [`Wire`]; the handshake has its own
//! services so that it never mixes with them.

use std::fmt::Debug;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use vip_msgs::{Handshake, ReplyMsg, SensorMsg};

use crate::link::wire::{SLICE, Wait, Wire};

/// Messages a subscriber buffers (a duplicate or a late reply must still be seen).
const BUFFER: usize = 8;

/// An iceoryx2 error as an `anyhow` one. iceoryx2's error types implement `Debug` only
/// (not `std::error::Error`), so they cannot be a source for `anyhow::Context`: the
/// message carries their `Debug` text instead.
pub fn iox<T, E: Debug>(r: Result<T, E>, what: &str) -> anyhow::Result<T> {
    r.map_err(|e| anyhow!("iceoryx2: {what}: {e:?}"))
}

/// A fresh run tag: the process id and a nonce (time and a counter), hex.
pub fn new_tag() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nonce = vip_msgs::fnv1a64(vip_msgs::FNV_OFFSET, &[nanos.to_le_bytes(), n.to_le_bytes()].concat());
    format!("{:x}x{:08x}", std::process::id(), nonce as u32)
}

/// Checks a tag given on the command line: 1 to 32 ASCII letters and digits.
pub fn check_tag(tag: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        !tag.is_empty() && tag.len() <= 32 && tag.bytes().all(|b| b.is_ascii_alphanumeric()),
        "link tag {tag:?}: expected 1 to 32 ASCII letters and digits"
    );
    Ok(())
}

/// The iceoryx2 configuration of run `tag`: the default, with the run's file prefix.
pub fn config(tag: &str) -> anyhow::Result<Config> {
    let mut cfg = Config::default();
    cfg.global.prefix = iox(FileName::new(prefix(tag).as_bytes()), "file prefix")?;
    Ok(cfg)
}

/// The prefix of every file of run `tag`.
pub fn prefix(tag: &str) -> String {
    format!("vip{tag}_")
}

/// Which end of the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Creates the services, sends frames.
    Plant,
    /// Opens them, sends replies.
    Node,
}

/// Names of the services one side sends on and receives from.
struct Names {
    tx: &'static str,
    rx: &'static str,
    hello_tx: &'static str,
    hello_rx: &'static str,
    ev_tx: &'static str,
    ev_rx: &'static str,
}

impl Side {
    fn names(self) -> Names {
        match self {
            Side::Plant => {
                Names { tx: "frame", rx: "reply", hello_tx: "hello/plant", hello_rx: "hello/node", ev_tx: "frame_ev", ev_rx: "reply_ev" }
            }
            Side::Node => {
                Names { tx: "reply", rx: "frame", hello_tx: "hello/node", hello_rx: "hello/plant", ev_tx: "reply_ev", ev_rx: "frame_ev" }
            }
        }
    }
}

/// One side of a run's link: a publisher and a subscriber of the tick messages, of the
/// handshake, and an event each way to wake a blocked receiver.
pub struct Endpoint<Tx: Debug + Copy + ZeroCopySend + 'static, Rx: Debug + Copy + ZeroCopySend + 'static> {
    tx: Publisher<ipc::Service, Tx, ()>,
    rx: Subscriber<ipc::Service, Rx, ()>,
    hello_tx: Publisher<ipc::Service, Handshake, ()>,
    hello_rx: Subscriber<ipc::Service, Handshake, ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    // Last: the ports above must go before their node.
    node: Node<ipc::Service>,
}

/// The plant's end.
pub type PlantEndpoint = Endpoint<SensorMsg, ReplyMsg>;
/// The node's end.
pub type NodeEndpoint = Endpoint<ReplyMsg, SensorMsg>;

fn service_name(tag: &str, what: &str) -> anyhow::Result<ServiceName> {
    iox(ServiceName::new(&format!("vip/{tag}/{what}")), "service name")
}

impl<Tx: Debug + Copy + ZeroCopySend + 'static, Rx: Debug + Copy + ZeroCopySend + 'static> Endpoint<Tx, Rx> {
    /// Creates (plant) or opens (node, retrying until `open_timeout`) the services of run `tag`.
    pub fn new(tag: &str, side: Side, open_timeout: Duration) -> anyhow::Result<Self> {
        set_log_level_from_env_or(LogLevel::Error);
        let cfg = config(tag)?;
        let node_name = iox(
            NodeName::new(match side {
                Side::Plant => "vip-plant",
                Side::Node => "vip-fsw-node",
            }),
            "node name",
        )?;
        // SIGINT/SIGTERM keep their default action (iceoryx2 would otherwise catch them).
        let node = iox(
            NodeBuilder::new().config(&cfg).name(&node_name).signal_handling_mode(SignalHandlingMode::Disabled).create::<ipc::Service>(),
            "node",
        )?;
        let n = side.names();
        let started = Instant::now();
        loop {
            match Self::ports(&node, tag, side, &n) {
                Ok((tx, rx, hello_tx, hello_rx, notifier, listener)) => {
                    return Ok(Self { tx, rx, hello_tx, hello_rx, notifier, listener, node });
                }
                Err(e) if side == Side::Node && started.elapsed() < open_timeout => {
                    let _ = e;
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => {
                    return Err(e).with_context(|| match side {
                        Side::Plant => format!("creating the link services of run {tag}"),
                        Side::Node => format!("opening the link of run {tag} (is the plant running with this tag?)"),
                    });
                }
            }
        }
    }

    #[allow(clippy::type_complexity)]
    fn ports(
        node: &Node<ipc::Service>,
        tag: &str,
        side: Side,
        n: &Names,
    ) -> anyhow::Result<(
        Publisher<ipc::Service, Tx, ()>,
        Subscriber<ipc::Service, Rx, ()>,
        Publisher<ipc::Service, Handshake, ()>,
        Subscriber<ipc::Service, Handshake, ()>,
        Notifier<ipc::Service>,
        Listener<ipc::Service>,
    )> {
        fn pubsub<T: Debug + Copy + ZeroCopySend + 'static>(
            node: &Node<ipc::Service>,
            name: &ServiceName,
            side: Side,
        ) -> anyhow::Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>> {
            let b = node
                .service_builder(name)
                .publish_subscribe::<T>()
                .subscriber_max_buffer_size(BUFFER)
                .history_size(0)
                .max_publishers(1)
                .max_subscribers(1)
                .max_nodes(2);
            match side {
                Side::Plant => iox(b.create(), "creating a service"),
                Side::Node => iox(b.open(), "opening a service"),
            }
        }
        fn event(
            node: &Node<ipc::Service>,
            name: &ServiceName,
            side: Side,
        ) -> anyhow::Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
            let b = node.service_builder(name).event().max_notifiers(1).max_listeners(1).max_nodes(2);
            match side {
                Side::Plant => iox(b.create(), "creating an event service"),
                Side::Node => iox(b.open(), "opening an event service"),
            }
        }
        let (tx_name, rx_name) = (service_name(tag, n.tx)?, service_name(tag, n.rx)?);
        let (htx_name, hrx_name) = (service_name(tag, n.hello_tx)?, service_name(tag, n.hello_rx)?);
        let (etx_name, erx_name) = (service_name(tag, n.ev_tx)?, service_name(tag, n.ev_rx)?);
        // The plant creates in this order and the node opens in the same, so a node that
        // opened the last service sees them all.
        let (tx_s, rx_s, htx_s, hrx_s, etx_s, erx_s) = match side {
            Side::Plant => {
                let tx = pubsub::<Tx>(node, &tx_name, side)?;
                let rx = pubsub::<Rx>(node, &rx_name, side)?;
                let htx = pubsub::<Handshake>(node, &htx_name, side)?;
                let hrx = pubsub::<Handshake>(node, &hrx_name, side)?;
                let etx = event(node, &etx_name, side)?;
                let erx = event(node, &erx_name, side)?;
                (tx, rx, htx, hrx, etx, erx)
            }
            Side::Node => {
                let rx = pubsub::<Rx>(node, &rx_name, side)?;
                let tx = pubsub::<Tx>(node, &tx_name, side)?;
                let hrx = pubsub::<Handshake>(node, &hrx_name, side)?;
                let htx = pubsub::<Handshake>(node, &htx_name, side)?;
                let erx = event(node, &erx_name, side)?;
                let etx = event(node, &etx_name, side)?;
                (tx, rx, htx, hrx, etx, erx)
            }
        };
        let tx = iox(tx_s.publisher_builder().create(), "publisher")?;
        let rx = iox(rx_s.subscriber_builder().buffer_size(BUFFER).create(), "subscriber")?;
        let hello_tx = iox(htx_s.publisher_builder().create(), "publisher")?;
        let hello_rx = iox(hrx_s.subscriber_builder().create(), "subscriber")?;
        let notifier = iox(etx_s.notifier_builder().create(), "notifier")?;
        let listener = iox(erx_s.listener_builder().create(), "listener")?;
        Ok((tx, rx, hello_tx, hello_rx, notifier, listener))
    }

    /// The iceoryx2 node of this side.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Sends `msg` and wakes the receiver.
    pub fn send(&self, msg: Tx) -> anyhow::Result<()> {
        iox(self.tx.send_copy(msg), "send")?;
        iox(self.notifier.notify(), "notify")?;
        Ok(())
    }

    /// The next message, if one is there (no system call).
    pub fn try_receive(&self) -> anyhow::Result<Option<Rx>> {
        Ok(iox(self.rx.receive(), "receive")?.map(|s| *s))
    }

    /// Sends this side's handshake.
    pub fn send_hello(&self, h: Handshake) -> anyhow::Result<()> {
        iox(self.hello_tx.send_copy(h), "send handshake")?;
        iox(self.notifier.notify(), "notify")?;
        Ok(())
    }

    /// Waits up to `timeout` for the other side's handshake, checking `alive` in between.
    pub fn receive_hello(&self, timeout: Duration, mut alive: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<Option<Handshake>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(h) = iox(self.hello_rx.receive(), "receive handshake")? {
                return Ok(Some(*h));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            iox(self.listener.timed_wait(|_| {}, (deadline - now).min(SLICE)), "wait")?;
            alive()?;
        }
    }

    /// Waits for the next message as `plan` says; `alive` is called after every block
    /// (at least every [`SLICE`]) and its error ends the wait.
    pub fn wait(&self, plan: Wait, mut alive: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<Option<Rx>> {
        loop {
            if let Some(m) = self.try_receive()? {
                return Ok(Some(m));
            }
            let now = Instant::now();
            if now >= plan.deadline {
                return Ok(None);
            }
            let block_until = match plan.sleep_until {
                Some(s) if now < s => {
                    // A plain sleep: socket timeouts, hence the event's timed wait, are
                    // rounded up to the kernel's tick (ms), far too coarse here.
                    std::thread::sleep((s - now).min(SLICE));
                    alive()?;
                    continue;
                }
                _ if now < plan.spin_until => {
                    // Yield rather than burn the slice: on a busy 2-core machine the
                    // sender may be waiting for this very CPU.
                    if plan.yield_cpu {
                        std::thread::yield_now()
                    } else {
                        core::hint::spin_loop()
                    }
                    continue;
                }
                _ => plan.deadline,
            };
            // Wake-ups of messages already taken while spinning are stale: drain them,
            // look once more (one may have come meanwhile), then block.
            iox(self.listener.try_wait(|_| {}), "wait")?;
            if let Some(m) = self.try_receive()? {
                return Ok(Some(m));
            }
            iox(self.listener.timed_wait(|_| {}, (block_until - now).min(SLICE)), "wait")?;
            alive()?;
        }
    }

    /// Removes what dead nodes of this run left behind; the number cleaned.
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
    }
}

impl<Tx: Debug + Copy + ZeroCopySend + 'static, Rx: Debug + Copy + ZeroCopySend + 'static> Wire<Tx, Rx> for Endpoint<Tx, Rx> {
    fn send(&mut self, m: &Tx) -> anyhow::Result<()> {
        Endpoint::send(self, *m)
    }

    fn recv(&mut self, plan: Wait, alive: &mut dyn FnMut() -> anyhow::Result<()>) -> anyhow::Result<Option<Rx>> {
        self.wait(plan, alive)
    }
}

/// The first node of run `tag` that iceoryx2 lists as dead, if any (its id).
pub fn dead_node(cfg: &Config) -> anyhow::Result<Option<String>> {
    let mut dead = None;
    iox(
        Node::<ipc::Service>::list(cfg, |state| {
            if let NodeState::Dead(view) = state {
                dead = Some(format!("{:?}", view.id()));
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        }),
        "listing nodes",
    )?;
    Ok(dead)
}

/// Removes, when dropped, the files iceoryx2 keeps for a prefix once no node of it is
/// left: the global management segment (a node counter that outlives its nodes by
/// design; with one prefix per run it would pile up, one per run).
pub struct PrefixSweep {
    cfg: Config,
    prefix: String,
}

impl PrefixSweep {
    /// The sweep of run `tag`.
    pub fn new(tag: &str) -> anyhow::Result<Self> {
        Ok(Self { cfg: config(tag)?, prefix: prefix(tag) })
    }
}

impl Drop for PrefixSweep {
    fn drop(&mut self) {
        let mut alive = false;
        let listed = Node::<ipc::Service>::list(&self.cfg, |state| {
            alive |= matches!(state, NodeState::Alive(_));
            CallbackProgression::Continue
        });
        if listed.is_err() || alive {
            return;
        }
        // POSIX shared memory lives in /dev/shm on Linux.
        let Ok(entries) = std::fs::read_dir("/dev/shm") else { return };
        for e in entries.flatten() {
            let name = e.file_name();
            let name = name.to_string_lossy();
            if name.starts_with(&self.prefix) && name.ends_with(".global_mgmt") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}
