//! `cbdem bench --scenes S --as-run` times `cbdem run S` as a user runs it, in each variant,
//! and reports a table with one row per variant and round counts (the figures are timings:
//! reported, never asserted).

#[test]
fn as_run_times_every_variant_and_reports_a_row_each() {
    let dir = std::env::temp_dir().join(format!("cbdem-as-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("tiny.toml");
    std::fs::write(
        &scene,
        "name = \"tiny\"\n[lattice]\nrows = 5\ncolumns = 8\n[loading]\ncompressive_steps = 30\n\
         [output]\nframes_every = 10\n",
    )
    .unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cbdem"))
        .args(["bench", "--scenes", scene.to_str().unwrap(), "--as-run"])
        .args(["--repeat", "2", "--busy", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!("{out}");
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| `cbdem run"))
        .collect();
    let variants = cbdem::bench::as_run::variants().len();
    assert_eq!(rows.len(), 2 * variants, "idle and busy rows: {out}");
    assert!(rows.iter().all(|r| r.contains("| 2 |")), "two rounds each");
    assert_eq!(
        rows.iter().filter(|r| r.contains("| yes |")).count(),
        variants
    );
    // The scratch folders are gone.
    assert!(!dir.join("as_run_0").exists() && !dir.join("as_run_1").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
