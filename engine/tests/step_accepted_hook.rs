//! The accepted-step hook of force elements (`ForceElement::step_accepted`,
//! issue 14): an element that records what it is told sees exactly the
//! accepted states (the integrator's own state after each step, the driver's
//! step times, the restarts at track joints), the states it sees satisfy the
//! constraints (the dependent coordinates were solved there), and an element
//! that only observes leaves the run unchanged.

use std::sync::{Arc, Mutex};

use engine::{
    BodyHandle, BodyWrenches, EngineError, ForceContext, ForceElement, Formulation,
    SimulationOptions, SolverChoice, System, SystemBuilder, SystemOptions, simulate_with_progress,
};
use integrators::{Integrator, Ndf, SolverOptions};
use wheel_rail::track::{CurveDirection, Track, TrackBuilder};

/// What the recorder was told: time, full coordinates, full velocities.
type Seen = Arc<Mutex<Vec<(f64, Vec<f64>, Vec<f64>)>>>;

/// Applies no force; records every accepted state it is told about, and
/// counts its force evaluations.
struct Recorder {
    bodies: [BodyHandle; 1],
    seen: Seen,
    evaluations: Arc<Mutex<u64>>,
}

impl ForceElement for Recorder {
    fn name(&self) -> &str {
        "recorder"
    }
    fn bodies(&self) -> &[BodyHandle] {
        &self.bodies
    }
    fn add_forces_in_place(
        &mut self,
        _ctx: &ForceContext,
        _out: &mut BodyWrenches,
    ) -> Result<(), EngineError> {
        *self.evaluations.lock().unwrap() += 1;
        Ok(())
    }
    fn uses_step_accepted(&self) -> bool {
        true
    }
    fn step_accepted(&mut self, ctx: &ForceContext) {
        self.seen
            .lock()
            .unwrap()
            .push((ctx.t(), ctx.q().to_vec(), ctx.qdot().to_vec()));
    }
}

fn curved_track() -> Track {
    TrackBuilder::new()
        .tangent(10.0)
        .transition(60.0, 300.0, CurveDirection::Left, 0.1)
        .curve(300.0, 300.0, CurveDirection::Left, 0.1)
        .build()
        .unwrap()
}

/// The bogie-like test model (two wheelsets on knife-edge constraints with
/// extras, a frame on bushings), optionally with the recorder on the frame.
fn model(track: Track, recorder: bool) -> (System, Seen, Arc<Mutex<u64>>) {
    model_with(track, recorder, Formulation::Partitioned)
}

fn model_with(
    track: Track,
    recorder: bool,
    formulation: Formulation,
) -> (System, Seen, Arc<Mutex<u64>>) {
    let mut b = SystemBuilder::new(track).options(SystemOptions {
        formulation,
        ..SystemOptions::default()
    });
    let [_, _, frame] = engine::test_models::bogie_like(&mut b, 3.0, 10.0);
    let seen: Seen = Arc::new(Mutex::new(Vec::new()));
    let evaluations = Arc::new(Mutex::new(0));
    if recorder {
        b.add_force(Recorder {
            bodies: [frame],
            seen: seen.clone(),
            evaluations: evaluations.clone(),
        });
    }
    (b.build().unwrap(), seen, evaluations)
}

fn solver_options() -> SolverOptions {
    SolverOptions {
        max_step: 5e-4,
        ..SolverOptions::with_tolerances(1e-6, 1e-8)
    }
}

/// Knife-edge residuals (`engine::test_models::ParabolicKnifeEdge`, c = 2,
/// r0 = 0.46, L = 0.75) of the wheelset whose coordinates start at `6 w`
/// and whose extras are `q[e], q[e + 1]`: max-norm, m.
fn knife_edge_residual(q: &[f64], w: usize, e: usize) -> f64 {
    let (y, z, phi) = (q[6 * w + 1], q[6 * w + 2], q[6 * w + 3]);
    let f = |s: f64| 2.0 * s * s;
    let (sl, sr) = (q[e], q[e + 1]);
    [
        y + sl + phi * (0.46 + f(sl)),
        z + phi * (0.75 + sl) - f(sl) - 0.46,
        y + sr + phi * (0.46 + f(sr)),
        z + phi * (-0.75 + sr) - f(sr) - 0.46,
    ]
    .iter()
    .fold(0.0f64, |a, r| a.max(r.abs()))
}

/// Driving the NDF by hand: after the initial state and after every step the
/// recorder has been told exactly the integrator's accepted state (its
/// coordinates and velocities, up to the round-off of the integrator's
/// history sum), once, at the integrator's time; the dependent coordinates
/// it sees satisfy the constraints; it is never called for the trial
/// evaluations (there are many more of those); the kinematic evaluations
/// made for it are counted: one per step in the partitioned form (the
/// accepted state is the last corrector iterate plus the last Newton
/// update), none in the index-1 form (its projection evaluates the accepted
/// state anyway).
#[test]
fn the_hook_sees_exactly_the_integrators_accepted_states() {
    check_accepted_states(Formulation::Partitioned);
    check_accepted_states(Formulation::FullIndex1);
}

fn check_accepted_states(formulation: Formulation) {
    let (mut sys, seen, evaluations) = model_with(Track::straight(), true, formulation);
    let x0 = sys.initial_state(0.0).unwrap();
    assert_eq!(seen.lock().unwrap().len(), 1, "the initial state is told");
    let coords = sys.state_coordinates().to_vec();
    let ns = coords.len();
    let mut integ = Ndf::new(sys, 0.0, &x0, solver_options()).unwrap();
    let steps = 400;
    for i in 0..steps {
        integ.step().unwrap();
        let s = seen.lock().unwrap();
        assert_eq!(s.len(), i + 2, "one call per accepted step");
        let (t, q, qd) = s.last().unwrap();
        assert_eq!(*t, integ.t(), "step {i}: time");
        let x = integ.state();
        // The integrator's state is its history's newest point, summed
        // from the differences: the state it passed to the system up to
        // round-off of that sum.
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-14 * (1.0 + b.abs());
        for (k, &g) in coords.iter().enumerate() {
            assert!(
                same(q[g], x[k]),
                "step {i}: coordinate {g}: {} vs {}",
                q[g],
                x[k]
            );
            assert!(
                same(qd[g], x[ns + k]),
                "step {i}: velocity {g}: {} vs {}",
                qd[g],
                x[ns + k]
            );
        }
        // Wheelsets 0 and 1, extras after the 18 body coordinates.
        for (w, e) in [(0, 18), (1, 20)] {
            let r = knife_edge_residual(q, w, e);
            assert!(
                r < 1e-10,
                "step {i}: knife-edge residual {r:e} of wheelset {w}"
            );
        }
    }
    let stats = *integ.stats();
    let est = *integ.problem().stats();
    assert_eq!(stats.steps, steps as u64);
    assert_eq!(est.accepted_steps, steps as u64);
    // One call per accepted step plus the initial state's (the counters
    // were not reset in between).
    assert_eq!(est.hook_calls, steps as u64 + 1);
    let expected = match formulation {
        Formulation::Partitioned => steps as u64,
        Formulation::FullIndex1 => 0,
    };
    assert_eq!(est.hook_evaluations, expected, "{formulation:?}");
    let n_eval = *evaluations.lock().unwrap();
    eprintln!(
        "{formulation:?}, {steps} steps: {} RHS evaluations, {n_eval} force evaluations of the \
         recorder, {} hook calls, {} hook evaluations",
        stats.rhs_evals, est.hook_calls, est.hook_evaluations
    );
    assert!(n_eval > steps as u64 + 1, "trial evaluations happen too");
}

/// Through `simulate`, on a track with joints (the driver restarts the
/// integrator at each body's crossing): the recorder is told the initial
/// state, every step the integrator accepts and every restart state; the
/// times it is told include every step time the driver reports, and every
/// other time is an accepted step that the driver cut back at a joint,
/// followed by the earlier crossing time. The last state is the final
/// output row. An element that only observes changes nothing: the same
/// steps, evaluations and time series as without it.
#[test]
fn the_hook_follows_the_driver_and_an_observer_changes_nothing() {
    let mut opts = SimulationOptions::new(1.0, 0.01, solver_options());
    opts.solver = SolverChoice::Ndf;
    let (sys, seen, _) = model(curved_track(), true);
    let mut steps_seen = Vec::new();
    let res = simulate_with_progress(sys, &opts, &mut |t| steps_seen.push(t)).unwrap();
    let (plain_sys, _, _) = model(curved_track(), false);
    let plain = simulate_with_progress(plain_sys, &opts, &mut |_| {}).unwrap();

    let s = seen.lock().unwrap();
    let times: Vec<f64> = s.iter().map(|e| e.0).collect();
    let steps = res.integrator_stats.steps as usize;
    // The front wheelset (s0 = 4.25 m), the frame (3 m) and the rear
    // wheelset (1.75 m) cross the joint at s = 10 m within the first second
    // (the driver may locate one crossing twice: the driven s is solved to
    // the Newton tolerance, so a restart a few 1e-13 s before the joint
    // crosses it again in the next step).
    let crossings = steps - steps_seen.len();
    let unmatched: Vec<f64> = times[1..]
        .iter()
        .copied()
        .filter(|t| !steps_seen.contains(t))
        .collect();
    eprintln!("told times that are not driver step times: {unmatched:?}");
    assert!((3..=6).contains(&crossings), "joint crossings {crossings}");
    assert_eq!(times.len(), 1 + steps + crossings);
    // The counters are reset after the initial state.
    assert_eq!(res.engine_stats.hook_calls as usize + 1, times.len());
    assert_eq!(times[0], 0.0);
    let (mut j, mut cut, mut restarts) = (0, 0, 0);
    for i in 1..times.len() {
        if j < steps_seen.len() && times[i] == steps_seen[j] {
            j += 1;
        } else if i + 1 < times.len() && times[i + 1] < times[i] {
            // A step cut back at a joint: the next call is the restart at
            // the crossing, earlier than this step's end.
            cut += 1;
        } else if times[i - 1] > times[i] {
            restarts += 1;
        } else {
            panic!(
                "time {} at call {i} is neither a step time, nor a cut step, nor a restart",
                times[i]
            );
        }
    }
    assert_eq!(j, steps_seen.len(), "every driver step time was told");
    assert_eq!((cut, restarts), (crossings, crossings));
    let (t_last, q_last, _) = s.last().unwrap();
    assert_eq!(*t_last, 1.0);
    let row = res.series.q_row(res.series.len() - 1);
    for (a, b) in q_last.iter().zip(row) {
        assert!((a - b).abs() < 1e-10, "last told state {a} vs output {b}");
    }

    // The observer changes nothing.
    assert_eq!(plain.engine_stats.hook_calls, 0);
    assert_eq!(plain.engine_stats.hook_evaluations, 0);
    assert_eq!(res.integrator_stats.steps, plain.integrator_stats.steps);
    assert_eq!(
        res.integrator_stats.rhs_evals,
        plain.integrator_stats.rhs_evals
    );
    let max_diff = res
        .series
        .q
        .iter()
        .zip(&plain.series.q)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    eprintln!(
        "{steps} steps, {crossings} crossings, {} hook evaluations; series difference with and \
         without the observer {max_diff:e}",
        res.engine_stats.hook_evaluations
    );
    assert!(
        max_diff < 1e-12,
        "an observer moved the run by {max_diff:e}"
    );
}
