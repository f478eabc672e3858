//! Pictures of one packing in the x–z plane (Figs. 1 and 2 of the paper): a slice through the
//! spheres, grey level ∝ size, and the force chains of a slab, line width ∝ normal force.

use plotters::prelude::*;

/// A sphere: centre (reduced units, `d_min`) and diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre x, y, z.
    pub centre: [f64; 3],
    /// Diameter.
    pub d: f64,
}

/// A particle–particle contact and its normal force (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bond {
    /// First particle (index into the spheres).
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Normal force, N.
    pub force: f64,
}

/// Largest picture side, px.
const SIDE: f64 = 520.0;
/// Room for the title, px.
const TOP: f64 = 30.0;

/// The cell's extent: x from 0 to the largest centre (x is periodic in `[0, L)`), z from 0 to
/// the highest sphere top; and the plane y0 = half the largest y (the middle of `[0, L)`).
fn frame(spheres: &[Sphere]) -> (f64, f64, f64) {
    let fold = |f: &dyn Fn(&Sphere) -> f64| spheres.iter().map(f).fold(0.0, f64::max);
    let lx = fold(&|s| s.centre[0]).max(1.0);
    let lz = fold(&|s| s.centre[2] + s.d / 2.0).max(1.0);
    let y0 = fold(&|s| s.centre[1]) / 2.0;
    (lx, lz, y0)
}

/// Pixels per `d_min` and the image size for a cell `lx` × `lz`.
fn scale(lx: f64, lz: f64) -> (f64, (u32, u32)) {
    let s = SIDE / lx.max(lz);
    (
        s,
        ((lx * s).ceil() as u32 + 2, (lz * s + TOP).ceil() as u32 + 2),
    )
}

/// The slice through the plane `y = y0`: each sphere it cuts is a disc of the cut's radius,
/// darker the larger the sphere (white = `d_min`, black = `d_max`).
pub fn slice(title: &str, spheres: &[Sphere]) -> Result<String, String> {
    let (lx, lz, y0) = frame(spheres);
    let (s, size) = scale(lx, lz);
    let d_lo = spheres.iter().map(|p| p.d).fold(f64::INFINITY, f64::min);
    let d_hi = spheres.iter().map(|p| p.d).fold(0.0, f64::max);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        root.draw(&Text::new(title.to_string(), (4, 6), ("sans-serif", 15)))
            .map_err(|e| e.to_string())?;
        let px = |x: f64, z: f64| ((1.0 + x * s) as i32, (TOP + (lz - z) * s) as i32);
        for p in spheres {
            let dy = p.centre[1] - y0;
            let r2 = p.d * p.d / 4.0 - dy * dy;
            if r2 <= 0.0 {
                continue;
            }
            let t = if d_hi > d_lo {
                (p.d - d_lo) / (d_hi - d_lo)
            } else {
                0.5
            };
            let g = (225.0 - 200.0 * t) as u8;
            let r = (r2.sqrt() * s).max(1.0) as i32;
            let c = px(p.centre[0], p.centre[2]);
            root.draw(&Circle::new(c, r, RGBColor(g, g, g).filled()))
                .map_err(|e| e.to_string())?;
            root.draw(&Circle::new(c, r, BLACK.stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Force chains of the slab `|y − y0| < d_max / 2`: a line between the centres of each contact
/// whose both spheres lie in it, width ∝ normal force (1 to 8 px). Contacts across the
/// periodic seam are left out (their line would cross the picture).
pub fn chains(title: &str, spheres: &[Sphere], bonds: &[Bond]) -> Result<String, String> {
    let (lx, lz, y0) = frame(spheres);
    let (s, size) = scale(lx, lz);
    let d_max = spheres.iter().map(|p| p.d).fold(0.0, f64::max);
    let in_slab = |p: &Sphere| (p.centre[1] - y0).abs() < d_max / 2.0;
    let f_max = bonds.iter().map(|b| b.force).fold(0.0, f64::max);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        root.draw(&Text::new(title.to_string(), (4, 6), ("sans-serif", 15)))
            .map_err(|e| e.to_string())?;
        let px = |x: f64, z: f64| ((1.0 + x * s) as i32, (TOP + (lz - z) * s) as i32);
        for b in bonds {
            let (Some(a), Some(c)) = (spheres.get(b.i), spheres.get(b.j)) else {
                continue;
            };
            if !(in_slab(a) && in_slab(c)) || (a.centre[0] - c.centre[0]).abs() > lx / 2.0 {
                continue;
            }
            let w = if f_max > 0.0 {
                1 + (7.0 * b.force / f_max).round() as u32
            } else {
                1
            };
            let line = vec![px(a.centre[0], a.centre[2]), px(c.centre[0], c.centre[2])];
            root.draw(&PathElement::new(line, BLACK.stroke_width(w)))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
