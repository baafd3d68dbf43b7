//! Rock properties → interelement parameters (docs/model.md §2, and the 2-D reading of §9).

use serde::{Deserialize, Serialize};

/// Which conversion formulas turn E and ν into spring stiffnesses (docs/model.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Conversion {
    /// Appendix A as published, for a 3-D close packing (Ks/Kn = 0.17 for ν = 0.16).
    #[default]
    #[serde(rename = "3d")]
    ThreeD,
    /// A single hexagonal layer of normal and shear springs (Ks/Kn = 0.45 for ν = 0.16).
    #[serde(rename = "2d")]
    TwoD,
}

impl Conversion {
    /// Largest Poisson's ratio (exclusive) for which Ks stays positive.
    pub fn nu_limit(self) -> f64 {
        match self {
            Conversion::ThreeD => 0.2,
            Conversion::TwoD => 1.0 / 3.0,
        }
    }
}

/// The five rock properties and the element diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rock {
    /// Young's modulus E (Pa).
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Uniaxial tensile strength Tu (Pa).
    pub tensile: f64,
    /// Uniaxial compressive strength Cu (Pa).
    pub compressive: f64,
    /// Coefficient of internal friction μi.
    pub friction: f64,
    /// Element diameter d (m).
    pub diameter: f64,
}

/// Interelement parameters (docs/model.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interelement {
    /// Normal stiffness Kn (N/m).
    pub kn: f64,
    /// Shear stiffness Ks (N/m).
    pub ks: f64,
    /// Interelement friction coefficient μp.
    pub mu_p: f64,
    /// Tensile breaking force Fb (N).
    pub fb: f64,
    /// Initial shear resistance Fs0 (N).
    pub fs0: f64,
}

impl Interelement {
    /// Breaking displacement Xb = Fb / Kn (m).
    pub fn xb(&self) -> f64 {
        self.fb / self.kn
    }
}

/// Converts rock properties with the chosen formulas. The caller has checked
/// that ν is below [`Conversion::nu_limit`], so that Ks > 0.
pub fn convert(rock: &Rock, conversion: Conversion) -> Interelement {
    let Rock {
        young: e,
        poisson: nu,
        tensile: tu,
        compressive: cu,
        friction: mu_i,
        diameter: d,
    } = *rock;
    let s2 = std::f64::consts::SQRT_2;
    let (kn, ks) = match conversion {
        Conversion::ThreeD => (
            s2 * e * d / (4.0 * (1.0 - 2.0 * nu)),
            s2 * (1.0 - 5.0 * nu) * e * d / (4.0 * (1.0 + nu) * (1.0 - 2.0 * nu)),
        ),
        Conversion::TwoD => {
            let s3 = 3f64.sqrt();
            (
                e * d / (s3 * (1.0 - nu)),
                (1.0 - 3.0 * nu) * e * d / (s3 * (1.0 + nu) * (1.0 - nu)),
            )
        }
    };
    let i = ((1.0 + mu_i * mu_i).sqrt() + mu_i).powi(2);
    let mu_p = (-2.0 * s2 + s2 * i) / (2.0 + 2.0 * i);
    // The strength formulas are the published ones for both conversions: they
    // depend on the stiffnesses only through the ratio Ks/Kn.
    let fb = (3.0 * kn + ks) / (6.0 * s2 * (kn + ks)) * tu * d * d;
    let fs0 = (1.0 - s2 * mu_p) / 6.0 * cu * d * d;
    Interelement {
        kn,
        ks,
        mu_p,
        fb,
        fs0,
    }
}

/// Young's modulus and Poisson's ratio of a single hexagonal layer of normal
/// (Kn) and shear (Ks) springs of spacing d, in plane stress per unit thickness d:
/// E = 2√3·Kn(Kn+Ks)/((3Kn+Ks)·d), ν = (Kn−Ks)/(3Kn+Ks) (docs/model.md §9).
pub fn hexagonal_layer_elastic(kn: f64, ks: f64, d: f64) -> (f64, f64) {
    let s3 = 3f64.sqrt();
    (
        2.0 * s3 * kn * (kn + ks) / ((3.0 * kn + ks) * d),
        (kn - ks) / (3.0 * kn + ks),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> Rock {
        Rock {
            young: 15e9,
            poisson: 0.16,
            tensile: 10e6,
            compressive: 180e6,
            friction: 1.0,
            diameter: 1e-3,
        }
    }

    fn three_sig(a: f64, b: f64) -> bool {
        ((a - b) / b).abs() < 5e-3
    }

    #[test]
    fn reproduces_the_reference_parameters() {
        let p = convert(&reference(), Conversion::ThreeD);
        assert!(three_sig(p.kn, 7.80e6), "Kn = {}", p.kn);
        assert!(three_sig(p.ks, 1.345e6), "Ks = {}", p.ks);
        assert!(three_sig(p.ks / p.kn, 0.172), "Ks/Kn = {}", p.ks / p.kn);
        assert!(three_sig(p.fb, 3.19), "Fb = {}", p.fb);
        assert!(three_sig(p.fs0, 13.18), "Fs0 = {}", p.fs0);
        assert!(three_sig(p.mu_p, 0.3964), "mu_p = {}", p.mu_p);
        assert!(three_sig(2.0 * p.fs0, 26.36), "Ff = {}", 2.0 * p.fs0);
        assert!(three_sig(p.xb(), 4.09e-7), "Xb = {}", p.xb());
    }

    #[test]
    fn two_d_conversion_round_trips_through_the_layer_moduli() {
        let rock = reference();
        let p = convert(&rock, Conversion::TwoD);
        assert!(three_sig(p.ks / p.kn, 0.448), "Ks/Kn = {}", p.ks / p.kn);
        let (e, nu) = hexagonal_layer_elastic(p.kn, p.ks, rock.diameter);
        assert!(((e - rock.young) / rock.young).abs() < 1e-12, "E = {e}");
        assert!((nu - rock.poisson).abs() < 1e-12, "nu = {nu}");
    }

    #[test]
    fn shear_stiffness_vanishes_at_the_nu_limit() {
        for conv in [Conversion::ThreeD, Conversion::TwoD] {
            let mut rock = reference();
            rock.poisson = conv.nu_limit();
            assert!(convert(&rock, conv).ks.abs() < 1e-3, "{conv:?}");
        }
    }
}
