//! `host table1`: the paper's Table 1 (minimum particle numbers) as CSV.

use crate::setup::physics::{class_diameters, min_class_counts, np_min, CLASSES, MIN_PER_CLASS};
use std::fmt::Write as _;

/// The paper's Table 1 as CSV (per-class counts rounded down in f64).
pub fn table1() -> String {
    let mut s = String::from("alpha,classes,min_per_class,np_min\n");
    for alpha in 1..=5 {
        let a = f64::from(alpha);
        let classes = if alpha == 1 { 1 } else { CLASSES };
        debug_assert_eq!(class_diameters(a).len(), classes);
        debug_assert_eq!(min_class_counts(a).len(), classes);
        let min = np_min(a).map_or("-".to_string(), |n| n.to_string());
        let _ = writeln!(s, "{alpha},{classes},{MIN_PER_CLASS},{min}");
    }
    s
}
