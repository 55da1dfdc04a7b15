//! How much memory a scene and its render may take: what the machine has free, and the
//! limits this process runs under (`RLIMIT_AS`, the cgroup's `memory.max`), read from
//! `/proc` and `/sys/fs/cgroup` where they exist.

use std::path::Path;

/// Bytes this process can still allocate: the smallest of the system's `MemAvailable`,
/// the headroom under each enclosing cgroup's `memory.max`, and the address space left
/// under `RLIMIT_AS`. `None` where none of them can be read.
pub fn available() -> Option<u64> {
    [mem_available(), cgroup_headroom(), address_space_headroom()]
        .into_iter()
        .flatten()
        .min()
}

/// The soft `RLIMIT_AS` of this process in bytes, `None` when unlimited or unknown.
pub fn address_space_limit() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let rest = limits
        .lines()
        .find_map(|l| l.strip_prefix("Max address space"))?;
    rest.split_whitespace().next()?.parse().ok()
}

/// Bytes of address space this process has mapped (`VmSize`).
pub fn address_space_used() -> Option<u64> {
    status_kib("VmSize:").map(|kib| kib * 1024)
}

/// `MemAvailable` from `/proc/meminfo`.
fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

fn address_space_headroom() -> Option<u64> {
    Some(address_space_limit()?.saturating_sub(address_space_used()?))
}

/// The smallest `memory.max − memory.current` over this process's cgroup (v2) and its
/// ancestors that set a limit.
fn cgroup_headroom() -> Option<u64> {
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let relative = cgroups.lines().find_map(|l| l.strip_prefix("0::"))?;
    let root = Path::new("/sys/fs/cgroup");
    let mut dir = root.join(relative.trim_start_matches('/'));
    let mut headroom: Option<u64> = None;
    loop {
        let read = |name: &str| -> Option<u64> {
            std::fs::read_to_string(dir.join(name))
                .ok()?
                .trim()
                .parse()
                .ok()
        };
        if let (Some(max), Some(current)) = (read("memory.max"), read("memory.current")) {
            let h = max.saturating_sub(current);
            headroom = Some(headroom.map_or(h, |x| x.min(h)));
        }
        if dir == root || !dir.pop() || !dir.starts_with(root) {
            return headroom;
        }
    }
}

fn status_kib(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn available_memory_is_known_and_below_the_machines() {
        // Linux has every file read here; the oracle is the machine's total memory.
        let text = std::fs::read_to_string("/proc/meminfo").unwrap();
        let total_kib: u64 = text
            .lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap();
        let available = super::available().expect("available memory");
        assert!(
            available > 0 && available <= total_kib * 1024,
            "{available}"
        );
        assert!(super::address_space_used().unwrap() > 0);
    }
}
