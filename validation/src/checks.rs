//! The checks of `railkec validate`: each compares a typed run summary with
//! the paper's published behaviour or with a second method in this engine,
//! states its criterion and whether it holds. They take typed results (no
//! file parsing), so a test can feed them a case that must be missed.

use contact_kec::KecWheelset;
use vehicle::RunSummary;
use wheel_rail::placement::Side;

use crate::paper;

/// One comparison line of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What is compared.
    pub what: String,
    /// Ours.
    pub ours: String,
    /// The paper's (or the reference's).
    pub reference: String,
    /// Tolerance or criterion.
    pub criterion: String,
    /// `Some(true)` holds, `Some(false)` missed, `None` not evaluated.
    pub holds: Option<bool>,
}

/// The report's word for a verdict.
pub fn verdict(h: Option<bool>) -> &'static str {
    match h {
        Some(true) => "holds",
        Some(false) => "**MISSED**",
        None => "not evaluated",
    }
}

/// One run of a case with one contact model: its summary if it ran (also
/// when it stopped early), or why it could not run.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// Contact model preset (`kec`, `elastic-1`, `elastic-2`).
    pub contact: String,
    /// The run's summary.
    pub summary: Option<RunSummary>,
    /// Why the run failed or stopped early.
    pub error: Option<String>,
}

impl CaseResult {
    /// Whether the run reached its end time.
    pub fn completed(&self) -> bool {
        self.summary.as_ref().is_some_and(|s| s.completed)
    }

    /// `pick` of the summary, NaN without one.
    pub fn value(&self, pick: impl Fn(&RunSummary) -> Option<f64>) -> f64 {
        self.summary.as_ref().and_then(pick).unwrap_or(f64::NAN)
    }

    /// A body's lateral displacement, mm.
    pub fn y_mm(&self, body: &str) -> f64 {
        self.value(|s| s.body(body).map(|b| b.y * 1e3))
    }

    /// A body's yaw angle, mrad.
    pub fn yaw_mrad(&self, body: &str) -> f64 {
        self.value(|s| s.body(body).map(|b| b.yaw * 1e3))
    }

    /// The paper's tread and flange normal forces F^t, F^f of a wheel (Eq.
    /// 12 for the KEC, the patches by contact angle for elastic contact), kN.
    pub fn tread_flange_kn(&self, wheelset: &str, side: Side) -> (f64, f64) {
        (
            self.value(|s| s.wheel(wheelset, side).map(|w| w.eq12_tread_normal * 1e-3)),
            self.value(|s| s.wheel(wheelset, side).map(|w| w.eq12_flange_normal * 1e-3)),
        )
    }

    /// Simulated time reached, s.
    pub fn simulated(&self) -> f64 {
        self.value(|s| Some(s.simulated))
    }
}

/// A number with `d` decimals, `n/a` if not finite.
pub fn f(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        "n/a".into()
    }
}

/// The y extent (m) of each of a wheel's regularised two-point zones
/// (approach + forbidden, paper Sect. 5.1) from the kinematic table:
/// `(y of the jump, y at one end, y at the other end)` sorted.
pub fn zone_extents_y(kec: &KecWheelset, side: Side) -> Vec<(f64, f64, f64)> {
    let p = kec.profile(side);
    p.zones()
        .iter()
        .map(|z| {
            let a = p.lateral_displacement(z.s_jump);
            let b = p.lateral_displacement(
                z.s_jump + z.toward_tread * (z.forbidden_length + z.approach_length),
            );
            (a, a.min(b), a.max(b))
        })
        .collect()
}

/// Checks of the single wheelset on the R = 100 m curve (paper Sect. 7.2):
/// two-point contact on the outer wheel, the stationary y inside a
/// regularised zone (`zones`: the outer wheel's zone extents in y, m, from
/// [`zone_extents_y`]), the Eq. 12 moment error, and the elastic models
/// against the KEC.
pub fn wheelset_checks(runs: &[CaseResult], zones: &[(f64, f64, f64)]) -> Vec<Check> {
    let mut checks = Vec::new();
    let kec = runs.iter().find(|r| r.contact == "kec");
    if let Some(k) = kec {
        let y = k.y_mm("wheelset");
        let (ft, ff) = k.tread_flange_kn("wheelset", Side::Right);
        let (_, lf) = k.tread_flange_kn("wheelset", Side::Left);
        checks.push(Check {
            what: "wheelset settles in two-point contact on the outer (right) wheel".into(),
            ours: format!(
                "right F^t = {} kN, F^f = {} kN; left flange {} kN",
                f(ft, 2),
                f(ff, 2),
                f(lf, 2)
            ),
            reference: format!(
                "paper: two-point contact on the right wheel (F^t {}, F^f {} kN)",
                paper::wheelset::TREAD_FN_KN,
                paper::wheelset::FLANGE_FN_KN
            ),
            criterion:
                "completes; F^f > 0 and F^t > 0 on the right wheel, no flange force on the left"
                    .into(),
            holds: Some(k.completed() && ff > 0.0 && ft > 0.0 && lf.abs() < 1e-9),
        });
        let inside = zones
            .iter()
            .find(|(_, lo, hi)| y * 1e-3 >= *lo && y * 1e-3 <= *hi);
        let nearest = inside.or_else(|| {
            zones
                .iter()
                .min_by(|a, b| (a.0 - y * 1e-3).abs().total_cmp(&(b.0 - y * 1e-3).abs()))
        });
        checks.push(Check {
            what: "stationary y lies in a regularised zone next to a jump".into(),
            ours: match nearest {
                Some((j, lo, hi)) => format!(
                    "y = {} mm; {} right-wheel zone {}..{} mm (jump at {} mm)",
                    f(y, 2),
                    if inside.is_some() { "in the" } else { "nearest" },
                    f(lo * 1e3, 2),
                    f(hi * 1e3, 2),
                    f(j * 1e3, 2)
                ),
                None => format!("y = {} mm; no zone", f(y, 2)),
            },
            reference: format!(
                "paper: y = {} mm against a jump at -{} mm",
                paper::wheelset::Y_MM,
                paper::table2::JUMP_Y_MM
            ),
            criterion: "completes; y within the y extent of a zone (approach + forbidden length mapped through the kinematic table)".into(),
            holds: Some(k.completed() && inside.is_some()),
        });
        let me = k.value(|s| s.moment_error.first().map(|m| m.1 * 100.0));
        checks.push(Check {
            what: "moment error of the Eq. 12 split is small".into(),
            ours: format!("{} %", f(me, 2)),
            reference: format!(
                "paper: {} % (Fig. 19, 'quite low')",
                paper::wheelset::MOMENT_ERROR_PCT
            ),
            criterion: format!("<= the paper's {} %", paper::wheelset::MOMENT_ERROR_PCT),
            holds: me
                .is_finite()
                .then_some(me.abs() <= paper::wheelset::MOMENT_ERROR_PCT),
        });
    }
    for r in runs.iter().filter(|r| r.contact != "kec") {
        let y = r.y_mm("wheelset");
        let yk = kec.map_or(f64::NAN, |k| k.y_mm("wheelset"));
        checks.push(Check {
            what: format!("wheelset with {} reaches the KEC stationary state", r.contact),
            ours: if r.completed() {
                format!("y = {} mm (KEC {} mm)", f(y, 2), f(yk, 2))
            } else {
                r.error
                    .clone()
                    .unwrap_or_default()
                    .chars()
                    .take(200)
                    .collect::<String>()
                    + " ..."
            },
            reference: "paper: compares elastic and KEC on the bogie only. Expected miss: the elastic model has \
                no steady curving state on R = 100 m with S1002/UIC60 (the yaw moment at lateral balance stays \
                negative, so the wheelset yaws outward and climbs: contact-elastic/tests/steady_curving.rs, \
                docs/assumptions.md elastic item 2b)"
                .into(),
            criterion: "completes; |y - y_KEC| <= 1.5 mm".into(),
            holds: Some(r.completed() && (y - yk).abs() <= 1.5),
        });
    }
    checks
}

/// Checks of the bogie on the R = 1000 m curve (paper Sect. 7.4, Table 4):
/// the ordering of the lateral positions, two-point contact at the front
/// wheelset only (every contact model), KEC against each elastic model.
pub fn bogie_checks(runs: &[CaseResult]) -> Vec<Check> {
    let mut checks = Vec::new();
    let get = |c: &str| runs.iter().find(|r| r.contact == c);
    let Some(k) = get("kec") else {
        return checks;
    };
    let (yf, yr, yb) = (
        k.y_mm("front_wheelset"),
        k.y_mm("rear_wheelset"),
        k.y_mm("bogie_frame"),
    );
    let [pf, pr, pb] = [0, 1, 2].map(|i| paper::TABLE4[i].1[0]);
    checks.push(Check {
        what: "ordering of lateral positions (KEC)".into(),
        ours: format!(
            "front {} < frame {} < rear {} mm",
            f(yf, 2),
            f(yb, 2),
            f(yr, 2)
        ),
        reference: format!("paper: front {pf} < frame {pb} < rear {pr} mm"),
        criterion: "completes; front < frame < rear (front wheelset furthest out)".into(),
        holds: Some(k.completed() && yf < yb && yb < yr),
    });
    // Every contact model: the paper states it for all three (Sect. 7.4).
    for r in runs.iter().filter(|r| r.completed()) {
        let (tf, ff) = r.tread_flange_kn("front_wheelset", Side::Right);
        let (tr, fr) = r.tread_flange_kn("rear_wheelset", Side::Right);
        checks.push(Check {
            what: format!(
                "only the front wheelset is in two-point contact ({})",
                r.contact
            ),
            ours: format!(
                "right wheel tread / flange force: front {} / {} kN, rear {} / {} kN",
                f(tf, 2),
                f(ff, 2),
                f(tr, 2),
                f(fr, 2)
            ),
            reference: "paper: two-point contact only at the front wheelset, with all three models"
                .into(),
            criterion: "front F^t > 0 and F^f > 0, rear F^f = 0".into(),
            holds: Some(tf > 0.0 && ff > 0.0 && fr.abs() < 1e-9),
        });
    }
    let (paper_dy, paper_dyaw) = paper::table4_max_kec_elastic1_difference();
    for e in ["elastic-1", "elastic-2"] {
        let Some(el) = get(e) else { continue };
        if !el.completed() {
            checks.push(Check {
                what: format!("KEC against {e}"),
                ours: el.error.clone().unwrap_or_else(|| "did not run".into()),
                reference: format!(
                    "paper: max |KEC - elastic-1| = {paper_dy} mm, {paper_dyaw} mrad"
                ),
                criterion: "run completes".into(),
                holds: Some(false),
            });
            continue;
        }
        let (mut dy, mut dyaw) = (0.0f64, 0.0f64);
        for (b, _, _) in paper::TABLE4 {
            dy = dy.max((k.y_mm(b) - el.y_mm(b)).abs());
            dyaw = dyaw.max((k.yaw_mrad(b) - el.yaw_mrad(b)).abs());
        }
        // The paper's own differences, rounded up to the next 0.5 (mm, mrad).
        let (tol_y, tol_yaw) = (
            (paper_dy * 2.0).ceil() / 2.0,
            (paper_dyaw * 2.0).ceil() / 2.0,
        );
        checks.push(Check {
            what: format!("stationary positions, KEC against {e}"),
            ours: format!(
                "max |difference| {} mm lateral, {} mrad yaw",
                f(dy, 2),
                f(dyaw, 3)
            ),
            reference: format!(
                "paper (KEC vs elastic-1): at most {paper_dy:.2} mm, {paper_dyaw:.2} mrad"
            ),
            criterion: format!(
                "<= {tol_y} mm and <= {tol_yaw} mrad (the paper's differences, rounded up)"
            ),
            holds: Some(k.completed() && dy <= tol_y && dyaw <= tol_yaw),
        });
    }
    checks
}

/// What the rails must supply to a vehicle in a steady curve, from its mass
/// and the curve (track frame of the curve, cant `phi` signed positive
/// raising the left rail, curvature `kappa` positive to the left):
/// `sum Y = m (kappa V^2 cos(phi) + g sin(phi))` and
/// `sum Q = m (g cos(phi) - kappa V^2 sin(phi))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveDemand {
    /// Total mass of the vehicle, kg.
    pub mass: f64,
    /// Lateral force the wheels must carry in total, N (+ left).
    pub lateral: f64,
    /// Vertical force the wheels must carry in total, N.
    pub vertical: f64,
}

impl CurveDemand {
    /// The demand of `mass` (kg) at `speed` (m/s) on a curve of signed
    /// curvature `kappa` (1/m) and signed cant `phi` (rad), gravity `g`.
    pub fn new(mass: f64, speed: f64, kappa: f64, phi: f64, g: f64) -> Self {
        let a = kappa * speed * speed;
        Self {
            mass,
            lateral: mass * (a * phi.cos() + g * phi.sin()),
            vertical: mass * (g * phi.cos() - a * phi.sin()),
        }
    }
}

/// The identities the reported wheel-rail forces must satisfy in a steady
/// curve (the rails are the vehicle's only lateral and vertical support):
/// the sum of every wheel's applied lateral force Y (the track-shifting
/// forces) equals the mass times the uncompensated lateral acceleration,
/// and the sum of the vertical forces Q the weight. A completed run only
/// (a stopped run has no steady state).
pub fn force_balance_checks(case: &str, runs: &[CaseResult], demand: CurveDemand) -> Vec<Check> {
    let mut checks = Vec::new();
    for r in runs {
        let sum_y = r.value(|s| Some(s.track_shifting.iter().map(|t| t.1).sum()));
        let sum_q = r.value(|s| Some(s.wheels.iter().map(|w| w.vertical).sum()));
        let (tol_y, tol_q) = (0.01 * demand.lateral.abs() + 1.0, 1e-3 * demand.vertical);
        checks.push(Check {
            what: format!("{case}: wheel-rail forces add up ({})", r.contact),
            ours: if r.completed() {
                format!(
                    "sum Y = {} kN, sum Q = {} kN",
                    f(sum_y * 1e-3, 4),
                    f(sum_q * 1e-3, 3)
                )
            } else {
                format!(
                    "run stopped at t = {} s (no steady state to balance); at the stop sum Y = {} kN, sum Q = {} kN",
                    f(r.simulated(), 2),
                    f(sum_y * 1e-3, 4),
                    f(sum_q * 1e-3, 3)
                )
            },
            reference: format!(
                "m a_uncompensated = {} kN, weight = {} kN ({} kg)",
                f(demand.lateral * 1e-3, 4),
                f(demand.vertical * 1e-3, 3),
                f(demand.mass, 0)
            ),
            criterion: format!(
                "completes; |sum Y - m a| <= {} N (1 % + 1 N), |sum Q - weight| <= {} N (0.1 %)",
                f(tol_y, 1),
                f(tol_q, 1)
            ),
            holds: Some(
                r.completed()
                    && (sum_y - demand.lateral).abs() <= tol_y
                    && (sum_q - demand.vertical).abs() <= tol_q,
            ),
        });
    }
    checks
}

/// Time and evaluation ratios of the bogie runs (paper Table 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostRatios {
    /// Fastest elastic wall time over the KEC's.
    pub time: f64,
    /// Fewest elastic contact evaluations over the KEC's.
    pub evaluations: f64,
}

/// Table 5's ratios from the bogie runs.
pub fn cost_ratios(runs: &[CaseResult]) -> CostRatios {
    let get = |c: &str, pick: fn(&RunSummary) -> f64| {
        runs.iter()
            .find(|r| r.contact == c)
            .map_or(f64::NAN, |r| r.value(|s| Some(pick(s))))
    };
    let wall = |c| get(c, |s| s.stats.wall_s);
    let evals = |c| get(c, |s| s.stats.contact_evals as f64);
    CostRatios {
        time: wall("elastic-1").min(wall("elastic-2")) / wall("kec"),
        evaluations: evals("elastic-1").min(evals("elastic-2")) / evals("kec"),
    }
}

/// Checks of the computational cost (paper Table 5): the KEC and elastic-1
/// wall-time targets and the elastic/KEC time ratio.
pub fn cost_checks(runs: &[CaseResult]) -> Vec<Check> {
    let get = |c: &str| runs.iter().find(|r| r.contact == c);
    let wall = |c: &str| get(c).map_or(f64::NAN, |r| r.value(|s| Some(s.stats.wall_s)));
    let (wk, we1) = (wall("kec"), wall("elastic-1"));
    let ratio = cost_ratios(runs).time;
    let bogie_time = get("kec").map_or(f64::NAN, |r| r.simulated());
    vec![
        Check {
            what: "bogie 8 s with KEC, wall time".into(),
            ours: format!("{} s for {} s simulated", f(wk, 3), f(bogie_time, 1)),
            reference: format!("paper {} s; target < 0.1 s", paper::table5::WALL_S[0]),
            criterion: "< 0.1 s (single thread, this machine)".into(),
            holds: wk.is_finite().then_some(wk < 0.1),
        },
        Check {
            what: "bogie 8 s with elastic-1, wall time".into(),
            ours: format!("{} s", f(we1, 3)),
            reference: format!("paper {} s; target < 5 s", paper::table5::WALL_S[1]),
            criterion: "< 5 s".into(),
            holds: we1.is_finite().then_some(we1 < 5.0),
        },
        Check {
            what: "elastic/KEC time ratio".into(),
            ours: f(ratio, 1),
            reference: format!("paper {}", paper::table5::TIME_RATIO),
            criterion: format!(
                ">= {} (the report explains a lower ratio)",
                paper::table5::TIME_RATIO
            ),
            holds: ratio
                .is_finite()
                .then_some(ratio >= paper::table5::TIME_RATIO),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle::{BodySummary, FinalState, RunStats, WheelSummary};

    fn wheel(ws: &str, side: Side, tread: f64, flange: f64) -> WheelSummary {
        WheelSummary {
            wheelset: ws.into(),
            side,
            normal: tread + flange,
            tread_normal: tread,
            flange_normal: flange,
            eq12_tread_normal: tread,
            eq12_flange_normal: flange,
            fx: 0.0,
            fy: 0.0,
            wheel_y: 0.0,
            flange_wheel_y: f64::NAN,
            lateral: 0.0,
            vertical: tread + flange,
            y_over_q: 0.0,
            y_over_q_max: 0.0,
            tgamma: 0.0,
        }
    }

    fn summary(contact: &str, y_mm: f64, right: (f64, f64), completed: bool) -> CaseResult {
        CaseResult {
            contact: contact.into(),
            summary: Some(RunSummary {
                vehicle: "wheelset_r100".into(),
                contact: contact.into(),
                simulated: 12.0,
                completed,
                failure: (!completed).then(|| "stopped".into()),
                final_state: FinalState::StationaryMean { window: 1.0 },
                stats: RunStats::default(),
                bodies: vec![BodySummary {
                    name: "wheelset".into(),
                    y: y_mm * 1e-3,
                    z: 0.0,
                    roll: 0.0,
                    yaw: 0.0,
                }],
                wheels: vec![
                    wheel("wheelset", Side::Left, 3.4e3, 0.0),
                    wheel("wheelset", Side::Right, right.0, right.1),
                ],
                moment_error: vec![("wheelset".into(), 0.0003)],
                track_shifting: vec![("wheelset".into(), 1.1e3)],
                nadal_limit: 1.34,
                lifts: Vec::new(),
            }),
            error: None,
        }
    }

    /// Zones of the outer wheel at -3.55..-4.99 mm (jump at -4.99 mm).
    const ZONES: [(f64, f64, f64); 1] = [(-4.99e-3, -4.99e-3, -3.55e-3)];

    fn verdict_of<'a>(checks: &'a [Check], what: &str) -> &'a Check {
        checks
            .iter()
            .find(|c| c.what.contains(what))
            .unwrap_or_else(|| panic!("no check '{what}'"))
    }

    #[test]
    fn a_state_that_satisfies_the_paper_holds() {
        let c = wheelset_checks(&[summary("kec", -4.2, (8.2e3, 1.1e3), true)], &ZONES);
        assert_eq!(verdict_of(&c, "two-point contact").holds, Some(true));
        assert_eq!(verdict_of(&c, "regularised zone").holds, Some(true));
        assert_eq!(verdict_of(&c, "moment error").holds, Some(true));
    }

    /// Each verdict can be missed, and the report's word for it is MISSED.
    #[test]
    fn states_that_contradict_the_paper_are_missed() {
        // Outside every zone (the -5.52 mm of a state past the jump), single
        // point on the outer wheel.
        let c = wheelset_checks(&[summary("kec", -5.52, (9.2e3, 0.0), true)], &ZONES);
        for what in ["two-point contact", "regularised zone"] {
            let ch = verdict_of(&c, what);
            assert_eq!(ch.holds, Some(false), "{what}: {ch:?}");
            assert_eq!(verdict(ch.holds), "**MISSED**");
        }
        // A run that stopped cannot hold, whatever its last values.
        let c = wheelset_checks(&[summary("kec", -4.2, (8.2e3, 1.1e3), false)], &ZONES);
        assert_eq!(verdict_of(&c, "two-point contact").holds, Some(false));
        // The elastic model far from the KEC state.
        let c = wheelset_checks(
            &[
                summary("kec", -4.2, (8.2e3, 1.1e3), true),
                summary("elastic-1", -7.0, (8.2e3, 1.1e3), true),
            ],
            &ZONES,
        );
        assert_eq!(verdict_of(&c, "elastic-1 reaches").holds, Some(false));
    }
}
