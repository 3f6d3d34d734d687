//! Figures of the joint-limit and clearance contacts of a run (`vip_model::contact`),
//! taken on the plant side at every base tick, per kind:
//!
//! - a **contact** starts at a base tick where some joint of that kind is beyond its
//!   cone (some clearance point below the bus plane) and none was at the tick before;
//! - the **time in contact** counts the base ticks with some contact of that kind;
//! - the **peak** is the largest contact torque of one joint (N m) or the largest sum
//!   of the clearance points' forces (N) seen at a base tick.
//!
//! A run whose configuration has neither reports nothing (`summary.json` unchanged).

use serde::{Deserialize, Serialize};
use vip_model::contact::ContactModel;
use vip_model::dynamics::Evaluation;

/// The figures of one kind of contact.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactKind {
    /// Contacts (rising edges).
    pub count: u32,
    /// Total time in contact, s.
    pub total_time_s: f64,
    /// Peak contact load: joint limits N m (one joint), clearance N (all points).
    pub peak: f64,
}

/// The contact figures of `summary.json`; a kind the configuration does not model is
/// absent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactFigures {
    /// Joint angular limits (peak in N m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_limits: Option<ContactKind>,
    /// Up-platform-to-bus clearance (peak in N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<ContactKind>,
}

/// One kind's rising-edge counter.
#[derive(Debug, Clone, Copy, Default)]
struct Edge {
    figures: ContactKind,
    in_contact: bool,
}

impl Edge {
    fn push(&mut self, contact: bool, load: f64, tick_s: f64) {
        if contact {
            self.figures.total_time_s += tick_s;
            if !self.in_contact {
                self.figures.count += 1;
            }
        }
        self.figures.peak = self.figures.peak.max(load);
        self.in_contact = contact;
    }
}

/// The tracker: `None` kinds are not modelled.
#[derive(Debug, Clone, Copy)]
pub struct ContactTracker {
    joints: Option<Edge>,
    clearance: Option<Edge>,
    tick_s: f64,
}

impl ContactTracker {
    /// A tracker for the contacts of `model`, sampled every `tick_s`.
    pub fn new(model: &ContactModel, tick_s: f64) -> Self {
        let edge = |on: bool| on.then(Edge::default);
        Self { joints: edge(model.has_joint_limits()), clearance: edge(model.has_clearance()), tick_s }
    }

    /// The plant at a base tick.
    pub fn plant(&mut self, eval: &Evaluation) {
        let c = &eval.contacts;
        if let Some(j) = &mut self.joints {
            let n = eval.n_struts;
            let peak = c.universal_torque_nm.iter().take(n).chain(c.spherical_torque_nm.iter().take(n)).fold(0.0, |a: f64, b| a.max(*b));
            j.push(c.joints_in_contact > 0, peak, self.tick_s);
        }
        if let Some(k) = &mut self.clearance {
            k.push(c.clearance_points_in_contact > 0, c.clearance_force_n, self.tick_s);
        }
    }

    /// The figures, `None` if the configuration has no contacts.
    pub fn finish(self) -> Option<ContactFigures> {
        let f = ContactFigures { joint_limits: self.joints.map(|e| e.figures), clearance: self.clearance.map(|e| e.figures) };
        (f.joint_limits.is_some() || f.clearance.is_some()).then_some(f)
    }
}
