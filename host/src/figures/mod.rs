//! `host figures DIR`: the paper's figures as SVG, redrawn from the CSV files of a run or sweep
//! into `DIR/figures/`.

pub mod charts;
pub mod pictures;

use crate::analysis::seed_stats::mean_sd;
use crate::analysis::summary::SummaryRow;
use crate::io::csv_table::{Table, TableError};
use charts::{line_chart, Axes, Series};
use pictures::{Bond, Sphere};
use plotters::chart::SeriesLabelPosition;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The paper's Φ at α = 1 and α = 5 (its Fig. 3), drawn as a dashed reference in Fig. 3.
const PAPER_PHI: [(f64, f64); 2] = [(1.0, 0.643), (5.0, 0.71)];

/// Connectivities plotted in Figs. 5 and 7.
const KEY_CONTACTS: [u32; 3] = [4, 5, 6];

/// α as a map key: the summary writes it with a few decimals, so thousandths identify it.
fn key(alpha: f64) -> i64 {
    (alpha * 1000.0).round() as i64
}

fn alpha_of(k: i64) -> f64 {
    k as f64 / 1000.0
}

fn io_error(path: &Path, e: std::io::Error) -> TableError {
    TableError {
        file: path.to_path_buf(),
        line: 0,
        message: format!("cannot write: {e}"),
    }
}

fn save(
    path: &Path,
    svg: Result<String, String>,
    written: &mut Vec<PathBuf>,
) -> Result<(), TableError> {
    let svg = svg.map_err(|message| TableError {
        file: path.to_path_buf(),
        line: 0,
        message: format!("cannot draw: {message}"),
    })?;
    crate::io::atomic::write(path, svg.as_bytes()).map_err(|e| io_error(path, e))?;
    written.push(path.to_path_buf());
    Ok(())
}

/// The values of one summary quantity, grouped by α.
fn rows_by_alpha(
    rows: &[SummaryRow],
    value: impl Fn(&SummaryRow) -> f64,
) -> BTreeMap<i64, Vec<f64>> {
    let mut m: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    for r in rows {
        m.entry(key(r.alpha)).or_default().push(value(r));
    }
    m
}

/// Seeds per α in `summary`: a fraction summed over seeds is divided by it.
fn seeds_per_alpha(summary: &[SummaryRow]) -> BTreeMap<i64, f64> {
    rows_by_alpha(summary, |r| r.phi)
        .into_iter()
        .map(|(k, v)| (k, v.len() as f64))
        .collect()
}

/// Fig. 3: Φ(α) of the whole cell and of the bulk window, mean ± sd over seeds.
fn fig3(summary: &[SummaryRow]) -> Result<String, String> {
    let mut series = Vec::new();
    let whole: fn(&SummaryRow) -> f64 = |r| r.phi;
    let bulk: fn(&SummaryRow) -> f64 = |r| r.phi_bulk;
    for (name, value) in [("whole cell", whole), ("bulk window", bulk)] {
        let m = rows_by_alpha(summary, value);
        let stats: Vec<(f64, (f64, f64))> =
            m.iter().map(|(k, v)| (alpha_of(*k), mean_sd(v))).collect();
        let several = m.values().any(|v| v.len() > 1);
        series.push(Series {
            name: name.into(),
            points: stats.iter().map(|(a, (m, _))| (*a, *m)).collect(),
            errors: if several {
                stats.iter().map(|(_, (_, sd))| *sd).collect()
            } else {
                Vec::new()
            },
            reference: false,
            labels: Vec::new(),
            markers: true,
        });
    }
    let mut paper = Series::new("paper (Φ 0.643 at α 1 to 0.71 at α 5)", PAPER_PHI.to_vec());
    paper.reference = true;
    series.push(paper);
    line_chart(
        &Axes {
            title: "Fig. 3: packing fraction",
            x: "size ratio α = d_max / d_min",
            y: "packing fraction Φ",
            log: (false, false),
            legend: SeriesLabelPosition::UpperLeft,
        },
        &series,
    )
}

/// Fig. 4: P_c(c), c = 0..12, one series per α (averaged over seeds).
fn fig4(conn: &Table, seeds: &BTreeMap<i64, f64>) -> Result<String, TableError> {
    let alphas = conn.numbers("alpha")?;
    let cs = conn.numbers("c")?;
    let fr = conn.numbers("fraction")?;
    let mut m: BTreeMap<i64, [f64; 13]> = BTreeMap::new();
    for ((a, c), f) in alphas.iter().zip(&cs).zip(&fr) {
        if (0.0..=12.0).contains(c) {
            m.entry(key(*a)).or_insert([0.0; 13])[*c as usize] += f;
        }
    }
    let series: Vec<Series> = m
        .iter()
        .map(|(k, p)| {
            let n = seeds.get(k).copied().unwrap_or(1.0);
            Series::new(
                format!("α = {}", alpha_of(*k)),
                (0..13).map(|c| (c as f64, p[c] / n)).collect(),
            )
        })
        .collect();
    line_chart(
        &Axes {
            title: "Fig. 4: connectivity distribution",
            x: "contacts per particle c",
            y: "fraction of particles P_c(c)",
            log: (false, false),
            legend: SeriesLabelPosition::UpperRight,
        },
        &series,
    )
    .map_err(|message| TableError {
        file: PathBuf::from("fig4"),
        line: 0,
        message,
    })
}

/// Fig. 5: P_dc(d_r, c) at `alpha` for c = 4, 5, 6 (fractions of all particles).
fn fig5(
    by_size: &Table,
    alpha: f64,
    seeds: &BTreeMap<i64, f64>,
) -> Result<Result<String, String>, TableError> {
    let alphas = by_size.numbers("alpha")?;
    let d = by_size.numbers("d_r")?;
    let cs = by_size.numbers("c")?;
    let fr = by_size.numbers("fraction")?;
    let want = key(alpha);
    if !alphas.iter().any(|a| key(*a) == want) {
        return Err(TableError {
            file: PathBuf::from("connectivity_by_size.csv"),
            line: 0,
            message: format!("no rows for alpha = {alpha}"),
        });
    }
    let n = seeds.get(&want).copied().unwrap_or(1.0);
    let series = KEY_CONTACTS
        .iter()
        .map(|&c| {
            let mut m: BTreeMap<i64, f64> = BTreeMap::new();
            for k in 0..alphas.len() {
                if key(alphas[k]) == want {
                    let e = m.entry((d[k] * 1e6).round() as i64).or_insert(0.0);
                    if cs[k] == f64::from(c) {
                        *e += fr[k];
                    }
                }
            }
            Series::new(
                format!("c = {c}"),
                m.iter().map(|(dk, f)| (*dk as f64 / 1e6, f / n)).collect(),
            )
        })
        .collect::<Vec<_>>();
    let title = format!("Fig. 5: connectivity by size, α = {alpha}");
    Ok(line_chart(
        &Axes {
            title: &title,
            x: "diameter d_r / d_min",
            y: "fraction of all particles P_dc(d_r, c)",
            log: (false, false),
            legend: SeriesLabelPosition::UpperRight,
        },
        &series,
    ))
}

/// Fig. 7: P_c(4), P_c(5), P_c(6) against α.
fn fig7(summary: &[SummaryRow]) -> Result<String, String> {
    let mut series = Vec::new();
    for c in KEY_CONTACTS {
        let m = rows_by_alpha(summary, |r| r.pc(c as usize).unwrap_or(f64::NAN));
        series.push(Series::new(
            format!("P_c({c})"),
            m.iter()
                .map(|(k, v)| (alpha_of(*k), mean_sd(v).0))
                .collect(),
        ));
    }
    line_chart(
        &Axes {
            title: "Fig. 7: fractions with 4, 5 and 6 contacts",
            x: "size ratio α = d_max / d_min",
            y: "fraction of particles",
            log: (false, false),
            legend: SeriesLabelPosition::MiddleRight,
        },
        &series,
    )
}

/// Spheres of a packing's `particles.csv` and particle contacts of its `contacts.csv`.
fn packing_data(dir: &Path) -> Result<(Vec<Sphere>, Vec<Bond>), TableError> {
    let p = Table::read(&dir.join("particles.csv"))?;
    let (x, y, z, d) = (
        p.numbers("x")?,
        p.numbers("y")?,
        p.numbers("z")?,
        p.numbers("d_r")?,
    );
    let spheres = (0..p.len())
        .map(|k| Sphere {
            centre: [x[k], y[k], z[k]],
            d: d[k],
        })
        .collect();
    let mut bonds = Vec::new();
    let path = dir.join("contacts.csv");
    if path.exists() {
        let c = Table::read(&path)?;
        let (i, j, f) = (
            c.numbers("i")?,
            c.numbers("j")?,
            c.numbers("normal_force_n")?,
        );
        let kinds = c.strings("kind")?;
        for k in 0..c.len() {
            if kinds[k] == "particle" {
                bonds.push(Bond {
                    i: i[k] as usize,
                    j: j[k] as usize,
                    force: f[k],
                });
            }
        }
    }
    Ok((spheres, bonds))
}

/// A drawn chart's SVG, or why it could not be drawn.
type Drawn = Result<String, String>;

/// Slabs of Φ(z) drawn next to each wall, in `d_max` (the layering; the bulk beyond is flat),
/// and at most half the cell.
const PROFILE_REACH_DMAX: f64 = 8.0;

/// A packing's structure charts, from its `phi_profile.csv` and `rdf.csv` when present:
/// Φ against the distance from each wall (`fig8_phi_profile_<dir>.svg`) and g(r) of the bulk
/// window (`fig9_rdf_<dir>.svg`), lengths in `d_min`.
fn structure_charts(dir: &Path, name: &str) -> Result<Vec<(String, Drawn)>, TableError> {
    let mut charts = Vec::new();
    let profile = dir.join("phi_profile.csv");
    if profile.exists() {
        let t = Table::read(&profile)?;
        let (lo, hi, top_lo, top_hi, phi) = (
            t.numbers("z_lo")?,
            t.numbers("z_hi")?,
            t.numbers("from_top_lo")?,
            t.numbers("from_top_hi")?,
            t.numbers("phi")?,
        );
        let d_max = Table::read(&dir.join("particles.csv"))
            .and_then(|p| p.numbers("d_r"))
            .map(|d| d.iter().copied().fold(1.0, f64::max))
            .unwrap_or(1.0);
        // At most half the cell from each wall, so the two curves do not repeat each other.
        let height = hi.iter().copied().fold(0.0, f64::max);
        let reach = (PROFILE_REACH_DMAX * d_max).min(0.5 * height);
        let side = |a: &[f64], b: &[f64]| -> Vec<(f64, f64)> {
            let mut v: Vec<(f64, f64)> = (0..phi.len())
                .map(|k| (0.5 * (a[k] + b[k]), phi[k]))
                .filter(|p| p.0 <= reach)
                .collect();
            v.sort_by(|x, y| x.0.total_cmp(&y.0));
            v
        };
        let series = [
            Series::curve("from the bottom wall", side(&lo, &hi)),
            Series::curve("from the top wall", side(&top_hi, &top_lo)),
        ];
        let title = format!("{name}: packing fraction next to the walls");
        let axes = Axes {
            title: &title,
            x: "distance from the wall / d_min",
            y: "Φ of a slab 0.1 d_min thick",
            log: (false, false),
            legend: SeriesLabelPosition::LowerRight,
        };
        charts.push((
            format!("fig8_phi_profile_{name}.svg"),
            line_chart(&axes, &series),
        ));
    }
    let rdf = dir.join("rdf.csv");
    if rdf.exists() {
        let t = Table::read(&rdf)?;
        let (lo, hi, g) = (t.numbers("r_lo")?, t.numbers("r_hi")?, t.numbers("g")?);
        let points = (0..g.len())
            .map(|k| (0.5 * (lo[k] + hi[k]), g[k]))
            .collect();
        let title = format!("{name}: radial distribution of the bulk window");
        let axes = Axes {
            title: &title,
            x: "r / d_min",
            y: "g(r)",
            log: (false, false),
            legend: SeriesLabelPosition::UpperRight,
        };
        charts.push((
            format!("fig9_rdf_{name}.svg"),
            line_chart(&axes, &[Series::curve("g(r)", points)]),
        ));
    }
    Ok(charts)
}

/// Draws every figure the files in `dir` allow into `dir/figures/` and returns their paths.
/// Figs. 3, 4, 5 and 7 need `summary.csv`, `connectivity.csv` and
/// `connectivity_by_size.csv`; the per-packing pictures need `alpha-*/particles.csv` (and
/// `contacts.csv` for the force chains). `pdc_alpha` picks Fig. 5's α (default: the largest).
/// The directory of a `host convergence` run (it holds `convergence.csv`) gets its two
/// error-against-run-time charts instead.
pub fn draw_all(dir: &Path, pdc_alpha: Option<f64>) -> Result<Vec<PathBuf>, TableError> {
    if dir.join("convergence.csv").exists() {
        return convergence_charts(dir);
    }
    let summary = SummaryRow::read(&dir.join("summary.csv"))?;
    let conn = Table::read(&dir.join("connectivity.csv"))?;
    let by_size = Table::read(&dir.join("connectivity_by_size.csv"))?;
    let out = dir.join("figures");
    let seeds = seeds_per_alpha(&summary);
    // Every figure is drawn before any is written: bad input leaves the old figures alone.
    let mut drawn: Vec<(PathBuf, Result<String, String>)> = Vec::new();
    drawn.push((out.join("fig3_phi.svg"), fig3(&summary)));
    drawn.push((out.join("fig4_connectivity.svg"), Ok(fig4(&conn, &seeds)?)));
    let largest = seeds.keys().next_back().map_or(1.0, |k| alpha_of(*k));
    let a5 = pdc_alpha.unwrap_or(largest);
    let svg = fig5(&by_size, a5, &seeds).map_err(|e| TableError {
        file: dir.join("connectivity_by_size.csv"),
        ..e
    })?;
    drawn.push((out.join(format!("fig5_pdc_alpha-{a5}.svg")), svg));
    drawn.push((out.join("fig7_pc456.svg"), fig7(&summary)));

    let mut packings: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io_error(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("alpha-") || n.starts_with("psd"))
                && p.join("particles.csv").exists()
        })
        .collect();
    packings.sort();
    for p in packings {
        let name = p
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("alpha")
            .to_string();
        for (file, svg) in structure_charts(&p, &name)? {
            drawn.push((out.join(file), svg));
        }
        let (spheres, bonds) = packing_data(&p)?;
        let title = format!("{name}: slice through the middle (grey ∝ size)");
        drawn.push((
            out.join(format!("fig1_slice_{name}.svg")),
            pictures::slice(&title, &spheres),
        ));
        if !bonds.is_empty() {
            let title = format!("{name}: force chains (width ∝ normal force)");
            drawn.push((
                out.join(format!("fig2_chains_{name}.svg")),
                pictures::chains(&title, &spheres, &bonds),
            ));
        }
    }
    let mut svgs = Vec::new();
    for (path, svg) in drawn {
        let svg = svg.map_err(|message| TableError {
            file: path.clone(),
            line: 0,
            message: format!("cannot draw: {message}"),
        })?;
        svgs.push((path, svg));
    }
    std::fs::create_dir_all(&out).map_err(|e| io_error(&out, e))?;
    let mut written = Vec::new();
    for (path, svg) in svgs {
        save(&path, Ok(svg), &mut written)?;
    }
    Ok(written)
}

/// Smallest error drawn on the log axis of the convergence charts (an exact 0 is drawn here).
const ERROR_FLOOR: f64 = 1e-5;

/// The error-against-run-time charts of `host convergence`: |ΔΦ| and |ΔZ_mech| of each rung
/// against its wall time, with the tolerances that pick the default. Written next to
/// `convergence.csv` as `convergence_phi.svg` and `convergence_zmech.svg`.
pub fn convergence_charts(dir: &Path) -> Result<Vec<PathBuf>, TableError> {
    let t = Table::read(&dir.join("convergence.csv"))?;
    let time = t.numbers("wall_time_s")?;
    let settings = t.strings("setting")?;
    let values = t.strings("value")?;
    let labels: Vec<String> = settings
        .iter()
        .zip(&values)
        .map(|(s, v)| format!("{s} {v}"))
        .collect();
    let mut written = Vec::new();
    for (col, tol, file, what) in [
        (
            "d_phi",
            crate::analysis::convergence::PHI_TOLERANCE,
            "convergence_phi.svg",
            "|Φ − Φ_ref|",
        ),
        (
            "d_z_mech",
            crate::analysis::convergence::Z_TOLERANCE,
            "convergence_zmech.svg",
            "|Z_mech − Z_mech,ref|",
        ),
    ] {
        let err = t.numbers(col)?;
        // The reference itself (first row) has no error to show.
        let points: Vec<(f64, f64)> = time
            .iter()
            .zip(&err)
            .skip(1)
            .map(|(w, e)| (w.max(1e-3), e.max(ERROR_FLOOR)))
            .collect();
        let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
            (lo.min(p.0), hi.max(p.0))
        });
        let mut tolerance = Series::new(format!("tolerance {tol}"), vec![(lo, tol), (hi, tol)]);
        tolerance.reference = true;
        let series = vec![
            Series::scatter("rung (setting value)", points, labels[1..].to_vec()),
            tolerance,
        ];
        let title = format!("Error against run time ({ERROR_FLOOR:e} = exact)");
        let y = format!("{what} against the tight reference");
        let svg = line_chart(
            &Axes {
                title: &title,
                x: "wall time, s",
                y: &y,
                log: (true, true),
                legend: SeriesLabelPosition::LowerLeft,
            },
            &series,
        );
        save(&dir.join(file), svg, &mut written)?;
    }
    Ok(written)
}
