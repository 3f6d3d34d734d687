//! The fuzz target's parameter tables: the firmware's generated `f32` table
//! (`firmware/src/params.rs`, the reference configuration) as it is, and the same
//! literals typed `f64` (the table's values are untyped float literals, so only the
//! function's signature changes). Both are what `FaultAwareController::new` validates
//! at start-up, so the fuzzer drives the flight software with the parameters it flies.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let src = "../firmware/src/params.rs";
    println!("cargo:rerun-if-changed={src}");
    println!("cargo:rerun-if-changed=build.rs");
    let table = fs::read_to_string(src).expect("read firmware/src/params.rs");
    // Inner doc comments cannot be include!d into a module; keep them as plain comments.
    let body: String = table.lines().map(|l| l.replacen("//!", "//", 1) + "\n").collect();
    let sig32 = "pub fn params() -> FaultAwareParams<f32> {";
    assert!(body.contains(sig32), "firmware/src/params.rs: `{sig32}` not found");
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::write(out.join("params_f32.rs"), &body).expect("write params_f32.rs");
    let body64 = body.replace(sig32, "pub fn params() -> FaultAwareParams<f64> {");
    let code_names_f32 = body64.lines().filter(|l| !l.trim_start().starts_with("//")).any(|l| l.contains("f32"));
    assert!(!code_names_f32, "the f32 table names f32 outside its signature");
    fs::write(out.join("params_f64.rs"), body64).expect("write params_f64.rs");
}
