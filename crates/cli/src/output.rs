//! Output shared by the commands: formats, stdout, progress bars, output folders.

use std::io::Write;
use std::path::Path;

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::{CliError, CliResult};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Aligned columns for reading.
    Table,
    Json,
    Csv,
}

/// Prints `text` to stdout; a closed pipe (`| head`) is not an error.
pub fn print(text: &str) -> CliResult {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::storage(format!("stdout: {e}"))),
    }
}

pub fn to_json<T: serde::Serialize>(value: &T) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("plain data serialises");
    s.push('\n');
    s
}

/// Creates the parent folder of `path` if needed.
pub fn ensure_parent(path: &Path) -> CliResult {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if let Some(file) = parent.ancestors().find(|a| a.is_file()) {
            return Err(CliError::input(format!(
                "{}: {} is a file, not a folder",
                path.display(),
                file.display()
            )));
        }
        std::fs::create_dir_all(parent)
            .map_err(|e| CliError::storage(format!("{}: {e}", parent.display())))?;
    }
    Ok(())
}

/// Checks, before any work, that a file can be written at `path`: its folder exists or can be made, and a file
/// can be created in it; `path` itself must not be a folder. Nothing is left behind.
pub fn check_writable(path: &Path) -> CliResult {
    if path.is_dir() {
        return Err(CliError::input(format!(
            "{}: is a folder, not a file",
            path.display()
        )));
    }
    if path.exists() && !path.is_file() {
        return Err(CliError::input(format!(
            "{}: not a regular file (a device or pipe is not written over)",
            path.display()
        )));
    }
    ensure_parent(path)?;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let probe = dir.join(format!(".wfiris-write-check-{}", std::process::id()));
    std::fs::File::create(&probe)
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| CliError::storage(format!("{}: cannot write here: {e}", path.display())))
}

/// [`check_writable`] for a figure: also that its extension is one the figures are drawn in (PNG or SVG), so
/// that a `.pdf` is refused before the work rather than after it.
pub fn check_figure_path(path: &Path) -> CliResult {
    check_writable(path)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "svg")) {
        return Err(CliError::input(format!(
            "{}: figures are written as .png or .svg",
            path.display()
        )));
    }
    Ok(())
}

/// Checks that `dir` is a folder that can be written (made if needed).
pub fn check_writable_dir(dir: &Path) -> CliResult {
    wfiris_report::check_report_dir(dir)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::storage(format!("{}: {e}", dir.display())))?;
    check_writable(&dir.join("probe"))
}

/// A progress bar on stderr: the stage, the bar, done/total, elapsed.
pub fn bar() -> ProgressBar {
    ProgressBar::new(0).with_style(
        ProgressStyle::with_template("{msg:>32} {bar:30} {pos}/{len} {elapsed}")
            .expect("static template"),
    )
}

/// A library's progress report shown on `bar`.
pub fn show(bar: &ProgressBar, stage: &str, done: usize, total: usize) {
    bar.set_length(total as u64);
    bar.set_position(done as u64);
    bar.set_message(stage.to_string());
}
