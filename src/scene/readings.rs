//! The readings of docs/model.md §9: where the paper leaves a choice, a scene option with the paper's default.
//!
//! The kernels take these as switches (see [`crate::model::switches`]); no reading is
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
    /// is at its cap (src/backend/quasi_static.rs; both backends).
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
    /// Each wall is a row of fixed, unbonded, frictionless wall elements of diameter d, 0.8·d
    /// apart along the wall, as MatDEM's box builder makes its boxes (docs/model.md §10),
    /// driven as the plane walls are. A contact with a wall element is a compression-only
    /// spring Kw along the line of centres, so it pushes a boundary element sideways as well;
    /// the cap (with `cap_on_walls`) sees its force as it sees any contact's. Each row is
    /// centred on its wall (so the model stays mirror-symmetric) and placed to touch the
    /// boundary elements nearest to one of its elements, so the others start with a gap
    /// (`crate::cpu::wall_elements`). CPU reference only (an exploratory reading).
    WallElements,
}

/// Whose failure force Ff a bond's cap is judged with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CapStrength {
    /// Each end with its own Ff (a seed's bond to a regular element compacts the seed alone).
    #[default]
    OwnElement,
    /// Both ends with the weaker end's Ff, min(Ff_i, Ff_j), as MatDEM breaks a bond at the
    /// weaker of its elements' strengths. A bond at that cap shrinks each end the shrink
    /// reading allows: under `shrink = every_element` both ends, so a seed's regular
    /// neighbours yield at the seed's 0.1·Ff. A wall contact keeps the element's own Ff.
    /// CPU reference only (an exploratory reading).
    WeakerEnd,
}

/// Which shear force the cap is judged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CapShearForce {
    /// |Fs| after this time step's shear break and sliding (docs/model.md §4).
    #[default]
    AfterSlide,
    /// The elastic |Fs| = Ks·|Xs| of this time step before a break or slide scales it back,
    /// as in MatDEM's contact update where sliding and breaking never happen in the same time
    /// step. CPU reference only (an exploratory reading).
    BeforeSlide,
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
    pub cap_strength: CapStrength,
    pub cap_shear_force: CapShearForce,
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
            cap_strength: CapStrength::default(),
            cap_shear_force: CapShearForce::default(),
        }
    }
}

impl Readings {
    /// The first reading of this set that lives in the CPU reference alone, as its scene key and
    /// value (the fast path and the GPU refuse a scene that has one).
    pub fn twin_only(&self) -> Option<String> {
        if self.wall_stiffness == WallStiffness::WallElements {
            return Some("readings.wall_stiffness = \"wall_elements\"".into());
        }
        if self.cap_strength == CapStrength::WeakerEnd {
            return Some("readings.cap_strength = \"weaker_end\"".into());
        }
        if self.cap_shear_force == CapShearForce::BeforeSlide {
            return Some("readings.cap_shear_force = \"before_slide\"".into());
        }
        None
    }
}
