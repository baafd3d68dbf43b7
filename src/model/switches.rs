//! The one list of kernel features a scene can compile out, and the readings that act as switches.
//!
//! The GPU pipelines get these as WGSL `override` constants of the same names
//! (see `shaders/common.wgsl`); the CPU kernels test the same flags, so a
//! feature that is off takes the same path on both backends.

use serde::Serialize;

use crate::model::params::Derived;
use crate::scene::readings::{
    CapCheck, CapShearForce, CapStrength, RepeatCompaction, Shrink, TensionShearLimit, Trigger,
    WallStiffness,
};
use crate::scene::Scene;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Switches {
    /// Shear springs (off when Ks = 0 or `interelement.shear = false`).
    pub shear: bool,
    /// Bonds can break (tension and shear).
    pub breakage: bool,
    /// The yield cap and compaction.
    pub cap: bool,
    /// The cap depends on |Fs| somewhere (some k finite).
    pub cap_shear: bool,
    /// k differs between elements (strips); otherwise one uniform k.
    pub per_element_k: bool,
    /// Gravity on.
    pub gravity: bool,
    /// Walls are elastic planes; off with a boundary layer of driven elements.
    pub wall_springs: bool,
    /// Reading: only the more loaded end of a critical bond shrinks.
    pub shrink_one_end: bool,
    /// Reading: wall contacts can reach the cap.
    pub cap_on_walls: bool,
    /// Reading: shear limit in tension is Fs0 alone (MatDEM).
    pub tension_limit_fs0: bool,
    /// Reading: the cap is checked only at the last time step of a compressive step.
    pub cap_once_per_compressive_step: bool,
    /// Reading: an element compacts again only after its forces were relieved.
    pub repeat_after_relief: bool,
    /// Reading: only the end of a critical bond ahead of the band shrinks.
    pub shrink_front_end: bool,
    /// Reading: only intact bonds trigger a compaction.
    pub intact_trigger: bool,
    /// Reading: walls of fixed wall elements (CPU reference only; not in [`Switches::list`]).
    pub wall_elements: bool,
    /// Reading: a bond's cap uses the weaker end's Ff (CPU reference only).
    pub cap_weaker_end: bool,
    /// Reading: the cap sees the shear force before sliding (CPU reference only).
    pub cap_pre_slide: bool,
    /// Reading: the quasi-static cap check. Not a kernel feature (the kernels never check the cap
    /// then; the host loop of src/backend/quasi_static.rs does), so not in [`Switches::list`].
    pub cap_quasi_static: bool,
}

impl Switches {
    pub fn new(scene: &Scene, derived: &Derived) -> Switches {
        let r = &scene.readings;
        let k = scene.cap.resolved_k();
        let cap = scene.cap.enabled && scene.cap.max_compactions > 0;
        Switches {
            shear: derived.ks > 0.0,
            breakage: scene.interelement.breakable,
            cap,
            cap_shear: cap && k.values().iter().any(|k| k.is_finite()),
            per_element_k: cap && k.per_element(),
            gravity: scene.loading.gravity > 0.0,
            wall_springs: r.wall_stiffness != WallStiffness::BoundaryLayer,
            shrink_one_end: cap && r.shrink == Shrink::MoreLoadedEnd,
            cap_on_walls: cap && r.cap_on_walls && r.wall_stiffness != WallStiffness::BoundaryLayer,
            tension_limit_fs0: r.tension_shear_limit == TensionShearLimit::Matdem,
            cap_once_per_compressive_step: r.cap_check == CapCheck::PerCompressiveStep,
            repeat_after_relief: r.repeat_compaction == RepeatCompaction::AfterRelief,
            shrink_front_end: cap && r.shrink == Shrink::FrontEnd,
            intact_trigger: cap && r.trigger == Trigger::IntactBonds,
            cap_quasi_static: cap && r.cap_check == CapCheck::QuasiStatic,
            wall_elements: r.wall_stiffness == WallStiffness::WallElements,
            cap_weaker_end: cap && r.cap_strength == CapStrength::WeakerEnd,
            cap_pre_slide: cap && r.cap_shear_force == CapShearForce::BeforeSlide,
        }
    }

    /// Every switch with its name, in one fixed order (for reports and shader constants).
    pub fn list(&self) -> [(&'static str, bool); 14] {
        [
            ("SHEAR", self.shear),
            ("BREAKAGE", self.breakage),
            ("CAP", self.cap),
            ("CAP_SHEAR", self.cap_shear),
            ("PER_ELEMENT_K", self.per_element_k),
            ("GRAVITY", self.gravity),
            ("WALL_SPRINGS", self.wall_springs),
            ("SHRINK_ONE_END", self.shrink_one_end),
            ("CAP_ON_WALLS", self.cap_on_walls),
            ("TENSION_LIMIT_FS0", self.tension_limit_fs0),
            (
                "CAP_ONCE_PER_COMPRESSIVE_STEP",
                self.cap_once_per_compressive_step,
            ),
            ("REPEAT_AFTER_RELIEF", self.repeat_after_relief),
            ("SHRINK_FRONT_END", self.shrink_front_end),
            ("INTACT_TRIGGER", self.intact_trigger),
        ]
    }
}
