//! The band-angle estimator on synthetic compacted sets of known geometry (lattice sites near polylines).

use cbdem::band::segments::{segments, Band};
use cbdem::model::lattice::Lattice;

const D: f64 = 1.0;

/// Sites of a 41-row × 60-column lattice (mm, d = 1 mm) within `half` of any of the polyline's pieces.
fn near(poly: &[[f64; 2]], half: f64) -> Vec<[f64; 2]> {
    let lat = Lattice::build(41, 60, D);
    lat.pos
        .iter()
        .copied()
        .filter(|p| {
            poly.windows(2).any(|w| {
                let (a, b) = (w[0], w[1]);
                let ab = [b[0] - a[0], b[1] - a[1]];
                let ap = [p[0] - a[0], p[1] - a[1]];
                let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1]))
                    .clamp(0.0, 1.0);
                let q = [a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1]];
                (q[0] * q[0] + q[1] * q[1]).sqrt() <= half
            })
        })
        .collect()
}

fn longest(b: &Band, n: usize) -> Vec<&cbdem::band::segments::Segment> {
    let mut s: Vec<_> = b.segments.iter().collect();
    s.sort_by(|a, b| b.length_mm.total_cmp(&a.length_mm));
    s.truncate(n);
    s
}

#[test]
fn a_horizontal_line_is_90_degrees() {
    let row20 = Lattice::build(41, 60, D).pos[Lattice::build(41, 60, D).index(20, 0)][1];
    let b = segments(&near(&[[5.0, row20], [50.0, row20]], 0.3), D);
    println!("{:?}", b.segments);
    assert_eq!(b.segments.len(), 1);
    assert!((b.segments[0].gamma_deg - 90.0).abs() < 3.0);
    assert!((b.segments[0].length_mm - 45.0).abs() < 2.0);
    assert!(b.segments[0].thickness < 1.3);
}

#[test]
fn a_45_degree_v_gives_two_45_degree_arms_and_a_turn() {
    let apex = [30.0, 10.0];
    let b = segments(&near(&[[15.0, 25.0], apex, [45.0, 25.0]], 0.5), D);
    let arms = longest(&b, 2);
    println!("{:?}", b.segments);
    for s in &arms {
        assert!((s.gamma_deg - 45.0).abs() < 3.0, "arm at {}", s.gamma_deg);
        assert!(s.length_mm > 15.0);
    }
    assert!(
        arms[0].slope_deg * arms[1].slope_deg < 0.0,
        "arms rise to opposite sides"
    );
    assert!(
        b.turns
            .iter()
            .any(|t| ((t[0] - apex[0]).powi(2) + (t[1] - apex[1]).powi(2)).sqrt() < 2.5),
        "turn near the apex: {:?}",
        b.turns
    );
}

#[test]
fn a_chevron_turning_at_the_top_wall_gives_two_arms_at_60_degrees() {
    // From the left, rising at 30° from the horizontal (γ = 60°) to the top wall, then back down.
    let lat = Lattice::build(41, 60, D);
    let top = lat.height - 0.5;
    let rise = 30f64.to_radians().tan();
    let x_apex = 10.0 + (top - 20.0) / rise;
    let b = segments(
        &near(
            &[[10.0, 20.0], [x_apex, top], [2.0 * x_apex - 10.0, 20.0]],
            0.5,
        ),
        D,
    );
    println!("{:?}", b.segments);
    // Exactly the two arms: a third (spurious) segment or a lost arm is a wrong band.
    assert_eq!(b.segments.len(), 2, "{:?}", b.segments);
    for s in &b.segments {
        assert!((s.gamma_deg - 60.0).abs() < 3.0, "arm at {}", s.gamma_deg);
        assert!(s.length_mm > 20.0, "arm of {} mm", s.length_mm);
    }
    assert!(
        b.segments[0].slope_deg > 0.0 && b.segments[1].slope_deg < 0.0,
        "the left arm rises, the right one falls: {:?}",
        b.segments
    );
    assert!(
        b.turns
            .iter()
            .any(|t| (t[0] - x_apex).abs() < 2.5 && (t[1] - top).abs() < 2.5),
        "{:?}",
        b.turns
    );
}

#[test]
fn a_thick_band_is_one_segment_several_elements_across() {
    let b = segments(&near(&[[4.0, 17.3], [52.0, 17.3]], 1.6), D);
    println!("{:?}", b.segments);
    let main = longest(&b, 1)[0];
    assert!((main.gamma_deg - 90.0).abs() < 3.0);
    assert!(main.thickness >= 3.0, "thickness {}", main.thickness);
    assert!(main.elements as f64 >= 0.9 * b.elements as f64);
}

#[test]
fn scattered_noise_does_not_hide_or_bend_the_band() {
    let mut pts = near(&[[5.0, 20.8], [50.0, 27.0]], 0.5); // γ = 82.2°
    let band_pts = pts.len();
    let lat = Lattice::build(41, 60, D);
    // A fixed linear congruential sequence picks 40 scattered sites.
    let mut x: u64 = 12345;
    for _ in 0..40 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let p = lat.pos[(x >> 33) as usize % lat.len()];
        if !pts.contains(&p) {
            pts.push(p);
        }
    }
    let b = segments(&pts, D);
    println!("{:?}", b.segments);
    let main = longest(&b, 1)[0];
    let expected = 90.0 - (6.2f64 / 45.0).atan().to_degrees();
    assert!(
        (main.gamma_deg - expected).abs() < 3.0,
        "γ {} expected {expected}",
        main.gamma_deg
    );
    assert!(main.elements as f64 >= 0.8 * band_pts as f64);
    for s in &b.segments {
        if !std::ptr::eq(s, main) {
            assert!(s.elements < band_pts / 3, "spurious segment {s:?}");
        }
    }
}
