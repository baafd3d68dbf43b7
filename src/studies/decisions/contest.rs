//! Two contacts of one element racing to its cap, judged at any k from one force state.
//!
//! An element's cap on a contact c is r_c(k) = (Fn_c² + (|Fs_c|/k)²)/Ff_c²; the contact with
//! the largest r_c triggers (docs/model.md §4). From one force state the order of two contacts
//! can only change with k through the shear term, so it flips at most once, at
//!
//!   k\*² = (Fs1²/F1² − Fs2²/F2²) / (Fn2²/F2² − Fn1²/F1²),
//!
//! which is the issue's k\*² = (Fn1²·r1² − Fn2²·r2²)/(Fn2² − Fn1²) (r = |Fs|/Fn) where both
//! contacts are judged with the same Ff. No positive k\*² means one contact leads at every k.

use serde::Serialize;

/// How near a wall (element centre to wall, in d) a compaction counts as at the wall.
pub const WALL_ZONE: f64 = 3.0;

/// Which contacts of an element count as what, for the trigger mix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// An intact bond to an element that has not compacted.
    Intact,
    /// A broken bond still in compression: a frictional contact that may slide.
    Broken,
    /// A bond (intact or broken) to an element that has compacted before.
    CompactedPartner,
    /// A wall.
    Wall,
}

impl ContactKind {
    pub fn name(self) -> &'static str {
        match self {
            ContactKind::Intact => "intact",
            ContactKind::Broken => "broken",
            ContactKind::CompactedPartner => "compacted_partner",
            ContactKind::Wall => "wall",
        }
    }
}

/// One compressive contact of an element at the time step the cap check read it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Contact {
    /// The event code of the contact (`1 + bond`, or `WALL_EVENT | wall`).
    pub code: u32,
    /// The element at the other end (None for a wall).
    pub partner: Option<usize>,
    /// Direction from the element to the partner (degrees from +x); for a wall, its normal
    /// pointing out of the lattice (180 left, 0 right, 270 bottom, 90 top).
    pub direction_deg: f64,
    pub kind: ContactKind,
    /// Fn (N, > 0) and |Fs| (N) as the cap reads them.
    pub fn_: f64,
    pub fs: f64,
    /// The Ff the cap judges this contact with (N): the element's, or under
    /// `cap_strength = "weaker_end"` the weaker end's.
    pub ff: f64,
    /// Whether the reading lets it trigger at all (`trigger = "intact_bonds"`, `cap_on_walls`).
    pub eligible: bool,
}

impl Contact {
    /// r(k) = (Fn² + (|Fs|/k)²)/Ff²; `inv_k` = 1/k (0: k = ∞).
    pub fn r(&self, inv_k: f64) -> f64 {
        let s = self.fs * inv_k;
        (self.fn_ * self.fn_ + s * s) / (self.ff * self.ff)
    }

    /// |Fs|/Fn.
    pub fn shear_ratio(&self) -> f64 {
        self.fs / self.fn_
    }

    /// "120° to 312", "wall 90°": how the tables name a contact.
    pub fn label(&self) -> String {
        match self.partner {
            Some(p) => format!("{:.0}° to {p}", self.direction_deg),
            None => format!("wall {:.0}°", self.direction_deg),
        }
    }
}

/// The k at which contacts a and b exchange their order, if they do at some 0 < k < ∞.
pub fn k_star(a: &Contact, b: &Contact) -> Option<f64> {
    let (fa2, fb2) = (a.ff * a.ff, b.ff * b.ff);
    let num = a.fs * a.fs / fa2 - b.fs * b.fs / fb2;
    let den = b.fn_ * b.fn_ / fb2 - a.fn_ * a.fn_ / fa2;
    let k2 = num / den;
    (den != 0.0 && k2.is_finite() && k2 > 0.0).then(|| k2.sqrt())
}

/// The ks a counterfactual table asks about, as 1/k (0: k = ∞).
pub const K_SET: [f64; 6] = [0.5, 0.75, 1.0, 1.5, 2.0, f64::INFINITY];

/// The eligible contact with the largest r at 1/k = `inv_k` (the first on a tie, as the
/// kernel ranks), as an index into `contacts`.
pub fn winner(contacts: &[Contact], inv_k: f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (n, c) in contacts.iter().enumerate() {
        if !c.eligible {
            continue;
        }
        let r = c.r(inv_k);
        if best.is_none_or(|(_, b)| r > b) {
            best = Some((n, r));
        }
    }
    best.map(|(n, _)| n)
}

/// 1/k of a k of [`K_SET`].
pub fn inv(k: f64) -> f64 {
    if k.is_finite() {
        1.0 / k
    } else {
        0.0
    }
}

/// The issue's decision point: the trigger and the runner-up lead to different partners, are
/// within `R_GAP` of each other in cap ratio, and differ in |Fs|/Fn by more than `SHEAR_GAP`.
pub const R_GAP: f64 = 0.03;
pub const SHEAR_GAP: f64 = 0.05;

///
/// "Within 3 %" is on the force ratio √r = √(Fn² + (|Fs|/k)²)/Ff, how far along the cap's
/// radius the contact is (the issue's 1.039 against 1.014 for element 259 at k = 0.5 are
/// these); on r itself, the squared ratio that tip.csv lists, the same race is 5 % apart.
pub fn is_decision(trigger: &Contact, runner: &Contact, inv_k: f64) -> bool {
    let (r1, r2) = (trigger.r(inv_k).sqrt(), runner.r(inv_k).sqrt());
    let other_partner = trigger.partner.is_none() || trigger.partner != runner.partner;
    other_partner
        && trigger.code != runner.code
        && (r1 - r2).abs() <= R_GAP * r1.max(r2)
        && (trigger.shear_ratio() - runner.shear_ratio()).abs() > SHEAR_GAP
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bond(fn_: f64, fs: f64, ff: f64) -> Contact {
        Contact {
            code: 1,
            partner: Some(1),
            direction_deg: 0.0,
            kind: ContactKind::Intact,
            fn_,
            fs,
            ff,
            eligible: true,
        }
    }

    /// The issue's element 259 in small_k0.5: bond 767 (Fn 26.11, |Fs| 4.14) against bond 628
    /// (26.38, 2.11): their order flips at k* = √(12.69/14.20) = 0.945.
    #[test]
    fn k_star_of_element_259_is_the_issues() {
        let a = bond(26.11, 4.14, 26.36);
        let b = bond(26.38, 2.11, 26.36);
        let k = k_star(&a, &b).unwrap();
        assert!((k - 0.9454).abs() < 1e-3, "{k}");
        // Below k*, the more sheared bond leads; above, the more compressed one.
        assert!(a.r(1.0 / 0.9) > b.r(1.0 / 0.9));
        assert!(a.r(1.0 / 1.0) < b.r(1.0 / 1.0));
        // At k* both have the same r.
        assert!((a.r(1.0 / k) - b.r(1.0 / k)).abs() < 1e-12);
    }

    #[test]
    fn no_flip_when_one_contact_leads_in_both_terms() {
        let a = bond(26.0, 4.0, 25.5);
        let b = bond(25.0, 2.0, 25.5);
        assert_eq!(k_star(&a, &b), None);
        assert_eq!(k_star(&b, &a), None);
        // Equal Fn: the order is the shear's at every k, no finite flip.
        assert_eq!(k_star(&bond(25.0, 4.0, 25.5), &bond(25.0, 2.0, 25.5)), None);
    }

    #[test]
    fn winner_follows_k_and_skips_ineligible_contacts() {
        let mut cs = vec![bond(26.11, 4.14, 25.5), bond(26.38, 2.11, 25.5)];
        assert_eq!(winner(&cs, inv(0.5)), Some(0));
        assert_eq!(winner(&cs, inv(2.0)), Some(1));
        assert_eq!(winner(&cs, inv(f64::INFINITY)), Some(1));
        cs[1].eligible = false;
        assert_eq!(winner(&cs, inv(2.0)), Some(0));
        cs[0].eligible = false;
        assert_eq!(winner(&cs, inv(2.0)), None);
    }

    #[test]
    fn decision_needs_close_caps_and_a_shear_contrast() {
        // Element 259 in small_k0.5 at Ff 26.36 N: √r 1.039 against 1.013 (r 1.080 against
        // 1.027), within 3 % on the force ratio.
        let a = bond(26.11, 4.14, 26.36);
        let mut b = bond(26.38, 2.11, 26.36);
        b.code = 2;
        b.partner = Some(2);
        assert!(is_decision(&a, &b, inv(0.5)));
        // The same partner is no choice between paths.
        let mut same = b;
        same.partner = a.partner;
        assert!(!is_decision(&a, &same, inv(0.5)));
        // Far apart in r: no race.
        let mut far = b;
        far.fn_ = 20.0;
        assert!(!is_decision(&a, &far, inv(0.5)));
        // No shear contrast: k cannot tell them apart.
        let mut flat = b;
        flat.fs = 4.0;
        assert!(!is_decision(&a, &flat, inv(0.5)));
    }
}
