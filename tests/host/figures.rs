//! Figures: each SVG is well-formed XML with the expected series and points for a known small
//! input, the same input gives the same bytes, and bad CSV is named by file and line.

use polypack_host::figures::draw_all;
use std::fs;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("polypack-fig-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&p);
    fs::create_dir_all(&p).unwrap();
    p
}

/// Two α (1 and 2), two seeds each; α = 2 has three size classes in the by-size table; one
/// packing (alpha-2) with four spheres and three contacts, one on a wall.
fn fixture(dir: &Path) {
    // Whole summary rows: α, seed, Φ, bulk Φ and P_c(4..6) as given, the rest filler.
    let rows = [
        (1, 1, "0.62,0.63", "0.1,0.2,0.3"),
        (1, 2, "0.63,0.64", "0.1,0.2,0.3"),
        (2, 1, "0.64,0.65", "0.2,0.25,0.2"),
        (2, 2, "0.65,0.66", "0.2,0.25,0.2"),
    ];
    let mut summary = polypack_host::analysis::summary::HEADER.join(",") + "\n";
    for (a, seed, phi, pc) in rows {
        summary.push_str(&format!(
            "{a},100,{seed},{phi},6,6,6,0.01,0.01,0.1,{pc},0.1,6,0.01,0.1,0.2,0.3,0.2,0.1,\
             1000,1e-3,1.0,1e-3,1.0,3,20,{:016x}\n",
            seed
        ));
    }
    fs::write(dir.join("summary.csv"), summary).unwrap();
    let mut conn = String::from("alpha,seed,c,count,fraction\n");
    for a in [1, 2] {
        for s in [1, 2] {
            for c in 0..=12 {
                conn.push_str(&format!("{a},{s},{c},1,{}\n", f64::from(c) / 78.0));
            }
        }
    }
    fs::write(dir.join("connectivity.csv"), conn).unwrap();
    let mut by = String::from("alpha,seed,class,d_r,c,count,fraction\n");
    for s in [1, 2] {
        for (k, d) in [1.0, 1.5, 2.0].iter().enumerate() {
            for c in 3..=7 {
                by.push_str(&format!("2,{s},{k},{d},{c},1,0.05\n"));
            }
        }
    }
    fs::write(dir.join("connectivity_by_size.csv"), by).unwrap();
    let p = dir.join("alpha-2");
    fs::create_dir_all(&p).unwrap();
    fs::write(
        p.join("particles.csv"),
        "id,class,d_r,x,y,z\n0,0,1,1.0,2.0,0.5\n1,2,2,2.4,2.0,1.5\n2,0,1,3.5,2.2,0.5\n3,0,1,0.5,9.0,3.0\n",
    )
    .unwrap();
    fs::write(
        p.join("contacts.csv"),
        "i,j,kind,overlap,normal_force_n\n0,1,particle,1e-4,0.5\n1,2,particle,1e-4,1.0\n0,-1,bottom_wall,1e-4,0.2\n",
    )
    .unwrap();
}

fn svg(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", path.display()));
    text
}

fn count(text: &str, tag: &str) -> usize {
    let doc = roxmltree::Document::parse(text).unwrap();
    doc.descendants().filter(|n| n.has_tag_name(tag)).count()
}

#[test]
fn figures_of_a_small_sweep_have_their_series_and_points_and_are_deterministic() {
    let dir = tmp("ok");
    fixture(&dir);
    let written = draw_all(&dir, None).expect("figures");
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "fig3_phi.svg",
            "fig4_connectivity.svg",
            "fig5_pdc_alpha-2.svg",
            "fig7_pc456.svg",
            "fig1_slice_alpha-2.svg",
            "fig2_chains_alpha-2.svg"
        ]
    );
    let f = dir.join("figures");
    // Markers: one circle per point plus one per marker series in the legend.
    // Fig. 3: 2 series (whole, bulk) × 2 α, + 2 legend (the paper line has no markers).
    assert_eq!(count(&svg(&f.join("fig3_phi.svg")), "circle"), 2 * 2 + 2);
    // Fig. 4: one series per α, c = 0..12.
    assert_eq!(
        count(&svg(&f.join("fig4_connectivity.svg")), "circle"),
        2 * 13 + 2
    );
    // Fig. 5: c = 4, 5, 6 over 3 sizes.
    assert_eq!(
        count(&svg(&f.join("fig5_pdc_alpha-2.svg")), "circle"),
        3 * 3 + 3
    );
    // Fig. 7: P_c(4..6) over 2 α.
    assert_eq!(count(&svg(&f.join("fig7_pc456.svg")), "circle"), 3 * 2 + 3);
    // Slice through y = 9.0 / 2: none of the four spheres reaches it...
    let slice = svg(&f.join("fig1_slice_alpha-2.svg"));
    assert_eq!(
        count(&slice, "circle"),
        0,
        "no sphere reaches the plane y = 4.5"
    );
    // ...and the force-chain slab |y − 4.5| < 1 holds none either: no lines.
    let chains = svg(&f.join("fig2_chains_alpha-2.svg"));
    assert_eq!(count(&chains, "polyline"), 0);
    // Same input, same bytes.
    let before: Vec<Vec<u8>> = written.iter().map(|p| fs::read(p).unwrap()).collect();
    draw_all(&dir, None).expect("again");
    let after: Vec<Vec<u8>> = written.iter().map(|p| fs::read(p).unwrap()).collect();
    assert!(before == after, "redrawing changed the bytes");
    let _ = fs::remove_dir_all(&dir);
}

/// Spheres cut by the middle plane become discs (filled + outline), and the contacts of the
/// slab become one line each, the wall contact none.
#[test]
fn slice_and_chains_draw_the_cut_spheres_and_slab_contacts() {
    let dir = tmp("pictures");
    fixture(&dir);
    // Spheres 0-2 to y = 4.4, 4.5, 4.6: the plane is y = 9.0 / 2 (half the largest y, the
    // middle of the periodic [0, L)), so they are cut and sit in the slab; sphere 3 is not.
    let p = dir.join("alpha-2/particles.csv");
    let text = fs::read_to_string(&p)
        .unwrap()
        .replace("1.0,2.0,0.5", "1.0,4.4,0.5")
        .replace("2.4,2.0,1.5", "2.4,4.5,1.5")
        .replace("3.5,2.2,0.5", "3.5,4.6,0.5");
    fs::write(&p, text).unwrap();
    draw_all(&dir, Some(2.0)).expect("figures");
    let f = dir.join("figures");
    let slice = svg(&f.join("fig1_slice_alpha-2.svg"));
    assert_eq!(
        count(&slice, "circle"),
        2 * 3,
        "three discs, each filled and outlined"
    );
    let chains = svg(&f.join("fig2_chains_alpha-2.svg"));
    assert_eq!(count(&chains, "polyline"), 2, "two particle contacts");
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_csv_is_named_by_file_and_line() {
    let dir = tmp("bad");
    fixture(&dir);
    let summary = dir.join("summary.csv");
    let text = fs::read_to_string(&summary)
        .unwrap()
        .replace("0.64,0.65", "abc,0.65");
    fs::write(&summary, text).unwrap();
    let e = draw_all(&dir, None)
        .expect_err("a malformed number")
        .to_string();
    assert!(
        e.contains("summary.csv line 4") && e.contains("`abc`") && e.contains("phi"),
        "{e}"
    );
    fixture(&dir);
    fs::remove_file(dir.join("connectivity.csv")).unwrap();
    let e = draw_all(&dir, None)
        .expect_err("a missing file")
        .to_string();
    assert!(
        e.contains("connectivity.csv") && e.contains("cannot read"),
        "{e}"
    );
    fs::write(&summary, "alpha,seed\n1,1,7\n").unwrap();
    let e = draw_all(&dir, None)
        .expect_err("a short header")
        .to_string();
    assert!(
        e.contains("summary.csv line 1: not the summary header"),
        "{e}"
    );
    let o = polypack_host::cli::execute(["host", "figures", dir.join("nowhere").to_str().unwrap()]);
    assert_eq!(o.code, 2);
    assert!(
        o.stderr.contains("nowhere is not a directory"),
        "{}",
        o.stderr
    );
    let o = polypack_host::cli::execute(["host", "figures", dir.to_str().unwrap()]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("summary.csv line 1"), "{}", o.stderr);
    let _ = fs::remove_dir_all(&dir);
}

/// Φ(z) next to each wall and g(r): one line each, every slab within 8 d_max of its wall a
/// point (d_max = 2 here, 0.1-thick slabs over a 40-high cell: 160 per wall), every shell a
/// point, no markers.
#[test]
fn structure_charts_draw_the_wall_profiles_and_g_of_r() {
    let dir = tmp("structure");
    fixture(&dir);
    let p = dir.join("alpha-2");
    let mut profile = String::from("z_lo,z_hi,from_top_lo,from_top_hi,phi\n");
    for k in 0..400 {
        let (lo, hi) = (f64::from(k) * 0.1, f64::from(k + 1) * 0.1);
        profile.push_str(&format!("{lo},{hi},{},{},0.6\n", 40.0 - hi, 40.0 - lo));
    }
    fs::write(p.join("phi_profile.csv"), profile).unwrap();
    let mut rdf = String::from("r_lo,r_hi,g\n");
    for k in 0..50 {
        rdf.push_str(&format!(
            "{},{},1.0\n",
            f64::from(k) * 0.02,
            f64::from(k + 1) * 0.02
        ));
    }
    fs::write(p.join("rdf.csv"), rdf).unwrap();
    draw_all(&dir, None).expect("figures");
    let points = |file: &str| -> Vec<usize> {
        let text = svg(&dir.join("figures").join(file));
        let doc = roxmltree::Document::parse(&text).unwrap();
        let mut n: Vec<usize> = doc
            .descendants()
            .filter(|e| e.has_tag_name("polyline"))
            .map(|e| {
                e.attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .count()
            })
            .filter(|&k| k > 2)
            .collect();
        n.sort();
        n
    };
    assert_eq!(points("fig8_phi_profile_alpha-2.svg"), [160, 160]);
    assert_eq!(points("fig9_rdf_alpha-2.svg"), [50]);
    let profile_svg = svg(&dir.join("figures/fig8_phi_profile_alpha-2.svg"));
    assert_eq!(
        count(&profile_svg, "circle"),
        0,
        "dense curves have no markers"
    );
    let _ = fs::remove_dir_all(&dir);
}
