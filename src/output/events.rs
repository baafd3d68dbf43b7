//! events.csv: every compaction and bond break, in time-step order.

use std::path::Path;

use crate::base::error::Result;
use crate::model::records::{Event, EventKind};
use crate::model::state::WALL_EVENT;
use crate::scene::WALL_NAMES;

pub const FILE: &str = "events.csv";

pub const HEADER: &str =
    "time_step,kind,index,compaction_number,fn_n,fs_n,wall,sigma_yy_pa,trigger,runner,runner_r,settled_fn_n\n";

/// A value, or an empty field for NaN ("not known").
fn num(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else {
        format!("{x:.9e}")
    }
}

/// One line of the file.
pub fn line(e: &Event) -> String {
    format!(
        "{},{},{},{},{:.9e},{:.9e},{},{},{},{},{},{}\n",
        e.step,
        e.kind.name(),
        e.index,
        e.number,
        e.fn_,
        e.fs,
        e.wall
            .map_or(String::new(), |w| WALL_NAMES[w as usize].to_string()),
        num(e.sigma_yy),
        contact_name(e.trigger),
        contact_name(e.runner),
        if e.kind == EventKind::Compaction {
            num(e.runner_r)
        } else {
            String::new()
        },
        num(e.settled_fn),
    )
}

/// The whole file.
pub fn csv(events: &[Event]) -> String {
    let mut s = String::from(HEADER);
    for e in events {
        s += &line(e);
    }
    s
}

/// A contact code as the file writes it: `b<bond>`, `wall_<name>`, or empty for none.
pub fn contact_name(code: u32) -> String {
    if code == 0 {
        String::new()
    } else if code & WALL_EVENT != 0 {
        format!("wall_{}", WALL_NAMES[(code & 3) as usize])
    } else {
        format!("b{}", code - 1)
    }
}

/// The inverse of [`contact_name`].
pub fn contact_code(name: &str) -> u32 {
    if let Some(w) = name.strip_prefix("wall_") {
        WALL_NAMES
            .iter()
            .position(|n| *n == w)
            .map_or(0, |w| WALL_EVENT | w as u32)
    } else if let Some(b) = name.strip_prefix('b') {
        b.parse::<u32>().map_or(0, |b| b + 1)
    } else {
        0
    }
}

/// Parses the file's text (the inverse of [`csv`], to the 10 digits written). The last four
/// columns came later: a file without them reads as "not known".
pub fn parse(text: &str) -> Vec<Event> {
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 8 {
            continue;
        }
        let kind = match f[1] {
            "compaction" => EventKind::Compaction,
            "break_tension" => EventKind::BreakTension,
            _ => EventKind::BreakShear,
        };
        out.push(Event {
            step: f[0].parse().unwrap_or(0),
            kind,
            index: f[2].parse().unwrap_or(0),
            number: f[3].parse().unwrap_or(0),
            fn_: f[4].parse().unwrap_or(f64::NAN),
            fs: f[5].parse().unwrap_or(f64::NAN),
            wall: WALL_NAMES.iter().position(|w| *w == f[6]).map(|w| w as u8),
            sigma_yy: f[7].parse().unwrap_or(f64::NAN),
            trigger: f.get(8).map_or(0, |x| contact_code(x)),
            runner: f.get(9).map_or(0, |x| contact_code(x)),
            runner_r: f.get(10).and_then(|x| x.parse().ok()).unwrap_or(0.0),
            settled_fn: f.get(11).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN),
        });
    }
    out
}

/// The events of a run folder's file.
pub fn read(dir: &Path) -> Result<Vec<Event>> {
    Ok(parse(&super::read(&dir.join(FILE))?))
}
