//! The switches the fast inner loops test, resolved at compile time per scene variant.
//!
//! The WGSL kernels take the switches as `override` constants; here a [`Features`] type carries
//! them, so a monomorphised loop has no test per bond. [`Fixed`] bakes them in as const
//! generics; [`RuntimeFeatures`] reads them at run time (loop-invariant) for the combinations not
//! specialised, and computes the same bits.

use crate::model::switches::Switches;

/// The switches the bond and element loops need.
pub trait Features: Copy + Send + Sync + 'static {
    fn shear(self) -> bool;
    fn breakage(self) -> bool;
    fn tension_limit_fs0(self) -> bool;
    fn wall_springs(self) -> bool;
    fn gravity(self) -> bool;
}

/// A variant with its switches as constants (shear, breakage, tension limit Fs0, wall
/// springs, gravity).
#[derive(Debug, Clone, Copy, Default)]
pub struct Fixed<const S: bool, const B: bool, const T: bool, const W: bool, const G: bool>;

impl<const S: bool, const B: bool, const T: bool, const W: bool, const G: bool> Features
    for Fixed<S, B, T, W, G>
{
    #[inline(always)]
    fn shear(self) -> bool {
        S
    }
    #[inline(always)]
    fn breakage(self) -> bool {
        B
    }
    #[inline(always)]
    fn tension_limit_fs0(self) -> bool {
        T
    }
    #[inline(always)]
    fn wall_springs(self) -> bool {
        W
    }
    #[inline(always)]
    fn gravity(self) -> bool {
        G
    }
}

/// Any combination, read at run time.
#[derive(Debug, Clone, Copy)]
pub struct RuntimeFeatures {
    pub shear: bool,
    pub breakage: bool,
    pub tension_limit_fs0: bool,
    pub wall_springs: bool,
    pub gravity: bool,
}

impl Features for RuntimeFeatures {
    #[inline(always)]
    fn shear(self) -> bool {
        self.shear
    }
    #[inline(always)]
    fn breakage(self) -> bool {
        self.breakage
    }
    #[inline(always)]
    fn tension_limit_fs0(self) -> bool {
        self.tension_limit_fs0
    }
    #[inline(always)]
    fn wall_springs(self) -> bool {
        self.wall_springs
    }
    #[inline(always)]
    fn gravity(self) -> bool {
        self.gravity
    }
}

impl RuntimeFeatures {
    pub fn of(sw: &Switches) -> RuntimeFeatures {
        RuntimeFeatures {
            shear: sw.shear,
            breakage: sw.breakage,
            tension_limit_fs0: sw.tension_limit_fs0,
            wall_springs: sw.wall_springs,
            gravity: sw.gravity,
        }
    }
}

/// The default reading (shear, breakage, the paper's tension limit, wall springs, no gravity).
pub type PaperFeatures = Fixed<true, true, false, true, false>;
/// The default with MatDEM's tension limit.
pub type Matdem = Fixed<true, true, true, true, false>;
/// No shear springs.
pub type NoShear = Fixed<false, true, false, true, false>;

/// Which variant a scene's switches select.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Default,
    Matdem,
    NoShear,
    /// Not specialised: [`RuntimeFeatures`].
    Generic,
}

impl Variant {
    pub fn of(sw: &Switches) -> Variant {
        match (
            sw.shear,
            sw.breakage,
            sw.tension_limit_fs0,
            sw.wall_springs,
            sw.gravity,
        ) {
            (true, true, false, true, false) => Variant::Default,
            (true, true, true, true, false) => Variant::Matdem,
            (false, true, false, true, false) => Variant::NoShear,
            _ => Variant::Generic,
        }
    }
}
