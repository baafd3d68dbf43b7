//! stress_strain.csv: one row per `output.every` compressive steps, and the last.

use std::path::Path;

use crate::base::error::Result;
use crate::model::records::Row;

pub const FILE: &str = "stress_strain.csv";

pub const HEADER: &str =
    "compressive_step,eps_yy,eps_xx,sigma_yy_pa,sigma_xx_pa,compacted,compactions,broken_bonds,kinetic_j\n";

/// One line of the file.
pub fn line(r: &Row) -> String {
    format!(
        "{},{:.9e},{:.9e},{:.9e},{:.9e},{},{},{},{:.6e}\n",
        r.compressive_step,
        r.eps_yy,
        r.eps_xx,
        r.sigma_yy,
        r.sigma_xx,
        r.compacted,
        r.compactions,
        r.broken_bonds,
        r.kinetic
    )
}

/// Whether row `k` of `n` goes into the file: every `every` compressive steps and the last.
pub fn kept(r: &Row, k: usize, n: usize, every: u64) -> bool {
    r.compressive_step.is_multiple_of(every) || k + 1 == n
}

/// The whole file of a run's rows.
pub fn csv(rows: &[Row], every: u64) -> String {
    let mut s = String::from(HEADER);
    let n = rows.len();
    for (k, r) in rows.iter().enumerate() {
        if kept(r, k, n, every) {
            s += &line(r);
        }
    }
    s
}

/// Parses the file's text (the inverse of [`csv`], to the 10 digits written).
pub fn parse(text: &str) -> Vec<Row> {
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let f: Vec<f64> = line
                .split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect();
            (f.len() >= 9).then(|| Row {
                compressive_step: f[0] as u64,
                eps_yy: f[1],
                eps_xx: f[2],
                sigma_yy: f[3],
                sigma_xx: f[4],
                compacted: f[5] as usize,
                compactions: f[6] as u64,
                broken_bonds: f[7] as usize,
                kinetic: f[8],
            })
        })
        .collect()
}

/// The rows of a run folder's file.
pub fn read(dir: &Path) -> Result<Vec<Row>> {
    Ok(parse(&super::read(&dir.join(FILE))?))
}
