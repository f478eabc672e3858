//! Error against run time: one scene built at a ladder of numerical settings, each compared
//! with a tight reference, next to the wall time it cost.
//!
//! Every rung changes one setting of the base configuration (the user's flags, by default the
//! documented defaults); the reference tightens the time step and all stop thresholds at
//! once. All rungs start from the same seeded gas. The rungs are ordinary packings (each in
//! its own directory, resumable), run concurrently like a sweep.

use crate::analysis::summary::SummaryRow;
use crate::config::RunConfig;
use crate::error::Error;
use crate::io::atomic;
use crate::sweep::Sweep;
use std::fmt::Write as _;
use std::path::PathBuf;

use crate::analysis::convergence::{PHI_TOLERANCE, Z_TOLERANCE};

/// One setting of the ladder.
#[derive(Debug, Clone)]
pub struct Rung {
    /// Which setting is varied (`reference` and `default` are the two anchors).
    pub setting: &'static str,
    /// Its value, as written in the table.
    pub value: String,
    /// The full configuration.
    pub config: RunConfig,
}

impl Rung {
    /// Directory name of this rung.
    pub fn label(&self) -> String {
        format!("{}-{}", self.setting, self.value)
    }
}

/// The ladder around `base`: the reference first, then the base itself, then one rung per
/// varied setting. Under FIRE the reference also tightens the trigger and the force limit,
/// and the rungs vary the FIRE knobs (trigger, limit, time-step ceiling, masses, approach
/// speed); under the damped method they vary its stop tests.
pub fn ladder(base: &RunConfig) -> Vec<Rung> {
    let mut rungs = Vec::new();
    let mut add = |setting: &'static str, value: String, edit: &dyn Fn(&mut RunConfig)| {
        let mut config = base.clone();
        edit(&mut config);
        rungs.push(Rung {
            setting,
            value,
            config,
        });
    };
    add("reference", "tight".into(), &|c| {
        c.numerics.dt_factor /= 2.0;
        c.stop.ke_tol /= 10.0;
        c.stop.phi_tol /= 2.0;
        c.stop.net_tol /= 2.0;
        c.stop.pc_tol /= 2.0;
        c.relax.trigger_ke /= 10.0;
        c.relax.trigger_phi /= 2.0;
        c.relax.tol /= 10.0;
    });
    add("default", "base".into(), &|_| {});
    for f in [0.05, 1.0 / 30.0] {
        add("dt_factor", format!("{f:.4}"), &move |c| {
            c.numerics.dt_factor = f
        });
    }
    if base.relax.method == crate::protocol::Method::Fire {
        for k in [10.0, 0.1] {
            add(
                "trigger_ke",
                format!("{:e}", base.relax.trigger_ke * k),
                &move |c| c.relax.trigger_ke *= k,
            );
        }
        add("fire_tol", format!("{:e}", base.relax.tol * 10.0), &|c| {
            c.relax.tol *= 10.0
        });
        add("fire_dt_max", "5".into(), &|c| c.relax.dt_max = 5.0);
        add("fire_mass", "equal".into(), &|c| {
            c.relax.masses = crate::protocol::Masses::Equal
        });
        add("approach_speed", "30".into(), &|c| {
            c.relax.approach_speed = 30.0
        });
    } else {
        for (name, k) in [("loose", 10.0), ("medium", 3.0)] {
            add("stop", name.into(), &move |c| {
                c.stop.ke_tol *= k;
                c.stop.phi_tol *= k.sqrt();
                c.stop.net_tol *= k.sqrt();
                c.stop.pc_tol *= k.sqrt();
            });
        }
    }
    for z in [0.3, 3.0] {
        add("damping_ratio_cap", format!("{z}"), &move |c| {
            c.numerics.damping_ratio_cap = z
        });
    }
    add("drag", "0.01".into(), &|c| c.numerics.drag = 0.01);
    for v in [1.5, 0.0] {
        add("wall_speed_cap", format!("{v}"), &move |c| {
            c.numerics.wall_speed_cap = v
        });
    }
    add("wall_mass_ratio", "1".into(), &|c| {
        c.numerics.wall_mass_ratio = 1.0
    });
    rungs
}

/// Columns of `convergence.csv`.
pub const HEADER: &[&str] = &[
    "setting",
    "value",
    "wall_time_s",
    "steps",
    "phi",
    "phi_bulk",
    "z_mech",
    "p_c4",
    "d_phi",
    "d_phi_bulk",
    "d_z_mech",
    "d_p_c4",
];

/// The measured quantities of one rung.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Wall time, s.
    pub wall_time: f64,
    /// Steps.
    pub steps: u64,
    /// Φ of the whole cell.
    pub phi: f64,
    /// Φ of the bulk window.
    pub phi_bulk: f64,
    /// Mechanical coordination number.
    pub z_mech: f64,
    /// Fraction of particles with four contacts.
    pub p_c4: f64,
}

impl Measured {
    /// The measures of a summary row.
    pub fn from_row(row: &SummaryRow) -> Measured {
        Measured {
            wall_time: row.wall_time_s,
            steps: row.steps,
            phi: row.phi,
            phi_bulk: row.phi_bulk,
            z_mech: row.z_mech,
            p_c4: row.p_c[1],
        }
    }

    /// Whether this rung is within [`PHI_TOLERANCE`] and [`Z_TOLERANCE`] of `reference`.
    pub fn converged(&self, reference: &Measured) -> bool {
        (self.phi - reference.phi).abs() < PHI_TOLERANCE
            && (self.z_mech - reference.z_mech).abs() < Z_TOLERANCE
    }
}

/// The table rows: each rung with its differences from the reference (the first rung).
pub fn table(rungs: &[Rung], measured: &[Measured]) -> Vec<Vec<String>> {
    let Some(reference) = measured.first() else {
        return Vec::new();
    };
    rungs
        .iter()
        .zip(measured)
        .map(|(r, m)| {
            vec![
                r.setting.to_string(),
                r.value.clone(),
                format!("{:.1}", m.wall_time),
                m.steps.to_string(),
                format!("{:.5}", m.phi),
                format!("{:.5}", m.phi_bulk),
                format!("{:.4}", m.z_mech),
                format!("{:.4}", m.p_c4),
                format!("{:.5}", (m.phi - reference.phi).abs()),
                format!("{:.5}", (m.phi_bulk - reference.phi_bulk).abs()),
                format!("{:.4}", (m.z_mech - reference.z_mech).abs()),
                format!("{:.4}", (m.p_c4 - reference.p_c4).abs()),
            ]
        })
        .collect()
}

/// The cheapest rung (by wall time, the reference excluded) within the tolerances.
pub fn cheapest_converged(rungs: &[Rung], measured: &[Measured]) -> Option<usize> {
    let reference = measured.first()?;
    (1..rungs.len().min(measured.len()))
        .filter(|&k| measured[k].converged(reference))
        .min_by(|&a, &b| measured[a].wall_time.total_cmp(&measured[b].wall_time))
}

/// Runs the ladder around `base` into `out` on `threads` threads; writes `convergence.csv`
/// and returns a printable table with the recommendation.
pub fn run(
    base: &RunConfig,
    out: PathBuf,
    force: bool,
    progress: crate::protocol::progress::Verbosity,
    threads: usize,
) -> Result<String, Error> {
    let rungs = ladder(base);
    let sweep = Sweep {
        jobs: rungs.iter().map(|r| r.config.clone()).collect(),
        labels: rungs.iter().map(Rung::label).collect(),
        out: out.clone(),
        force,
        progress,
        restart: false,
        whole: None,
    };
    sweep.validate(threads)?;
    // Held until convergence.csv and its charts are written.
    let lock = crate::io::out_lock::OutLock::acquire(&out)?;
    let rows = sweep.run_locked(&lock, threads)?;
    let measured: Vec<Measured> = rows.iter().map(Measured::from_row).collect();
    let table = table(&rungs, &measured);
    atomic::write_csv(&out.join("convergence.csv"), HEADER, &table)
        .map_err(|e| Error::Run(format!("writing convergence.csv: {e}")))?;
    crate::figures::convergence_charts(&out).map_err(|e| Error::Run(e.to_string()))?;
    let mut text = atomic::csv_bytes(HEADER, &table)
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .map_err(|e| Error::Run(e.to_string()))?;
    match cheapest_converged(&rungs, &measured) {
        Some(k) => {
            let _ = writeln!(
                text,
                "cheapest setting within |d_phi| < {PHI_TOLERANCE} and |d_z_mech| < {Z_TOLERANCE}: {} = {} ({:.1} s)",
                rungs[k].setting, rungs[k].value, measured[k].wall_time
            );
        }
        None => {
            let _ = writeln!(
                text,
                "no setting is within |d_phi| < {PHI_TOLERANCE} and |d_z_mech| < {Z_TOLERANCE} of the reference"
            );
        }
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> RunConfig {
        RunConfig {
            alpha: 3.0,
            particles: 100,
            ..RunConfig::default()
        }
    }

    #[test]
    fn every_rung_but_the_reference_changes_one_setting_and_labels_are_unique() {
        for method in [
            crate::protocol::Method::Fire,
            crate::protocol::Method::Damped,
        ] {
            let mut b = base();
            b.relax.method = method;
            let rungs = ladder(&b);
            assert_eq!(rungs[1].config, b);
            let labels: std::collections::BTreeSet<String> =
                rungs.iter().map(Rung::label).collect();
            assert_eq!(labels.len(), rungs.len());
            for r in &rungs[2..] {
                assert_ne!(r.config, b, "{} changes nothing", r.label());
                let groups = [
                    r.config.numerics != b.numerics,
                    r.config.stop != b.stop,
                    r.config.relax != b.relax,
                ];
                assert_eq!(
                    groups.iter().filter(|&&g| g).count(),
                    1,
                    "{} changes two groups",
                    r.label()
                );
                // A rung of the other method's knobs would measure nothing.
                assert_eq!(r.config.relax.method, method, "{}", r.label());
            }
            let fire_rungs = rungs[2..]
                .iter()
                .filter(|r| r.config.relax != b.relax)
                .count();
            assert_eq!(fire_rungs > 0, method == crate::protocol::Method::Fire);
        }
    }

    #[test]
    fn the_cheapest_converged_rung_is_chosen_and_the_reference_is_not() {
        let rungs = ladder(&base());
        let m = |wall_time: f64, phi: f64, z_mech: f64| Measured {
            wall_time,
            steps: 1,
            phi,
            phi_bulk: phi,
            z_mech,
            p_c4: 0.1,
        };
        let mut measured = vec![m(1.0, 0.640, 6.0)]; // reference: cheapest, but excluded
        measured.extend((1..rungs.len()).map(|k| m(100.0 + k as f64, 0.640, 6.0)));
        measured[2] = m(5.0, 0.6425, 6.0); // fast but Φ off by 0.0025
        measured[3] = m(7.0, 0.6410, 6.015); // within both
        assert_eq!(cheapest_converged(&rungs, &measured), Some(3));
        let t = table(&rungs, &measured);
        assert_eq!(t[2][8], "0.00250");
    }
}
