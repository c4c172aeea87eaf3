//! Helpers shared by the CLI tests.
// Each test binary uses some of these helpers.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `wfiris` binary under test.
pub fn wfiris(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wfiris"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh, empty folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wfiris-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Asserts a bad-input failure: exit code 2, one line on stderr containing `needle`, no panic.
pub fn assert_bad_input(out: &Output, needle: &str) {
    assert_error(out, 2, needle);
}

/// Asserts a failure with exit code `code`: one line on stderr containing `needle`, no panic, no Debug text.
pub fn assert_error(out: &Output, code: i32, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "stderr: {stderr}");
    assert!(
        !stderr.contains("Os {") && !stderr.contains("Error("),
        "Debug text: {stderr}"
    );
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "one line expected: {stderr}"
    );
    assert!(stderr.contains(needle), "'{needle}' not in: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `../shared/data/REL`, or `None` after printing why the test skips; a CI run must have it.
pub fn shared_data(rel: &str, what: &str) -> Option<std::path::PathBuf> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    if path.exists() {
        return Some(path);
    }
    assert!(
        !in_ci(),
        "CI must have ../shared/data/{rel} ({})",
        path.display()
    );
    println!(
        "skipped: {} not found ({what} is not shipped with wfiris)",
        path.display()
    );
    None
}

/// Whether this is a CI run (`CI` set, and not to false or 0).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}
