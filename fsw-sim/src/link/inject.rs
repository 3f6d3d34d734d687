//! Link faults injected on the node's side (tests only: `fsw-sim node --inject ...`), as
//! a wrapper around any node-side [`Wire`] ([`Injector`]), after smoltcp's
//! `phy::FaultInjector`: the node's loop runs unchanged and the wrapper drops,
//! duplicates or reorders the reply to tick K, hangs or dies when frame K comes, or the
//! node announces a wrong handshake ([`Inject::tamper`]).

use std::str::FromStr;
use std::time::Duration;

use vip_msgs::{Handshake, ReplyMsg, SensorMsg, frame_kind, reply_kind};

use crate::link::wire::{Wait, Wire};

/// A fault the node injects (tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inject {
    /// The reply to tick K is lost (counted as sent, never delivered).
    Drop(u64),
    /// The reply to tick K is delivered twice.
    Dup(u64),
    /// After the reply to tick K, the previous reply is delivered again (arrives out of order).
    Reorder(u64),
    /// At tick K the node stops answering (alive, silent).
    Hang(u64),
    /// At tick K the node aborts.
    Die(u64),
    /// The handshake announces another protocol version.
    BadVersion,
    /// The handshake announces another configuration hash.
    BadHash,
}

impl FromStr for Inject {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let tick = |v: &str| v.parse::<u64>().map_err(|e| format!("--inject {s}: tick {v:?}: {e}"));
        match s.split_once(':') {
            Some(("drop", k)) => Ok(Inject::Drop(tick(k)?)),
            Some(("dup", k)) => Ok(Inject::Dup(tick(k)?)),
            Some(("reorder", k)) => Ok(Inject::Reorder(tick(k)?)),
            Some(("hang", k)) => Ok(Inject::Hang(tick(k)?)),
            Some(("die", k)) => Ok(Inject::Die(tick(k)?)),
            None if s == "bad-version" => Ok(Inject::BadVersion),
            None if s == "bad-hash" => Ok(Inject::BadHash),
            _ => Err(format!("--inject {s}: expected drop:K, dup:K, reorder:K, hang:K, die:K, bad-version or bad-hash")),
        }
    }
}

impl Inject {
    /// The node's handshake as this fault announces it.
    pub fn tamper(self, h: &mut Handshake) {
        match self {
            Inject::BadVersion => h.protocol_version += 1,
            Inject::BadHash => h.config_hash ^= 0x5a5a,
            _ => {}
        }
    }
}

/// A node-side wire that misbehaves as its [`Inject`] says.
pub struct Injector<W> {
    inner: W,
    inject: Inject,
    /// The tick of the last tick frame received (the one the next command answers).
    answering: Option<u64>,
    /// The last command reply the node sent (or meant to send).
    previous: Option<ReplyMsg>,
}

impl<W: Wire<ReplyMsg, SensorMsg>> Injector<W> {
    /// `inner`, misbehaving as `inject` says.
    pub fn new(inner: W, inject: Inject) -> Self {
        Self { inner, inject, answering: None, previous: None }
    }
}

impl<W: Wire<ReplyMsg, SensorMsg>> Wire<ReplyMsg, SensorMsg> for Injector<W> {
    fn send(&mut self, r: &ReplyMsg) -> anyhow::Result<()> {
        let at = |k: u64| r.kind == reply_kind::COMMAND && self.answering == Some(k);
        match self.inject {
            Inject::Drop(k) if at(k) => {}
            Inject::Dup(k) if at(k) => {
                self.inner.send(r)?;
                self.inner.send(r)?;
            }
            Inject::Reorder(k) if at(k) => {
                self.inner.send(r)?;
                if let Some(p) = self.previous {
                    self.inner.send(&p)?;
                }
            }
            _ => self.inner.send(r)?,
        }
        if r.kind == reply_kind::COMMAND {
            self.previous = Some(*r);
        }
        Ok(())
    }

    fn recv(&mut self, plan: Wait, alive: &mut dyn FnMut() -> anyhow::Result<()>) -> anyhow::Result<Option<SensorMsg>> {
        let m = self.inner.recv(plan, alive)?;
        if let Some(m) = m.filter(|m| m.kind == frame_kind::TICK) {
            self.answering = Some(m.tick);
            match self.inject {
                Inject::Hang(k) if k == m.tick => loop {
                    std::thread::sleep(Duration::from_millis(10));
                    alive()?;
                },
                Inject::Die(k) if k == m.tick => std::process::abort(),
                _ => {}
            }
        }
        Ok(m)
    }
}
