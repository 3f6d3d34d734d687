//! The committed ground dictionary (`docs/dictionary.json`) is the current rendering of
//! the code (`fsw_sim::link::dictionary`): a changed message, event or enumeration fails
//! here until the file is regenerated with
//! `cargo run --release -p fsw-sim -- dictionary --out docs/dictionary.json`
//! (or `VIP_BLESS=1` on this test). It also checks that the file reads back as JSON with
//! what a ground tool needs to decode an event and a telemetry message.

use std::path::Path;

#[test]
fn committed_dictionary_is_fresh() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/dictionary.json");
    let want = fsw_sim::link::dictionary::json();
    if std::env::var("VIP_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} is not the dictionary of the current code; regenerate it: cargo run --release -p fsw-sim -- dictionary --out docs/dictionary.json",
        path.display()
    );
    let v: serde_json::Value = serde_json::from_str(&have).unwrap();
    // An isolation event decodes by its id, its kind by the FaultKind enumeration.
    let isolated = v["events"].as_array().unwrap().iter().find(|e| e["name"] == "fault-isolated").unwrap();
    assert_eq!(isolated["id"], u64::from(vip_fsw::events::EventCode::FaultIsolated.code()));
    let kinds = v["enums"].as_array().unwrap().iter().find(|e| e["name"] == "FaultKind").unwrap();
    assert!(kinds["values"].as_array().unwrap().iter().any(|k| k["name"] == "stuck" && k["code"] == 2));
    // The telemetry message's fields tile its size.
    let tm = v["messages"].as_array().unwrap().iter().find(|m| m["name"] == "TelemetryMsg").unwrap();
    let end: u64 = tm["fields"].as_array().unwrap().iter().map(|f| f["size"].as_u64().unwrap()).sum();
    assert_eq!(end, tm["size"].as_u64().unwrap());
}
