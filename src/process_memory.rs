//! This process's host memory as Linux reports it (`/proc/self/status`): what scale
//! measurements and the viewer's soak read. Zero where the file is not there. And the machine's
//! memory (`/proc/meminfo`), which bounds what a scene's images may decode to.

/// Resident and peak resident set sizes, in bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProcessMemory {
    /// VmRSS: resident now.
    pub resident: u64,
    /// VmHWM: the most that has been resident at once.
    pub peak: u64,
}

impl ProcessMemory {
    pub fn now() -> ProcessMemory {
        std::fs::read_to_string("/proc/self/status")
            .map(|s| ProcessMemory::parse(&s))
            .unwrap_or_default()
    }

    fn parse(status: &str) -> ProcessMemory {
        ProcessMemory {
            resident: kib_field(status, "VmRSS:").unwrap_or(0),
            peak: kib_field(status, "VmHWM:").unwrap_or(0),
        }
    }
}

/// The machine's memory (MemTotal), in bytes; `None` where /proc/meminfo is not there.
pub fn machine_total() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    kib_field(&meminfo, "MemTotal:")
}

/// A `NAME:   1234 kB` line of a /proc file, in bytes.
fn kib_field(text: &str, name: &str) -> Option<u64> {
    text.lines()
        .find_map(|l| l.strip_prefix(name))
        .and_then(|rest| rest.trim().strip_suffix("kB"))
        .and_then(|kb| kb.trim().parse::<u64>().ok())
        .map(|kb| kb * 1024)
}

/// Bytes as MiB.
pub fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 20) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_fields_are_read_in_bytes() {
        let status = "Name:\tvkrt\nVmHWM:\t  204800 kB\nVmRSS:\t  102400 kB\n";
        assert_eq!(
            ProcessMemory::parse(status),
            ProcessMemory {
                resident: 100 << 20,
                peak: 200 << 20
            }
        );
        assert_eq!(
            kib_field("MemTotal:       24683520 kB\n", "MemTotal:"),
            Some(24683520 * 1024)
        );
        assert!(machine_total().is_some_and(|t| t > 0));
        let now = ProcessMemory::now();
        assert!(now.resident > 0 && now.peak >= now.resident, "{now:?}");
    }
}
