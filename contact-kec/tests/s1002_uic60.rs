//! The KEC construction on the project's default pair, S1002 on UIC60 1:40
//! (gauge 1435 mm, back-to-back 1360 mm, r0 460 mm), from wheel-rail's CLT.
//! The reference values are our own independent checks
//! (/work/shared/notes/kec-geometry-s1002-uic60.md, profiles README Sect. 4):
//! jumps near 0.23, 5.0 and 6.26 mm of lateral shift per side.

use std::sync::OnceLock;
use std::time::Instant;

use contact_kec::planar::{sample_from_planar, table_from_clt};
use contact_kec::{
    EquivalentProfile, EquivalentProfileOptions, KecWheelset, KinematicTable, NewtonOptions,
    RailIrregularity, Side,
};
use wheel_rail::{
    builtin, clt::ContactLookupTable, placement::PlacementParams, planar::WheelRailPair,
};

struct Fixture {
    pair: WheelRailPair,
    table: KinematicTable,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let pair = WheelRailPair::new(
            builtin::s1002(),
            builtin::uic60(),
            PlacementParams::default(),
        )
        .unwrap();
        let t0 = Instant::now();
        let clt = ContactLookupTable::build(&pair, -8e-3, 8e-3, 0.02e-3).unwrap();
        eprintln!(
            "CLT: {} samples, {} jumps in {:.2} s",
            clt.samples().len(),
            clt.jumps().len(),
            t0.elapsed().as_secs_f64()
        );
        let table = table_from_clt(&clt, pair.placement()).unwrap();
        Fixture { pair, table }
    })
}

fn wheelset(opts: &EquivalentProfileOptions) -> KecWheelset {
    let t = &fixture().table;
    KecWheelset::new(
        EquivalentProfile::build(t, Side::Left, opts).unwrap(),
        EquivalentProfile::build(t, Side::Right, opts).unwrap(),
    )
    .unwrap()
}

#[test]
fn jumps_kinks_and_zones_of_s1002_on_uic60() {
    let ws = wheelset(&EquivalentProfileOptions::default());
    for side in [Side::Left, Side::Right] {
        let p = ws.profile(side);
        eprintln!("{side}: s_centre {:.4} mm", p.s_centre() * 1e3);
        for k in p.kinks() {
            eprintln!(
                "  kink s_k {:8.4} mm y {:8.4} mm slope {:7.4} -> {:7.4} h {:.4} mm shift {:.4} mm own {} value jump {:.2e} m",
                k.s_k * 1e3,
                k.y * 1e3,
                k.slope_below,
                k.slope_above,
                k.half_width * 1e3,
                k.max_rounding_shift() * 1e3,
                k.own_jump,
                k.value_jump
            );
        }
        for (j, z) in p.jumps().iter().zip(p.zones()) {
            eprintln!(
                "  jump s_k {:8.4} mm y {:8.4} mm wheel {:8.3} -> {:8.3} mm rail {:7.3} -> {:7.3} mm zone {:.3}+{:.3} mm (scale {:.3})",
                j.s_k * 1e3,
                j.y * 1e3,
                j.tread.wheel_y * 1e3,
                j.flange.wheel_y * 1e3,
                j.tread.rail_y * 1e3,
                j.flange.rail_y * 1e3,
                z.forbidden_length * 1e3,
                z.approach_length * 1e3,
                z.scale
            );
        }
    }
    // Three jumps per side (the double flank jump merged), at the shifts of the notes.
    let left = ws.left();
    let ys: Vec<f64> = left.jumps().iter().map(|j| j.y * 1e3).collect();
    assert_eq!(ys.len(), 3, "left jumps at y = {ys:?} mm");
    let mut ys_sorted = ys.clone();
    ys_sorted.sort_by(f64::total_cmp);
    for (got, want) in ys_sorted.iter().zip([0.23, 5.0, 6.26]) {
        assert!(
            (got - want).abs() < 0.05,
            "left jump at {got:.4} mm, notes say about {want} mm"
        );
    }
    // Symmetric pair: the right wheel jumps at -y.
    for (a, b) in left.jumps().iter().zip(ws.right().jumps().iter().rev()) {
        assert!((a.y + b.y).abs() < 1e-7, "{} vs {}", a.y, b.y);
    }
}

#[test]
fn kec_reproduces_the_real_kinematics() {
    let f = fixture();
    let ws = wheelset(&EquivalentProfileOptions {
        rounding_length: 0.0,
        ..Default::default()
    });
    // Continuation outward from the centre (a cold planar solve beyond the
    // flank, |y| > 7 mm, can fail to find the gap minimum).
    let irr = RailIrregularity::default();
    // (max |dz| m, max |droll| rad, y of max |dz|) away from / across the flank.
    let mut worst = (0.0f64, 0.0f64, 0.0);
    let mut flank = (0.0f64, 0.0f64, 0.0);
    for dir in [1.0, -1.0] {
        let mut hint = None;
        let mut x = ws.initial_guess(0.0);
        for k in 0..=750 {
            let y = dir * (7.5e-3 * k as f64 / 750.0 + 0.37e-6);
            ws.solve_in_place(y, &irr, &mut x, &NewtonOptions::default())
                .unwrap();
            let c = f.pair.solve_with_hint(y, hint.as_ref()).unwrap();
            hint = Some(c);
            let exact = sample_from_planar(&c, f.pair.placement());
            let dz = (x.zbar - exact.zbar).abs();
            let w = if (6.2e-3..6.55e-3).contains(&y.abs()) {
                &mut flank
            } else {
                &mut worst
            };
            if dz > w.0 {
                w.0 = dz;
                w.2 = y;
            }
            w.1 = w.1.max((x.roll - exact.roll).abs());
        }
    }
    let z0 = {
        let mut x = ws.initial_guess(0.0);
        ws.solve_in_place(0.0, &irr, &mut x, &NewtonOptions::default())
            .unwrap();
        x.zbar
    };
    eprintln!(
        "S1002/UIC60 reproduction: max |dz| {:.3e} m at y {:.4} mm, max |droll| {:.3e} rad; \
         across the flank (6.2..6.55 mm) {:.3e} m at y {:.4} mm, {:.3e} rad; zbar(0) = {:.4} mm",
        worst.0,
        worst.2 * 1e3,
        worst.1,
        flank.0,
        flank.2 * 1e3,
        flank.1,
        z0 * 1e3
    );
    // Datum check against the notes: zbar(0) about -0.18 mm over the rail tops.
    assert!((z0 * 1e3 + 0.18).abs() < 0.02, "zbar(0) = {} mm", z0 * 1e3);
    // Same subspace of motion (Fig. 4): what is left is interpolation error of
    // the C1 Hermite branches on the CLT's 0.02 mm grid, O(h^4) where f^k is
    // smooth: measured <= 3e-12 m for |y| < 5 mm, 1.2e-10 m for 5..6 mm, 1.3e-9 m at
    // |y| = 6.19 mm where the contact sweeps the conformal R13 root/gauge
    // corner (dwheel_y/dy ~ 15, large high derivatives of f^k) ...
    assert!(
        worst.0 < 5e-9 && worst.1 < 5e-9,
        "away from the flank: {worst:?}"
    );
    // ... and O(h^2) where the flank contact crosses S1002's E|F section join
    // (wheel y = -39.76 mm, curvature 0 -> 1/20 mm, so f^k is only C1 there;
    // measured 1.2e-6 m at dy = 0.02 and 0.01 mm, 3.0e-7 m at 0.005 mm).
    assert!(
        flank.0 < 2e-6 && flank.1 < 3e-6,
        "across the flank: {flank:?}"
    );
}

/// dzbar/dy along the allowed motion from y0 to y1 (warm-started sweep).
fn dzdy(ws: &KecWheelset, y0: f64, y1: f64, n: usize) -> Vec<(f64, f64)> {
    let irr = RailIrregularity::default();
    let mut x = ws.initial_guess(y0);
    (0..=n)
        .map(|k| {
            let y = y0 + (y1 - y0) * k as f64 / n as f64;
            ws.solve_in_place(y, &irr, &mut x, &NewtonOptions::default())
                .unwrap();
            (y, ws.tangent(&x).unwrap().zbar)
        })
        .collect()
}

#[test]
fn flank_rounding_removes_the_velocity_jump() {
    let raw = wheelset(&EquivalentProfileOptions {
        rounding_length: 0.0,
        ..Default::default()
    });
    let rounded = wheelset(&EquivalentProfileOptions::default());
    // Approach the left flank (y > 0) across the root and flank jumps, at
    // two resolutions: a continuous dz/dy halves its largest step when dy
    // halves, a jump keeps it.
    let (y0, y1) = (4.5e-3, 6.5e-3);
    let step = |v: &[(f64, f64)]| {
        v.windows(2)
            .map(|w| ((w[1].1 - w[0].1).abs(), w[0].0))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    let r = dzdy(&raw, y0, y1, 20_000);
    let (jr, yr) = step(&r);
    let (jr2, _) = step(&dzdy(&raw, y0, y1, 40_000));
    let (js, ys) = step(&dzdy(&rounded, y0, y1, 20_000));
    let (js2, _) = step(&dzdy(&rounded, y0, y1, 40_000));
    let before = r.iter().find(|p| p.0 > 6.25e-3).unwrap().1;
    let after = r.iter().find(|p| p.0 > 6.2595e-3 + 1e-6).unwrap().1;
    let dy = (y1 - y0) / 40_000.0;
    let d2 = js2 / dy;
    eprintln!(
        "flank: raw dz/dy {before:.3} -> {after:.3}, largest step {jr:.3} at y {:.4} mm ({jr2:.3} at half dy); \
         rounded largest step {js:.2e} at y {:.4} mm ({js2:.2e} at half dy), max d2z/dy2 ~ {d2:.3e} 1/m, \
         i.e. a vertical acceleration d2z/dy2 v^2 = {:.0} m/s^2 at 0.05 m/s lateral speed",
        yr * 1e3,
        ys * 1e3,
        d2 * 0.05 * 0.05
    );
    // The notes' numbers: dz/dy about 0.5 before and about 12 after the flank jump.
    assert!(
        before > 0.3 && before < 0.8 && after > 9.0 && after < 15.0,
        "{before} {after}"
    );
    assert!(jr > 5.0 && jr2 > 5.0, "raw velocity jump {jr}, {jr2}");
    assert!(
        js / js2 > 1.7,
        "rounded dz/dy step {js} -> {js2} at half dy: not continuous (y {ys})"
    );
}

/// The online planar solver as a source (our own jump bisection) gives the
/// same jumps as the CLT's.
#[test]
fn online_source_finds_the_clt_jumps() {
    use contact_kec::JumpSearch;
    use contact_kec::planar::PlanarKinematics;
    let f = fixture();
    let src = PlanarKinematics::new(&f.pair);
    let table =
        KinematicTable::from_source(&src, -7.5e-3, 7.5e-3, 151, JumpSearch::default()).unwrap();
    let o = EquivalentProfileOptions::default();
    let online = EquivalentProfile::build(&table, Side::Right, &o).unwrap();
    let clt = EquivalentProfile::build(&f.table, Side::Right, &o).unwrap();
    assert_eq!(online.jumps().len(), clt.jumps().len());
    for (a, b) in online.jumps().iter().zip(clt.jumps()) {
        assert!((a.y - b.y).abs() < 1e-8, "jump at {} vs CLT {}", a.y, b.y);
        assert!((a.s_k - b.s_k).abs() < 1e-7, "s_k {} vs {}", a.s_k, b.s_k);
        assert!((a.flange.wheel_y - b.flange.wheel_y).abs() < 1e-6);
    }
}

/// `write_profiles_csv_file` on S1002/UIC60, into a fresh temporary
/// directory (unique per process and test), read back: every data row's
/// f_k is the profile's value at its s_k (to the rounding of the 1e-6 mm
/// the file prints).
/// `railkec kec-profile` writes the same file for plotting.
#[test]
fn s1002_profiles_csv_round_trips() {
    let ws = wheelset(&EquivalentProfileOptions::default());
    let dir = std::env::temp_dir().join(format!(
        "railkec-s1002_profiles_csv_round_trips-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("kec_s1002_uic60.csv");
    contact_kec::write_profiles_csv_file(&path, &ws, 0.05e-3).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let mut rows = [0usize; 2];
    let mut worst = 0.0f64;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("side,"))
    {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 13, "row {line}");
        let (k, side) = match f[0] {
            "left" => (0, Side::Left),
            "right" => (1, Side::Right),
            other => panic!("side {other} in row {line}"),
        };
        let s_mm: f64 = f[1].parse().unwrap();
        let f_mm: f64 = f[2].parse().unwrap();
        let df: f64 = f[4].parse().unwrap();
        // Both columns are printed to 1e-6 mm: f_k to within 5e-7 mm, plus
        // the slope times the 5e-7 mm rounding of s_k.
        let e = (ws.profile(side).eval(s_mm * 1e-3).f * 1e3 - f_mm).abs();
        worst = worst.max(e / (5e-7 * (1.0 + df.abs()) + 1e-12));
        rows[k] += 1;
    }
    // 0.05 mm steps over each profile's s range (over 50 mm), plus the
    // kink and zone points.
    for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        let (lo, hi) = ws.profile(side).s_range();
        assert!(
            rows[k] as f64 > (hi - lo) / 0.05e-3,
            "{side}: {} rows for {:.1} mm",
            rows[k],
            (hi - lo) * 1e3
        );
    }
    assert!(
        worst <= 1.0,
        "f_k differs from the profile by {worst} times the print rounding"
    );
}

/// The Eq. 10 lookups interpolate neighbouring table normals linearly
/// (renormalised), which departs from angle interpolation by dtheta^3 / 12;
/// both depart from the true normal between entries by about dtheta^2 / 8.
/// On S1002/UIC60 at 0.02 mm of y the largest step between neighbours
/// (100 mrad, the last interval before the flank jump at 6.26 mm; below
/// 40 mrad elsewhere) keeps the difference below a tenth of the table's own
/// interpolation error.
#[test]
fn table_normal_steps_keep_the_linear_normal_interpolation_exact_enough() {
    let ws = wheelset(&EquivalentProfileOptions::default());
    for side in [Side::Left, Side::Right] {
        let step = ws.profile(side).max_adjacent_normal_step();
        eprintln!("{side}: largest normal step {:.2} mrad", step * 1e3);
        assert!(step > 0.0);
        let added = step.powi(3) / 12.0;
        let table = step * step / 8.0;
        assert!(
            added < 0.1 * table,
            "{side}: normal step {:.1} mrad between neighbouring entries: linear normal error {added:.1e} rad against the table's {table:.1e} rad",
            step * 1e3
        );
    }
}
