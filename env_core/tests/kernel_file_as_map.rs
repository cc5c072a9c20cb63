//! `reset(options={"map_file": "/proc/kmsg"})` blocked forever: a kernel file is a regular
//! file that reports 0 bytes and whose read waits for kernel messages. A file of 0 bytes is
//! now refused before it is opened, so the error comes at once and names the file.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use env_core::world::load_map_file;

mod common;

/// `load_map_file(path)` on another thread: its error text, or None if it has not returned
/// within `wait` (the thread is then left blocked; the test fails on it).
fn error_within(path: &Path, wait: Duration) -> Option<String> {
    let (tx, rx) = mpsc::channel();
    let path = path.to_path_buf();
    std::thread::spawn(move || {
        let outcome = load_map_file(&path, 0.05).map(|_| ()).map_err(|e| e.to_string());
        let _ = tx.send(outcome);
    });
    match rx.recv_timeout(wait) {
        Ok(Ok(())) => Some(String::from("(loaded)")),
        Ok(Err(e)) => Some(e),
        Err(_) => None,
    }
}

#[test]
fn an_empty_map_file_is_refused_before_it_is_read() {
    let dir = common::fresh_dir("kernel-file", "empty");
    let path = common::write(&dir, "empty.pgm", b"");
    let e = error_within(&path, Duration::from_secs(30)).expect("an empty file must not block");
    assert!(e.contains("empty") && e.contains("empty.pgm"), "{e}");
}

#[test]
fn a_kernel_file_that_reports_no_bytes_is_refused_at_once() {
    // Files of /proc report a size of 0 however much they hold; some block on read.
    let candidates = ["/proc/kmsg", "/proc/self/status"];
    let Some(path) = candidates
        .iter()
        .map(Path::new)
        .find(|p| std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.len() == 0))
    else {
        return; // no /proc on this system: nothing of the kind to read
    };
    let e = error_within(path, Duration::from_secs(30))
        .unwrap_or_else(|| panic!("reading {} as a map must not block", path.display()));
    assert!(e.contains("empty") || e.contains("Permission denied"), "{}: {e}", path.display());
}
