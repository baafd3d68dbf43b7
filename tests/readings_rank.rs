//! The readings ranking is lexicographic: the band geometry (the paper's central result) first,
//! the secondary observations next, then whether the k = 2 angle survives other settling times.

use std::collections::BTreeMap;
use std::path::PathBuf;

use cbdem::band::tip::TipSummary;
use cbdem::reports::readings_report::{rank, ByK, Robustness, RunMeasure, GEOMETRY};

fn run(arm: f64, limb: f64, onset: f64) -> RunMeasure {
    RunMeasure {
        dir: PathBuf::new(),
        arm_gamma: Some(arm),
        limb_gamma: Some(limb),
        limbs: 1,
        wall_turns: 0,
        front_horizontal: None,
        onset_mpa: Some(onset),
        boundary_first: true,
        tip: TipSummary {
            median_settled_fn: Some(3.0),
            ..Default::default()
        },
        compactions: 100,
    }
}

/// Runs at k = 0.5, 1, 2 with γ (arms = limbs) and onset σyy.
fn combo(g: [f64; 3], onset: f64) -> [Vec<RunMeasure>; 3] {
    g.map(|x| vec![run(x, x, onset)])
}

const BOUND: f64 = 6.86;

#[test]
fn the_angle_outranks_every_secondary_observation() {
    let mut runs: ByK = BTreeMap::new();
    // Gets the paper's geometry but its onset (40 MPa) and its settled trigger force are off.
    let mut angle = combo([90.0, 65.0, 45.0], 40.0);
    for r in angle.iter_mut().flatten() {
        r.tip.median_settled_fn = Some(10.0);
    }
    runs.insert("angle".into(), angle);
    // Keeps every secondary observation, at 66° at k = 2.
    runs.insert("keeps".into(), combo([90.0, 80.0, 66.0], 28.0));
    let (ranked, _) = rank(&runs, &BTreeMap::new(), BOUND);
    let names: Vec<&str> = ranked.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(names, ["angle", "keeps"]);
    let ok = |v: &[cbdem::reports::readings_report::Verdict]| {
        (
            v[..GEOMETRY].iter().filter(|x| x.ok).count(),
            v[GEOMETRY..].iter().filter(|x| x.ok).count(),
        )
    };
    assert_eq!(ok(&ranked[0].1), (3, 1));
    // A count of all six observations would put "keeps" (5) above "angle" (4).
    assert_eq!(ok(&ranked[1].1), (2, 3));
}

#[test]
fn within_a_tier_an_angle_that_holds_at_other_settling_times_ranks_first() {
    let mut runs: ByK = BTreeMap::new();
    // "fragile" has the larger k effect, so only the settling scan can put "holds" first.
    runs.insert("fragile".into(), combo([90.0, 66.0, 42.0], 28.0));
    runs.insert("holds".into(), combo([90.0, 66.0, 46.0], 28.0));
    let mut settling = BTreeMap::new();
    settling.insert(
        "holds".to_string(),
        vec![
            (25, vec![run(48.0, 48.0, 28.0)]),
            (100, vec![run(44.0, 44.0, 28.0)]),
        ],
    );
    settling.insert(
        "fragile".to_string(),
        vec![
            (25, vec![run(80.0, 80.0, 28.0)]),
            (100, vec![run(43.0, 43.0, 28.0)]),
        ],
    );
    let (ranked, robust) = rank(&runs, &settling, BOUND);
    let names: Vec<&str> = ranked.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(names, ["holds", "fragile"]);
    assert_eq!(robust["holds"], Robustness::Holds);
    assert_eq!(robust["fragile"], Robustness::Fragile(vec![25]));
    // Without the scan both are untested and the k effect decides.
    let (ranked, robust) = rank(&runs, &BTreeMap::new(), BOUND);
    assert_eq!(ranked[0].0, "fragile");
    assert_eq!(robust["holds"], Robustness::Untested);
}

#[test]
fn k1_must_stand_apart_from_both_ends_by_more_than_the_spread() {
    let mut runs: ByK = BTreeMap::new();
    // γ(1) 2° from γ(0.5): not between, though it is below it.
    runs.insert("close".into(), combo([90.0, 88.0, 45.0], 28.0));
    let (ranked, _) = rank(&runs, &BTreeMap::new(), BOUND);
    assert!(ranked[0].1[0].ok && ranked[0].1[1].ok && !ranked[0].1[2].ok);
    // Arms at 45° but limbs at 66°: not the chevron.
    let mut runs: ByK = BTreeMap::new();
    let mut c = combo([90.0, 66.0, 45.0], 28.0);
    c[2][0].limb_gamma = Some(66.0);
    runs.insert("arms_only".into(), c);
    let (ranked, _) = rank(&runs, &BTreeMap::new(), BOUND);
    assert!(!ranked[0].1[1].ok, "{}", ranked[0].1[1].value);
}

#[test]
fn gamma_k_run_names_take_any_k_and_replicas() {
    use cbdem::reports::gamma_k::parse;
    assert_eq!(parse("default_k0.75_r2"), Some(("default".into(), 0.75)));
    assert_eq!(
        parse("wall_elements_k2"),
        Some(("wall_elements".into(), 2.0))
    );
    assert_eq!(
        parse("every_step_kinf_r3"),
        Some(("every_step".into(), f64::INFINITY))
    );
    assert_eq!(parse("default_s25_k2"), Some(("default_s25".into(), 2.0)));
    for bad in [
        "default",
        "_k2",
        "default_k",
        "default_k-1",
        "default_k0",
        "default_kx",
    ] {
        assert_eq!(parse(bad), None, "{bad}");
    }
}
