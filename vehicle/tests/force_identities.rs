//! Issue 17 part 1: the wheel-rail forces the contact elements report add up.
//!
//! In a steady curve the rails are the only lateral and vertical supports of
//! the vehicle (the driving constraints act along the track), so the sum over
//! all wheels of the applied lateral force `y` (track frame, positive left)
//! equals the vehicle's mass times its uncompensated lateral acceleration,
//! and the sum of the vertical force `q` its weight, both in the canted track
//! frame (cant phi signed, positive raising the left rail; signed curvature
//! kappa, positive left):
//!
//! ```text
//! sum Y = sum_b m_b (a_b cos(phi) + g sin(phi)) + sum_b m_b dy_b/dt |window / T
//! sum Q = sum_b m_b (g cos(phi) - a_b sin(phi)) + sum_b m_b dz_b/dt |window / T
//! ```
//!
//! with the centripetal acceleration `a_b = kappa V^2 (1 - kappa d_b)` of a
//! body whose centre runs at the horizontal offset `d_b` from the centreline
//! (the driving constraint holds the centreline speed at V);
//! the last terms are the window mean of each body's track-frame acceleration,
//! exact for a mean, zero in a stationary state. Checked for the KEC and the
//! elastic contact on the shipped cases and on curves with cant, through the
//! public `vehicle` API (scenario files mapped by `vehicle::scenario`).

use std::path::Path;

use vehicle::scenario::schema::{ContactMethod, Scenario, SegmentSpec, read_scenario};

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    read_scenario(&p).unwrap_or_else(|d| panic!("{name}: {d:?}"))
}

fn elastic(s: &mut Scenario, preset: &str) {
    let law = contact_elastic::NormalLaw::preset(preset).unwrap();
    let (k, c) = (law.k_h, law.c_h);
    s.contact.method = ContactMethod::Elastic;
    s.contact.preset = preset.into();
    s.contact.k_h = k;
    s.contact.c_h = c;
}

/// Gives the curve `cant_mm` and the transition before it `transition_m`.
fn set_cant(s: &mut Scenario, cant_mm: f64, transition_m: f64) {
    for seg in &mut s.track.segments {
        match seg {
            SegmentSpec::Curve { cant_mm: c, .. } => *c = cant_mm,
            SegmentSpec::Transition { length_m } => *length_m = transition_m,
            SegmentSpec::Tangent { .. } => {}
        }
    }
}

/// Window means of the applied wheel-rail force sums and their expected values.
struct Balance {
    sum_y: f64,
    want_y: f64,
    sum_q: f64,
    want_q: f64,
    /// The lateral demand without the acceleration terms, N (for tolerances).
    demand_y: f64,
}

/// Trapezoidal time mean of `v` over the rows `i0..=i1`.
fn mean(t: &[f64], v: &[f64], i0: usize, i1: usize) -> f64 {
    let mut a = 0.0;
    for i in i0..i1 {
        a += 0.5 * (v[i] + v[i + 1]) * (t[i + 1] - t[i]);
    }
    a / (t[i1] - t[i0])
}

/// Runs `s` and balances the force sums over the last `window` s.
fn balance(s: &Scenario, window: f64) -> Balance {
    let model = vehicle::scenario::vehicle(s)
        .and_then(|b| b.build())
        .expect("model builds");
    let track = model.system.track().clone();
    let wheelsets = model.wheelsets.clone();
    let res = model.run();
    if let Some(f) = &res.failure {
        panic!("{}: run failed: {f}", s.name);
    }
    let ts = &res.series;
    let t = &ts.t;
    let i1 = t.len() - 1;
    let i0 = t.iter().position(|&x| x >= t[i1] - window - 1e-9).unwrap();
    let (mut sum_y, mut sum_q) = (0.0, 0.0);
    for w in &wheelsets {
        let e = &w.contact_element;
        let get = |n: &str| {
            ts.output(&format!("{e}.{n}"))
                .unwrap_or_else(|| panic!("no output {e}.{n}"))
        };
        let shifting = get("track_shifting");
        let (yl, yr) = (get("left.y"), get("right.y"));
        let (ql, qr) = (get("left.q"), get("right.q"));
        for i in i0..=i1 {
            // The wheelset sum is the sum of its wheels.
            assert!((shifting[i] - yl[i] - yr[i]).abs() <= 1e-9 * shifting[i].abs().max(1.0));
        }
        sum_y += mean(t, &shifting, i0, i1);
        sum_q += mean(t, &ql, i0, i1) + mean(t, &qr, i0, i1);
    }
    let g = s.gravity_m_s2;
    let v = s.motion.speed_m_s;
    let (mut want_y, mut want_q, mut demand_y) = (0.0, 0.0, 0.0);
    let col = |name: &str| ts.coordinate_names.iter().position(|(c, _)| c == name);
    let nq = ts.coordinate_names.len();
    for b in &s.bodies {
        let m = b.mass_kg;
        let js = col(&format!("{}.s", b.name)).unwrap();
        let p = track.point(ts.q[i1 * nq + js]);
        let (sf, cf) = p.cant.sin_cos();
        let dy = |j: usize| (ts.qdot[i1 * nq + j] - ts.qdot[i0 * nq + j]) / (t[i1] - t[i0]);
        let jy = col(&format!("{}.y", b.name)).unwrap();
        let jz = col(&format!("{}.z", b.name)).unwrap();
        // The body's centre runs at the horizontal offset d (toward +Y) from
        // the centreline, at the speed V (1 - kappa d) on the radius
        // 1/kappa - d: centripetal kappa V^2 (1 - kappa d).
        let d = ts.q[i1 * nq + jy] * cf - ts.q[i1 * nq + jz] * sf;
        let a_c = p.curvature * v * v * (1.0 - p.curvature * d);
        demand_y += m * (a_c * cf + g * sf);
        want_y += m * (a_c * cf + g * sf + dy(jy));
        want_q += m * (g * cf - a_c * sf + dy(jz));
    }
    // Each body's lateral equation is written in the track frame at its own
    // s, so the internal forces cancel in the sum only up to their
    // longitudinal components seen across the heading differences: an
    // element's longitudinal force fx on body1 (element x axis, the body's
    // longitudinal axis to within its yaw) and -fx on body2 add
    // fx (theta_1 - theta_2) to the sum of the bodies' lateral equations, so
    // sum Y = sum m a + sum_e fx_e (theta_1 - theta_2). (Elements to the
    // track are external: none in these vehicles.)
    let mut frames = 0.0;
    let heading =
        |body: &str| col(&format!("{body}.s")).map(|j| track.point(ts.q[i1 * nq + j]).heading);
    for e in &s.suspensions {
        if let (Some(fx), Some(h1), Some(h2)) = (
            ts.output(&format!("{}.fx", e.name)),
            heading(&e.body1),
            heading(&e.body2),
        ) {
            frames += mean(t, &fx, i0, i1) * (h1 - h2);
        }
    }
    want_y += frames;
    eprintln!(
        "{} ({}): sum Y {:.2} N (expected {:.2} with {:.2} from the frames' headings, demand {:.2}), sum Q {:.2} N (expected {:.2})",
        s.name, s.contact.preset, sum_y, want_y, frames, demand_y, sum_q, want_q
    );
    Balance {
        sum_y,
        want_y,
        sum_q,
        want_q,
        demand_y,
    }
}

/// Asserts both identities: lateral within `tol_y` N, vertical within
/// `tol_q_rel` of the weight.
fn check(b: &Balance, tol_y: f64, tol_q_rel: f64, what: &str) {
    assert!(
        (b.sum_y - b.want_y).abs() <= tol_y,
        "{what}: sum of Y {:.2} N, expected {:.2} N (demand {:.2} N, tolerance {tol_y} N)",
        b.sum_y,
        b.want_y,
        b.demand_y
    );
    assert!(
        (b.sum_q - b.want_q).abs() <= tol_q_rel * b.want_q,
        "{what}: sum of Q {:.2} N, expected {:.2} N",
        b.sum_q,
        b.want_q
    );
}

// KEC: the reported y, q are the constraint's multipliers (previous accepted
// step) plus the creep forces, i.e. what the dynamics apply; in a stationary
// state the identities hold to the integrator's residual acceleration. 1 N
// on lateral demands of 0.4-1.1 kN and 1e-4 of the weight. The heading
// term of `balance` (each body's y in the track frame at its own s) is
// -0.05 N (no cant) and +0.30 N (100 mm cant, 20 m/s) on the bogie, whose
// residuals it removes (0.00 N measured after it), and +10.2 N on the coach
// (primary longitudinal forces of about 1.8 kN per wheelset seen across
// 6.9-9.0 mrad), where 1.6 N remains.

#[test]
fn kec_wheelset_r100_forces_add_up() {
    let b = balance(&scenario("wheelset_r100.toml"), 1.0);
    check(&b, 1.0, 1e-4, "KEC wheelset R100");
}

#[test]
fn kec_bogie_r1000_forces_add_up() {
    let b = balance(&scenario("bogie_r1000.toml"), 1.0);
    check(&b, 1.0, 1e-4, "KEC bogie R1000");
}

/// 100 mm cant on R = 100 m at 10 m/s: V^2/R = 1.0 m/s^2 against
/// g sin(phi) = 0.654 m/s^2 (cant deficiency).
#[test]
fn kec_wheelset_r100_with_cant_forces_add_up() {
    let mut s = scenario("wheelset_r100.toml");
    set_cant(&mut s, 100.0, 10.0);
    s.end_time_s = 12.0;
    let b = balance(&s, 1.0);
    check(&b, 1.0, 1e-4, "KEC wheelset R100, 100 mm cant");
}

/// 100 mm cant on R = 1000 m at 20 m/s: V^2/R = 0.4 m/s^2 against
/// g sin(phi) = 0.654 m/s^2 (cant excess: the bogie is pushed inward). The
/// cant is ramped over 60 m: over the shipped 10 m transition the KEC front
/// wheelset stops with a lift-off at the transition's start (the cant-rate
/// jump is a velocity event, issue 17 part 2).
#[test]
fn kec_bogie_r1000_with_cant_forces_add_up() {
    let mut s = scenario("bogie_r1000.toml");
    set_cant(&mut s, 100.0, 60.0);
    s.motion.speed_m_s = 20.0;
    let b = balance(&s, 1.0);
    assert!(b.demand_y < -500.0, "cant excess expected: {}", b.demand_y);
    check(&b, 1.0, 1e-4, "KEC bogie R1000, 100 mm cant, 20 m/s");
}

/// The Manchester coach (7 bodies, 8 wheels, 6-DOF primaries and
/// secondaries, bump stops) on R = 1200 m with 100 mm cant at 40 m/s: the
/// issue's case, where the Eq. 11 point forces summed to 68.5-69.3 kN
/// against the 30.1 kN the uncompensated lateral acceleration needs.
#[test]
fn kec_coach_r1200_with_cant_forces_add_up() {
    let b = balance(&scenario("manchester_vehicle1_curve.toml"), 1.0);
    assert!(
        b.demand_y > 25e3,
        "cant deficiency expected: {}",
        b.demand_y
    );
    // 3 N = 1e-4 of the lateral demand (measured 1.6 N after the heading
    // term of 10.2 N; the car body rolls in a lightly damped 0.6 Hz mode, so
    // the window is not stationary and its mean accelerations carry -64 N).
    check(
        &b,
        3.0,
        1e-4,
        "KEC Manchester coach R1200, 100 mm cant, 40 m/s",
    );
}

// Elastic: the reported y, q are the contact forces applied. The bogie
// settles; the R = 100 m wheelset does not (docs/assumptions.md, elastic
// item 2: it bounces on the flange root), so there the window means carry
// the acceleration terms and the sampling error of a bouncing signal
// (output every 1 ms).

#[test]
fn elastic_bogie_r1000_forces_add_up() {
    let mut s = scenario("bogie_r1000.toml");
    elastic(&mut s, "elastic-1");
    let b = balance(&s, 1.0);
    check(&b, 2.0, 1e-4, "elastic-1 bogie R1000");
}

#[test]
fn elastic_bogie_r1000_with_cant_forces_add_up() {
    let mut s = scenario("bogie_r1000.toml");
    elastic(&mut s, "elastic-1");
    set_cant(&mut s, 100.0, 60.0);
    s.motion.speed_m_s = 20.0;
    let b = balance(&s, 1.0);
    check(&b, 2.0, 1e-4, "elastic-1 bogie R1000, 100 mm cant, 20 m/s");
}

#[test]
fn elastic_wheelset_r100_forces_add_up() {
    let mut s = scenario("wheelset_r100.toml");
    elastic(&mut s, "elastic-1");
    s.end_time_s = 4.5;
    s.output.interval_s = 1e-3;
    let b = balance(&s, 1.0);
    check(
        &b,
        20.0,
        2e-3,
        "elastic-1 wheelset R100 (bouncing on the root)",
    );
}
