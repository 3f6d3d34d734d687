//! `events.csv`: every event the flight software reported during a run, one line each,
//! in the order its telemetry carried them, with the numbers as they crossed the link
//! and the host's decoding of them (`fsw::fdi_params::EventText`).
//!
//! Columns: `t_s` (the event's base tick over the base rate), `tick`, `severity`,
//! `code` (the wire code), `name`, `unit` (the strut, sensor or CMG id the code names;
//! 0 for none), `value0`, `value1` (meaning per code: `vip_fsw::events::EventCode`), and
//! `text`, quoted. Events the flight software could not fit into its telemetry are not
//! here; `summary.json` counts them (`events_lost`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use vip_fsw::events::{Event, EventCode, Severity};
use vip_msgs::EventEntry;

use crate::fsw::fdi_params::EventText;

/// The file's name in a run directory.
pub const EVENTS_FILE: &str = "events.csv";

/// The header line.
pub const HEADER: &str = "t_s,tick,severity,code,name,unit,value0,value1,text";

/// The event of a link entry, if its code and severity are known.
pub fn decode(e: &EventEntry) -> Option<Event<f64>> {
    let code = EventCode::from_code(u8::try_from(e.code).ok()?)?;
    let severity = match e.severity {
        0 => Severity::Info,
        1 => Severity::Warning,
        2 => Severity::Critical,
        _ => return None,
    };
    Some(Event::new(e.tick, severity, code, e.strut, e.values))
}

/// The file's text.
pub fn render(events: &[EventEntry], base_rate_hz: f64) -> String {
    let mut s = String::with_capacity(64 * (events.len() + 1));
    s.push_str(HEADER);
    s.push('\n');
    for e in events {
        let t = e.tick as f64 / base_rate_hz;
        let (severity, name, text) = match decode(e) {
            Some(ev) => (ev.severity.name(), ev.code.name(), EventText { event: &ev, base_rate_hz }.to_string()),
            None => ("unknown", "unknown", format!("undecoded event code {} severity {}", e.code, e.severity)),
        };
        let [a, b] = e.values;
        // Quotes inside the text are doubled (RFC 4180).
        let _ = writeln!(s, "{t},{},{severity},{},{name},{},{a},{b},\"{}\"", e.tick, e.code, e.strut, text.replace('"', "\"\""));
    }
    s
}

/// Writes `dir/events.csv`.
pub fn write(dir: &Path, events: &[EventEntry], base_rate_hz: f64) -> Result<()> {
    let path = dir.join(EVENTS_FILE);
    std::fs::write(&path, render(events, base_rate_hz)).with_context(|| format!("writing {}", path.display()))
}

/// The severity and text of each line of `dir/events.csv`, if the file is there (a run
/// directory written before the file existed has none).
pub fn read_texts(dir: &Path) -> Result<Option<Vec<(String, String)>>> {
    let path = dir.join(EVENTS_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        // Eight plain fields, then the quoted text (which may hold commas).
        let fields: Vec<&str> = line.splitn(9, ',').collect();
        let [_, _, severity, _, _, _, _, _, quoted] = fields.as_slice() else {
            anyhow::bail!("{} line {}: expected 9 fields ({HEADER})", path.display(), i + 1);
        };
        let body = quoted.strip_prefix('"').and_then(|q| q.strip_suffix('"')).unwrap_or(quoted);
        out.push(((*severity).to_string(), body.replace("\"\"", "\"")));
    }
    Ok(Some(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(tick: u64, code: u16, severity: u8, strut: u8, values: [f64; 2]) -> EventEntry {
        EventEntry { tick, values, code, severity, strut, _pad: [0; 4] }
    }

    #[test]
    fn one_line_per_event_with_its_text() {
        let code = u16::from(EventCode::FaultIsolated.code());
        let s = render(&[entry(524, code, 2, 3, [1.0, 4.125]), entry(600, 999, 7, 0, [0.0, 0.0])], 1000.0);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], HEADER);
        assert_eq!(
            lines[1],
            "0.524,524,critical,2,fault-isolated,3,1,4.125,\"t=0.5240 s tick 524 critical fault-isolated strut 3: fractured (load-cell statistic 4.1)\""
        );
        // An unknown code is kept, not dropped.
        assert!(lines[2].starts_with("0.6,600,unknown,999,unknown,0,0,0,"), "{}", lines[2]);
    }

    #[test]
    fn the_texts_read_back() {
        let dir = std::env::temp_dir().join(format!("vip-events-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(read_texts(&dir).unwrap().is_none());
        let code = u16::from(EventCode::FaultIsolated.code());
        write(&dir, &[entry(524, code, 2, 3, [1.0, 4.125])], 1000.0).unwrap();
        let texts = read_texts(&dir).unwrap().unwrap();
        assert_eq!(texts.len(), 1);
        assert_eq!(texts[0].0, "critical");
        assert!(texts[0].1.starts_with("t=0.5240 s tick 524 critical fault-isolated strut 3: fractured"), "{}", texts[0].1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
