//! Wheel lift-off and landing of a KEC wheelset, read from the engine's
//! unilateral events (issue 17 part 2; the rows are [`crate::LIFT_ROWS`],
//! the settings [`crate::LiftSettings`]).

use engine::{ConstraintHandle, UnilateralEvent, UnilateralEventKind};

use crate::Side;

/// One flight of a KEC wheel: from its release (the vertical reaction of its
/// constraint rows pulled) to its landing (the gap closed), SI.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelLift {
    /// Which wheel.
    pub side: Side,
    /// Release time, s.
    pub lift_time: f64,
    /// Arc length of the wheelset at release, m.
    pub lift_s: f64,
    /// Lateral displacement of the wheelset at release, m.
    pub lift_y: f64,
    /// Tension of the wheel's vertical reaction at release, N.
    pub lift_tension: f64,
    /// Landing time, s (`None`: still in the air when the run ended).
    pub land_time: Option<f64>,
    /// Arc length at landing, m (NaN while in the air).
    pub land_s: f64,
    /// Lateral displacement at landing, m (NaN while in the air).
    pub land_y: f64,
    /// Largest height of the wheel above its knife edge during the flight
    /// (sampled at accepted steps), m (NaN while in the air: see the
    /// `lift` output).
    pub peak_height: f64,
    /// Vertical approach speed of the wheel at landing (negative), m/s.
    pub landing_speed: f64,
    /// Its rebound speed after the landing impulse (0: plastic), m/s.
    pub rebound_speed: f64,
}

/// The flights of the wheels of the KEC `constraint` in `events` (the
/// engine's [`engine::System::unilateral_events`]), in time order. A
/// rebounding landing ends one flight and starts the next.
pub fn wheel_lifts(events: &[UnilateralEvent], constraint: ConstraintHandle) -> Vec<WheelLift> {
    let mut out: Vec<WheelLift> = Vec::new();
    let mut open: [Option<usize>; 2] = [None, None];
    for e in events.iter().filter(|e| e.constraint == constraint) {
        let (k, side) = match e.row {
            r if r == crate::LIFT_ROWS[0] => (0, Side::Left),
            r if r == crate::LIFT_ROWS[1] => (1, Side::Right),
            _ => continue,
        };
        let start = |out: &mut Vec<WheelLift>, tension: f64| {
            out.push(WheelLift {
                side,
                lift_time: e.time,
                lift_s: e.body_q[0],
                lift_y: e.body_q[1],
                lift_tension: tension,
                land_time: None,
                land_s: f64::NAN,
                land_y: f64::NAN,
                peak_height: f64::NAN,
                landing_speed: f64::NAN,
                rebound_speed: f64::NAN,
            });
            out.len() - 1
        };
        match e.kind {
            UnilateralEventKind::Release => open[k] = Some(start(&mut out, e.tension)),
            UnilateralEventKind::Landing => {
                if let Some(i) = open[k].take() {
                    let l = &mut out[i];
                    l.land_time = Some(e.time);
                    l.land_s = e.body_q[0];
                    l.land_y = e.body_q[1];
                    l.peak_height = e.peak_gap;
                    l.landing_speed = e.approach_speed;
                    l.rebound_speed = e.rebound_speed;
                }
                if !e.attached {
                    open[k] = Some(start(&mut out, 0.0));
                }
            }
        }
    }
    out
}
