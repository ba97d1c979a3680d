//! Rail irregularities: lateral and vertical deviation of each rail from its
//! nominal position, as functions of the track arc length.
//!
//! Each of the four channels (left/right rail, lateral/vertical) is a natural
//! cubic spline through tabulated values, so values, first and second
//! derivatives along `s` are continuous (the KEC constraint differentiates
//! them). Outside the tabulated range a channel holds its end value (zero
//! slope). With no data every channel is zero (the paper's ideal track).
//!
//! Frames and signs: lateral along the track-frame Y axis (positive to the
//! left), vertical along the track-frame Z axis (positive up), m.
//!
//! # CSV format
//!
//! A header line naming the columns, then one row per station, separated by
//! commas (blank lines and lines starting with `#` are skipped):
//!
//! ```text
//! s_m,left_lateral_mm,left_vertical_mm,right_lateral_mm,right_vertical_mm
//! 0.0,0.0,0.0,0.0,0.0
//! 1.0,0.3,-0.1,0.2,0.0
//! ```
//!
//! Column order is free. The arc-length column is `s_m`; each irregularity
//! column is `{left,right}_{lateral,vertical}_{mm,m}` (unit by suffix).
//! Missing irregularity columns are zero. `s` must increase strictly.

use std::path::Path;

use crate::WheelRailError;

/// A natural cubic spline through `(x_i, y_i)`.
#[derive(Debug, Clone, PartialEq)]
struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        let mut m = vec![0.0; n];
        if n >= 3 {
            // Thomas algorithm for the natural spline (m_0 = m_{n-1} = 0).
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = x[i] - x[i - 1];
                let h1 = x[i + 1] - x[i];
                let a = h0 / 6.0;
                let b = (h0 + h1) / 3.0;
                let cc = h1 / 6.0;
                let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
                let denom = b - a * c[i - 1];
                c[i] = cc / denom;
                d[i] = (r - a * d[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        Self { x, y, m }
    }

    /// Value, first and second derivative at `s`.
    fn eval(&self, s: f64) -> [f64; 3] {
        let n = self.x.len();
        if n == 1 {
            return [self.y[0], 0.0, 0.0];
        }
        if s <= self.x[0] {
            return [self.y[0], 0.0, 0.0];
        }
        if s >= self.x[n - 1] {
            return [self.y[n - 1], 0.0, 0.0];
        }
        let i = self.x.partition_point(|&v| v <= s).clamp(1, n - 1) - 1;
        let h = self.x[i + 1] - self.x[i];
        let a = (self.x[i + 1] - s) / h;
        let b = (s - self.x[i]) / h;
        let (m0, m1, y0, y1) = (self.m[i], self.m[i + 1], self.y[i], self.y[i + 1]);
        let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d =
            (y1 - y0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0 + (3.0 * b * b - 1.0) / 6.0 * h * m1;
        let dd = a * m0 + b * m1;
        [v, d, dd]
    }
}

/// Irregularities of both rails at one arc length (track frame, m), with
/// derivatives along `s`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailIrregularitySample {
    /// Left rail lateral deviation (track Y, positive left), m.
    pub left_lateral: f64,
    /// Left rail vertical deviation (track Z, positive up), m.
    pub left_vertical: f64,
    /// Right rail lateral deviation (track Y, positive left), m.
    pub right_lateral: f64,
    /// Right rail vertical deviation (track Z, positive up), m.
    pub right_vertical: f64,
    /// `d/ds` of `[left_lateral, left_vertical, right_lateral, right_vertical]`, m/m.
    pub d_ds: [f64; 4],
    /// `d^2/ds^2` of the same four channels, 1/m.
    pub d2_ds2: [f64; 4],
}

impl RailIrregularitySample {
    /// Gauge variation: increase of the distance between the rails, m
    /// (left lateral minus right lateral).
    pub fn gauge_variation(&self) -> f64 {
        self.left_lateral - self.right_lateral
    }

    /// Cross-level: left rail height minus right rail height, m.
    pub fn cross_level(&self) -> f64 {
        self.left_vertical - self.right_vertical
    }

    /// Alignment: mean lateral deviation of the two rails, m.
    pub fn alignment(&self) -> f64 {
        0.5 * (self.left_lateral + self.right_lateral)
    }

    /// Vertical profile: mean vertical deviation of the two rails, m.
    pub fn vertical_profile(&self) -> f64 {
        0.5 * (self.left_vertical + self.right_vertical)
    }
}

/// Lateral and vertical irregularities of both rails (zero by default).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RailIrregularities {
    /// Channels in the order left lateral, left vertical, right lateral, right vertical;
    /// `None` is identically zero.
    channels: [Option<CubicSpline>; 4],
}

/// Names of the four channels (without unit suffix), in storage order.
const CHANNELS: [&str; 4] = [
    "left_lateral",
    "left_vertical",
    "right_lateral",
    "right_vertical",
];

impl RailIrregularities {
    /// Ideal track: every irregularity zero.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Whether every channel is identically zero.
    pub fn is_zero(&self) -> bool {
        self.channels.iter().all(Option::is_none)
    }

    /// From tabulated values (SI): stations `s` (m, strictly increasing) and
    /// up to four channels `[left_lateral, left_vertical, right_lateral,
    /// right_vertical]` (m), `None` for a zero channel.
    pub fn from_table(s: &[f64], channels: [Option<&[f64]>; 4]) -> Result<Self, WheelRailError> {
        if s.is_empty() {
            return Err(WheelRailError::InvalidInput {
                field: "irregularity stations".into(),
                message: "need at least one station".into(),
            });
        }
        for (i, w) in s.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(WheelRailError::InvalidInput {
                    field: "irregularity stations".into(),
                    message: format!(
                        "s must increase strictly: s[{i}] = {} m, s[{}] = {} m",
                        w[0],
                        i + 1,
                        w[1]
                    ),
                });
            }
        }
        let mut out = Self::default();
        for (k, ch) in channels.iter().enumerate() {
            if let Some(v) = ch {
                if v.len() != s.len() {
                    return Err(WheelRailError::InvalidInput {
                        field: CHANNELS[k].into(),
                        message: format!("{} values for {} stations", v.len(), s.len()),
                    });
                }
                if let Some(bad) = v.iter().position(|x| !x.is_finite()) {
                    return Err(WheelRailError::InvalidInput {
                        field: CHANNELS[k].into(),
                        message: format!("value {bad} is not finite"),
                    });
                }
                out.channels[k] = Some(CubicSpline::new(s.to_vec(), v.to_vec()));
            }
        }
        Ok(out)
    }

    /// Reads the CSV format of the module docs.
    pub fn from_csv_file(path: impl AsRef<Path>) -> Result<Self, WheelRailError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| WheelRailError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_csv_str(&text, path)
    }

    /// Parses CSV text; `source` names it in errors (file path or description).
    pub fn from_csv_str(text: &str, source: impl AsRef<Path>) -> Result<Self, WheelRailError> {
        let source = source.as_ref();
        let err = |line: usize, message: String| WheelRailError::Parse {
            path: source.to_path_buf(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hline, header) = lines
            .next()
            .ok_or_else(|| err(1, "empty file: expected a header line".into()))?;
        // Column map: index in row -> (channel or s, scale to m).
        let mut s_col = None;
        let mut cols: Vec<Option<(usize, f64)>> = Vec::new();
        for (ci, name) in header.split(',').map(str::trim).enumerate() {
            if name == "s_m" {
                s_col = Some(ci);
                cols.push(None);
                continue;
            }
            let found = CHANNELS.iter().enumerate().find_map(|(k, ch)| {
                name.strip_prefix(ch).and_then(|u| match u {
                    "_mm" => Some((k, 1e-3)),
                    "_m" => Some((k, 1.0)),
                    _ => None,
                })
            });
            match found {
                Some(f) => {
                    if cols.iter().flatten().any(|&(k, _)| k == f.0) {
                        return Err(err(
                            hline,
                            format!("column for {} given twice", CHANNELS[f.0]),
                        ));
                    }
                    cols.push(Some(f));
                }
                None => {
                    return Err(err(
                        hline,
                        format!(
                            "unknown column '{name}': expected s_m or {{left,right}}_{{lateral,vertical}}_{{mm,m}}"
                        ),
                    ));
                }
            }
        }
        let s_col = s_col.ok_or_else(|| err(hline, "no 's_m' column in the header".into()))?;
        let mut s = Vec::new();
        let mut data: [Vec<f64>; 4] = Default::default();
        let mut last_line = hline;
        for (ln, line) in lines {
            last_line = ln;
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != cols.len() {
                return Err(err(
                    ln,
                    format!("{} fields, expected {}", fields.len(), cols.len()),
                ));
            }
            for (ci, f) in fields.iter().enumerate() {
                let v: f64 = f
                    .parse()
                    .map_err(|_| err(ln, format!("field {} '{f}' is not a number", ci + 1)))?;
                if !v.is_finite() {
                    return Err(err(ln, format!("field {} '{f}' is not finite", ci + 1)));
                }
                if ci == s_col {
                    if let Some(&prev) = s.last()
                        && v <= prev
                    {
                        return Err(err(
                            ln,
                            format!("s_m = {v} does not increase (previous {prev})"),
                        ));
                    }
                    s.push(v);
                } else if let Some((k, scale)) = cols[ci] {
                    data[k].push(v * scale);
                }
            }
        }
        if s.is_empty() {
            return Err(err(last_line, "no data rows after the header".into()));
        }
        let present: [bool; 4] = std::array::from_fn(|k| !data[k].is_empty());
        let ch: [Option<&[f64]>; 4] =
            std::array::from_fn(|k| present[k].then(|| data[k].as_slice()));
        Self::from_table(&s, ch)
    }

    /// Irregularities and their `s`-derivatives at arc length `s` (m).
    #[inline]
    pub fn at(&self, s: f64) -> RailIrregularitySample {
        if self.is_zero() {
            // The ideal track (the common case, once per constraint
            // evaluation): what the loop below gives without channels.
            return RailIrregularitySample::default();
        }
        let mut v = [0.0; 4];
        let mut d = [0.0; 4];
        let mut dd = [0.0; 4];
        for (k, ch) in self.channels.iter().enumerate() {
            if let Some(sp) = ch {
                let [a, b, c] = sp.eval(s);
                v[k] = a;
                d[k] = b;
                dd[k] = c;
            }
        }
        RailIrregularitySample {
            left_lateral: v[0],
            left_vertical: v[1],
            right_lateral: v[2],
            right_vertical: v[3],
            d_ds: d,
            d2_ds2: dd,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn zero_by_default() {
        let r = RailIrregularities::default();
        assert!(r.is_zero());
        assert_eq!(r.at(12.0), RailIrregularitySample::default());
    }

    #[test]
    fn spline_reproduces_a_cubic_interior_and_derivatives() {
        // A natural spline through samples of a smooth function: converges
        // O(h^4) away from the ends; check values and derivatives of sin.
        let s: Vec<f64> = (0..=400).map(|i| i as f64 * 0.25).collect();
        let v: Vec<f64> = s.iter().map(|x| 1e-3 * (0.3 * x).sin()).collect();
        let r = RailIrregularities::from_table(&s, [Some(&v), None, None, None]).unwrap();
        for &x in &[20.1, 50.0, 77.77] {
            let a = r.at(x);
            assert!((a.left_lateral - 1e-3 * (0.3 * x).sin()).abs() < 1e-9);
            assert!((a.d_ds[0] - 0.3e-3 * (0.3 * x).cos()).abs() < 1e-8);
            assert!((a.d2_ds2[0] + 0.09e-3 * (0.3 * x).sin()).abs() < 1e-7);
        }
        // Interpolates the knots exactly.
        assert_relative_eq!(r.at(s[17]).left_lateral, v[17], epsilon = 1e-18);
        // Held outside the range.
        assert_relative_eq!(r.at(-5.0).left_lateral, v[0], epsilon = 1e-18);
        assert_relative_eq!(r.at(500.0).left_lateral, v[400], epsilon = 1e-18);
    }

    #[test]
    fn csv_round_trip_gauge_and_cross_level() {
        let text = "# test\ns_m,right_vertical_mm,left_lateral_mm,left_vertical_m\n0,1,2,0.003\n1,1,2,0.003\n2,1,2,0.003\n";
        let r = RailIrregularities::from_csv_str(text, "mem.csv").unwrap();
        let a = r.at(1.3);
        assert_relative_eq!(a.left_lateral, 2e-3, epsilon = 1e-15);
        assert_relative_eq!(a.right_lateral, 0.0);
        assert_relative_eq!(a.cross_level(), 3e-3 - 1e-3, epsilon = 1e-15);
        assert_relative_eq!(a.gauge_variation(), 2e-3, epsilon = 1e-15);
    }

    #[test]
    fn csv_errors_name_file_and_line() {
        let bad = "s_m,left_lateral_mm\n0,1\n1,x\n";
        match RailIrregularities::from_csv_str(bad, "irr.csv") {
            Err(WheelRailError::Parse { path, line, .. }) => {
                assert_eq!(path.to_str(), Some("irr.csv"));
                assert_eq!(line, 3);
            }
            other => panic!("expected parse error, got {other:?}"),
        }
        let dec = "s_m,left_lateral_mm\n0,1\n0,1\n";
        assert!(matches!(
            RailIrregularities::from_csv_str(dec, "a"),
            Err(WheelRailError::Parse { line: 3, .. })
        ));
        let unk = "s_m,foo\n0,1\n";
        assert!(matches!(
            RailIrregularities::from_csv_str(unk, "a"),
            Err(WheelRailError::Parse { line: 1, .. })
        ));
        assert!(matches!(
            RailIrregularities::from_csv_file("/nonexistent/irr.csv"),
            Err(WheelRailError::Io { .. })
        ));
    }
}
