//! stress_strain.csv and events.csv written line by line as a run goes and flushed every
//! compressive step, so a killed run leaves its history; the run rewrites them whole at the end.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{events, stress_strain};
use crate::base::error::{Error, Result};
use crate::model::records::Event;
use crate::model::records::Row;

/// One streamed file.
struct Writer {
    out: BufWriter<File>,
    path: PathBuf,
}

impl Writer {
    fn open(dir: &Path, name: &str, header: &str) -> Result<Writer> {
        let path = dir.join(name);
        let mut w = Writer {
            out: BufWriter::new(File::create(&path).map_err(|source| Error::Output {
                path: path.clone(),
                source,
            })?),
            path,
        };
        w.append(std::iter::once(header.to_string()))?;
        Ok(w)
    }

    /// Appends the lines and flushes.
    fn append(&mut self, lines: impl Iterator<Item = String>) -> Result<()> {
        let err = |source| Error::Output {
            path: self.path.clone(),
            source,
        };
        for l in lines {
            self.out.write_all(l.as_bytes()).map_err(err)?;
        }
        self.out.flush().map_err(err)
    }
}

/// The two streamed files of a run folder.
pub struct Stream {
    rows: Writer,
    events: Writer,
    /// Rows are kept every this many compressive steps (`output.every`).
    every: u64,
}

impl Stream {
    pub fn open(dir: &Path, every: u64) -> Result<Stream> {
        Ok(Stream {
            rows: Writer::open(dir, stress_strain::FILE, stress_strain::HEADER)?,
            events: Writer::open(dir, events::FILE, events::HEADER)?,
            every,
        })
    }

    /// Writes what a run had streamed by its checkpoint: its kept rows and its final events.
    pub fn replay(&mut self, rows: &[Row], events: &[Event]) -> Result<()> {
        self.events.append(events.iter().map(events::line))?;
        let every = self.every;
        self.rows.append(
            rows.iter()
                .filter(|r| r.compressive_step.is_multiple_of(every))
                .map(stress_strain::line),
        )
    }

    /// After a compressive step: its row (where kept) and the events final by then.
    pub fn step(&mut self, row: &Row, events: &[Event]) -> Result<()> {
        if !events.is_empty() {
            self.events.append(events.iter().map(events::line))?;
        }
        if row.compressive_step.is_multiple_of(self.every) {
            self.rows
                .append(std::iter::once(stress_strain::line(row)))?;
        }
        Ok(())
    }
}
