//! Checkpoint and restart: every `cbdem run` writes checkpoints (about every 2 minutes, or
//! every N compressive steps with `--checkpoint-every N`; 0: none), and `cbdem run --resume
//! DIR` continues from one.
//!
//! A checkpoint is everything the loading driver ([`crate::engine::drive`]) keeps at the end of a
//! compressive step, so that a run resumed from it writes the same stress_strain.csv and
//! events.csv, byte for byte, as the run would have written uninterrupted: the backend's state
//! in its own precision, the rows and events so far (the last step's compaction events still
//! waiting for their settled Fn among them), the walls' accumulated work of the energy guard,
//! and the wall and frame time spent.
//!
//! The file is `OUT/checkpoint.bin` ([`FILE`]), written through a temporary of its own
//! (`OUT/.checkpoint.bin.PID.N.tmp`, [`crate::base::files::temp_beside`]), fsync and a rename, so a
//! killed run leaves the previous checkpoint or the new one, never half of one. Format version
//! 2 ([`VERSION`]); every scalar little-endian:
//!
//! | field | encoding |
//! |---|---|
//! | magic | the 8 bytes `CBDEMCKP` ([`MAGIC`]) |
//! | format version | u32 |
//! | precision | u32: bytes per scalar of the state, 8 (f64: CPU f64) or 4 (f32: CPU f32 or GPU) |
//! | scene | the scene as TOML (`toml::to_string` of [`crate::scene::Scene`]): u64 length, UTF-8 |
//! | backend | the writer's [`crate::engine::Engine::describe`]: u64 length, UTF-8 |
//! | build | the writer's [`crate::base::provenance::build`] ("cbdem 0.1.0 (3f2a9c1d0b7e)"): u64 length, UTF-8 |
//! | history | the backends the run went through, the writer's last: u64 count, then each as u64 length, UTF-8 |
//! | total, cs, time_steps, pending_from, frames_every | u64 each ([`Mark`]) |
//! | work, wall_seconds, frame_seconds | f64 each ([`Mark`]) |
//! | state | `kin`, `contacts`, `flags`, `bond`, `bond_status` of [`State`]: each a u64 count and the Pod structs' bytes as laid out in src/model/state.rs |
//! | rows | u64 count, then per row `compressive_step` u64, `eps_yy`, `eps_xx`, `sigma_yy`, `sigma_xx` f64, `compacted`, `compactions`, `broken_bonds` u64, `kinetic` f64 |
//! | events | u64 count, then per event `step` u64, `kind` u8 (0 compaction, 1 break_tension, 2 break_shear), `index` u64, `number` u32, `fn_`, `fs` f64, `wall` u8 (255: none), `sigma_yy` f64, `trigger`, `runner` u32, `runner_r`, `settled_fn` f64 |
//! | checksum | u64 FNV-1a of every byte before it |
//!
//! Floats are stored as their bits, NaN included. The state arrays are the in-memory bytes of
//! the Pod structs, which are little-endian on every target cbdem builds for; a big-endian
//! machine refuses to write or read a checkpoint. An f64 checkpoint resumes on the CPU in f64;
//! an f32 one on the CPU in f32 or on the GPU, whichever wrote it.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::base::error::{Error, Result};
use crate::base::real::Real;
use crate::model::records::{Event, EventKind, Row};
use crate::model::state::{BondForce, ElemFlags, Kin, State, StepContacts};

/// The checkpoint's file name in the output folder.
pub const FILE: &str = "checkpoint.bin";
/// The first bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"CBDEMCKP";
/// The format version this build writes and reads.
pub const VERSION: u32 = 2;

pub use crate::model::records::AnyState;

/// Where the loading loop stands at the end of compressive step `cs`: the scalars of a checkpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mark {
    /// Compressive steps the run is to reach.
    pub total: u64,
    /// The compressive step reached.
    pub cs: u64,
    /// Time steps done.
    pub time_steps: u64,
    /// `events[pending_from..]` are compressive step `cs`'s, their settled Fn still to read and
    /// not yet in the streamed events.csv.
    pub pending_from: usize,
    /// Compressive steps between frames (0: none).
    pub frames_every: u64,
    /// The walls' work so far, as the energy guard sums it (J).
    pub work: f64,
    /// Wall time of the run so far (s).
    pub wall_seconds: f64,
    /// Part of it spent on frames (s).
    pub frame_seconds: f64,
}

/// A checkpoint read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The scene, as TOML.
    pub scene: String,
    /// The backend that wrote it.
    pub backend: String,
    /// The build that wrote it ([`crate::base::provenance::build`]).
    pub build: String,
    /// The backends the run went through up to this checkpoint, `backend` last.
    pub history: Vec<String>,
    pub mark: Mark,
    pub state: AnyState,
    pub rows: Vec<Row>,
    pub events: Vec<Event>,
}

/// What a checkpoint holds, borrowed for writing.
#[derive(Clone, Copy, Debug)]
pub struct Parts<'a> {
    pub scene: &'a str,
    pub backend: &'a str,
    /// The backends so far, `backend` last (the build written is always this one's).
    pub history: &'a [String],
    pub mark: &'a Mark,
    pub state: &'a AnyState,
    pub rows: &'a [Row],
    pub events: &'a [Event],
}

impl Checkpoint {
    pub fn parts(&self) -> Parts<'_> {
        Parts {
            scene: &self.scene,
            backend: &self.backend,
            history: &self.history,
            mark: &self.mark,
            state: &self.state,
            rows: &self.rows,
            events: &self.events,
        }
    }
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

fn fnv(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(FNV_PRIME);
    }
    h
}

fn little_endian() -> Result<()> {
    if cfg!(target_endian = "big") {
        return Err(Error::Checkpoint(
            "checkpoints hold little-endian state arrays; this machine is big-endian".into(),
        ));
    }
    Ok(())
}

/// A writer that keeps the checksum of what went through it.
struct Enc<W: Write> {
    w: W,
    hash: u64,
}

impl<W: Write> Enc<W> {
    fn bytes(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.hash = fnv(self.hash, b);
        self.w.write_all(b)
    }
    fn u8(&mut self, x: u8) -> std::io::Result<()> {
        self.bytes(&[x])
    }
    fn u32(&mut self, x: u32) -> std::io::Result<()> {
        self.bytes(&x.to_le_bytes())
    }
    fn u64(&mut self, x: u64) -> std::io::Result<()> {
        self.bytes(&x.to_le_bytes())
    }
    fn f64(&mut self, x: f64) -> std::io::Result<()> {
        self.u64(x.to_bits())
    }
    fn str(&mut self, s: &str) -> std::io::Result<()> {
        self.u64(s.len() as u64)?;
        self.bytes(s.as_bytes())
    }
    fn array<P: bytemuck::Pod>(&mut self, a: &[P]) -> std::io::Result<()> {
        self.u64(a.len() as u64)?;
        self.bytes(bytemuck::cast_slice(a))
    }
    fn state<T: Real>(&mut self, s: &State<T>) -> std::io::Result<()> {
        self.array(&s.kin)?;
        self.array(&s.contacts)?;
        self.array(&s.flags)?;
        self.array(&s.bond)?;
        self.array(&s.bond_status)
    }
}

/// Writes the checkpoint to `w` in the format of the module header.
pub fn encode(w: impl Write, p: Parts<'_>) -> Result<()> {
    little_endian()?;
    let mut e = Enc {
        w,
        hash: FNV_OFFSET,
    };
    let io = |e: std::io::Error| Error::Checkpoint(format!("writing: {e}"));
    (|| -> std::io::Result<()> {
        e.bytes(MAGIC)?;
        e.u32(VERSION)?;
        e.u32(match p.state {
            AnyState::F64(_) => 8,
            AnyState::F32(_) => 4,
        })?;
        e.str(p.scene)?;
        e.str(p.backend)?;
        e.str(&crate::base::provenance::build())?;
        e.u64(p.history.len() as u64)?;
        for h in p.history {
            e.str(h)?;
        }
        let m = p.mark;
        for x in [
            m.total,
            m.cs,
            m.time_steps,
            m.pending_from as u64,
            m.frames_every,
        ] {
            e.u64(x)?;
        }
        for x in [m.work, m.wall_seconds, m.frame_seconds] {
            e.f64(x)?;
        }
        match p.state {
            AnyState::F64(s) => e.state(s)?,
            AnyState::F32(s) => e.state(s)?,
        }
        e.u64(p.rows.len() as u64)?;
        for r in p.rows {
            e.u64(r.compressive_step)?;
            for x in [r.eps_yy, r.eps_xx, r.sigma_yy, r.sigma_xx] {
                e.f64(x)?;
            }
            for x in [r.compacted as u64, r.compactions, r.broken_bonds as u64] {
                e.u64(x)?;
            }
            e.f64(r.kinetic)?;
        }
        e.u64(p.events.len() as u64)?;
        for v in p.events {
            e.u64(v.step)?;
            e.u8(match v.kind {
                EventKind::Compaction => 0,
                EventKind::BreakTension => 1,
                EventKind::BreakShear => 2,
            })?;
            e.u64(v.index as u64)?;
            e.u32(v.number)?;
            e.f64(v.fn_)?;
            e.f64(v.fs)?;
            e.u8(v.wall.unwrap_or(255))?;
            e.f64(v.sigma_yy)?;
            e.u32(v.trigger)?;
            e.u32(v.runner)?;
            e.f64(v.runner_r)?;
            e.f64(v.settled_fn)?;
        }
        let sum = e.hash;
        e.bytes(&sum.to_le_bytes())?;
        e.w.flush()
    })()
    .map_err(io)
}

/// A reader of the bytes after the magic and the version.
struct Dec<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Dec<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| Error::Checkpoint(format!("truncated at byte {}", self.at)))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn usize(&mut self) -> Result<usize> {
        let x = self.u64()?;
        usize::try_from(x).map_err(|_| Error::Checkpoint(format!("count {x} too large")))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn str(&mut self) -> Result<String> {
        let n = self.usize()?;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| Error::Checkpoint("a text field is not UTF-8".into()))
    }
    fn array<P: bytemuck::Pod>(&mut self) -> Result<Vec<P>> {
        let n = self.usize()?;
        let bytes = n
            .checked_mul(std::mem::size_of::<P>())
            .ok_or_else(|| Error::Checkpoint(format!("count {n} too large")))?;
        Ok(bytemuck::pod_collect_to_vec(self.take(bytes)?))
    }
    fn state<T: Real>(&mut self) -> Result<State<T>> {
        Ok(State {
            kin: self.array::<Kin<T>>()?,
            contacts: self.array::<StepContacts<T>>()?,
            flags: self.array::<ElemFlags>()?,
            bond: self.array::<BondForce<T>>()?,
            bond_status: self.array::<u32>()?,
        })
    }
}

/// Reads a checkpoint from its bytes: refused with the reason if the magic, the version, the
/// checksum or the lengths are wrong.
pub fn from_bytes(b: &[u8]) -> Result<Checkpoint> {
    little_endian()?;
    if b.len() < 16 + 8 || &b[..8] != MAGIC {
        return Err(Error::Checkpoint(
            "not a cbdem checkpoint (no CBDEMCKP header)".into(),
        ));
    }
    let (body, sum) = b.split_at(b.len() - 8);
    let mut d = Dec { b: body, at: 8 };
    let version = d.u32()?;
    if version != VERSION {
        return Err(Error::Checkpoint(format!(
            "format version {version} (written by {} cbdem); this cbdem reads version {VERSION}",
            if version < VERSION {
                "an older"
            } else {
                "a newer"
            }
        )));
    }
    if fnv(FNV_OFFSET, body).to_le_bytes() != sum {
        return Err(Error::Checkpoint(
            "checksum mismatch: the file is damaged".into(),
        ));
    }
    let width = d.u32()?;
    let scene = d.str()?;
    let backend = d.str()?;
    let build = d.str()?;
    let n = d.usize()?;
    let mut history = Vec::with_capacity(n.min(64));
    for _ in 0..n {
        history.push(d.str()?);
    }
    let mut u = [0u64; 5];
    for x in &mut u {
        *x = d.u64()?;
    }
    let mut f = [0f64; 3];
    for x in &mut f {
        *x = d.f64()?;
    }
    let mark = Mark {
        total: u[0],
        cs: u[1],
        time_steps: u[2],
        pending_from: usize::try_from(u[3])
            .map_err(|_| Error::Checkpoint("pending_from too large".into()))?,
        frames_every: u[4],
        work: f[0],
        wall_seconds: f[1],
        frame_seconds: f[2],
    };
    let state = match width {
        8 => AnyState::F64(d.state()?),
        4 => AnyState::F32(d.state()?),
        w => {
            return Err(Error::Checkpoint(format!(
                "precision of {w} bytes per scalar (8: f64, 4: f32)"
            )))
        }
    };
    let n = d.usize()?;
    let mut rows = Vec::with_capacity(n.min(1 << 20));
    for _ in 0..n {
        rows.push(Row {
            compressive_step: d.u64()?,
            eps_yy: d.f64()?,
            eps_xx: d.f64()?,
            sigma_yy: d.f64()?,
            sigma_xx: d.f64()?,
            compacted: d.usize()?,
            compactions: d.u64()?,
            broken_bonds: d.usize()?,
            kinetic: d.f64()?,
        });
    }
    let n = d.usize()?;
    let mut events = Vec::with_capacity(n.min(1 << 20));
    for _ in 0..n {
        let step = d.u64()?;
        let kind = match d.u8()? {
            0 => EventKind::Compaction,
            1 => EventKind::BreakTension,
            2 => EventKind::BreakShear,
            k => return Err(Error::Checkpoint(format!("event kind {k}"))),
        };
        events.push(Event {
            step,
            kind,
            index: d.usize()?,
            number: d.u32()?,
            fn_: d.f64()?,
            fs: d.f64()?,
            wall: match d.u8()? {
                255 => None,
                w => Some(w),
            },
            sigma_yy: d.f64()?,
            trigger: d.u32()?,
            runner: d.u32()?,
            runner_r: d.f64()?,
            settled_fn: d.f64()?,
        });
    }
    if d.at != body.len() {
        return Err(Error::Checkpoint(format!(
            "{} bytes after the events",
            body.len() - d.at
        )));
    }
    if mark.pending_from > events.len() || rows.len() as u64 != mark.cs {
        return Err(Error::Checkpoint(format!(
            "inconsistent: {} rows and {} events at compressive step {} (pending from {})",
            rows.len(),
            events.len(),
            mark.cs,
            mark.pending_from
        )));
    }
    Ok(Checkpoint {
        scene,
        backend,
        build,
        history,
        mark,
        state,
        rows,
        events,
    })
}

/// The checkpoint file of an output folder.
pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE)
}

/// Writes the checkpoint into `dir` through a temporary file of its own, fsync and a rename;
/// a failed write (a full disk) removes its temporary and leaves the previous checkpoint.
pub fn save(dir: &Path, p: Parts<'_>) -> Result<()> {
    let path = path(dir);
    let tmp = crate::base::files::temp_beside(&path);
    let written = write_through(&tmp, &path, p);
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

fn write_through(tmp: &Path, path: &Path, p: Parts<'_>) -> Result<()> {
    let err = |source| Error::Output {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(tmp).map_err(err)?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    encode(&mut w, p).map_err(|e| match e {
        // The I/O error of a write (a full disk) names the file, as any output's does.
        Error::Checkpoint(m) => err(std::io::Error::other(m)),
        other => other,
    })?;
    let file = w.into_inner().map_err(|e| err(e.into_error()))?;
    file.sync_all().map_err(err)?;
    drop(file);
    std::fs::rename(tmp, path).map_err(err)
}

/// Refuses a checkpoint written by another build of cbdem, unless `any_version`.
pub fn check_build(c: &Checkpoint, any_version: bool) -> Result<()> {
    let ours = crate::base::provenance::build();
    if c.build == ours || any_version {
        return Ok(());
    }
    Err(Error::OtherBuild {
        written_by: c.build.clone(),
        ours,
    })
}

/// Reads `dir/checkpoint.bin`.
pub fn load(dir: &Path) -> Result<Checkpoint> {
    let path = path(dir);
    let bytes = std::fs::read(&path)
        .map_err(|e| Error::Checkpoint(format!("cannot read {}: {e}", path.display())))?;
    from_bytes(&bytes).map_err(|e| match e {
        Error::Checkpoint(m) => Error::Checkpoint(format!("{}: {m}", path.display())),
        other => other,
    })
}
