//! Peak resident memory of this process, per pipeline stage.
//!
//! Linux only (elsewhere every function returns `None` / does nothing): [`peak_rss`] reads
//! `VmHWM` from `/proc/self/status`; [`reset_peak`] writes `5` to `/proc/self/clear_refs`,
//! which resets that high-water mark to the current resident size (Linux ≥ 4.0), so the
//! peak read after a stage is the peak *during* it. Measurements only: nothing decides on
//! them, and they are kept out of `result.json` (they go to `timings.json`).
//!
//! Cost: one small file read or write per call (microseconds). Written by hand: no
//! maintained crate exposes the resettable high-water mark (`memory-stats` and `sysinfo`
//! give the current size or a lifetime peak).

/// Peak resident set size in bytes since the process started or the last [`reset_peak`].
pub fn peak_rss() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Reset the peak to the current resident size; `false` when the system does not allow it
/// (the next [`peak_rss`] is then the lifetime peak, an upper bound).
pub fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_grows_with_a_large_allocation_and_resets() {
        if peak_rss().is_none() {
            eprintln!("SKIPPED: no /proc/self/status on this system");
            return;
        }
        reset_peak();
        let before = peak_rss().unwrap();
        let v = vec![1u8; 256 << 20];
        std::hint::black_box(&v);
        let during = peak_rss().unwrap();
        assert!(during >= before + (200 << 20), "{before} -> {during}");
        drop(v);
        if reset_peak() {
            let after = peak_rss().unwrap();
            assert!(after + (200 << 20) <= during, "{during} -> {after}");
        }
    }
}
