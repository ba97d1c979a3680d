//! A built vehicle and its run: the engine system with every element,
//! simulated to the end time, with a typed [`RunSummary`] of the result.

use std::sync::Arc;

use contact_kec::KecWheelset;
use engine::{BodyHandle, EngineError, ForceHandle, SimulationOptions, System, TimeSeries};

use crate::builder::SimulationSettings;
use crate::contact::{ContactModel, WheelRail};
use crate::summary::{RunStats, RunSummary};

/// One body of a built vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyInfo {
    /// Name.
    pub name: String,
    /// Engine handle.
    pub handle: BodyHandle,
    /// Nominal centre-of-mass height above the rail tops, m (the datum of
    /// reported vertical displacements).
    pub nominal_z: f64,
    /// Whether it is a wheelset.
    pub wheelset: bool,
}

/// One wheelset of a built vehicle and where its outputs live.
#[derive(Debug, Clone)]
pub struct WheelsetInfo {
    /// Body name.
    pub name: String,
    /// Engine handle.
    pub body: BodyHandle,
    /// Its contact model.
    pub contact: ContactModel,
    /// Name of the contact force element (outputs are `ELEMENT.left.fn`, ...).
    pub contact_element: String,
    /// Handle of the contact force element (for its work counters).
    pub contact_handle: ForceHandle,
    /// The KEC geometry (shared between wheelsets with the same settings).
    pub kec: Option<Arc<KecWheelset>>,
    /// The KEC constraint (for `contact_kec::wheel_lifts` on the system's
    /// unilateral events), `None` for elastic contact.
    pub kec_constraint: Option<engine::ConstraintHandle>,
}

/// A vehicle ready to run (from [`crate::VehicleBuilder::build`]).
pub struct VehicleModel {
    /// Vehicle name.
    pub name: String,
    /// The multibody system, in its initial quasi-static equilibrium.
    pub system: System,
    /// The engine's simulation options.
    pub options: SimulationOptions,
    /// The settings they came from.
    pub settings: SimulationSettings,
    /// Bodies in the order they were added.
    pub bodies: Vec<BodyInfo>,
    /// Wheelsets in the order they were added.
    pub wheelsets: Vec<WheelsetInfo>,
    /// The vehicle's contact model (wheelsets may override it).
    pub contact: ContactModel,
    /// Nadal's limit of Y/Q for the wheel's flank angle and the friction.
    pub nadal_limit: f64,
    /// The shared wheel-rail set-up.
    pub wheel_rail: Arc<WheelRail>,
}

/// Why a run stopped before its end time. The partial result is kept in
/// [`RunResult`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("simulation stopped: {source}")]
pub struct RunFailure {
    /// Simulated time reached, s.
    pub time: f64,
    /// What stopped it (derailment, lift-off, non-convergence, ...).
    #[source]
    pub source: EngineError,
}

impl RunFailure {
    /// A one-word kind for tables: `derailment`, `lift-off`,
    /// `non-convergence` or `stopped`.
    pub fn kind(&self) -> &'static str {
        let text = self.source.to_string();
        if text.contains("lift-off") {
            "lift-off"
        } else if text.contains("derail") {
            "derailment"
        } else if matches!(
            self.source,
            EngineError::ConstraintNewton { .. } | EngineError::Integrator { .. }
        ) {
            "non-convergence"
        } else {
            "stopped"
        }
    }
}

/// What a run produced: the time series (SI), its typed summary, and, for a
/// run that stopped early, why.
pub struct RunResult {
    /// Recorded time series, SI.
    pub series: TimeSeries,
    /// The summary (stationary state or state at the stop, per-wheel
    /// forces, counters).
    pub summary: RunSummary,
    /// Why the run stopped early, if it did.
    pub failure: Option<RunFailure>,
    /// The system in its final state (`None` if the integrator failed while starting).
    pub system: Option<System>,
    /// The vehicle's bodies (names, handles, nominal heights).
    pub bodies: Vec<BodyInfo>,
    /// The vehicle's wheelsets (names, contact elements).
    pub wheelsets: Vec<WheelsetInfo>,
    /// Nadal's limit of Y/Q.
    pub nadal_limit: f64,
}

impl VehicleModel {
    /// Runs to the end time.
    pub fn run(self) -> RunResult {
        self.run_with_progress(&mut |_| {})
    }

    /// As [`Self::run`], calling `progress(t)` with the simulated time after
    /// every accepted step (keep it cheap).
    pub fn run_with_progress(self, progress: &mut dyn FnMut(f64)) -> RunResult {
        let VehicleModel {
            name,
            system,
            options,
            settings,
            bodies,
            wheelsets,
            contact,
            nadal_limit,
            ..
        } = self;
        let (result, failure) = match engine::simulate_with_progress(system, &options, progress) {
            Ok(r) => (r, None),
            Err(f) => {
                let time = f.partial.t_reached;
                (
                    f.partial,
                    Some(RunFailure {
                        time,
                        source: f.error,
                    }),
                )
            }
        };
        let mut kec_counted: Vec<&Arc<KecWheelset>> = Vec::new();
        let mut contact_evals = 0;
        for w in &wheelsets {
            match (&w.kec, &result.system) {
                (Some(ws), _) => {
                    if !kec_counted.iter().any(|k| Arc::ptr_eq(k, ws)) {
                        contact_evals += ws.counts().residual_evals;
                        kec_counted.push(ws);
                    }
                }
                (None, Some(sys)) => {
                    contact_evals += sys
                        .force_element(w.contact_handle)
                        .work_counters()
                        .into_iter()
                        .filter(|(name, _)| *name == "newton_iterations")
                        .map(|(_, n)| n)
                        .sum::<u64>()
                }
                (None, None) => {}
            }
        }
        let stats = RunStats {
            wall_s: result.wall_time,
            steps: result.integrator_stats.steps,
            rejected_steps: result.integrator_stats.rejected_steps,
            rhs_evals: result.integrator_stats.rhs_evals,
            jacobian_evals: result.integrator_stats.jacobian_evals,
            stability_limits: result.integrator_stats.stability_limits,
            lu_factorisations: result.integrator_stats.lu_factorisations,
            constraint_evals: result.engine_stats.constraint_evaluations,
            contact_evals,
        };
        let contact_name = if wheelsets.iter().all(|w| w.contact == contact) {
            contact.name()
        } else {
            let mut names: Vec<String> = wheelsets.iter().map(|w| w.contact.name()).collect();
            names.dedup();
            names.join("+")
        };
        let summary = RunSummary::from_series(
            &name,
            &contact_name,
            &result.series,
            result.t_reached,
            stats,
            &bodies,
            &wheelsets,
            settings.summary_window,
            failure.as_ref(),
            nadal_limit,
        )
        .with_lifts(
            result
                .system
                .as_ref()
                .map_or(&[][..], |s| s.unilateral_events()),
            &wheelsets,
        );
        RunResult {
            series: result.series,
            summary,
            failure,
            system: result.system,
            bodies,
            wheelsets,
            nadal_limit,
        }
    }
}
