//! Run outputs in the units a railway engineer reads: the time-series CSV
//! (one column per quantity, unit in the header), `summary.json` and PNG plots.

use std::path::Path;

use anyhow::{Context, Result};
use engine::TimeSeries;
use plotters::style::RGBColor;
use serde_json::{Map, Value, json};
use vehicle::{FinalState, RunSummary};

use crate::plot::{PALETTE, Panel, Series, draw_panels, nth_style};

/// How a SI quantity is written: (scale, unit name).
fn engineering_unit(unit: &str) -> (f64, &'static str) {
    match unit {
        "m" => (1e3, "mm"),
        "rad" => (1e3, "mrad"),
        "N" => (1e-3, "kN"),
        "N m" | "Nm" => (1e-3, "kNm"),
        "m/s" => (1.0, "m_s"),
        "rad/s" => (1.0, "rad_s"),
        "1" => (1.0, "1"),
        _ => (1.0, "si"),
    }
}

/// One column of the CSV: header name and values.
pub struct Column {
    /// Header, e.g. `wheelset.y_mm`.
    pub header: String,
    /// Values in the header's unit.
    pub values: Vec<f64>,
}

/// The columns of a run's time series in engineering units. Body
/// coordinates: `s` in m, `y`, `z` in mm (z relative to `nominal_z`), angles
/// in mrad, pitch as the pitch rate in rad/s; every element output with its
/// unit converted (N to kN, m to mm).
pub fn columns(ts: &TimeSeries, nominal_z: &dyn Fn(&str) -> Option<f64>) -> Vec<Column> {
    let n = ts.len();
    let mut cols = vec![Column {
        header: "t_s".into(),
        values: ts.t.clone(),
    }];
    let nq = ts.coordinate_names.len();
    for (j, (name, unit)) in ts.coordinate_names.iter().enumerate() {
        let col = |i: usize| ts.q[i * nq + j];
        if let Some(body) = name.strip_suffix(".s") {
            let _ = body;
            cols.push(Column {
                header: format!("{name}_m"),
                values: (0..n).map(col).collect(),
            });
        } else if let Some(body) = name.strip_suffix(".pitch") {
            cols.push(Column {
                header: format!("{body}.pitch_rate_rad_s"),
                values: (0..n).map(|i| ts.qdot[i * nq + j]).collect(),
            });
        } else if let Some(body) = name.strip_suffix(".z") {
            let z0 = nominal_z(body).unwrap_or(0.0);
            cols.push(Column {
                header: format!("{name}_mm"),
                values: (0..n).map(|i| (col(i) - z0) * 1e3).collect(),
            });
        } else {
            let (k, u) = engineering_unit(unit);
            cols.push(Column {
                header: format!("{name}_{u}"),
                values: (0..n).map(|i| col(i) * k).collect(),
            });
        }
    }
    let no = ts.output_names.len();
    for (j, (name, unit)) in ts.output_names.iter().enumerate() {
        let (k, u) = if name.ends_with("moment_error") {
            (100.0, "pct")
        } else {
            engineering_unit(unit)
        };
        cols.push(Column {
            header: format!("{name}_{u}"),
            values: (0..n).map(|i| ts.outputs[i * no + j] * k).collect(),
        });
    }
    cols
}

/// Writes the columns as CSV.
pub fn write_csv(path: &Path, cols: &[Column]) -> Result<()> {
    let n = cols.first().map_or(0, |c| c.values.len());
    let mut s: Vec<u8> = Vec::with_capacity((n + 1) * cols.len() * 12);
    for (k, c) in cols.iter().enumerate() {
        if k > 0 {
            s.push(b',');
        }
        s.extend_from_slice(c.header.as_bytes());
    }
    s.push(b'\n');
    for i in 0..n {
        for (k, c) in cols.iter().enumerate() {
            if k > 0 {
                s.push(b',');
            }
            push_fixed6(&mut s, c.values[i]);
        }
        s.push(b'\n');
    }
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
}

/// Appends `v` with six decimals, the text of `format!("{v:.6}")` (the exact
/// binary value rounded half to even, "-0.000000" for small negatives),
/// and "nan" for a value that is not finite. Integer arithmetic on the
/// value's mantissa and exponent: about a tenth of the formatting
/// machinery's cost, which was most of the time-series writer's (issue 14).
fn push_fixed6(s: &mut Vec<u8>, v: f64) {
    const SCALE: u128 = 1_000_000;
    if !v.is_finite() {
        s.extend_from_slice(b"nan");
        return;
    }
    let bits = v.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    // |v| = m 2^e exactly (subnormals included).
    let (m, e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if e > 0 || v.abs() >= 1e12 {
        // Integers beyond 2^53 and large values: the general formatter.
        s.extend_from_slice(format!("{v:.6}").as_bytes());
        return;
    }
    let p = u128::from(m) * SCALE;
    let shift = (-e) as u32;
    let mut n = if shift >= 128 { 0 } else { p >> shift };
    if (1..128).contains(&shift) {
        let rem = p & ((1u128 << shift) - 1);
        let half = 1u128 << (shift - 1);
        if rem > half || (rem == half && n & 1 == 1) {
            n += 1;
        }
    }
    if v.is_sign_negative() {
        s.push(b'-');
    }
    // n < 1e18 here (|v| < 1e12): u64 division, not u128's.
    let n = n as u64;
    let (int, dec) = (n / 1_000_000, (n % 1_000_000) as u32);
    let mut buf = [0u8; 20];
    let mut k = buf.len();
    let mut x = int;
    loop {
        k -= 1;
        buf[k] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    let mut digits = [b'.', b'0', b'0', b'0', b'0', b'0', b'0'];
    let mut d = dec;
    for slot in digits[1..].iter_mut().rev() {
        *slot = b'0' + (d % 10) as u8;
        d /= 10;
    }
    s.extend_from_slice(&buf[k..]);
    s.extend_from_slice(&digits);
}

fn find<'a>(cols: &'a [Column], header: &str) -> Option<&'a Column> {
    cols.iter().find(|c| c.header == header)
}

/// Rounds for JSON (keeps files readable; 6 significant decimals).
fn r(x: f64) -> Value {
    if x.is_finite() {
        json!((x * 1e6).round() / 1e6)
    } else {
        Value::Null
    }
}

/// `summary.json` of a run, in mm, mrad and kN: stationary values (means
/// over the summary window) or, for a run that stopped, the state at the stop.
pub fn summary_json(sm: &RunSummary) -> Value {
    let mut fin = Map::new();
    for b in &sm.bodies {
        fin.insert(
            b.name.clone(),
            json!({
                "y_mm": r(b.y * 1e3),
                "z_mm": r(b.z * 1e3),
                "roll_mrad": r(b.roll * 1e3),
                "yaw_mrad": r(b.yaw * 1e3),
            }),
        );
    }
    let mut wheels = Map::new();
    for w in &sm.wheels {
        wheels.insert(
            format!("{}.{}", w.wheelset, w.side),
            json!({
                "fn_kn": r(w.normal * 1e-3),
                "tread_fn_kn": r(w.tread_normal * 1e-3),
                "flange_fn_kn": r(w.flange_normal * 1e-3),
                "eq12_tread_fn_kn": r(w.eq12_tread_normal * 1e-3),
                "eq12_flange_fn_kn": r(w.eq12_flange_normal * 1e-3),
                "fx_kn": r(w.fx * 1e-3),
                "fy_kn": r(w.fy * 1e-3),
                "wheel_y_mm": r(w.wheel_y * 1e3),
                "flange_wheel_y_mm": r(w.flange_wheel_y * 1e3),
                "y_kn": r(w.lateral * 1e-3),
                "q_kn": r(w.vertical * 1e-3),
                "y_over_q": r(w.y_over_q),
                "y_over_q_max": r(w.y_over_q_max),
                "tgamma_n": r(w.tgamma),
            }),
        );
    }
    let moment_error_pct = if sm.moment_error.len() == 1 {
        r(sm.moment_error[0].1 * 100.0)
    } else {
        Value::Object(
            sm.moment_error
                .iter()
                .map(|(n, e)| (n.clone(), r(e * 100.0)))
                .collect(),
        )
    };
    let (final_kind, final_time, window) = match sm.final_state {
        FinalState::StationaryMean { window } => {
            ("mean over the last summary_window_s", Value::Null, window)
        }
        FinalState::AtStop { time } => ("state at the stop", r(time), f64::NAN),
    };
    let st = &sm.stats;
    json!({
        "scenario": sm.vehicle,
        "contact": sm.contact,
        "simulated_s": r(sm.simulated),
        "completed": sm.completed,
        "failure": sm.failure,
        "final_is": final_kind,
        "final_time_s": final_time,
        "summary_window_s": r(window),
        "stats": {
            "wall_s": r(st.wall_s),
            "steps": st.steps,
            "rejected_steps": st.rejected_steps,
            "rhs_evals": st.rhs_evals,
            "jacobian_evals": st.jacobian_evals,
            "stability_limits": st.stability_limits,
            "lu_factorisations": st.lu_factorisations,
            "constraint_evals": st.constraint_evals,
            "contact_evals": st.contact_evals,
            "rhs_evals_per_step": r(st.rhs_per_step()),
            "contact_evals_per_step": r(st.contact_evals_per_step()),
        },
        "final": fin,
        "wheels": wheels,
        "moment_error_pct": moment_error_pct,
        "track_shifting_kn": sm.track_shifting.iter().map(|(n, y)| (n.clone(), r(y * 1e-3))).collect::<Map<String, Value>>(),
        "nadal_limit": r(sm.nadal_limit),
        "lifts": sm.lifts.iter().map(|l| json!({
            "wheel": format!("{}.{}", l.wheelset, l.side),
            "releases": l.releases,
            "flights_over_1um": l.flights.len(),
            "max_height_mm": r(l.flights.iter().map(|f| f.peak_height).fold(f64::NAN, f64::max) * 1e3),
            "flights": l.flights.iter().take(50).map(|f| json!({
                "lift_t_s": r(f.lift_time), "lift_s_m": r(f.lift_s), "lift_y_mm": r(f.lift_y * 1e3),
                "land_t_s": f.land_time.map(r), "land_s_m": r(f.land_s),
                "peak_height_mm": r(f.peak_height * 1e3), "landing_speed_m_s": r(f.landing_speed),
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn series_of(cols: &[Column], header: &str, label: &str, color: RGBColor) -> Option<Series> {
    let t = &find(cols, "t_s")?.values;
    let c = find(cols, header)?;
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(&c.values)
        .filter(|(_, v)| v.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    (!pts.is_empty()).then(|| Series::new(label, pts, color))
}

/// The `i`-th of many lines of a panel: distinct colour and line style
/// ([`nth_style`]), so any number of bodies or wheels stay apart.
fn nth_series_of(cols: &[Column], header: &str, label: &str, i: usize) -> Option<Series> {
    let (color, style) = nth_style(i);
    series_of(cols, header, label, color).map(|s| s.with_style(style))
}

/// Above this many bodies, a vehicle with wheelsets and other bodies gets
/// its kinematics in two columns (wheelsets | other bodies), so each panel
/// keeps a few lines on a scale of its own.
const SPLIT_KINEMATICS_ABOVE: usize = 4;

/// Draws the standard plots of a run into `dir`: `kinematics.png`
/// (lateral displacement, vertical displacement, yaw, roll of every body;
/// paper Figs. 15, 16, 20, 21; with more than `SPLIT_KINEMATICS_ABOVE`
/// bodies in two columns, wheelsets and other bodies), `wheel_forces.png`
/// (every wheelset's track-shifting force, every wheel's total wheel-rail
/// forces Y and Q, from the contact elements' `ELEMENT.left.y`, `.q`,
/// `ELEMENT.track_shifting`) and, per wheelset, `contact_BODY.png` (contact
/// positions, normal forces, creep forces, Y and track-shifting force, Q,
/// Y/Q, wear number, moment error; paper Figs. 17-19). Lines of many bodies
/// or wheels differ in colour and, past ten, in line style. Returns the
/// files written.
pub fn plots(
    dir: &Path,
    cols: &[Column],
    bodies: &[String],
    wheelsets: &[(String, String)],
    title: &str,
    nadal_limit: f64,
) -> Result<Vec<String>> {
    let mut files = Vec::new();
    let body_panel = |group: &[&String], q: &str, unit: &str, what: &str| Panel {
        title: format!("{what} ({title})"),
        x_label: "time [s]".into(),
        y_label: format!("{q} [{unit}]"),
        series: group
            .iter()
            .enumerate()
            .filter_map(|(i, b)| nth_series_of(cols, &format!("{b}.{q}_{unit}"), b, i))
            .collect(),
    };
    let is_wheelset = |b: &String| wheelsets.iter().any(|(w, _)| w == b);
    let (ws_bodies, other_bodies): (Vec<&String>, Vec<&String>) =
        bodies.iter().partition(|b| is_wheelset(b));
    let split =
        bodies.len() > SPLIT_KINEMATICS_ABOVE && !ws_bodies.is_empty() && !other_bodies.is_empty();
    let quantities = [
        ("y", "mm", "Lateral displacement"),
        ("z", "mm", "Vertical displacement from nominal"),
        ("yaw", "mrad", "Yaw angle"),
        ("roll", "mrad", "Roll angle"),
    ];
    let all: Vec<&String> = bodies.iter().collect();
    let (panels, grid_cols, size) = if split {
        let mut p = Vec::new();
        for (q, unit, what) in quantities {
            p.push(body_panel(
                &ws_bodies,
                q,
                unit,
                &format!("{what}, wheelsets"),
            ));
            p.push(body_panel(
                &other_bodies,
                q,
                unit,
                &format!("{what}, bodies"),
            ));
        }
        (p, 2, (1400, 1600))
    } else {
        let p = quantities
            .iter()
            .map(|(q, unit, what)| body_panel(&all, q, unit, what))
            .collect();
        (p, 2, (1400, 900))
    };
    let path = dir.join("kinematics.png");
    draw_panels(&path, &panels, grid_cols, size)?;
    files.push("kinematics.png".to_string());
    // Every wheel's total wheel-rail force (Y lateral, Q vertical, track
    // frame) and every wheelset's track-shifting force on one page.
    let mut y_wheels = Vec::new();
    let mut q_wheels = Vec::new();
    let mut shifting = Vec::new();
    for (k, (body, el)) in wheelsets.iter().enumerate() {
        for (j, side) in ["left", "right"].iter().enumerate() {
            let label = format!("{body} {side}");
            if let Some(s) = nth_series_of(cols, &format!("{el}.{side}.y_kN"), &label, 2 * k + j) {
                y_wheels.push(s);
            }
            if let Some(s) = nth_series_of(cols, &format!("{el}.{side}.q_kN"), &label, 2 * k + j) {
                q_wheels.push(s);
            }
        }
        if let Some(s) = nth_series_of(cols, &format!("{el}.track_shifting_kN"), body, k) {
            shifting.push(s);
        }
    }
    let force_panels: Vec<Panel> = [
        (
            "Track-shifting force (sum of Y of a wheelset)",
            "track-shifting force [kN]",
            shifting,
        ),
        (
            "Lateral wheel-rail force Y per wheel, track frame (+ left)",
            "Y [kN]",
            y_wheels,
        ),
        ("Vertical wheel-rail force Q per wheel", "Q [kN]", q_wheels),
    ]
    .into_iter()
    .filter(|(_, _, s)| !s.is_empty())
    .map(|(what, y_label, series)| Panel {
        title: format!("{what} ({title})"),
        x_label: "time [s]".into(),
        y_label: y_label.into(),
        series,
    })
    .collect();
    if !force_panels.is_empty() {
        let h = 450 * force_panels.len() as u32;
        draw_panels(&dir.join("wheel_forces.png"), &force_panels, 1, (1400, h))?;
        files.push("wheel_forces.png".to_string());
    }
    for (body, el) in wheelsets {
        let side_series = |q: &str, unit: &str| -> Vec<Series> {
            let mut v = Vec::new();
            for (k, side) in ["left", "right"].iter().enumerate() {
                if let Some(s) =
                    series_of(cols, &format!("{el}.{side}.{q}_{unit}"), side, PALETTE[k])
                {
                    v.push(s);
                }
            }
            v
        };
        let mut normal = Vec::new();
        for (k, (q, label)) in [
            ("fn", "resultant F^n"),
            ("tread_fn", "tread (< 15 deg)"),
            ("flange_fn", "flange (>= 15 deg)"),
        ]
        .iter()
        .enumerate()
        {
            if let Some(s) = series_of(
                cols,
                &format!("{el}.right.{q}_kN"),
                &format!("right {label}"),
                PALETTE[k],
            ) {
                normal.push(s);
            }
            if let Some(s) = series_of(
                cols,
                &format!("{el}.left.{q}_kN"),
                &format!("left {label}"),
                PALETTE[k + 3],
            ) {
                normal.push(s);
            }
        }
        let mut pos = side_series("wheel_y", "mm");
        for (k, side) in ["left", "right"].iter().enumerate() {
            if let Some(s) = series_of(
                cols,
                &format!("{el}.{side}.flange_wheel_y_mm"),
                &format!("{side} flange point"),
                PALETTE[k + 2],
            ) {
                pos.push(s);
            }
        }
        let mut creep = Vec::new();
        for (k, (q, label)) in [("fx", "Fx"), ("fy", "Fy")].iter().enumerate() {
            for (j, side) in ["left", "right"].iter().enumerate() {
                if let Some(s) = series_of(
                    cols,
                    &format!("{el}.{side}.{q}_kN"),
                    &format!("{side} {label}"),
                    PALETTE[2 * k + j],
                ) {
                    creep.push(s);
                }
            }
        }
        let mut panels = vec![
            Panel {
                title: format!("Contact points on the real wheels ({body})"),
                x_label: "time [s]".into(),
                y_label: "wheel profile y [mm]".into(),
                series: pos,
            },
            Panel {
                title: format!("Normal contact forces ({body})"),
                x_label: "time [s]".into(),
                y_label: "normal force [kN]".into(),
                series: normal,
            },
            Panel {
                title: format!("Creep forces, track frame ({body})"),
                x_label: "time [s]".into(),
                y_label: "force [kN]".into(),
                series: creep,
            },
        ];
        let mut lateral = Vec::new();
        for (j, side) in ["left", "right"].iter().enumerate() {
            if let Some(s) = series_of(
                cols,
                &format!("{el}.{side}.y_kN"),
                &format!("{side} Y"),
                PALETTE[j],
            ) {
                lateral.push(s);
            }
        }
        if let Some(s) = series_of(
            cols,
            &format!("{el}.track_shifting_kN"),
            "track-shifting (sum of Y)",
            PALETTE[6],
        ) {
            lateral.push(s.with_style(crate::plot::LineStyle::Dashed));
        }
        panels.push(Panel {
            title: format!("Lateral wheel-rail forces Y and track-shifting force ({body})"),
            x_label: "time [s]".into(),
            y_label: "force [kN]".into(),
            series: lateral,
        });
        let mut vertical = Vec::new();
        for (j, side) in ["left", "right"].iter().enumerate() {
            if let Some(s) = series_of(
                cols,
                &format!("{el}.{side}.q_kN"),
                &format!("{side} Q"),
                PALETTE[j],
            ) {
                vertical.push(s);
            }
        }
        panels.push(Panel {
            title: format!("Vertical wheel-rail forces Q ({body})"),
            x_label: "time [s]".into(),
            y_label: "force [kN]".into(),
            series: vertical,
        });
        let mut yq = side_series("y_over_q", "1");
        if let (Some(first), true) = (yq.first(), nadal_limit.is_finite()) {
            let (t0, t1) = (first.points[0].0, first.points[first.points.len() - 1].0);
            yq.push(Series::new(
                "Nadal limit",
                vec![(t0, nadal_limit), (t1, nadal_limit)],
                PALETTE[4],
            ));
        }
        panels.push(Panel {
            title: format!("Derailment quotient Y/Q ({body})"),
            x_label: "time [s]".into(),
            y_label: "Y/Q [-]".into(),
            series: yq,
        });
        panels.push(Panel {
            title: format!("Wear number T-gamma ({body})"),
            x_label: "time [s]".into(),
            y_label: "T-gamma [kN]".into(),
            series: side_series("tgamma", "kN"),
        });
        if let Some(s) = series_of(
            cols,
            &format!("{el}.moment_error_pct"),
            "moment error",
            PALETTE[0],
        ) {
            panels.push(Panel {
                title: format!("Moment error of the tread/flange split, Eq. 12 ({body})"),
                x_label: "time [s]".into(),
                y_label: "error [%]".into(),
                series: vec![s],
            });
        }
        let panels: Vec<Panel> = panels
            .into_iter()
            .filter(|p| !p.series.is_empty())
            .collect();
        if panels.is_empty() {
            continue;
        }
        let name = format!("contact_{body}.png");
        let rows = panels.len().div_ceil(2) as u32;
        draw_panels(&dir.join(&name), &panels, 2, (1400, 450 * rows))?;
        files.push(name);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    /// The fast writer against the standard formatter: ties (dyadic values
    /// with six-decimal halves), rounding boundaries, signs, zeros,
    /// subnormals, large values and a million pseudo-random bit patterns
    /// over the magnitudes of the time series.
    #[test]
    fn fixed6_is_the_standard_formatter() {
        let check = |v: f64| {
            let mut s = Vec::new();
            super::push_fixed6(&mut s, v);
            let s = String::from_utf8(s).expect("ASCII");
            let want = if v.is_finite() {
                format!("{v:.6}")
            } else {
                "nan".to_string()
            };
            assert_eq!(s, want, "bits {:#x}", v.to_bits());
        };
        for v in [
            0.0,
            -0.0,
            1e-9,
            -1e-9,
            5e-7,
            -5e-7,
            2.5e-6,
            0.0078125,
            0.0234375,
            -0.0078125,
            0.5,
            1.5,
            2.5,
            999999.9999995,
            1e12,
            -1e12,
            9.99e11,
            123_456_789.123_456_78,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            4503599627370496.0,
            9007199254740993.0,
        ] {
            check(v);
        }
        // k / 2^j with six-decimal ties and their neighbours.
        for j in 1..=20 {
            for k in 0..2000u64 {
                let v = k as f64 / f64::from(1u32 << j);
                check(v);
                check(-v);
                check(f64::from_bits(v.to_bits() + 1));
                check(f64::from_bits(v.to_bits().saturating_sub(1)));
            }
        }
        // Values near the rounding boundaries (n + 1/2) 1e-6.
        for n in 0..20000u64 {
            let v = (n as f64 + 0.5) * 1e-6 * 37.0;
            for d in [-2i64, -1, 0, 1, 2] {
                check(f64::from_bits((v.to_bits() as i64 + d) as u64));
            }
        }
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..1_000_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Exponents of 1e-12 .. 1e13, any mantissa and sign.
            let exp = 983 + (x >> 40) % 84;
            let v = f64::from_bits((x & 0x800f_ffff_ffff_ffff) | (exp << 52));
            check(v);
        }
    }

    use super::*;

    #[test]
    fn units_convert_to_engineering() {
        assert_eq!(engineering_unit("m"), (1e3, "mm"));
        assert_eq!(engineering_unit("N"), (1e-3, "kN"));
        assert_eq!(engineering_unit("rad"), (1e3, "mrad"));
    }
}
