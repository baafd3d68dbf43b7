//! The structure-of-arrays state: one array per scalar of [`crate::model::state::Kin`], `StepContacts`,
//! `ElemFlags` and `BondForce`, and raw views of them for the thread team.

/// Declares a struct of arrays with a shared view, a mutable view and a raw view whose
/// parts the team hands to its threads.
macro_rules! soa {
    ($(#[$m:meta])* $name:ident, $shared:ident, $part:ident, $raw:ident { $($(#[$fm:meta])* $f:ident : $t:ty),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $name<T> { $($(#[$fm])* pub $f: Vec<$t>,)* }

        /// Every item, shared.
        pub struct $shared<'a, T> { $(pub $f: &'a [$t],)* }

        /// A range of items, to write.
        pub struct $part<'a, T> { $(pub $f: &'a mut [$t],)* }

        /// Raw pointers to the arrays, for the team (see [`crate::fast::team`] for the discipline).
        pub struct $raw<T> { $($f: *mut $t,)* len: usize }

        impl<T> Clone for $raw<T> {
            fn clone(&self) -> Self {
                *self
            }
        }
        impl<T> Copy for $raw<T> {}

        impl<T: Copy + Default> $name<T> {
            /// `len` items, all zero.
            pub fn zeroed(len: usize) -> Self {
                $name { $($f: vec![<$t>::default(); len],)* }
            }
        }

        impl<T> $name<T> {
            pub fn shared(&self) -> $shared<'_, T> {
                $shared { $($f: &self.$f,)* }
            }
            pub fn part(&mut self) -> $part<'_, T> {
                $part { $($f: &mut self.$f,)* }
            }
            pub fn raw(&mut self) -> $raw<T> {
                let len = self.len();
                $raw { $($f: self.$f.as_mut_ptr(),)* len }
            }
        }

        impl<T> $part<'_, T> {
            /// Items `start..start + n` of this part.
            pub fn sub(&mut self, start: usize, n: usize) -> $part<'_, T> {
                $part { $($f: &mut self.$f[start..start + n],)* }
            }
        }

        impl<T> $raw<T> {
            /// # Safety
            /// Nobody writes any item while the view lives.
            pub unsafe fn shared<'a>(&self) -> $shared<'a, T> {
                $shared { $($f: std::slice::from_raw_parts(self.$f, self.len),)* }
            }
            /// # Safety
            /// `start + n <= len`, and nobody else reads or writes items `start..start + n` while the view lives.
            pub unsafe fn part<'a>(&self, start: usize, n: usize) -> $part<'a, T> {
                debug_assert!(start + n <= self.len);
                $part { $($f: std::slice::from_raw_parts_mut(self.$f.add(start), n),)* }
            }
        }
    };
}

soa!(
    /// Element state: kinematics, wall forces, event records, flags, and two derived arrays.
    Elems, ElemsRef, ElemsMut, ElemsRaw {
        ux: T, uy: T,
        /// Kahan compensation of u.
        cx: T, cy: T,
        vx: T, vy: T,
        ax: T, ay: T,
        /// Wall forces (left, right, bottom, top).
        w0: T, w1: T, w2: T, w3: T,
        ev_fn: T, ev_fs: T, runner_r: T,
        compactions: u32, armed: u32, event: u32, runner: u32,
        /// Radius lost, `T::of_u32(compactions) · shrink`, kept with `compactions`.
        dr: T,
        /// Scratch: this step's sum of bond forces, as the twin's `integrate` forms it.
        sx: T, sy: T,
    }
);

soa!(
    /// Bond state in the fast numbering ([`crate::fast::numbering::Layout`]).
    Bonds, BondsRef, BondsMut, BondsRaw {
        fn_: T, fs: T, nx: T, ny: T, xn: T, ut: T, slip: T,
        status: u32,
        /// Force on the second element, `Fn·n − Fs·t`, as the twin's `integrate` forms it.
        fx: T, fy: T,
    }
);

impl<T> Elems<T> {
    pub fn len(&self) -> usize {
        self.ux.len()
    }
    pub fn is_empty(&self) -> bool {
        self.ux.is_empty()
    }
}

impl<T> Bonds<T> {
    pub fn len(&self) -> usize {
        self.fn_.len()
    }
    pub fn is_empty(&self) -> bool {
        self.fn_.is_empty()
    }
}

/// A bond's force on its second element, `Fn·n − Fs·t`, as the twin's `integrate` forms it
/// (kept per bond for the element phase's sums).
#[inline(always)]
pub fn force_on_second<T: crate::base::real::Real>(fn_: T, fs: T, n0: T, n1: T) -> (T, T) {
    (fn_ * n0 + fs * n1, fn_ * n1 - fs * n0)
}
