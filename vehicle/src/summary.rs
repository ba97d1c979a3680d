//! The typed result of a run: per body, per wheel, counters. SI throughout;
//! the CLI writes it in mm, mrad and kN at the edge.

use engine::TimeSeries;
use wheel_rail::placement::Side;

use crate::model::{BodyInfo, RunFailure, WheelsetInfo};

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStats {
    /// Wall-clock time of the integration, s.
    pub wall_s: f64,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// RHS evaluations (including finite-difference Jacobian columns).
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// NDF order choices limited by absolute stability on the Jacobian's
    /// modes (`integrators::Stats::stability_limits`).
    pub stability_limits: u64,
    /// LU factorisations.
    pub lu_factorisations: u64,
    /// Constraint residual evaluations (engine).
    pub constraint_evals: u64,
    /// Contact constraint evaluations, the paper's Table 5 count: KEC = Eq. 9
    /// residual evaluations in the constraint Newton; elastic = Newton
    /// iterations on the contact conditions of every zone.
    pub contact_evals: u64,
}

impl RunStats {
    /// RHS evaluations per accepted step.
    pub fn rhs_per_step(&self) -> f64 {
        self.rhs_evals as f64 / self.steps.max(1) as f64
    }
    /// Contact evaluations per accepted step.
    pub fn contact_evals_per_step(&self) -> f64 {
        self.contact_evals as f64 / self.steps.max(1) as f64
    }
}

/// What the summary's per-body and per-wheel values are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FinalState {
    /// Means over the last `window` s of a completed run (its stationary state).
    StationaryMean {
        /// The averaging window, s.
        window: f64,
    },
    /// The state at the last recorded time of a run that stopped early.
    AtStop {
        /// Time of that state, s.
        time: f64,
    },
}

/// A body's final state, track frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySummary {
    /// Body name.
    pub name: String,
    /// Lateral displacement, m.
    pub y: f64,
    /// Vertical displacement from the nominal height, m.
    pub z: f64,
    /// Roll angle, rad.
    pub roll: f64,
    /// Yaw angle, rad.
    pub yaw: f64,
}

/// One wheel's forces and contact positions (from the contact element's
/// outputs), final state as [`RunSummary::final_state`] says.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelSummary {
    /// Wheelset name.
    pub wheelset: String,
    /// Which wheel.
    pub side: Side,
    /// Resultant normal force, N.
    pub normal: f64,
    /// Normal force on the tread (contact angle below 15 deg), N.
    pub tread_normal: f64,
    /// Normal force on the flange (root and flank, contact angle from
    /// 15 deg), N.
    pub flange_normal: f64,
    /// The paper's Eq. 12 tread force F^t, N: the KEC's force at the
    /// tread-side point of a two-point zone (F^n in single-point contact,
    /// wherever the point is); for elastic contact the same as
    /// `tread_normal`.
    pub eq12_tread_normal: f64,
    /// The paper's Eq. 12 flange force F^f, N (elastic: `flange_normal`).
    pub eq12_flange_normal: f64,
    /// Longitudinal creep force, track frame, N.
    pub fx: f64,
    /// Lateral creep force, track frame, N.
    pub fy: f64,
    /// Lateral position of the (tread) contact point on the wheel profile, m.
    pub wheel_y: f64,
    /// Lateral position of the flange contact point on the wheel profile, m
    /// (NaN without flange contact).
    pub flange_wheel_y: f64,
    /// Total lateral wheel-rail force on the wheel that the dynamics apply
    /// (normal reaction + creep), track frame, + left, N.
    pub lateral: f64,
    /// Total vertical wheel-rail force on the wheel, track frame, + up, N.
    pub vertical: f64,
    /// Derailment quotient Y/Q (from `lateral` toward the track centre and
    /// `vertical`).
    pub y_over_q: f64,
    /// Largest Y/Q over the whole run.
    pub y_over_q_max: f64,
    /// Wear number T-gamma, N.
    pub tgamma: f64,
}

/// Flights of one KEC wheel (lift-off to landing, issue 17), with the
/// near-zero ones (chatter at the release threshold, peak below
/// [`LIFT_HEIGHT_FLOOR`]) counted apart.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelLifts {
    /// Wheelset name.
    pub wheelset: String,
    /// Which wheel.
    pub side: Side,
    /// Every release of the wheel's constraint.
    pub releases: usize,
    /// The flights whose peak height reached [`LIFT_HEIGHT_FLOOR`] (or that
    /// had not landed when the run ended), in time order.
    pub flights: Vec<contact_kec::WheelLift>,
}

/// Peak height below which a release counts as chatter, not a flight, m
/// (1 um: a tenth of the wheel's Hertz deflection at its static load).
pub const LIFT_HEIGHT_FLOOR: f64 = 1e-6;

/// The typed summary of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Vehicle (scenario) name.
    pub vehicle: String,
    /// Contact model name (`kec`, `elastic-1`, ...).
    pub contact: String,
    /// Simulated time reached, s.
    pub simulated: f64,
    /// Whether the run reached its end time.
    pub completed: bool,
    /// Why it stopped early (the failure's message).
    pub failure: Option<String>,
    /// What the per-body and per-wheel values are.
    pub final_state: FinalState,
    /// Counters.
    pub stats: RunStats,
    /// Every body, in the order added.
    pub bodies: Vec<BodySummary>,
    /// Every wheel, wheelsets in the order added, left first.
    pub wheels: Vec<WheelSummary>,
    /// Per wheelset: the moment error of the Eq. 12 tread/flange split
    /// (fraction; NaN for elastic contact).
    pub moment_error: Vec<(String, f64)>,
    /// Per wheelset: the track-shifting force, the sum of both wheels'
    /// `lateral`, N.
    pub track_shifting: Vec<(String, f64)>,
    /// Nadal's limit of Y/Q.
    pub nadal_limit: f64,
    /// Per KEC wheel: its lifts and landings.
    pub lifts: Vec<WheelLifts>,
}

/// Mean of the finite values of `v` whose times lie in the last `window` s.
pub fn mean_last(t: &[f64], v: &[f64], window: f64) -> f64 {
    let Some(&t_end) = t.last() else {
        return f64::NAN;
    };
    let (sum, n) = t
        .iter()
        .zip(v)
        .filter(|(ti, x)| **ti >= t_end - window - 1e-12 && x.is_finite())
        .fold((0.0, 0usize), |(s, n), (_, x)| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

impl RunSummary {
    /// The summary of a run's series: means over the last `window` s if
    /// the run completed, the state at the last row otherwise.
    #[allow(clippy::too_many_arguments)]
    pub fn from_series(
        vehicle: &str,
        contact: &str,
        ts: &TimeSeries,
        simulated: f64,
        stats: RunStats,
        bodies: &[BodyInfo],
        wheelsets: &[WheelsetInfo],
        window: f64,
        failure: Option<&RunFailure>,
        nadal_limit: f64,
    ) -> Self {
        let final_state = match failure {
            None => FinalState::StationaryMean { window },
            Some(_) => FinalState::AtStop {
                time: ts.t.last().copied().unwrap_or(0.0),
            },
        };
        let reduce = |v: Option<Vec<f64>>| -> f64 {
            let Some(v) = v else { return f64::NAN };
            match final_state {
                FinalState::StationaryMean { window } => mean_last(&ts.t, &v, window),
                FinalState::AtStop { .. } => v.last().copied().unwrap_or(f64::NAN),
            }
        };
        let max_of = |v: Option<Vec<f64>>| {
            v.map_or(f64::NAN, |v| {
                v.into_iter()
                    .filter(|x| x.is_finite())
                    .fold(f64::NAN, f64::max)
            })
        };
        let bodies = bodies
            .iter()
            .map(|b| {
                let c = |q: &str| ts.coordinate(&format!("{}.{q}", b.name));
                BodySummary {
                    name: b.name.clone(),
                    y: reduce(c("y")),
                    z: reduce(c("z").map(|v| v.into_iter().map(|z| z - b.nominal_z).collect())),
                    roll: reduce(c("roll")),
                    yaw: reduce(c("yaw")),
                }
            })
            .collect();
        let mut wheels = Vec::new();
        let mut moment_error = Vec::new();
        let mut track_shifting = Vec::new();
        for w in wheelsets {
            for side in Side::BOTH {
                let o = |q: &str| ts.output(&format!("{}.{side}.{q}", w.contact_element));
                wheels.push(WheelSummary {
                    wheelset: w.name.clone(),
                    side,
                    normal: reduce(o("fn")),
                    tread_normal: reduce(o("tread_fn")),
                    flange_normal: reduce(o("flange_fn")),
                    eq12_tread_normal: reduce(o("eq12_tread_fn").or_else(|| o("tread_fn"))),
                    eq12_flange_normal: reduce(o("eq12_flange_fn").or_else(|| o("flange_fn"))),
                    fx: reduce(o("fx")),
                    fy: reduce(o("fy")),
                    wheel_y: reduce(o("wheel_y")),
                    flange_wheel_y: reduce(o("flange_wheel_y")),
                    lateral: reduce(o("y")),
                    vertical: reduce(o("q")),
                    y_over_q: reduce(o("y_over_q")),
                    y_over_q_max: max_of(o("y_over_q")),
                    tgamma: reduce(o("tgamma")),
                });
            }
            track_shifting.push((
                w.name.clone(),
                reduce(ts.output(&format!("{}.track_shifting", w.contact_element))),
            ));
            moment_error.push((
                w.name.clone(),
                reduce(ts.output(&format!("{}.moment_error", w.contact_element))),
            ));
        }
        Self {
            vehicle: vehicle.to_string(),
            contact: contact.to_string(),
            simulated,
            completed: failure.is_none(),
            failure: failure.map(|f| f.to_string()),
            final_state,
            stats,
            bodies,
            wheels,
            moment_error,
            track_shifting,
            nadal_limit,
            lifts: Vec::new(),
        }
    }

    /// Fills [`Self::lifts`] from the engine's unilateral events.
    pub fn with_lifts(
        mut self,
        events: &[engine::UnilateralEvent],
        wheelsets: &[WheelsetInfo],
    ) -> Self {
        for w in wheelsets {
            let Some(c) = w.kec_constraint else { continue };
            let all = contact_kec::wheel_lifts(events, c);
            for side in Side::BOTH {
                let of_side: Vec<_> = all.iter().filter(|l| l.side == side).collect();
                self.lifts.push(WheelLifts {
                    wheelset: w.name.clone(),
                    side,
                    releases: of_side.len(),
                    flights: of_side
                        .into_iter()
                        .filter(|l| l.land_time.is_none() || l.peak_height >= LIFT_HEIGHT_FLOOR)
                        .cloned()
                        .collect(),
                });
            }
        }
        self
    }

    /// The final state of the body named `name`.
    pub fn body(&self, name: &str) -> Option<&BodySummary> {
        self.bodies.iter().find(|b| b.name == name)
    }

    /// The `side` wheel of the wheelset named `wheelset`.
    pub fn wheel(&self, wheelset: &str, side: Side) -> Option<&WheelSummary> {
        self.wheels
            .iter()
            .find(|w| w.wheelset == wheelset && w.side == side)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_over_window() {
        let t = [0.0, 1.0, 2.0, 3.0];
        let v = [10.0, 20.0, 30.0, 40.0];
        assert_eq!(mean_last(&t, &v, 1.0), 35.0);
        assert_eq!(mean_last(&t, &v, 10.0), 25.0);
        assert!(mean_last(&[], &[], 1.0).is_nan());
        assert!(mean_last(&t, &[f64::NAN; 4], 1.0).is_nan());
    }
}
