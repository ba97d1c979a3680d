//! Built-in profiles generated from their defining formulas: the S1002 wheel
//! (EN 13715 / UIC 510-2, sections A..H) and the UIC60 = 60E1 rail head
//! (EN 13674-1, a chain of tangent arcs).
//!
//! Each profile is a list of [`Section`]s (polynomial, circle or line, in the
//! standards' millimetre, z-down convention). Nodes are placed at every section
//! join and at most [`NODE_ARC_SPACING_MM`] of arc length apart inside a
//! section; at each node the section's exact value, slope and second derivative
//! are taken and a quintic Hermite [`Profile`] is built through them. Inside a
//! section the spline is C2 and deviates from the formula by less than 1e-9 mm
//! (tested); at a join it uses each section's own curvature on its own side.
//!
//! **The two steps in the published S1002 coefficients.** The coefficients
//! leave a value step of 1.2e-4 mm at the D|C join (y = -35 mm) and 3.7e-5 mm
//! at C|B (y = -26 mm), and slopes that agree to about 1e-4 only. At every join
//! the node takes the *mean* of the two sections' values and slopes (each
//! section keeps its own second derivative), so the profile is C1 everywhere
//! and departs from the formulas by at most half the step (6e-5 mm), fading
//! within one node interval (<= 0.2 mm) of the join.
//!
//! **Clipping.** S1002's section H ends with a vertical tangent at the flange
//! back (y = -70 mm), which a single-valued z(y) cannot hold; the built-in
//! stops at y = [`S1002_Y_MIN_MM`] = -69.5 mm (slope 77 deg), which no rail
//! reaches in tread or flange contact. The UIC60 head is sampled over
//! |y| <= 37.05 mm, down to the R3 fillet tangent points of the 1:20 side faces
//! (35.3 mm below the top): the fillet and the under-head line are not part of
//! the running surface.
//!
//! References: EN 13715 annex / UIC 510-2 (S1002 formulas, coefficients as in
//! the `s1002` function credited to H. Netter, DLR); EN 13674-1 (60E1 head
//! radii R300, R80, R13 and widths 20.456, 52.053 mm); see
//! `../shared/profiles/README.md`.

use crate::profile::{HermiteNode, Profile};

/// Names accepted by [`by_name`].
pub const NAMES: [&str; 2] = ["s1002", "uic60"];

/// Maximum arc length between nodes of a built-in profile, mm.
pub const NODE_ARC_SPACING_MM: f64 = 0.2;

/// Flange-back end of the built-in S1002, mm (wheel profile coordinate).
pub const S1002_Y_MIN_MM: f64 = -69.5;

/// One section of a profile formula in the standards' convention
/// (y and z in mm, z positive **down**).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Section {
    /// `z = sum_k c[k] y^k` (up to degree 8; unused coefficients zero).
    Polynomial {
        /// Coefficients of y^0 .. y^8, mm^(1-k).
        c: [f64; 9],
    },
    /// `z = zc + sign * sqrt(r^2 - (y - yc)^2)`.
    Circle {
        /// Centre lateral position, mm.
        yc: f64,
        /// Centre height (z down), mm.
        zc: f64,
        /// Radius, mm.
        r: f64,
        /// +1 for the lower half (z below the centre), -1 for the upper half.
        sign: f64,
    },
}

impl Section {
    /// Value, slope and second derivative `(z, dz/dy, d2z/dy2)` at `y`, mm units, z down.
    pub fn eval(&self, y: f64) -> (f64, f64, f64) {
        match *self {
            Section::Polynomial { c } => {
                let (mut z, mut dz, mut d2z) = (0.0, 0.0, 0.0);
                for k in (0..9).rev() {
                    d2z = d2z * y + 2.0 * dz;
                    dz = dz * y + z;
                    z = z * y + c[k];
                }
                (z, dz, d2z)
            }
            Section::Circle { yc, zc, r, sign } => {
                let u = y - yc;
                let w = (r * r - u * u).max(0.0).sqrt();
                (zc + sign * w, -sign * u / w, -sign * r * r / (w * w * w))
            }
        }
    }

    /// Arc length between `a` and `b` (mm), `a < b`.
    fn arc_length(&self, a: f64, b: f64) -> f64 {
        match *self {
            Section::Circle { yc, r, .. } => {
                r * (((b - yc) / r).clamp(-1.0, 1.0).asin()
                    - ((a - yc) / r).clamp(-1.0, 1.0).asin())
            }
            Section::Polynomial { .. } => {
                let n = 2000;
                let h = (b - a) / n as f64;
                (0..n)
                    .map(|i| {
                        let d = self.slope(a + (i as f64 + 0.5) * h);
                        (1.0 + d * d).sqrt() * h
                    })
                    .sum()
            }
        }
    }

    /// Slope dz/dy at `y` (mm units, z down).
    fn slope(&self, y: f64) -> f64 {
        match *self {
            Section::Polynomial { c } => {
                let (mut z, mut dz) = (0.0, 0.0);
                for k in (0..9).rev() {
                    dz = dz * y + z;
                    z = z * y + c[k];
                }
                dz
            }
            Section::Circle { .. } => self.eval(y).1,
        }
    }

    /// Lateral positions at arc lengths `ds, 2 ds, ..., (n - 1) ds` from `a`
    /// (mm), in one pass: a circle in closed form, a polynomial section by a
    /// march in steps of [`ARC_MARCH_STEP_MM`] with the midpoint slope,
    /// interpolated linearly inside the step that reaches each arc length.
    fn ys_at_arcs(&self, a: f64, ds: f64, n: usize, out: &mut Vec<f64>) {
        out.clear();
        match *self {
            Section::Circle { yc, r, .. } => {
                let t0 = ((a - yc) / r).clamp(-1.0, 1.0).asin();
                out.extend((1..n).map(|i| yc + r * (t0 + ds * i as f64 / r).sin()));
            }
            Section::Polynomial { .. } => {
                // Sections with polynomials are gentle; one march serves every node.
                let h = ARC_MARCH_STEP_MM;
                let (mut y, mut acc) = (a, 0.0);
                let mut i = 1;
                while i < n {
                    let d = self.slope(y + 0.5 * h);
                    let step = (1.0 + d * d).sqrt() * h;
                    while i < n && acc + step >= ds * i as f64 {
                        out.push(y + h * (ds * i as f64 - acc) / step);
                        i += 1;
                    }
                    acc += step;
                    y += h;
                }
            }
        }
    }
}

/// Step of the arc-length march over a polynomial section, mm.
pub const ARC_MARCH_STEP_MM: f64 = 1e-3;

/// A section with its `[y_start, y_end]` range, mm.
pub type SectionRange = (f64, f64, Section);

/// A profile definition: consecutive sections over increasing y ranges (mm, z down).
#[derive(Clone, Debug)]
pub struct SectionProfile {
    /// Sections and their `[y_start, y_end]` ranges, mm, in increasing y.
    pub sections: Vec<SectionRange>,
}

impl SectionProfile {
    /// Formula value `(z, dz, d2z)` at `y` (mm, z down), taking the section
    /// whose range contains `y` (the right one at a join); `None` outside.
    pub fn eval_mm(&self, y: f64) -> Option<(f64, f64, f64)> {
        self.sections
            .iter()
            .rev()
            .find(|(a, b, _)| y >= *a && y <= *b)
            .map(|(_, _, s)| s.eval(y))
    }

    /// Builds the quintic Hermite profile (SI, z up) through nodes at every
    /// join and at most `ds_mm` of arc length apart (see module docs for the
    /// treatment of joins).
    pub fn to_profile(&self, name: &str, ds_mm: f64) -> Profile {
        let to_si = |y: f64, z: f64, dz: f64, d2l: f64, d2r: f64| HermiteNode {
            y: y * 1e-3,
            z: -z * 1e-3,
            dz: -dz,
            d2z_left: -d2l * 1e3,
            d2z_right: -d2r * 1e3,
        };
        let mut nodes = Vec::new();
        let mut inner = Vec::new();
        let ns = self.sections.len();
        for (k, &(a, b, sec)) in self.sections.iter().enumerate() {
            // Node at the section start (a join with the previous section, or the first point).
            let (z, dz, d2) = sec.eval(a);
            if k == 0 {
                nodes.push(to_si(a, z, dz, d2, d2));
            } else {
                let prev = self.sections[k - 1].2;
                let (zp, dzp, d2p) = prev.eval(a);
                nodes.push(to_si(a, 0.5 * (z + zp), 0.5 * (dz + dzp), d2p, d2));
            }
            let len = sec.arc_length(a, b);
            let n = (len / ds_mm).ceil().max(1.0) as usize;
            let ds = len / n as f64;
            sec.ys_at_arcs(a, ds, n, &mut inner);
            for &y in &inner {
                if y > a && y < b {
                    let (z, dz, d2) = sec.eval(y);
                    nodes.push(to_si(y, z, dz, d2, d2));
                }
            }
            if k == ns - 1 {
                let (z, dz, d2) = sec.eval(b);
                nodes.push(to_si(b, z, dz, d2, d2));
            }
        }
        Profile::from_hermite_nodes(name, &nodes).expect("built-in section nodes are valid")
    }
}

/// The S1002 wheel profile definition, sections A..H (mm, z down, y from the
/// tape circle, positive toward the field side), clipped at
/// [`S1002_Y_MIN_MM`].
pub fn s1002_sections() -> SectionProfile {
    const AA: f64 = 1.364323640;
    const BA: f64 = 0.066666667;
    const B: [f64; 9] = [
        0.0,
        -3.358537058e-02,
        1.565681624e-03,
        -2.810427944e-05,
        5.844240864e-08,
        -1.562379023e-08,
        5.309217349e-15,
        -5.957839843e-12,
        2.646656573e-13,
    ];
    const C: [f64; 9] = [
        -4.320221063e+03,
        -1.038384026e+03,
        -1.065501873e+02,
        -6.051367875,
        -2.054332446e-01,
        -4.169739389e-03,
        -4.687195829e-05,
        -2.252755540e-07,
        0.0,
    ];
    const AE: f64 = 93.576667419;
    const BE: f64 = 2.747477419;
    let mut a = [0.0; 9];
    a[0] = AA;
    a[1] = -BA;
    let mut e = [0.0; 9];
    e[0] = -AE;
    e[1] = -BE;
    SectionProfile {
        sections: vec![
            // H: flange back, circle R20.5 (vertical tangent at -70, clipped).
            (
                S1002_Y_MIN_MM,
                -62.764705882,
                Section::Circle {
                    yc: -49.5,
                    zc: 9.519259302,
                    r: 20.5,
                    sign: 1.0,
                },
            ),
            // G: flange tip, circle R12.
            (
                -62.764705882,
                -49.662510381,
                Section::Circle {
                    yc: -55.0,
                    zc: 16.0,
                    r: 12.0,
                    sign: 1.0,
                },
            ),
            // F: circle R20.
            (
                -49.662510381,
                -39.764473993,
                Section::Circle {
                    yc: -58.558326413,
                    zc: 8.834924130,
                    r: 20.0,
                    sign: 1.0,
                },
            ),
            // E: straight 70 deg flank.
            (-39.764473993, -38.426669071, Section::Polynomial { c: e }),
            // D: flange root, circle R13.
            (
                -38.426669071,
                -35.0,
                Section::Circle {
                    yc: -26.210665,
                    zc: 16.446,
                    r: 13.0,
                    sign: -1.0,
                },
            ),
            // C: polynomial.
            (-35.0, -26.0, Section::Polynomial { c: C }),
            // B: tread polynomial.
            (-26.0, 32.15796, Section::Polynomial { c: B }),
            // A: 1:15 cone.
            (32.15796, 60.0, Section::Polynomial { c: a }),
        ],
    }
}

/// Geometry of the 60E1 head construction (right half, mm, z down), derived
/// from its radii and widths: returned as `(sections, side_face_end)`.
fn uic60_right_half() -> (Vec<SectionRange>, (f64, f64)) {
    let crown_r = 300.0;
    let y1 = 20.456 / 2.0;
    let r2 = 80.0;
    let y2 = 52.053 / 2.0;
    let r3 = 13.0;
    let side_slope: f64 = 20.0; // dz/dy of the 1:20 side face (z down, outward)
    let fillet_r = 3.0;
    let underhead_z0: f64 = 51.0; // under-head line meets the centre line here
    let underhead_slope: f64 = -1.0 / 2.75; // dz/dy, rising outward

    let crown = Section::Circle {
        yc: 0.0,
        zc: crown_r,
        r: crown_r,
        sign: -1.0,
    };
    // Tangent arc: the next centre lies on the normal through the join point.
    let next = |sec: Section, y: f64, r_new: f64| -> Section {
        let Section::Circle { yc, zc, r, .. } = sec else {
            unreachable!()
        };
        let (z, _, _) = sec.eval(y);
        let (ny, nz) = ((yc - y) / r, (zc - z) / r);
        Section::Circle {
            yc: y + r_new * ny,
            zc: z + r_new * nz,
            r: r_new,
            sign: -1.0,
        }
    };
    let arc2 = next(crown, y1, r2);
    let arc3 = next(arc2, y2, r3);
    let Section::Circle { yc: c3y, .. } = arc3 else {
        unreachable!()
    };
    // End of R13 where its tangent reaches the side-face slope.
    let y3 = c3y + r3 * side_slope / (1.0 + side_slope * side_slope).sqrt();
    let (z3, _, _) = arc3.eval(y3);
    // Side face: z = z3 + side_slope (y - y3). R3 fillet tangent to it and to
    // the under-head line z = underhead_z0 + underhead_slope y, on the material side.
    // Unit normals pointing into the material (toward the rail centre line / up).
    let n_side = {
        let (a, b) = (-side_slope, 1.0); // gradient of z - side_slope*y
        let l = (a * a + b * b).sqrt();
        (a / l, b / l)
    };
    // Material is at smaller y than the side face: normal pointing inside has ny < 0.
    let n_side = if n_side.0 < 0.0 {
        n_side
    } else {
        (-n_side.0, -n_side.1)
    };
    let n_under = {
        let (a, b) = (-underhead_slope, 1.0);
        let l = (a * a + b * b).sqrt();
        (a / l, b / l)
    };
    // Material is above the under-head line (smaller z): normal with nz < 0.
    let n_under = if n_under.1 < 0.0 {
        n_under
    } else {
        (-n_under.0, -n_under.1)
    };
    // Centre c satisfies: (c - p_side) . n_side = R, (c - p_under) . n_under = R.
    let (ps, pu) = ((y3, z3), (0.0, underhead_z0));
    let rhs1 = fillet_r + ps.0 * n_side.0 + ps.1 * n_side.1;
    let rhs2 = fillet_r + pu.0 * n_under.0 + pu.1 * n_under.1;
    let det = n_side.0 * n_under.1 - n_side.1 * n_under.0;
    let cy = (rhs1 * n_under.1 - n_side.1 * rhs2) / det;
    let cz = (n_side.0 * rhs2 - rhs1 * n_under.0) / det;
    let y4 = cy - fillet_r * n_side.0;
    let z4 = cz - fillet_r * n_side.1;
    let mut side = [0.0; 9];
    side[0] = z3 - side_slope * y3;
    side[1] = side_slope;
    (
        vec![
            (0.0, y1, crown),
            (y1, y2, arc2),
            (y2, y3, arc3),
            (y3, y4, Section::Polynomial { c: side }),
        ],
        (y4, z4),
    )
}

/// The UIC60 (60E1) rail head definition (mm, z down, y from the head centre
/// line, untilted), both halves.
pub fn uic60_sections() -> SectionProfile {
    let (right, _) = uic60_right_half();
    let mut sections = Vec::new();
    for &(a, b, sec) in right.iter().rev() {
        let mirrored = match sec {
            Section::Circle { yc, zc, r, sign } => Section::Circle {
                yc: -yc,
                zc,
                r,
                sign,
            },
            Section::Polynomial { c } => {
                let mut m = c;
                for (k, v) in m.iter_mut().enumerate() {
                    if k % 2 == 1 {
                        *v = -*v;
                    }
                }
                Section::Polynomial { c: m }
            }
        };
        sections.push((-b, -a, mirrored));
    }
    sections.extend(right);
    SectionProfile { sections }
}

/// The built-in S1002 wheel profile (SI, z up, y from the tape circle toward
/// the field side; radius `r0 - z`).
pub fn s1002() -> Profile {
    s1002_sections().to_profile("s1002", NODE_ARC_SPACING_MM)
}

/// The built-in UIC60 (60E1) rail head (SI, z up, untilted, y = 0 on the
/// head centre line).
pub fn uic60() -> Profile {
    uic60_sections().to_profile("uic60", NODE_ARC_SPACING_MM)
}

/// Built-in profile by (case-insensitive) name: `s1002`, `uic60` (alias `60e1`).
pub fn by_name(name: &str) -> Option<Profile> {
    match name.to_ascii_lowercase().as_str() {
        "s1002" => Some(s1002()),
        "uic60" | "60e1" => Some(uic60()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// z (mm, down) of the built-in profile.
    fn zmm(p: &Profile, y_mm: f64) -> f64 {
        -p.height(y_mm * 1e-3) * 1e3
    }

    /// Lateral position where the (monotone on [a, b]) profile reaches depth z_mm.
    fn y_at_depth(p: &Profile, z_mm: f64, mut a: f64, mut b: f64) -> f64 {
        let fa = zmm(p, a) - z_mm;
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (zmm(p, m) - z_mm).signum() == fa.signum() {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    #[test]
    fn s1002_documented_facts() {
        let w = s1002();
        // Flange height 28.0 mm at the tip y = -55.
        assert!(
            (zmm(&w, -55.0) - 28.0).abs() < 1e-9,
            "tip {}",
            zmm(&w, -55.0)
        );
        assert!(w.slope(-55e-3).abs() < 1e-9);
        // Flange thickness 32.5 mm at z = 10 from the flange back (-70).
        let y10 = y_at_depth(&w, 10.0, -45.0, -30.0);
        assert!((y10 - (-37.5)).abs() < 1e-4, "face at z=10: {y10}");
        // qR = 10.79: face points at z = 10 and z = 26 (flange side).
        let y26 = y_at_depth(&w, 26.0, -50.0, -40.0);
        assert!(((y10 - y26) - 10.79).abs() < 5e-3, "qR {}", y10 - y26);
        // Flank 70 deg in section E.
        let ang = w.slope(-39.0e-3).atan().to_degrees();
        assert!((ang - 70.0).abs() < 1e-3, "flank {ang}");
        // Tape circle slope (z down) -0.0336.
        assert!((-w.slope(0.0) - (-0.03358537058)).abs() < 1e-12);
    }

    #[test]
    fn s1002_matches_its_formulas() {
        let w = s1002();
        let secs = s1002_sections();
        let joins: Vec<f64> = secs.sections.iter().map(|s| s.0).collect();
        let mut worst_far = 0.0_f64;
        let mut worst_near = 0.0_f64;
        let n = 13_000;
        for i in 0..=n {
            let y = S1002_Y_MIN_MM + (60.0 - S1002_Y_MIN_MM) * i as f64 / n as f64;
            let (z, dz, _) = secs.eval_mm(y).unwrap();
            let ez = (zmm(&w, y) - z).abs();
            let near = joins.iter().any(|j| (y - j).abs() < NODE_ARC_SPACING_MM);
            if near {
                worst_near = worst_near.max(ez);
            } else {
                worst_far = worst_far.max(ez);
                assert!((-w.slope(y * 1e-3) - dz).abs() < 1e-7, "slope at {y}");
            }
        }
        assert!(
            worst_far < 1e-9,
            "interpolation error away from joins {worst_far} mm"
        );
        assert!(
            worst_near < 7e-5,
            "error near joins {worst_near} mm (half the 1.2e-4 step)"
        );
    }

    #[test]
    fn uic60_documented_facts() {
        let (right, (y4, z4)) = uic60_right_half();
        // R80 and R13 centres and the side face end as published (README table).
        let Section::Circle { yc, zc, .. } = right[1].2 else {
            panic!()
        };
        assert!(
            (yc - 7.500533).abs() < 2e-6 && (zc - 80.127896).abs() < 2e-6,
            "{yc} {zc}"
        );
        let Section::Circle { yc, zc, .. } = right[2].2 else {
            panic!()
        };
        assert!(
            (yc - 23.016030).abs() < 2e-6 && (zc - 14.949147).abs() < 2e-6,
            "{yc} {zc}"
        );
        assert!(
            (y4 - 37.048580).abs() < 2e-5 && (z4 - 35.275334).abs() < 2e-4,
            "{y4} {z4}"
        );
        let r = uic60();
        // Head width 72.0 mm at 14.3 mm below the top.
        let yw = y_at_depth(&r, 14.3, 30.0, 36.5);
        assert!((2.0 * yw - 72.0).abs() < 0.01, "head width {}", 2.0 * yw);
        // Symmetric, top at z = 0, crown radius 300.
        for k in 0..100 {
            let y = -37.0 + 0.74 * k as f64;
            assert!((r.height(y * 1e-3) - r.height(-y * 1e-3)).abs() < 1e-15);
        }
        assert!(r.height(0.0).abs() < 1e-15);
        assert!((r.curvature(0.0) + 1.0 / 0.3).abs() < 1e-9);
        let secs = uic60_sections();
        let mut worst = (0.0_f64, 0.0);
        for i in 0..=7000 {
            let y = -37.0 + 74.0 * i as f64 / 7000.0;
            // Distance normal to the curve (the side faces are 20:1 steep).
            let e = (zmm(&r, y) - secs.eval_mm(y).unwrap().0).abs() / r.slope(y * 1e-3).hypot(1.0);
            if e > worst.0 {
                worst = (e, y);
            }
        }
        assert!(
            worst.0 < 1e-6,
            "uic60 interpolation error (normal distance) {worst:?} mm"
        );
    }

    /// The built-ins against the tabulations of the project's profile
    /// generator (wheel-rail/tests/data, see its README): a second
    /// implementation of the same formulas. A missing file fails.
    #[test]
    fn builtins_agree_with_the_tabulated_profiles() {
        let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
        for (file, prof) in [("s1002_wheel.csv", s1002()), ("uic60_rail.csv", uic60())] {
            let path = data.join(file);
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("reference data {}: {e}", path.display()));
            let mut compared = 0;
            let mut worst = 0.0_f64;
            for line in text
                .lines()
                .filter(|l| !l.starts_with('#') && !l.starts_with('y'))
            {
                let mut it = line.split(',');
                let y: f64 = it.next().unwrap().trim().parse().unwrap();
                let z: f64 = it.next().unwrap().trim().parse().unwrap();
                if prof.contains(y * 1e-3) {
                    worst = worst.max((zmm(&prof, y) - z).abs());
                    compared += 1;
                }
            }
            assert!(compared > 2000, "{file}: only {compared} points compared");
            assert!(worst < 2e-4, "{file}: max deviation {worst} mm");
        }
    }
}
