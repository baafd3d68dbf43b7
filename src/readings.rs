//! The readings of docs/model.md §9: where the paper leaves a choice, a scene option with the paper's default.
//!
//! The kernels take these as switches (see [`crate::switches`]); no reading is
//! a copy of kernel code.

use serde::{Deserialize, Serialize};

/// Which element shrinks when a bond's force state reaches a cap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Shrink {
    /// Every element whose own cap is reached by one of its contacts.
    #[default]
    EveryElement,
    /// Only the more loaded end of a critical bond: the end whose cap is
    /// exceeded by the larger ratio (Fn² + (|Fs|/k)²)/Ff²; on an exact tie the
    /// end with the larger sum of compressive normal forces; on a tie of both
    /// (a mirror-symmetric bond) both ends, since nothing tells them apart.
    MoreLoadedEnd,
    /// Only the end of a critical bond that is ahead of the band: the end with
    /// fewer compacted neighbours (its partner on the bond not counted; an end
    /// with no compaction left is never the front). A tie goes to the more
    /// loaded end as in `MoreLoadedEnd`, an exact tie of both to both ends.
    /// So a compaction drops the bond's Fn by ε·R0·Kn (19.5 N), not twice that.
    FrontEnd,
}

/// Which contacts of an element can trigger its compaction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Trigger {
    /// Any compressive contact, intact bond or broken one.
    #[default]
    AnyContact,
    /// Intact bonds only ("the force state of a bond"); wall contacts still
    /// follow `cap_on_walls`.
    IntactBonds,
}

/// Where the shear stiffness Ks comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShearStiffness {
    /// The conversion formulas (`material.conversion`), or `interelement.Ks` if given.
    #[default]
    Conversion,
    /// Kn from the conversion, and Ks such that a single hexagonal layer has the
    /// Poisson's ratio the paper tested on its lattice (`material.tested_nu`,
    /// 0.19): ν = (Kn − Ks)/(3Kn + Ks), so Ks = Kn·(1 − 3ν)/(1 + ν).
    TestedNu,
}

/// Shear limit of an intact bond while it carries tension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TensionShearLimit {
    /// `Fs0 + μp·Fn` (reduced by the tension), the paper's equation.
    #[default]
    Paper,
    /// `Fs0` alone, as in MatDEM's code.
    Matdem,
}

/// When the cap is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CapCheck {
    /// Every time step ("compacted immediately").
    EveryStep,
    /// Once per compressive step, after its settling time steps: the default, chosen by the
    /// readings search (docs/results/paper/readings.md) together with `cap_on_walls`.
    #[default]
    PerCompressiveStep,
    /// After the settling time steps, only the contact with the largest cap ratio compacts (and
    /// its mirror twin), the model settles again with the walls held, and so on until no contact
    /// is at its cap (src/quasi_static.rs; both backends).
    QuasiStatic,
}

/// When an element that has compacted may compact again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RepeatCompaction {
    /// At any later time step.
    #[default]
    AnyStep,
    /// Only after all of its contacts have dropped below its cap.
    AfterRelief,
}

/// How the walls hold the lattice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallStiffness {
    /// Rigid smooth planes with Kw = Kn.
    #[default]
    Kn,
    /// Rigid smooth planes with Kw = 2·Kn.
    #[serde(rename = "2kn")]
    TwoKn,
    /// No wall springs: the outermost elements (those touching a wall) move
    /// with their wall in its normal direction, free along it; the wall force
    /// is the reaction that holds them.
    BoundaryLayer,
}

/// All readings (docs/model.md §9). The default reading is the combination that reproduced
/// most of the paper's observations in the readings search: the cap acts on wall contacts too,
/// and is checked once per compressive step; everything else as first listed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Readings {
    pub shrink: Shrink,
    pub cap_on_walls: bool,
    pub tension_shear_limit: TensionShearLimit,
    pub cap_check: CapCheck,
    pub repeat_compaction: RepeatCompaction,
    pub wall_stiffness: WallStiffness,
    pub trigger: Trigger,
    pub ks: ShearStiffness,
}

impl Default for Readings {
    fn default() -> Readings {
        Readings {
            shrink: Shrink::default(),
            cap_on_walls: true,
            tension_shear_limit: TensionShearLimit::default(),
            cap_check: CapCheck::default(),
            repeat_compaction: RepeatCompaction::default(),
            wall_stiffness: WallStiffness::default(),
            trigger: Trigger::default(),
            ks: ShearStiffness::default(),
        }
    }
}
