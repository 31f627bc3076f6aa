//! The process's memory as the kernel counts it: what `fly`'s report and `bench stream`
//! record of a run.

/// The process's peak resident set so far (`VmHWM` in `/proc/self/status`), MB; 0 where the
/// system has no such file.
pub fn peak_rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0.0);
    kb / 1024.0
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_peak_counts_what_was_touched() {
        let before = super::peak_rss_mb();
        if before == 0.0 {
            return; // no /proc here
        }
        // 64 MB written page by page is resident, so the peak is at least that much higher
        // than nothing and no lower than before.
        let block = vec![1u8; 64 << 20];
        let after = super::peak_rss_mb();
        assert!(after >= before && after >= 64.0, "{before} -> {after} MB");
        assert_eq!(block.iter().map(|&b| b as usize).sum::<usize>(), 64 << 20);
    }
}
