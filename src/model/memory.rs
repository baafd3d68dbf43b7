//! What a run needs of the machine's memory, estimated from the scene alone before anything is
//! allocated, and what the machine (or the process's cgroup) has available: checked once, when
//! a scene is set up ([`crate::model::setup::Setup::new`]).

use crate::base::error::{Bytes, Error, Result};
use crate::model::records::{Event, Row};
use crate::model::state::{BondForce, ElemFlags, Kin, StepContacts};
use crate::scene::Scene;

/// Copies of the evolving state a run may hold at once: the backend's own, the float64 copy
/// handed to frames, snapshots and checks, and the copy a checkpoint is written from (on a
/// CPU adapter such as lavapipe a GPU's buffers are host memory too).
pub const STATE_COPIES: u64 = 3;

/// Bytes per element and per bond of what a run keeps besides the evolving state: the
/// lattice (positions, rows and columns, bonds), the model (bond geometry, adjacency,
/// strengths, wall gaps) and the outputs (a snapshot and its JSON text, element stresses, a
/// VTK frame),
/// and the events, estimated at one per element.
const ELEMENT_FIXED: u64 = 16 + 8 + 1 // lattice: pos, row_col; seed mark
    + 4 + 56 // adjacency: start, and the per-element lists it is built from
    + 8 + 8 + 32 + 4 // model: Ff, 1/k, wall gaps, fixed walls (float64)
    + 4 + 32 // ω bound: degree, wall gaps
    + 21 + 64 + 16 // snapshot: x, y, r, σyy, compactions, seed; its JSON; element stress
    + 28 + 64 // snapshot: u, v, σxx, first compaction; their JSON
    + 90; // VTK frame: both files' points, the point data, vertex cells
const BOND_FIXED: u64 = 8 // lattice bond
    + 8 + 16 + 16 + 8 // model: ends, r0, initial length and overlap, adjacency entries
    + 8 // snapshot: a broken bond's element pair
    + 9 + 26 // snapshot: status, Fn, Fs; their JSON
    + 34; // VTK frame: line cells, cell data

/// Memory a run of a scene needs, estimated before anything is allocated from the lattice
/// size and the run length alone: per element and per bond from the sizes of the state's
/// structs ([`Kin`], [`StepContacts`], [`ElemFlags`], [`BondForce`] in float64 and the bond status)
/// times [`STATE_COPIES`], plus the lattice, model and outputs; and one [`Row`] per
/// compressive step (twice over: a growing list may hold its old and new buffer at once).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryEstimate {
    pub elements: u64,
    pub bonds: u64,
    pub compressive_steps: u64,
    /// Lattice, model, state copies, outputs and events (bytes).
    pub lattice_bytes: u64,
    /// Rows of the whole run (bytes).
    pub rows_bytes: u64,
}

impl MemoryEstimate {
    /// Elements and bonds of a `rows` × `columns` lattice, counted as [`crate::model::lattice::Lattice::build`] lays
    /// them out (even rows `columns`, odd rows `columns − 1`) without building it.
    pub fn counts(rows: u64, columns: u64) -> (u64, u64) {
        let (even, odd) = (rows.div_ceil(2), rows / 2);
        let (c1, c2) = (columns.saturating_sub(1), columns.saturating_sub(2));
        let elements = even
            .saturating_mul(columns)
            .saturating_add(odd.saturating_mul(c1));
        let horizontal = even
            .saturating_mul(c1)
            .saturating_add(odd.saturating_mul(c2));
        let upward = c1.saturating_mul(rows.saturating_sub(1)).saturating_mul(2);
        (elements, horizontal.saturating_add(upward))
    }

    pub fn of(scene: &Scene) -> MemoryEstimate {
        let (elements, bonds) =
            Self::counts(scene.lattice.rows as u64, scene.lattice.columns as u64);
        let size = |n: usize| n as u64;
        let per_element = STATE_COPIES
            * size(
                std::mem::size_of::<Kin<f64>>()
                    + std::mem::size_of::<StepContacts<f64>>()
                    + std::mem::size_of::<ElemFlags>(),
            )
            + ELEMENT_FIXED
            + size(std::mem::size_of::<Event>());
        let per_bond = STATE_COPIES
            * size(std::mem::size_of::<BondForce<f64>>() + std::mem::size_of::<u32>())
            + BOND_FIXED;
        let steps = scene.loading.compressive_steps;
        MemoryEstimate {
            elements,
            bonds,
            compressive_steps: steps,
            lattice_bytes: elements
                .saturating_mul(per_element)
                .saturating_add(bonds.saturating_mul(per_bond)),
            rows_bytes: steps.saturating_mul(2 * size(std::mem::size_of::<Row>())),
        }
    }

    pub fn total(&self) -> u64 {
        self.lattice_bytes.saturating_add(self.rows_bytes)
    }

    /// Refuses the scene when the estimate exceeds `available` bytes (`None`: unknown, accepted).
    pub fn check(&self, available: Option<u64>) -> Result<()> {
        self.check_against(available.map(|bytes| Available {
            bytes,
            from: "the memory available",
        }))
    }

    /// [`MemoryEstimate::check`] against memory read from the machine, named in the refusal.
    pub fn check_against(&self, available: Option<Available>) -> Result<()> {
        match available {
            Some(Available { bytes, from }) if self.total() > bytes => Err(Error::Memory {
                needed: Bytes(self.total()),
                available: Bytes(bytes),
                from,
                detail: format!(
                    "the lattice (`lattice.rows` × `lattice.columns` = {} elements, {} bonds) takes {}, \
                     the rows of the run (one per compressive step, `loading.compressive_steps` = {}) take {}; {}",
                    self.elements,
                    self.bonds,
                    Bytes(self.lattice_bytes),
                    self.compressive_steps,
                    Bytes(self.rows_bytes),
                    if self.lattice_bytes >= self.rows_bytes {
                        "lower `lattice.rows` or `lattice.columns`"
                    } else {
                        "lower `loading.compressive_steps`"
                    }
                ),
            }),
            _ => Ok(()),
        }
    }
}

/// Memory a new run may take, and where that was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Available {
    pub bytes: u64,
    pub from: &'static str,
}

/// The environment variable that stands in for a cgroup memory limit (bytes), this process's
/// resident memory then counting as the cgroup's usage: how the tests put a scene near the
/// limit without a cgroup of their own.
pub const MEMORY_LIMIT_VAR: &str = "CBDEM_MEMORY_LIMIT";

/// Memory available to a new run, in bytes: the lesser of MemAvailable (/proc/meminfo) and
/// what the process's cgroup still allows (its limit less its usage; v2 `memory.max` and
/// `memory.current`, or v1 `memory.limit_in_bytes` and `memory.usage_in_bytes`); `None` where
/// neither can be read (not Linux), and the memory check is then skipped.
pub fn available_memory() -> Option<u64> {
    memory_available().map(|a| a.bytes)
}

/// [`available_memory`] with where it was read.
pub fn memory_available() -> Option<Available> {
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| parse_mem_available(&t))
        .map(|bytes| Available {
            bytes,
            from: "MemAvailable in /proc/meminfo",
        });
    let cgroup = cgroup_room().map(|bytes| Available {
        bytes,
        from: "the cgroup's memory limit less its usage",
    });
    match (meminfo, cgroup) {
        (Some(m), Some(c)) => Some(if c.bytes < m.bytes { c } else { m }),
        (m, c) => m.or(c),
    }
}

/// A cgroup limit above this is no limit (v1 writes "unlimited" as about 2^63).
const NO_LIMIT: u64 = 1 << 60;

/// What the process's cgroup still allows: its limit less its usage, where it has a limit.
fn cgroup_room() -> Option<u64> {
    if let Some(limit) = std::env::var(MEMORY_LIMIT_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
    {
        let rss = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|t| parse_kb_field(&t, "VmRSS:"))
            .unwrap_or(0);
        return Some(limit.saturating_sub(rss));
    }
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let read = |p: String| -> Option<u64> {
        let t = std::fs::read_to_string(p).ok()?;
        t.trim().parse::<u64>().ok()
    };
    for line in cgroups.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let (base, max, current) = match controllers {
            // v2: one unified hierarchy.
            "" => ("/sys/fs/cgroup", "memory.max", "memory.current"),
            c if c.split(',').any(|c| c == "memory") => (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            ),
            _ => continue,
        };
        // Inside a container the cgroup's own folder is often mounted as the root.
        for dir in [format!("{base}{path}"), base.to_string()] {
            if let (Some(limit), Some(usage)) = (
                read(format!("{dir}/{max}")),
                read(format!("{dir}/{current}")),
            ) {
                return (limit < NO_LIMIT).then(|| limit.saturating_sub(usage));
            }
        }
    }
    None
}

/// A "Name:   123 kB" field of /proc/self/status, in bytes.
fn parse_kb_field(text: &str, field: &str) -> Option<u64> {
    let v = text.lines().find_map(|l| l.strip_prefix(field))?;
    let kb: u64 = v.split_whitespace().next()?.parse().ok()?;
    kb.checked_mul(1024)
}

/// MemAvailable from the text of /proc/meminfo ("MemAvailable:   24104400 kB"), in bytes.
pub fn parse_mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?;
    let mut parts = line.split_whitespace();
    let value: u64 = parts.next()?.parse().ok()?;
    let scale = match parts.next() {
        None | Some("B") => 1,
        Some("kB") => 1024,
        Some("MB") => 1024 * 1024,
        Some("GB") => 1024 * 1024 * 1024,
        Some(_) => return None,
    };
    value.checked_mul(scale)
}
