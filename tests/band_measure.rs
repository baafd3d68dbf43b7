//! The band measures (arms, limbs, front steps, central onset) on fabricated runs of known
//! geometry: lattice sites near polylines, compacted in the order in which a band would grow from
//! the seeds, without running the simulator.

use cbdem::band::limbs::{limbs, Limb, Limbs};
use cbdem::band::run_band::{analyze, band_elements, BandReport};
use cbdem::engine::{Event, EventKind};
use cbdem::model::measure::Row;
use cbdem::model::setup::Setup;
use cbdem::model::snapshot::Snapshot;
use cbdem::scene::Scene;

/// The small model: 13 rows × 48 columns, the paper's four central seeds.
fn small() -> Setup {
    let text = "[lattice]\nrows = 13\ncolumns = 48\n[loading]\ncompressive_steps = 100\n\
                [seeds]\nelements = [[6, 23], [6, 24], [5, 23], [7, 23]]\n";
    Setup::new(Scene::parse(text, "small").unwrap(), false).unwrap()
}

/// The large model: 27 rows × 96 columns, three central seeds.
fn tall() -> Setup {
    let text = "[lattice]\nrows = 27\ncolumns = 96\n[loading]\ncompressive_steps = 100\n\
                [seeds]\nelements = [[13, 46], [13, 47], [13, 48]]\n";
    Setup::new(Scene::parse(text, "tall").unwrap(), false).unwrap()
}

fn mm(s: &Setup, i: usize) -> [f64; 2] {
    s.lattice.pos[i].map(|v| v * 1e3)
}

fn seed_centre(s: &Setup) -> [f64; 2] {
    let seeds: Vec<usize> = (0..s.lattice.len()).filter(|&i| s.seeds[i]).collect();
    let n = seeds.len() as f64;
    [
        seeds.iter().map(|&i| mm(s, i)[0]).sum::<f64>() / n,
        seeds.iter().map(|&i| mm(s, i)[1]).sum::<f64>() / n,
    ]
}

/// Sites within `half` (mm) of any piece of the polyline.
fn near(s: &Setup, poly: &[[f64; 2]], half: f64) -> Vec<usize> {
    (0..s.lattice.len())
        .filter(|&i| {
            let p = mm(s, i);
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

fn neighbours(s: &Setup, i: usize) -> Vec<usize> {
    let (start, adj) = s.lattice.adjacency();
    adj[start[i] as usize..start[i + 1] as usize]
        .iter()
        .map(|&e| {
            let [a, b] = s.lattice.bonds[(e >> 1) as usize];
            if a as usize == i {
                b as usize
            } else {
                a as usize
            }
        })
        .collect()
}

/// The seeds, then `set` in breadth-first order from them through the lattice (ties by index):
/// the order in which a band grows from the seeds.
fn growth_order(s: &Setup, set: &[usize]) -> Vec<usize> {
    let mut inside = vec![false; s.lattice.len()];
    for &i in set {
        inside[i] = true;
    }
    let mut order: Vec<usize> = (0..s.lattice.len()).filter(|&i| s.seeds[i]).collect();
    let mut seen = vec![false; s.lattice.len()];
    for &i in &order {
        seen[i] = true;
    }
    let mut k = 0;
    while k < order.len() {
        let mut next: Vec<usize> = neighbours(s, order[k])
            .into_iter()
            .filter(|&j| inside[j] && !seen[j])
            .collect();
        next.sort();
        for j in next {
            seen[j] = true;
            order.push(j);
        }
        k += 1;
    }
    assert_eq!(
        order.iter().filter(|&&i| !s.seeds[i]).count(),
        set.iter().filter(|&&i| !s.seeds[i]).count(),
        "the fabricated band is connected to the seeds"
    );
    order
}

fn compaction(index: usize, step: u64, number: u32, sigma_yy: f64, wall: Option<u8>) -> Event {
    Event {
        step,
        kind: EventKind::Compaction,
        index,
        number,
        fn_: 0.0,
        fs: 0.0,
        wall,
        sigma_yy,
        trigger: 0,
        runner: 0,
        runner_r: 0.0,
        settled_fn: f64::NAN,
    }
}

/// First compactions in `order`, one per time step.
fn events(order: &[usize]) -> Vec<Event> {
    order
        .iter()
        .enumerate()
        .map(|(k, &i)| compaction(i, 1000 + 7 * k as u64, 1, 20e6 + k as f64, None))
        .collect()
}

/// A final snapshot with the elements of `events` compacted, at their initial positions.
fn snapshot(s: &Setup, events: &[Event]) -> Snapshot {
    let lat = &s.lattice;
    let mut compactions = vec![0u32; lat.len()];
    for e in events.iter().filter(|e| e.kind == EventKind::Compaction) {
        compactions[e.index] = compactions[e.index].max(e.number);
    }
    Snapshot {
        scene: s.scene.name.clone(),
        k: "2".into(),
        compressive_step: 100,
        eps_yy: 0.0,
        sigma_yy: 0.0,
        walls_mm: [0.0, lat.width * 1e3, 0.0, lat.height * 1e3],
        extent_mm: [lat.width * 1e3, lat.height * 1e3],
        x: lat.pos.iter().map(|p| (p[0] * 1e3) as f32).collect(),
        y: lat.pos.iter().map(|p| (p[1] * 1e3) as f32).collect(),
        r: vec![(lat.d * 0.5e3) as f32; lat.len()],
        compactions,
        seed: s.seeds.clone(),
        stress_yy: vec![0.0; lat.len()],
        broken: Vec::new(),
        ..Snapshot::default()
    }
}

/// Fabricates the run of a band over `set` grown from the seeds and analyses it.
fn run_of(s: &Setup, set: &[usize]) -> (BandReport, Vec<usize>) {
    let order = growth_order(s, set);
    let ev = events(&order);
    let snap = snapshot(s, &ev);
    let members = band_elements(s, &snap.compactions, &ev);
    assert_eq!(members.len(), order.len(), "every site is a band element");
    (analyze(s, &snap, &[], &ev), order)
}

fn close(x: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (x - want).abs() <= tol,
        "{what}: {x} instead of {want} ± {tol}"
    );
}

fn close_to(p: [f64; 2], q: [f64; 2], tol: f64, what: &str) {
    let dist = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    assert!(dist <= tol, "{what}: {p:?} is {dist} mm from {q:?}");
}

/// Every quadrant of an arm set at γ = 45° with the slope sign of an X about the centre.
fn assert_x_arms(set: &cbdem::band::arms::ArmSet, what: &str) {
    for (q, sign, name) in [
        (&set.upper_left, -1.0, "upper left"),
        (&set.upper_right, 1.0, "upper right"),
        (&set.lower_left, 1.0, "lower left"),
        (&set.lower_right, -1.0, "lower right"),
    ] {
        assert!(q.count >= 5, "{what} {name}: {} points", q.count);
        close(q.gamma_deg.unwrap(), 45.0, 3.0, &format!("{what} {name} γ"));
        close(
            q.slope_deg.unwrap(),
            45.0 * sign,
            3.0,
            &format!("{what} {name} slope"),
        );
        assert!(q.anisotropy.unwrap() > 0.9, "{what} {name}: {q:?}");
        assert!(q.spread_d.unwrap() < 0.6, "{what} {name}: {q:?}");
    }
    close(
        set.arm_gamma_deg.unwrap(),
        45.0,
        3.0,
        &format!("{what} arm γ"),
    );
}

#[test]
fn an_x_from_the_seed_has_four_45_degree_arms_and_two_straight_limbs() {
    let s = tall();
    let c = seed_centre(&s);
    let l = 10.0;
    let mut set = near(&s, &[[c[0] - l, c[1] - l], [c[0] + l, c[1] + l]], 0.5);
    set.extend(near(&s, &[[c[0] - l, c[1] + l], [c[0] + l, c[1] - l]], 0.5));
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.arms);
    println!("{:#?}", r.limbs);
    println!("{:#?}", r.front_steps);
    assert_x_arms(&r.arms.first_24, "first 24");
    assert_x_arms(&r.arms.first_48, "first 48");
    assert_x_arms(&r.arms.within_10mm, "within 10 mm");
    assert_eq!(r.arms.first_24.elements, 24);
    assert_eq!(r.arms.first_48.elements, 48);
    // Two straight limbs crossing at the seed, no turn.
    let long: Vec<_> = r
        .limbs
        .limbs
        .iter()
        .filter(|l| l.length_mm > 10.0)
        .collect();
    assert_eq!(long.len(), 2, "{:?}", r.limbs.limbs);
    for limb in &long {
        close(limb.gamma_deg, 45.0, 3.0, "limb γ");
        close(limb.length_mm, 2.0 * l * 2f64.sqrt(), 2.0, "limb length");
    }
    assert!(long[0].slope_deg * long[1].slope_deg < 0.0);
    assert!(r.limbs.turns.is_empty(), "{:?}", r.limbs.turns);
    assert_eq!(r.limbs.junctions.len(), 1);
    close_to(r.limbs.junctions[0], c, 1.0, "junction");
    close(r.limbs.mean_gamma_deg.unwrap(), 45.0, 3.0, "mean limb γ");
    // A 45° line on the hexagonal lattice: about 0.27 of its steps horizontal.
    let f = &r.front_steps;
    assert_eq!(f.detached, 0);
    assert_eq!(f.steps, set.iter().filter(|&&i| !s.seeds[i]).count());
    close(
        f.share_horizontal.unwrap(),
        0.27,
        0.1,
        "share of horizontal steps",
    );
    close(f.stride_mean_gamma_deg.unwrap(), 45.0, 3.0, "stride γ");
    let central: usize = f.stride_histogram[3..=6].iter().sum();
    assert!(central as f64 >= 0.9 * f.strides as f64, "{f:?}");
}

#[test]
fn a_bow_tie_gives_45_degree_arms_and_limbs_turning_to_horizontal_tails() {
    // An X out to 6 mm either side of the seed, whose four arms then turn horizontal to ±30 mm.
    let s = tall();
    let c = seed_centre(&s);
    let (a, t) = (6.0, 30.0);
    let mut set = Vec::new();
    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        let corner = [c[0] + sx * a, c[1] + sy * a];
        set.extend(near(&s, &[c, corner, [c[0] + sx * t, corner[1]]], 0.5));
    }
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.limbs);
    println!("{:#?}", r.band.segments);
    assert_x_arms(&r.arms.first_24, "first 24");
    let diagonal: Vec<_> = r
        .limbs
        .limbs
        .iter()
        .filter(|l| l.gamma_deg < 70.0)
        .collect();
    let tails: Vec<_> = r
        .limbs
        .limbs
        .iter()
        .filter(|l| l.gamma_deg >= 70.0)
        .collect();
    assert_eq!(r.limbs.limbs.len(), 6, "{:?}", r.limbs.limbs);
    assert_eq!(diagonal.len(), 2);
    for limb in &diagonal {
        close(limb.gamma_deg, 45.0, 3.0, "diagonal γ");
        close(
            limb.length_mm,
            2.0 * a * 2f64.sqrt(),
            2.0,
            "diagonal length",
        );
    }
    for limb in &tails {
        close(limb.gamma_deg, 90.0, 3.0, "tail γ");
        close(limb.length_mm, t - a, 2.0, "tail length");
    }
    assert_eq!(r.limbs.turns.len(), 4, "{:?}", r.limbs.turns);
    for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
        let corner = [c[0] + sx * a, c[1] + sy * a];
        let turn = r
            .limbs
            .turns
            .iter()
            .find(|x| ((x.at[0] - corner[0]).powi(2) + (x.at[1] - corner[1]).powi(2)).sqrt() < 1.5)
            .unwrap_or_else(|| panic!("no turn at {corner:?}: {:?}", r.limbs.turns));
        close(turn.angle_deg, 45.0, 4.0, "turn angle");
        assert!(!turn.at_wall);
    }
}

#[test]
fn a_diamond_that_turns_horizontal_gives_its_edges_and_tails() {
    // From the seed two diamonds (vertices 6 mm up and down, 12 mm out), then horizontal tails
    // from their far vertices to 40 mm either side.
    let s = tall();
    let c = seed_centre(&s);
    let (h, far, t) = (6.0, 12.0, 40.0);
    let mut set = Vec::new();
    for sx in [-1.0, 1.0] {
        let tip = [c[0] + sx * far, c[1]];
        for sy in [-1.0, 1.0] {
            set.extend(near(&s, &[c, [c[0] + sx * h, c[1] + sy * h], tip], 0.5));
        }
        set.extend(near(&s, &[tip, [c[0] + sx * t, c[1]]], 0.5));
    }
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.arms);
    println!("{:#?}", r.limbs);
    assert_x_arms(&r.arms.first_24, "first 24");
    // Within 10 mm the far edges come in, falling back towards the axis: the arms flatten.
    let g10 = r.arms.within_10mm.arm_gamma_deg.unwrap();
    assert!(g10 > 50.0, "within 10 mm: {g10}");
    let lim = &r.limbs;
    assert_eq!(lim.limbs.len(), 8, "{:?}", lim.limbs);
    let tails: Vec<_> = lim.limbs.iter().filter(|l| l.gamma_deg > 70.0).collect();
    assert_eq!(tails.len(), 2);
    for l in &tails {
        close(l.gamma_deg, 90.0, 3.0, "tail γ");
        close(l.length_mm, t - far, 2.0, "tail length");
    }
    for l in lim.limbs.iter().filter(|l| l.gamma_deg <= 70.0) {
        close(l.gamma_deg, 45.0, 3.0, "edge γ");
    }
    // Two straight edges through the seed, 2·6·√2 = 17 mm long.
    let through: Vec<_> = lim
        .limbs
        .iter()
        .filter(|l| (l.length_mm - 2.0 * h * 2f64.sqrt()).abs() < 2.0)
        .collect();
    assert_eq!(through.len(), 2, "{:?}", lim.limbs);
    // Right-angle turns at the upper and lower vertices, none at the walls; junctions at the seed
    // and the far vertices (the skeleton's node there: where the converging edges share columns,
    // up to 2 mm inside the vertex).
    assert_eq!(lim.turns.len(), 4, "{:?}", lim.turns);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            let v = [c[0] + sx * h, c[1] + sy * h];
            let turn = lim
                .turns
                .iter()
                .find(|x| ((x.at[0] - v[0]).powi(2) + (x.at[1] - v[1]).powi(2)).sqrt() < 1.5)
                .unwrap_or_else(|| panic!("no turn at {v:?}: {:?}", lim.turns));
            close(turn.angle_deg, 90.0, 5.0, "turn angle");
            assert!(!turn.at_wall);
        }
    }
    assert_eq!(lim.junctions.len(), 3, "{:?}", lim.junctions);
    for j in [c, [c[0] - far, c[1]], [c[0] + far, c[1]]] {
        assert!(
            lim.junctions
                .iter()
                .any(|x| ((x[0] - j[0]).powi(2) + (x[1] - j[1]).powi(2)).sqrt() < 2.0),
            "no junction at {j:?}: {:?}",
            lim.junctions
        );
    }
}

#[test]
fn a_zigzag_reflecting_at_both_walls_gives_45_degree_limbs_and_wall_turns() {
    let s = small();
    let lat = &s.lattice;
    let (top, bottom) = (mm(&s, lat.index(11, 0))[1], mm(&s, lat.index(1, 0))[1]);
    let c = seed_centre(&s);
    // Through the seed centre at +45°, reflecting at rows 1 and 11 (next to the walls' rows).
    let x_up = c[0] + (top - c[1]);
    let x_down = c[0] - (c[1] - bottom);
    let span = top - bottom;
    let poly = [
        [x_down - 2.0 * span, bottom],
        [x_down - span, top],
        [x_down, bottom],
        [x_up, top],
        [x_up + span, bottom],
        [x_up + 2.0 * span, top],
    ];
    let set = near(&s, &poly, 0.5);
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.limbs);
    println!("{:#?}", r.band.segments);
    let lim = &r.limbs;
    assert_eq!(lim.limbs.len(), 5, "{:?}", lim.limbs);
    for (k, l) in lim.limbs.iter().enumerate() {
        close(l.gamma_deg, 45.0, 3.0, &format!("limb {k} γ"));
        close(
            l.length_mm,
            span * 2f64.sqrt(),
            2.5,
            &format!("limb {k} length"),
        );
    }
    let mut slopes: Vec<f64> = lim.limbs.iter().map(|l| l.slope_deg).collect();
    slopes.sort_by(f64::total_cmp);
    assert!(slopes[1] < 0.0 && slopes[2] > 0.0, "{slopes:?}");
    assert_eq!(lim.turns.len(), 4, "{:?}", lim.turns);
    for v in &poly[1..5] {
        let turn = lim
            .turns
            .iter()
            .find(|x| (x.at[0] - v[0]).abs() < 1.5 && (x.at[1] - v[1]).abs() < 1.5)
            .unwrap_or_else(|| panic!("no turn at {v:?}: {:?}", lim.turns));
        close(turn.angle_deg, 90.0, 5.0, "turn angle");
        assert!(turn.at_wall, "{turn:?}");
    }
    assert!(lim.junctions.is_empty(), "{:?}", lim.junctions);
    close(lim.mean_gamma_deg.unwrap(), 45.0, 3.0, "mean limb γ");
}

#[test]
fn a_thick_horizontal_band_is_one_horizontal_limb() {
    // Rows 5–7 (the seeds' rows), 3 elements thick, from x = 6 to 42 mm.
    let s = small();
    let set: Vec<usize> = (0..s.lattice.len())
        .filter(|&i| {
            let row = s.lattice.row_col[i][0];
            let x = mm(&s, i)[0];
            (5..=7).contains(&row) && (6.0..=42.0).contains(&x)
        })
        .collect();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.limbs);
    let lim = &r.limbs;
    assert_eq!(lim.limbs.len(), 1, "{:?}", lim.limbs);
    let l = &lim.limbs[0];
    close(l.gamma_deg, 90.0, 3.0, "γ");
    close(l.slope_deg.abs(), 0.0, 3.0, "slope");
    close(l.length_mm, 36.0, 1.5, "length");
    assert_eq!(l.elements, set.len());
    assert!(lim.turns.is_empty() && lim.junctions.is_empty());
    close(lim.mean_gamma_deg.unwrap(), 90.0, 3.0, "mean limb γ");
}

#[test]
fn a_single_row_band_grows_by_horizontal_steps_and_has_horizontal_arms() {
    // Row 6 from x = 10 to 38 mm, through the two seeds of that row.
    let s = small();
    let row6: Vec<usize> = (0..s.lattice.len())
        .filter(|&i| {
            let x = mm(&s, i)[0];
            s.lattice.row_col[i][0] == 6 && (10.0..=38.0).contains(&x)
        })
        .collect();
    let mut set = row6.clone();
    set.extend((0..s.lattice.len()).filter(|&i| s.seeds[i]));
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.arms);
    println!("{:#?}", r.front_steps);
    let f = &r.front_steps;
    assert_eq!(f.steps, row6.len() - 2);
    assert_eq!(f.inclined, 0);
    assert_eq!(f.share_horizontal, Some(1.0));
    assert_eq!(f.stride_mean_gamma_deg, Some(90.0));
    assert_eq!(f.stride_histogram[9], f.strides);
    assert_eq!(
        f.strides,
        row6.len() - 4,
        "two steps from each seed have no stride"
    );
    // The row is the seeds' level: each side feeds its upper and lower quadrant alike.
    for q in [
        &r.arms.first_24.upper_left,
        &r.arms.first_24.lower_left,
        &r.arms.first_24.upper_right,
        &r.arms.first_24.lower_right,
    ] {
        assert_eq!(q.count, 12);
        close(q.gamma_deg.unwrap(), 90.0, 0.01, "γ");
        close(q.anisotropy.unwrap(), 1.0, 1e-9, "anisotropy");
    }
    assert_eq!(r.limbs.limbs.len(), 1);
    close(r.limbs.limbs[0].gamma_deg, 90.0, 3.0, "limb γ");
}

/// Sites of the small lattice in rows `rows` with x in `xs` (mm).
fn block(
    s: &Setup,
    rows: std::ops::RangeInclusive<u32>,
    xs: std::ops::RangeInclusive<f64>,
) -> Vec<usize> {
    (0..s.lattice.len())
        .filter(|&i| rows.contains(&s.lattice.row_col[i][0]) && xs.contains(&mm(s, i)[0]))
        .collect()
}

#[test]
fn parallel_bands_joined_by_rungs_stay_three_straight_limbs() {
    // Bands in rows 2–3, 5–7 and 9–10 from x = 3 to 45 mm, joined by rungs (rows 4 and 8 filled)
    // at x = 10–11.5 and 36–37.5 mm: each band column beside a rung is one tall skeleton node.
    let s = small();
    let mut set = Vec::new();
    for rows in [2..=3, 5..=7, 9..=10] {
        set.extend(block(&s, rows, 3.0..=45.0));
    }
    for xs in [10.0..=11.5, 36.0..=37.5] {
        set.extend(block(&s, 4..=4, xs.clone()));
        set.extend(block(&s, 8..=8, xs));
    }
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.limbs);
    let lim = &r.limbs;
    assert_eq!(lim.limbs.len(), 3, "{:?}", lim.limbs);
    let mut ys: Vec<f64> = lim
        .limbs
        .iter()
        .map(|l| 0.5 * (l.start[1] + l.end[1]))
        .collect();
    ys.sort_by(f64::total_cmp);
    let row_y = |r: usize| mm(&s, s.lattice.index(r, 0))[1];
    for (y, want) in ys.iter().zip([
        0.5 * (row_y(2) + row_y(3)),
        row_y(6),
        0.5 * (row_y(9) + row_y(10)),
    ]) {
        close(*y, want, 0.3, "band height");
    }
    for l in &lim.limbs {
        close(l.gamma_deg, 90.0, 3.0, "band γ");
        close(l.length_mm, 42.0, 1.5, "band length");
    }
    assert!(lim.turns.is_empty(), "{:?}", lim.turns);
    assert_eq!(lim.junctions.len(), 2, "{:?}", lim.junctions);
}

#[test]
fn two_bands_merging_into_a_thick_one_give_no_steep_connectors() {
    // Thin bands in rows 2–3 and 9–10 out to the walls, merging into one block of rows 2–10
    // between x = 18 and 30 mm (a filled bow-tie's medial band): five horizontal limbs.
    let s = small();
    let mut set = Vec::new();
    for rows in [2..=3, 9..=10] {
        set.extend(block(&s, rows, 1.0..=47.0));
    }
    set.extend(block(&s, 4..=8, 18.0..=30.0));
    set.sort();
    set.dedup();
    let (r, _) = run_of(&s, &set);
    println!("{:#?}", r.limbs);
    let lim = &r.limbs;
    assert_eq!(lim.limbs.len(), 5, "{:?}", lim.limbs);
    for l in &lim.limbs {
        close(l.gamma_deg, 90.0, 3.0, "limb γ");
    }
    assert!(lim.turns.is_empty(), "{:?}", lim.turns);
    assert_eq!(lim.junctions.len(), 2, "{:?}", lim.junctions);
    close(lim.mean_gamma_deg.unwrap(), 90.0, 1.0, "mean limb γ");
}

/// A fixed linear congruential sequence.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as usize % n
    }
}

#[test]
fn scattered_noise_gives_spread_arms_and_no_long_limb() {
    let s = tall();
    let mut rng = Lcg(2024);
    let mut order = Vec::new();
    while order.len() < 200 {
        let i = rng.next(s.lattice.len());
        if !order.contains(&i) && !s.seeds[i] {
            order.push(i);
        }
    }
    let ev = events(&order);
    let snap = snapshot(&s, &ev);
    let r = analyze(&s, &snap, &[], &ev);
    println!("{:#?}", r.arms.first_48);
    println!("{:#?}", r.limbs);
    println!("{:#?}", r.front_steps);
    for set in [&r.arms.first_24, &r.arms.first_48] {
        for q in [
            &set.upper_left,
            &set.upper_right,
            &set.lower_left,
            &set.lower_right,
        ] {
            if let Some(spread) = q.spread_d {
                assert!(spread > 1.5, "noise looks like an arm: {q:?}");
            }
        }
    }
    assert!(r.limbs.longest_mm < 6.0, "{:?}", r.limbs.limbs);
    let f = &r.front_steps;
    assert!(f.detached > 2 * f.steps, "{f:?}");
    assert_eq!(f.steps + f.detached, r.band_elements);
    // No seed compacted: no central onset.
    assert_eq!(r.central_onset.element, None);
    assert_eq!(
        r.central_onset.boundary_first,
        r.central_onset.boundary_compactions > 0
    );
}

#[test]
fn the_central_onset_comes_after_the_wall_drops_and_is_told_apart_from_them() {
    let s = small();
    let lat = &s.lattice;
    let sub = s.scene.loading.substeps as u64;
    let at = |row: usize, col: usize| lat.index(row, col);
    let seeds: Vec<usize> = (0..lat.len()).filter(|&i| s.seeds[i]).collect();
    // σyy rises 1 MPa per compressive step to 25 MPa, drops after each boundary compaction.
    let drops = [(10u64, 2.0e6), (14, 1.5e6), (18, 0.5e6)];
    let sigma = |cs: u64| {
        let base = 15e6 + cs as f64 * 1e6 * 10.0 / 25.0;
        base - drops
            .iter()
            .filter(|(d, _)| cs >= *d && cs < d + 2)
            .map(|(_, x)| x)
            .sum::<f64>()
    };
    let rows: Vec<Row> = (1..=40)
        .map(|cs| Row {
            compressive_step: cs,
            eps_yy: 0.0,
            eps_xx: 0.0,
            sigma_yy: sigma(cs),
            sigma_xx: 0.0,
            compacted: 0,
            compactions: 0,
            broken_bonds: 0,
            kinetic: 0.0,
        })
        .collect();
    let mut ev = vec![
        // At the top wall, at the bottom wall, and an interior element through a wall contact.
        compaction(at(12, 10), 10 * sub - 3, 1, 25e6, None),
        compaction(at(12, 11), 10 * sub - 2, 1, 25e6, None),
        compaction(at(0, 30), 14 * sub, 1, 25.2e6, None),
        compaction(at(1, 40), 18 * sub - 1, 1, 25.5e6, Some(2)),
        // An interior element far from the seeds.
        compaction(at(3, 5), 19 * sub, 1, 26e6, None),
    ];
    for (k, &i) in seeds.iter().enumerate() {
        ev.push(compaction(i, 20 * sub + k as u64, 1, 27e6, None));
    }
    // A second compaction of a seed is no onset; the element beside the seeds is.
    ev.push(compaction(seeds[0], 21 * sub, 2, 27.5e6, None));
    let first = at(6, 22);
    ev.push(compaction(first, 22 * sub - 5, 1, 28e6, None));
    ev.push(compaction(at(6, 21), 23 * sub, 1, 28.5e6, None));
    // A boundary compaction after the onset is not in the list.
    ev.push(compaction(at(12, 30), 24 * sub, 1, 29e6, None));
    let snap = snapshot(&s, &ev);
    let r = analyze(&s, &snap, &rows, &ev);
    println!("{:#?}", r.central_onset);
    let o = &r.central_onset;
    assert_eq!(o.element, Some(first));
    assert_eq!(o.sigma_yy, Some(28e6));
    assert_eq!(o.compressive_step, Some(22));
    assert_eq!(o.step, Some(22 * sub - 5));
    let eps = cbdem::model::measure::strains(&s, s.wall_disp(22)).0;
    assert!(eps > 0.0);
    assert_eq!(o.eps_yy, Some(eps));
    assert!(o.boundary_first);
    assert_eq!(o.boundary_compactions, 4);
    assert_eq!(o.boundary_drops.len(), 3, "{:?}", o.boundary_drops);
    for (drop, (cs, size), count) in o
        .boundary_drops
        .iter()
        .zip(drops)
        .zip([2, 1, 1])
        .map(|((a, b), c)| (a, b, c))
    {
        assert_eq!(drop.compressive_step, cs);
        assert_eq!(drop.compactions, count);
        assert_eq!(drop.sigma_yy_before, sigma(cs - 1));
        assert_eq!(
            drop.sigma_yy_event,
            ev.iter()
                .find(|e| e.step.div_ceil(sub) == cs)
                .unwrap()
                .sigma_yy
        );
        // The least σyy of rows cs..cs+5 is the drop's own row.
        close(
            drop.delta_sigma.unwrap(),
            sigma(cs - 1) - sigma(cs),
            1e-6,
            "Δσ",
        );
        close(drop.delta_sigma.unwrap(), size - 0.4e6, 1e-6, "Δσ");
    }
    // The old onset is the isolated interior element at 26 MPa; the band's is at 28 MPa.
    assert_eq!(r.onset_sigma_yy, Some(26e6));
    // Sparse rows (every 5th): σyy before comes from the last row at or before cs − 1.
    let sparse: Vec<Row> = rows
        .iter()
        .copied()
        .filter(|r| r.compressive_step % 5 == 0)
        .collect();
    let o2 = cbdem::band::onset::central_onset(&s, &sparse, &ev);
    assert_eq!(o2.boundary_drops[0].sigma_yy_before, sigma(5));
    assert_eq!(o2.boundary_drops[1].sigma_yy_before, sigma(10));
    assert_eq!(o2.boundary_drops[2].sigma_yy_before, sigma(15));
    assert_eq!(o2.sigma_yy, Some(28e6));
}

/// A mirror line of the model: the vertical or the horizontal line through its centre (an odd
/// number of rows mirrors up–down onto itself).
#[derive(Clone, Copy, Debug)]
enum Mirror {
    LeftRight,
    UpDown,
}

impl Mirror {
    fn element(self, s: &Setup, i: usize) -> usize {
        let lat = &s.lattice;
        let [r, c] = lat.row_col[i];
        let (r, c) = (r as usize, c as usize);
        match self {
            Mirror::LeftRight => lat.index(r, lat.row_len(r) - 1 - c),
            Mirror::UpDown => {
                assert!(
                    lat.rows % 2 == 1,
                    "an even number of rows has no up–down mirror"
                );
                lat.index(lat.rows - 1 - r, c)
            }
        }
    }

    fn point(self, s: &Setup, p: [f64; 2]) -> [f64; 2] {
        match self {
            Mirror::LeftRight => [s.lattice.width * 1e3 - p[0], p[1]],
            Mirror::UpDown => [p[0], s.lattice.height * 1e3 - p[1]],
        }
    }

    /// Signed distance of `p` from the mirror line (mm).
    fn side(self, s: &Setup, p: [f64; 2]) -> f64 {
        match self {
            Mirror::LeftRight => p[0] - 0.5 * s.lattice.width * 1e3,
            Mirror::UpDown => p[1] - 0.5 * s.lattice.height * 1e3,
        }
    }

    fn set(self, s: &Setup, set: &[usize]) -> Vec<usize> {
        let mut out: Vec<usize> = set.iter().map(|&i| self.element(s, i)).collect();
        out.sort();
        out
    }

    /// `set` with its mirror image.
    fn with(self, s: &Setup, set: &[usize]) -> Vec<usize> {
        let mut out = self.set(s, set);
        out.extend(set);
        out.sort();
        out.dedup();
        out
    }
}

/// The limbs of the band `set` at the initial lattice positions.
fn limbs_of(s: &Setup, set: &[usize]) -> Limbs {
    let pos: Vec<[f64; 2]> = (0..s.lattice.len()).map(|i| mm(s, i)).collect();
    let walls = [0.0, s.lattice.width * 1e3, 0.0, s.lattice.height * 1e3];
    limbs(s, set, &pos, walls)
}

fn print_limbs(what: &str, l: &Limbs) {
    println!("{what}: mean γ {:?}", l.mean_gamma_deg);
    for x in &l.limbs {
        println!(
            "  γ {:6.2}  slope {:7.2}  ({:6.2}, {:5.2}) to ({:6.2}, {:5.2})  {} elements",
            x.gamma_deg, x.slope_deg, x.start[0], x.start[1], x.end[0], x.end[1], x.elements
        );
    }
}

/// The limbs `b` are the limbs `a` mirrored by `m`: as many, and each of `a` has a partner in
/// `b` with its ends mirrored (within 0.1 mm, either way round), its γ and its slope negated
/// (within 1°), and as many elements.
fn assert_mirror_images(s: &Setup, m: Mirror, a: &Limbs, b: &Limbs, what: &str) {
    let d = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
    assert_eq!(
        a.limbs.len(),
        b.limbs.len(),
        "{what} ({m:?}): {a:#?}\n{b:#?}"
    );
    for (k, x) in a.limbs.iter().enumerate() {
        let (p, q) = (m.point(s, x.start), m.point(s, x.end));
        let partner = b.limbs.iter().any(|y| {
            let ends = (d(y.start, p) <= 0.1 && d(y.end, q) <= 0.1)
                || (d(y.start, q) <= 0.1 && d(y.end, p) <= 0.1);
            let slope = (y.slope_deg + x.slope_deg).rem_euclid(180.0);
            ends && (y.gamma_deg - x.gamma_deg).abs() <= 1.0
                && slope.min(180.0 - slope) <= 1.0
                && y.elements == x.elements
        });
        assert!(
            partner,
            "{what} ({m:?}): limb {k} {x:?} has no mirror image among {:#?}",
            b.limbs
        );
    }
}

/// The limbs of a set that is its own mirror image under `m`: each limb's mirror image is one of
/// them, and as many lie on either side of the mirror line (`at_least` on each).
fn assert_symmetric(s: &Setup, m: Mirror, l: &Limbs, at_least: usize, what: &str) {
    assert_mirror_images(s, m, l, l, what);
    let side = |x: &Limb| {
        m.side(
            s,
            [0.5 * (x.start[0] + x.end[0]), 0.5 * (x.start[1] + x.end[1])],
        )
    };
    let on = |sign: f64| l.limbs.iter().filter(|x| side(x) * sign > 0.1).count();
    assert_eq!(on(-1.0), on(1.0), "{what} ({m:?}): {:#?}", l.limbs);
    assert!(on(1.0) >= at_least, "{what} ({m:?}): {:#?}", l.limbs);
}

#[test]
fn mirrored_synthetic_sets_give_mirrored_limbs() {
    let s = tall();
    // A chevron with a thick stretch, in the left half: its mirror image's limbs are its limbs
    // mirrored, and the two together have the same limbs on both halves.
    let chevron = [
        [44.0, 6.0],
        [36.0, 16.0],
        [30.0, 8.0],
        [18.0, 14.0],
        [6.0, 14.0],
    ];
    let mut left = near(&s, &chevron, 0.5);
    left.extend(near(&s, &chevron[2..4], 1.0));
    left.sort();
    left.dedup();
    let right = Mirror::LeftRight.set(&s, &left);
    let (l, r) = (limbs_of(&s, &left), limbs_of(&s, &right));
    print_limbs("chevron", &l);
    print_limbs("its mirror image", &r);
    assert!(l.limbs.len() >= 4, "{:?}", l.limbs);
    assert_mirror_images(&s, Mirror::LeftRight, &l, &r, "chevron");
    let both = limbs_of(&s, &Mirror::LeftRight.with(&s, &left));
    print_limbs("both chevrons", &both);
    assert_symmetric(&s, Mirror::LeftRight, &both, 4, "both chevrons");
    // A W across the centre, its own mirror image: a path through the mirror line.
    let w = [
        [10.0, 18.0],
        [30.0, 5.0],
        [48.0, 15.0],
        [66.0, 5.0],
        [86.0, 18.0],
    ];
    let w = limbs_of(&s, &Mirror::LeftRight.with(&s, &near(&s, &w, 0.5)));
    print_limbs("W", &w);
    assert_symmetric(&s, Mirror::LeftRight, &w, 2, "W");
    // Up–down: a zigzag across the lower half and its mirror image in the upper half.
    let zigzag = [
        [4.0, 3.0],
        [20.0, 9.0],
        [34.0, 4.0],
        [60.0, 10.0],
        [90.0, 5.0],
    ];
    let zigzags = limbs_of(&s, &Mirror::UpDown.with(&s, &near(&s, &zigzag, 0.5)));
    print_limbs("zigzags", &zigzags);
    assert_symmetric(&s, Mirror::UpDown, &zigzags, 4, "zigzags");
}

#[test]
fn mirror_images_of_random_bands_give_mirror_image_limbs() {
    let mut rng = Lcg(7);
    for (s, cases) in [(small(), 60), (tall(), 60)] {
        let (w, h) = (s.lattice.width * 1e3, s.lattice.height * 1e3);
        for case in 0..cases {
            // Three to five vertices anywhere, bands one to three elements thick.
            let poly: Vec<[f64; 2]> = (0..3 + rng.next(3))
                .map(|_| {
                    [
                        1.0 + rng.next(1000) as f64 * (w - 2.0) / 1000.0,
                        1.0 + rng.next(1000) as f64 * (h - 2.0) / 1000.0,
                    ]
                })
                .collect();
            let half = 0.5 + rng.next(3) as f64 * 0.4;
            let set = near(&s, &poly, half);
            let l = limbs_of(&s, &set);
            for m in [Mirror::LeftRight, Mirror::UpDown] {
                let what = format!("case {case} {poly:?} ± {half} mm");
                assert_mirror_images(&s, m, &l, &limbs_of(&s, &m.set(&s, &set)), &what);
                let both = limbs_of(&s, &m.with(&s, &set));
                assert_symmetric(&s, m, &both, 0, &format!("{what} with its mirror image"));
            }
        }
    }
}

#[test]
fn the_small_k2_band_has_the_same_limbs_on_both_halves() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/small_k2.toml"
    ))
    .unwrap();
    let s = Setup::new(Scene::parse(&text, "small_k2").unwrap(), false).unwrap();
    // The elements compacted at the end of `cbdem run scenarios/small_k2.toml` (default reading).
    let fixture = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/small_k2_compacted.txt"
    ))
    .unwrap();
    let compacted: Vec<usize> = fixture.lines().map(|l| l.trim().parse().unwrap()).collect();
    assert_eq!(compacted.len(), 334);
    for m in [Mirror::LeftRight, Mirror::UpDown] {
        assert_eq!(
            m.set(&s, &compacted),
            compacted,
            "the fixture is its own {m:?} mirror"
        );
    }
    let mut compactions = vec![0u32; s.lattice.len()];
    for &i in &compacted {
        compactions[i] = 1;
    }
    let band = band_elements(&s, &compactions, &[]);
    let l = limbs_of(&s, &band);
    print_limbs("small_k2", &l);
    assert_symmetric(&s, Mirror::LeftRight, &l, 4, "small_k2");
    assert_symmetric(&s, Mirror::UpDown, &l, 4, "small_k2");
}
