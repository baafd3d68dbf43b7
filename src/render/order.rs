//! The compaction-order view: each compacted element coloured by the compressive step of its
//! first compaction (viridis, early dark purple to late yellow), intact elements grey, seeds
//! ringed in the seed blue: the colour map of `final_order.png` (drawn by [`super::final_pictures::final_order_png`]) and of the order frames.
//!
//! The snapshot does not carry the first-compaction step: it comes from the run's events
//! ([`first_compaction_steps`]) or, during a run, from [`OrderColors::record`] fed with each
//! compressive step's events. An element whose first compaction lies after the snapshot's
//! compressive step is drawn intact, so a frame remade from a finished run's events shows the
//! order as it stood then.

use plotters::prelude::{ColorMap, ViridisRGB};

use crate::model::records::{Event, EventKind};
use crate::model::setup::Setup;

/// Intact elements in the order view: a neutral grey, off the viridis map's hues.
pub const ORDER_INTACT: [u8; 3] = [205, 205, 205];

/// File name of the final order frame in a run folder.
pub const FINAL_ORDER: &str = "final_order.png";

/// Colour of a first compaction at compressive step `cs` on a map from `lo` (dark purple) to
/// `hi` (yellow); steps outside are clamped, and a map of one step (`hi <= lo`) is all `lo`.
pub fn order_color(cs: u64, lo: u64, hi: u64) -> [u8; 3] {
    let t = if hi <= lo {
        0.0
    } else {
        (cs.clamp(lo, hi) - lo) as f64 / (hi - lo) as f64
    };
    let c = ViridisRGB.get_color_normalized(t as f32, 0.0, 1.0);
    [c.0, c.1, c.2]
}

/// Compressive step of each element's first compaction (`None`: never compacted): its earliest
/// compaction event, compressive step = time step ÷ substeps, rounded up ([`crate::model::snapshot::FirstCompaction`]).
pub fn first_compaction_steps(setup: &Setup, events: &[Event]) -> Vec<Option<u64>> {
    let mut first = crate::model::snapshot::FirstCompaction::new(setup);
    first.record(events);
    first.steps()
}

/// What the order view colours by: first-compaction steps and the range of the colour map.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderColors {
    /// Compressive step of each element's first compaction.
    pub first_cs: Vec<Option<u64>>,
    /// Steps at the bottom and at the top of the colour map.
    pub lo: u64,
    pub hi: u64,
}

impl OrderColors {
    /// The map spans the first and the last first compaction (1 to 1 when none compacted): the
    /// most contrast for one picture, such as final_order.png.
    pub fn new(first_cs: Vec<Option<u64>>) -> OrderColors {
        let lo = first_cs.iter().flatten().min().copied().unwrap_or(1);
        let hi = first_cs.iter().flatten().max().copied().unwrap_or(lo);
        OrderColors { first_cs, lo, hi }
    }

    /// A fixed map, e.g. 1 to the run's last compressive step, so that frames of a movie
    /// colour an element alike from frame to frame.
    pub fn with_range(first_cs: Vec<Option<u64>>, lo: u64, hi: u64) -> OrderColors {
        OrderColors { first_cs, lo, hi }
    }

    /// [`OrderColors::with_range`] over `range` where one is given, else [`OrderColors::new`].
    pub fn in_range(first_cs: Vec<Option<u64>>, range: Option<[u64; 2]>) -> OrderColors {
        match range {
            Some([lo, hi]) => OrderColors::with_range(first_cs, lo, hi),
            None => OrderColors::new(first_cs),
        }
    }

    /// Notes the first compactions among `events` (the range is left as it is).
    pub fn record(&mut self, events: &[Event], substeps: u64) {
        for e in events {
            if e.kind != EventKind::Compaction || e.number != 1 {
                continue;
            }
            let cs = e.step.div_ceil(substeps.max(1));
            if let Some(slot) = self.first_cs.get_mut(e.index) {
                *slot = Some(slot.map_or(cs, |old| old.min(cs)));
            }
        }
    }

    /// Colour of element `i` in a snapshot at compressive step `now` (seeds as any element:
    /// their ring is drawn over the disc).
    pub fn color(&self, i: usize, now: u64) -> [u8; 3] {
        match self.first_cs.get(i).copied().flatten() {
            Some(cs) if cs <= now => order_color(cs, self.lo, self.hi),
            _ => ORDER_INTACT,
        }
    }
}
