//! The bump stop: a clearance followed by a nonlinear force-deflection table.

use nalgebra::Vector3;

use super::{Anchor, Attachment, apply_force, apply_torque, coupled_bodies, end1_on_body};
use crate::body::BodyHandle;
use crate::error::EngineError;
use crate::force::{
    BodyWrenches, ElementFrame, ForceContext, ForceElement, ForceResult, OutputName,
};

/// A monotone piecewise-linear force-deflection curve for deflections `u >=
/// 0`: zero up to the first point (the clearance), linear between points,
/// and continued with the last segment's slope beyond the last point.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceTable {
    /// Deflections, m (>= 0, strictly increasing).
    x: Vec<f64>,
    /// Forces, N (first 0, non-decreasing).
    f: Vec<f64>,
    /// Energy stored at each point, J (`integral of F` from 0).
    e: Vec<f64>,
}

impl ForceTable {
    /// A table from `(deflection m, force N)` points: at least two, finite,
    /// deflections `>= 0` and strictly increasing, the first force zero (the
    /// stop is free up to the first deflection, so the force is continuous)
    /// and forces non-decreasing (the stop never softens into a negative
    /// stiffness).
    pub fn new(points: &[(f64, f64)]) -> Result<Self, String> {
        if points.len() < 2 {
            return Err(format!(
                "needs at least 2 (deflection, force) points, got {}",
                points.len()
            ));
        }
        for (i, (x, f)) in points.iter().enumerate() {
            if !(x.is_finite() && f.is_finite()) {
                return Err(format!("point {}: ({x}, {f}) is not finite", i + 1));
            }
        }
        if points[0].0 < 0.0 {
            return Err(format!(
                "the first deflection (the clearance) must be >= 0, got {}",
                points[0].0
            ));
        }
        if points[0].1 != 0.0 {
            return Err(format!(
                "the first force must be 0 (the stop is free up to the first deflection), got {}",
                points[0].1
            ));
        }
        for (i, w) in points.windows(2).enumerate() {
            if w[1].0 <= w[0].0 {
                return Err(format!(
                    "deflections must increase strictly: point {} ({}) follows {}",
                    i + 2,
                    w[1].0,
                    w[0].0
                ));
            }
            if w[1].1 < w[0].1 {
                return Err(format!(
                    "forces must not decrease (monotone stop): point {} ({}) follows {}",
                    i + 2,
                    w[1].1,
                    w[0].1
                ));
            }
        }
        let x: Vec<f64> = points.iter().map(|p| p.0).collect();
        let f: Vec<f64> = points.iter().map(|p| p.1).collect();
        let mut e = vec![0.0; x.len()];
        for i in 1..x.len() {
            e[i] = e[i - 1] + 0.5 * (f[i] + f[i - 1]) * (x[i] - x[i - 1]);
        }
        Ok(Self { x, f, e })
    }

    /// The segment holding `u` (index of its left point), for `u > x[0]`.
    fn segment(&self, u: f64) -> usize {
        let n = self.x.len();
        // Few points: a linear scan is as fast as a bisection.
        let mut i = 0;
        while i + 2 < n && u > self.x[i + 1] {
            i += 1;
        }
        i
    }

    /// Force at deflection `u >= 0`, N.
    pub fn force(&self, u: f64) -> f64 {
        if u <= self.x[0] {
            return 0.0;
        }
        let i = self.segment(u);
        let slope = (self.f[i + 1] - self.f[i]) / (self.x[i + 1] - self.x[i]);
        self.f[i] + slope * (u - self.x[i])
    }

    /// Stored energy at deflection `u >= 0` (integral of the force from 0), J.
    pub fn energy(&self, u: f64) -> f64 {
        if u <= self.x[0] {
            return 0.0;
        }
        let i = self.segment(u);
        let du = u - self.x[i];
        self.e[i] + 0.5 * (self.f[i] + self.force(u)) * du
    }

    /// The clearance (first deflection), m.
    pub fn clearance(&self) -> f64 {
        self.x[0]
    }
}

/// Which deflections a [`BumpStop`] resists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BumpStopSides {
    /// Both signs, symmetric (a lateral stop on either side).
    #[default]
    Both,
    /// Only positive deflections.
    Positive,
    /// Only negative deflections.
    Negative,
}

/// A bump stop (clearance and nonlinear stop) along one axis between two
/// points. With the unit `axis` in `frame` (`a = R_frame axis`), the
/// deflection is `u = a . (p2 - p1)`; body 1 receives `F(u) a` at its point
/// with `F(u) = sign(u) table(|u|)` on the active sides, body 2 the
/// opposite, and the frame's body carries the couple `(p2 - p1) x F a`, so
/// the stop is exactly conservative with stored energy `table.energy(|u|)`.
#[derive(Debug, Clone)]
pub struct BumpStop {
    name: String,
    bodies: Vec<BodyHandle>,
    /// First end (on a body).
    pub end1: Attachment,
    /// Second end.
    pub end2: Attachment,
    /// Frame of the axis.
    pub frame: ElementFrame,
    /// Unit direction in `frame`.
    pub axis: Vector3<f64>,
    /// The force-deflection curve.
    pub table: ForceTable,
    /// The active sides.
    pub sides: BumpStopSides,
}

impl BumpStop {
    /// A bump stop; `axis` must be a unit vector (within 1e-6).
    pub fn new(
        name: impl Into<String>,
        end1: Attachment,
        end2: Attachment,
        frame: ElementFrame,
        axis: Vector3<f64>,
        table: ForceTable,
        sides: BumpStopSides,
    ) -> Result<Self, EngineError> {
        let name = name.into();
        let n = axis.norm();
        if n.is_nan() || (n - 1.0).abs() >= 1e-6 {
            return Err(EngineError::InvalidModel {
                field: format!("suspension element '{name}' axis"),
                message: format!(
                    "must be a unit direction, got {:?} (norm {n})",
                    axis.as_slice()
                ),
            });
        }
        end1_on_body(&name, &end1.anchor)?;
        Ok(Self {
            bodies: coupled_bodies(&[end1.anchor, end2.anchor], Some(&frame)),
            name,
            end1,
            end2,
            frame,
            axis,
            table,
            sides,
        })
    }

    /// `(u, F, a, delta, arms)`.
    fn evaluate(
        &self,
        ctx: &ForceContext,
    ) -> (f64, f64, Vector3<f64>, Vector3<f64>, [Vector3<f64>; 2]) {
        let s1 = self.end1.state(ctx);
        let s2 = self.end2.state(ctx);
        let a = self.frame.rotation(ctx) * self.axis;
        let delta = s2.position - s1.position;
        let u = a.dot(&delta);
        let active = match self.sides {
            BumpStopSides::Both => true,
            BumpStopSides::Positive => u > 0.0,
            BumpStopSides::Negative => u < 0.0,
        };
        let f = if active {
            u.signum() * self.table.force(u.abs())
        } else {
            0.0
        };
        (u, f, a, delta, [s1.arm, s2.arm])
    }
}

impl ForceElement for BumpStop {
    crate::element_identity!();
    fn add_forces_in_place(&mut self, ctx: &ForceContext, out: &mut BodyWrenches) -> ForceResult {
        let (_, f, a, delta, arms) = self.evaluate(ctx);
        if f == 0.0 {
            return Ok(());
        }
        let fv = a * f;
        apply_force(out, ctx, &self.end1.anchor, &arms[0], &fv);
        apply_force(out, ctx, &self.end2.anchor, &arms[1], &(-fv));
        let couple = delta.cross(&fv);
        match self.frame {
            ElementFrame::Body(b) => apply_torque(out, ctx, &Anchor::Body(b), &couple),
            ElementFrame::AxleBox(b) => apply_torque(out, ctx, &Anchor::AxleBox(b), &couple),
            ElementFrame::Global | ElementFrame::TrackAt(_) => {}
        }
        Ok(())
    }
    fn output_names(&self) -> Vec<OutputName> {
        vec![
            OutputName::new("deflection", "m"),
            OutputName::new("force", "N"),
        ]
    }
    /// Deflection `u` (m) and force on body 1 along the axis (N).
    fn outputs_in_place(&self, ctx: &ForceContext, out: &mut [f64]) {
        let (u, f, ..) = self.evaluate(ctx);
        out[0] = u;
        out[1] = f;
    }
    fn potential_energy(&self, ctx: &ForceContext) -> f64 {
        let (u, f, ..) = self.evaluate(ctx);
        if f == 0.0 {
            0.0
        } else {
            self.table.energy(u.abs())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;

    /// The Manchester Vehicle 1 lateral stop (docs/assumptions.md): free to
    /// 25 mm, then 0.6 ... 230 kN at 30 ... 65 mm.
    fn manchester() -> ForceTable {
        let mm = [25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 65.0];
        let kn = [0.0, 0.6, 1.76, 3.73, 6.87, 11.58, 17.17, 29.2, 230.0];
        let p: Vec<(f64, f64)> = mm
            .iter()
            .zip(kn)
            .map(|(x, f)| (x * 1e-3, f * 1e3))
            .collect();
        ForceTable::new(&p).unwrap()
    }

    /// Hand values: 0 inside the clearance, 0.6 kN at 30 mm, the midpoint of
    /// 35-40 mm is (1.76 + 3.73) / 2 = 2.745 kN, beyond 65 mm the last slope
    /// (200.8 kN / 5 mm) continues: 230 + 40.16 = 270.16 kN at 66 mm.
    #[test]
    fn table_matches_hand_values_and_energy_is_its_integral() {
        let t = manchester();
        assert_eq!(t.force(0.010), 0.0);
        assert_eq!(t.force(0.025), 0.0);
        assert!((t.force(0.030) - 600.0).abs() < 1e-9);
        assert!((t.force(0.0375) - 2745.0).abs() < 1e-9);
        assert!((t.force(0.066) - 270_160.0).abs() < 1e-6);
        // Energy by the trapezoid rule on a fine grid.
        let n = 200_000;
        let (a, b) = (0.0, 0.0655);
        let h = (b - a) / n as f64;
        let mut e = 0.0;
        for i in 0..n {
            let x0 = a + i as f64 * h;
            e += 0.5 * (t.force(x0) + t.force(x0 + h)) * h;
        }
        assert!((t.energy(b) - e).abs() < 1e-6 * e, "{} vs {e}", t.energy(b));
        // F = dV/du by finite differences at a few points.
        for u in [0.027, 0.0431, 0.0599, 0.07] {
            let d = (t.energy(u + 1e-7) - t.energy(u - 1e-7)) / 2e-7;
            assert!((d - t.force(u)).abs() < 1e-5 * t.force(u), "{u}");
        }
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert!(
            ForceTable::new(&[(0.0, 0.0)])
                .unwrap_err()
                .contains("at least 2")
        );
        assert!(
            ForceTable::new(&[(0.0, 0.0), (0.01, 5.0), (0.02, 4.0)])
                .unwrap_err()
                .contains("must not decrease")
        );
        assert!(
            ForceTable::new(&[(0.0, 0.0), (0.02, 5.0), (0.01, 6.0)])
                .unwrap_err()
                .contains("increase strictly")
        );
        assert!(
            ForceTable::new(&[(0.0, 1.0), (0.02, 5.0)])
                .unwrap_err()
                .contains("first force")
        );
        assert!(
            ForceTable::new(&[(-0.01, 0.0), (0.02, 5.0)])
                .unwrap_err()
                .contains("clearance")
        );
        assert!(
            ForceTable::new(&[(0.0, 0.0), (f64::NAN, 5.0)])
                .unwrap_err()
                .contains("finite")
        );
    }

    fn q() -> [f64; 12] {
        // Bodies 41 mm apart laterally (beyond the clearance).
        [
            40.0, 0.03, 1.2, 0.01, -0.02, 0.015, 40.02, -0.011, 0.55, -0.02, 0.7, -0.01,
        ]
    }

    #[test]
    fn stop_is_conservative_and_acts_only_beyond_the_clearance() {
        let make = |sides| {
            move |a, b| -> Box<dyn ForceElement> {
                Box::new(
                    BumpStop::new(
                        "stop",
                        Attachment::body(a, Vector3::new(0.0, 0.0, -0.6)),
                        Attachment::body(b, Vector3::new(0.0, 0.0, 0.05)),
                        ElementFrame::Body(a),
                        Vector3::y(),
                        manchester(),
                        sides,
                    )
                    .unwrap(),
                )
            }
        };
        let mut s = two_bodies(&q(), &[0.0; 12], make(BumpStopSides::Both));
        let (_, out) = generalized_forces(&mut s, &q(), &[0.0; 12], &[]);
        assert!(out[0] < -0.035 && out[1] < -1000.0, "{out:?}");
        check_conservative(&mut s, &q(), &[], 1e-6);
        let mut s = two_bodies(&q(), &[0.0; 12], make(BumpStopSides::Positive));
        let (qf, out) = generalized_forces(&mut s, &q(), &[0.0; 12], &[]);
        assert!(out[1] == 0.0 && qf.iter().all(|v| *v == 0.0));
        // Inside the clearance: nothing.
        let mut qc = q();
        qc[7] = 0.02;
        let mut s = two_bodies(&qc, &[0.0; 12], make(BumpStopSides::Both));
        let (qf, _) = generalized_forces(&mut s, &qc, &[0.0; 12], &[]);
        assert!(qf.iter().all(|v| *v == 0.0));
    }
}
