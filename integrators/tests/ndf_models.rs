//! NDF/BDF on the model problems, against exact solutions, published
//! reference values and diffsol's BDF.
#![allow(clippy::field_reassign_with_default)]

mod common;

use integrators::test_models::{
    CircleProjection, DampedOscillator, ExpSin, Heat1d, Robertson, StiffLinear, VanDerPol,
};
use integrators::{
    Integrator, IntegratorError, LinearSolverChoice, Ndf, OdeProblem, RhsError, SolverOptions,
    Stats, StepOutcome, Tolerance,
};

/// Runs to `t_end`; returns the state, the counters and the highest order used.
fn run<P: OdeProblem>(
    p: P,
    x0: &[f64],
    t_end: f64,
    opts: SolverOptions,
) -> (Vec<f64>, Stats, usize) {
    let mut s = Ndf::new(p, 0.0, x0, opts).unwrap();
    s.set_stop_time(Some(t_end)).unwrap();
    let mut max_order = 0;
    while s.step().unwrap() != StepOutcome::ReachedStop {
        max_order = max_order.max(s.order());
    }
    assert_eq!(s.t(), t_end);
    (s.state().to_vec(), *s.stats(), max_order)
}

fn robertson_opts(rtol: f64, atol: f64) -> SolverOptions {
    let mut o = SolverOptions::with_tolerances(rtol, atol);
    // y2 ~ 1e-5 .. 1e-13: its absolute tolerance must be far below y1's.
    o.atol = Tolerance::Vector(vec![atol, atol * 1e-6, atol]);
    o
}

/// Robertson to t = 1e11 against the IVP Test Set reference (Mazzia and
/// Magherini, ROBER; the problem of Hairer and Wanner II, IV.10).
#[test]
fn robertson_matches_the_test_set_reference_at_1e11() {
    let r = Robertson::REF_T1E11;
    for (rtol, atol, bound) in [
        (1e-6, 1e-12, 1e-4),
        (1e-8, 1e-14, 2e-6),
        (1e-10, 1e-16, 1e-7),
    ] {
        for analytic in [true, false] {
            let (y, st, _) = run(
                Robertson {
                    analytic_jacobian: analytic,
                },
                &Robertson::X0,
                1e11,
                robertson_opts(rtol, atol),
            );
            for i in 0..3 {
                let rel = ((y[i] - r[i]) / r[i]).abs();
                assert!(
                    rel < bound,
                    "rtol {rtol} analytic {analytic}: y{} rel. error {rel:e} (bound {bound:e})",
                    i + 1
                );
            }
            // A linear invariant is kept by any linear multistep method.
            assert!((y[0] + y[1] + y[2] - 1.0).abs() < 1e-12);
            assert!(st.steps < 4000, "{st:?}");
        }
    }
}

/// Robertson to t = 4e10: the asymptotic law y1 -> 1 / (4.8e-4 t) (from
/// the quasi-steady balance, 2083.34 / t with the test set's constant) and
/// diffsol's BDF at the same tolerances.
#[test]
fn robertson_at_4e10_agrees_with_diffsol_and_the_asymptote() {
    let (rtol, atol) = (1e-8, 1e-14);
    let (y, _, _) = run(
        Robertson {
            analytic_jacobian: true,
        },
        &Robertson::X0,
        4e10,
        robertson_opts(rtol, atol),
    );
    let d = common::diffsol_bdf(
        &Robertson {
            analytic_jacobian: true,
        },
        &Robertson::X0,
        4e10,
        rtol,
        &[atol, atol * 1e-6, atol],
    );
    for i in 0..3 {
        let rel = ((y[i] - d.y[i]) / d.y[i]).abs();
        assert!(rel < 1e-5, "y{} ours {} diffsol {}", i + 1, y[i], d.y[i]);
    }
    let asym = Robertson::REF_T1E11[0] * 1e11 / 4e10;
    assert!(
        ((y[0] - asym) / asym).abs() < 1e-4,
        "y1 {} asymptote {asym}",
        y[0]
    );
}

/// Van der Pol, mu = 1000, on [0, 3000] (MATLAB's vdp1000): agreement with
/// diffsol's BDF, and self-convergence as rtol falls.
#[test]
fn van_der_pol_mu_1000() {
    let p = VanDerPol {
        mu: 1000.0,
        analytic_jacobian: true,
    };
    let (reference, _, _) = run(
        p.clone(),
        &VanDerPol::X0,
        3000.0,
        SolverOptions::with_tolerances(1e-10, 1e-10),
    );
    let d = common::diffsol_bdf(&p, &VanDerPol::X0, 3000.0, 1e-9, &[1e-9, 1e-9]);
    assert!(
        (reference[0] - d.y[0]).abs() < 1e-5,
        "ours {reference:?} diffsol {:?}",
        d.y
    );
    let mut last = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8] {
        let (y, _, _) = run(
            p.clone(),
            &VanDerPol::X0,
            3000.0,
            SolverOptions::with_tolerances(rtol, rtol),
        );
        let err = (y[0] - reference[0]).abs();
        assert!(
            err < last,
            "rtol {rtol}: error {err:e} did not fall (previous {last:e})"
        );
        last = err;
    }
    // At rtol 1e-8 both codes land within 1e-5 of the reference (measured:
    // ours 4.0e-6, diffsol 2.6e-6; at looser tolerances diffsol's PI step
    // control keeps the phase of the jumps 2-15x better at equal steps).
    assert!(last < 1e-5, "rtol 1e-8: error {last:e}");
    let ds = common::diffsol_bdf(&p, &VanDerPol::X0, 3000.0, 1e-8, &[1e-8, 1e-8]);
    assert!((ds.y[0] - reference[0]).abs() < 1e-5);
    // ode15s defaults: the right branch at t = 3000 (period 1614, two jumps done).
    let (y, st, _) = run(p, &VanDerPol::X0, 3000.0, SolverOptions::default());
    assert!(
        (y[0] - reference[0]).abs() < 0.05,
        "{y:?} vs {reference:?} ({st:?})"
    );
}

/// The stiff linear system with exact solution: the error at t = 1 is a
/// small multiple of rtol, and falls with rtol at least as rtol^(2/3)
/// (global error of a k-th order method ~ tol^(k/(k+1))).
#[test]
fn stiff_linear_exact_solution_and_convergence_in_rtol() {
    let e = StiffLinear::exact(1.0);
    let mut errs = Vec::new();
    for rtol in [1e-3, 1e-5, 1e-7, 1e-9] {
        let (y, st, _) = run(
            StiffLinear,
            &StiffLinear::X0,
            1.0,
            SolverOptions::with_tolerances(rtol, rtol * 1e-3),
        );
        let err = ((y[0] - e[0]).abs() / e[0].abs()).max((y[1] - e[1]).abs() / e[1].abs());
        assert!(err < 20.0 * rtol, "rtol {rtol}: relative error {err:e}");
        assert_eq!(
            st.jacobian_evals, 1,
            "constant Jacobian must be evaluated once: {st:?}"
        );
        errs.push(err);
    }
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "errors {errs:?}");
    }
    assert!(
        errs[3] < errs[0] * 1e6f64.powf(-2.0 / 3.0),
        "errors {errs:?}"
    );
}

/// The lightly damped stiff oscillator (1000 kg on 1e10 N/m, damping ratio
/// 0.03, gravity), the shape of the elastic wheel-rail contact.
#[test]
fn stiff_damped_oscillator() {
    let osc = DampedOscillator::wheel_on_rail();
    // Tight tolerance: follows the 503 Hz oscillation during the transient.
    let (y, _, _) = run(
        osc.clone(),
        &[0.0, 0.0],
        0.01,
        SolverOptions::with_tolerances(1e-8, 1e-14),
    );
    let ex = osc.exact(0.01, 0.0, 0.0);
    assert!(
        (y[0] - ex[0]).abs() < 1e-11,
        "x {:e} exact {:e}",
        y[0],
        ex[0]
    );
    assert!(
        (y[1] - ex[1]).abs() < 1e-7,
        "v {:e} exact {:e}",
        y[1],
        ex[1]
    );

    // The paper's setting (ode15s defaults, max step 5e-4) at max order 2
    // (A-stable): settles on the static deflection.
    let mut o = SolverOptions::default();
    o.max_step = 5e-4;
    o.max_order = 2;
    let (y, st, _) = run(osc.clone(), &[0.0, 0.0], 1.0, o.clone());
    assert!((y[0] - osc.equilibrium()).abs() < 1e-9, "x {:e}", y[0]);
    assert!(y[1].abs() < 1e-6, "v {:e}", y[1]);
    assert!(st.steps < 2600, "{st:?}");

    // At max order 5 without the stability-aware order choice the step
    // control settles into the known limit cycle of BDF/NDF orders >= 3,
    // whose stability regions miss part of the imaginary axis (Shampine and
    // Reichelt §2.1): the position stays within atol of the equilibrium but
    // the velocity keeps a residual oscillation (ode15s does the same; its
    // users set MaxOrder = 2 for such modes).
    o.max_order = 5;
    o.stability_max_dim = 0;
    let (y, st5_off, _) = run(osc.clone(), &[0.0, 0.0], 1.0, o.clone());
    assert!((y[0] - osc.equilibrium()).abs() < 1e-6, "x {:e}", y[0]);
    assert!(
        st5_off.steps > st.steps,
        "order 5 {st5_off:?} vs order 2 {st:?}"
    );
    assert_eq!(st5_off.stability_limits, 0);

    // With it (the default), orders 3-5 are used only at steps where they
    // are stable on the oscillator's mode (-95 +- 3161i 1/s): the run
    // settles as at max order 2 and takes no more steps.
    o.stability_max_dim = SolverOptions::default().stability_max_dim;
    let (y, st5, _) = run(osc.clone(), &[0.0, 0.0], 1.0, o);
    assert!((y[0] - osc.equilibrium()).abs() < 1e-9, "x {:e}", y[0]);
    assert!(y[1].abs() < 1e-6, "v {:e}", y[1]);
    assert!(st5.stability_limits > 0, "{st5:?}");
    assert!(st5.steps <= st.steps, "order 5 {st5:?} vs order 2 {st:?}");
    assert!(
        st5.rejected_steps < st5_off.rejected_steps,
        "{st5:?} vs {st5_off:?}"
    );
}

/// Work-precision at fixed maximum order: log(error) against log(steps) has
/// slope -k for a k-th order method (measured over tolerances 1e-4..1e-8 on
/// a smooth problem; the start-up at lower orders blurs it a little).
#[test]
fn fixed_order_runs_show_their_order() {
    let expected = [
        (1, 0.9, 1.1),
        (2, 1.8, 3.0),
        (3, 2.8, 4.2),
        (4, 3.6, 6.0),
        (5, 4.4, 7.0),
    ];
    for (k, lo, hi) in expected {
        let mut pts = Vec::new();
        for rtol in [1e-4, 1e-6, 1e-8] {
            let mut o = SolverOptions::with_tolerances(rtol, rtol);
            o.max_order = k;
            // Global error as the maximum over all step ends (a single end
            // point can sit near a sign change of the error).
            let mut s = Ndf::new(ExpSin, 0.0, &[1.0], o).unwrap();
            let mut err: f64 = 0.0;
            while s.t() < 6.0 {
                s.step().unwrap();
                assert!(s.order() <= k);
                err = err.max((s.state()[0] - s.t().sin().exp()).abs());
            }
            pts.push((s.stats().steps as f64, err));
        }
        let slope = (pts[0].1 / pts[2].1).ln() / (pts[2].0 / pts[0].0).ln();
        assert!(
            (lo..hi).contains(&slope),
            "order {k}: slope {slope} from {pts:?}"
        );
    }
}

/// The projection hook: restoring x^2 + y^2 = 1 after every step keeps the
/// history (the order climbs to 5 and stays high) and costs no extra steps.
#[test]
fn projection_hook_keeps_the_order() {
    let opts = SolverOptions::with_tolerances(1e-6, 1e-8);
    let (_, free, _) = run(
        CircleProjection {
            project: false,
            projections: 0,
        },
        &[1.0, 0.0],
        20.0,
        opts.clone(),
    );
    let mut s = Ndf::new(
        CircleProjection {
            project: true,
            projections: 0,
        },
        0.0,
        &[1.0, 0.0],
        opts,
    )
    .unwrap();
    let mut orders = Vec::new();
    while s.t() < 20.0 {
        s.step().unwrap();
        orders.push(s.order());
        let y = s.state();
        assert!(((y[0] * y[0] + y[1] * y[1]).sqrt() - 1.0).abs() < 1e-15);
    }
    let late_min = orders[orders.len() / 4..].iter().min().copied().unwrap();
    assert!(
        late_min >= 3,
        "order fell to {late_min} after projections: {orders:?}"
    );
    let st = s.stats();
    assert_eq!(st.projections, st.steps);
    assert!(
        st.steps as f64 <= 1.1 * free.steps as f64,
        "projected {st:?} vs free {free:?}"
    );
    let t = s.t();
    let y = s.state();
    assert!((y[0] - t.cos()).abs() < 1e-4 && (y[1] - t.sin()).abs() < 1e-4);
    // Interpolation within the last step ends on the corrected state.
    let mut out = [0.0; 2];
    s.interpolate_in_place(t, &mut out).unwrap();
    assert_eq!(out, [y[0], y[1]]);
}

/// Dense output: the interpolant over each step against the exact solution.
#[test]
fn interpolation_within_steps() {
    let mut s = Ndf::new(
        ExpSin,
        0.0,
        &[1.0],
        SolverOptions::with_tolerances(1e-8, 1e-10),
    )
    .unwrap();
    let mut out = [0.0];
    let mut worst: f64 = 0.0;
    while s.t() < 5.0 {
        s.step().unwrap();
        let (a, b) = (s.t_previous(), s.t());
        for j in 0..=4 {
            let t = a + (b - a) * j as f64 / 4.0;
            s.interpolate_in_place(t, &mut out).unwrap();
            worst = worst.max((out[0] - t.sin().exp()).abs());
        }
    }
    assert!(worst < 2e-6, "worst interpolation error {worst:e}");
    assert!(matches!(
        s.interpolate_in_place(s.t() + 1.0, &mut out),
        Err(IntegratorError::InterpolationOutOfRange { .. })
    ));
}

#[test]
fn max_step_is_honoured() {
    let mut o = SolverOptions::default();
    o.max_step = 5e-4;
    let mut s = Ndf::new(StiffLinear, 0.0, &StiffLinear::X0, o.clone()).unwrap();
    while s.t() < 0.1 {
        s.step().unwrap();
        assert!(s.t() - s.t_previous() <= 5e-4 * (1.0 + 1e-12));
    }
    // Also with output times that are not multiples of the step.
    let mut s = Ndf::new(StiffLinear, 0.0, &StiffLinear::X0, o).unwrap();
    for i in 1..=100 {
        let t_out = i as f64 * 1.003e-3;
        s.set_stop_time(Some(t_out)).unwrap();
        while s.step().unwrap() != StepOutcome::ReachedStop {
            assert!(s.t() - s.t_previous() <= 5e-4 * (1.0 + 1e-9));
        }
        assert!(s.t() - s.t_previous() <= 5e-4 * (1.0 + 1e-9));
        assert_eq!(s.t(), t_out);
    }
}

/// The heat equation with a tridiagonal pattern selects faer's sparse LU at
/// n = 200 and matches the exact semi-discrete solution and the dense path.
#[test]
fn sparse_path_matches_exact_and_dense() {
    let heat = Heat1d {
        n: 200,
        diffusivity: 1.0,
        sink: 0.0,
    };
    let x0 = heat.x0();
    let ex = heat.exact(0.1);
    let mut results = Vec::new();
    for ls in [LinearSolverChoice::Auto, LinearSolverChoice::Dense] {
        let mut o = SolverOptions::with_tolerances(1e-6, 1e-9);
        o.linear_solver = ls;
        let mut s = Ndf::new(heat.clone(), 0.0, &x0, o).unwrap();
        assert_eq!(s.uses_sparse_lu(), ls == LinearSolverChoice::Auto);
        s.advance_to(0.1).unwrap();
        let err = s
            .state()
            .iter()
            .zip(&ex)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-5 * ex.iter().fold(0.0f64, |m, v| m.max(v.abs())),
            "{ls:?}: error {err:e}"
        );
        // Grouped finite differences: 3 colours, not 200 evaluations per Jacobian.
        let st = *s.stats();
        assert!(
            st.rhs_evals <= st.newton_iterations + 3 * st.jacobian_evals + 2,
            "{st:?}"
        );
        results.push(s.state().to_vec());
    }
    let d = results[0]
        .iter()
        .zip(&results[1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-10, "sparse and dense differ by {d:e}");
}

/// Plain BDF (kappa = 0) against NDF and the exact solution.
#[test]
fn bdf_variant_works() {
    let mut o = SolverOptions::with_tolerances(1e-7, 1e-10);
    o.ndf = false;
    let (y, _, _) = run(StiffLinear, &StiffLinear::X0, 5.0, o);
    let e = StiffLinear::exact(5.0);
    assert!((y[0] - e[0]).abs() < 1e-7 * 50.0);
}

/// The answers agree with diffsol's BDF on the stiff model problems.
#[test]
fn agrees_with_diffsol_bdf() {
    let rtol = 1e-7;
    let (y, _, _) = run(
        StiffLinear,
        &StiffLinear::X0,
        2.0,
        SolverOptions::with_tolerances(rtol, 1e-12),
    );
    let d = common::diffsol_bdf(&StiffLinear, &StiffLinear::X0, 2.0, rtol, &[1e-12, 1e-12]);
    for i in 0..2 {
        assert!(
            (y[i] - d.y[i]).abs() < 1e-6 * d.y[i].abs(),
            "{y:?} vs {:?}",
            d.y
        );
    }
    let osc = DampedOscillator::wheel_on_rail();
    let (y, _, _) = run(
        osc.clone(),
        &[0.0, 0.0],
        0.005,
        SolverOptions::with_tolerances(rtol, 1e-14),
    );
    let d = common::diffsol_bdf(&osc, &[0.0, 0.0], 0.005, rtol, &[1e-14, 1e-14]);
    assert!(
        (y[0] - d.y[0]).abs() < 1e-3 * osc.equilibrium().abs(),
        "{y:?} vs {:?}",
        d.y
    );
}

/// y' = -y that fails (recoverably) when a step reaches more than 0.01 past
/// the last accepted point inside (1, 1.2).
#[derive(Clone)]
struct Fussy {
    t_accepted: f64,
}

impl OdeProblem for Fussy {
    fn dim(&self) -> usize {
        1
    }
    fn rhs_in_place(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        if t > 1.0 && t < 1.2 && t - self.t_accepted > 0.01 {
            return Err(RhsError::Recoverable {
                reason: "contact search left the profile".into(),
            });
        }
        f[0] = -y[0];
        Ok(())
    }
    fn step_accepted(&mut self, t: f64, _x: &mut [f64]) -> Result<bool, RhsError> {
        self.t_accepted = t;
        Ok(false)
    }
}

#[test]
fn recoverable_rhs_failure_halves_the_step() {
    let (y, st, _) = run(
        Fussy { t_accepted: 0.0 },
        &[1.0],
        2.0,
        SolverOptions::with_tolerances(1e-6, 1e-9),
    );
    assert!(st.recoverable_rhs_failures > 0, "{st:?}");
    assert!((y[0] - (-2.0f64).exp()).abs() < 1e-5);
}

struct Blows;
impl OdeProblem for Blows {
    fn dim(&self) -> usize {
        3
    }
    fn rhs_in_place(&mut self, t: f64, y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = -y[0];
        f[1] = 1.0;
        f[2] = if t > 0.5 { f64::INFINITY } else { 0.0 };
        Ok(())
    }
}

struct Fatal;
impl OdeProblem for Fatal {
    fn dim(&self) -> usize {
        1
    }
    fn rhs_in_place(&mut self, t: f64, _y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        if t > 0.3 {
            return Err(RhsError::Fatal {
                reason: "derailment".into(),
            });
        }
        f[0] = 1.0;
        Ok(())
    }
}

#[test]
fn errors_are_typed() {
    let mut s = Ndf::new(Blows, 0.0, &[1.0, 0.0, 0.0], SolverOptions::default()).unwrap();
    match s.advance_to(1.0) {
        Err(IntegratorError::NonFiniteRhs { t, component, .. }) => {
            assert_eq!(component, 2);
            assert!(t > 0.5);
        }
        other => panic!("expected NonFiniteRhs, got {other:?}"),
    }
    let mut s = Ndf::new(Fatal, 0.0, &[0.0], SolverOptions::default()).unwrap();
    assert!(matches!(
        s.advance_to(1.0),
        Err(IntegratorError::Rhs {
            source: RhsError::Fatal { .. },
            ..
        })
    ));
    assert!(matches!(
        Ndf::new(StiffLinear, 0.0, &[1.0], SolverOptions::default()),
        Err(IntegratorError::DimensionMismatch { .. })
    ));
    let mut o = SolverOptions::default();
    o.max_order = 0;
    assert!(matches!(
        Ndf::new(StiffLinear, 0.0, &[1.0, 0.0], o),
        Err(IntegratorError::InvalidOptions {
            field: "max_order",
            ..
        })
    ));
}

/// Steps capped by `max_step` on a nonlinear, stiff chain (the bogie-target
/// shape): the Newton corrections accepted after one iteration on a
/// remembered rate (the over-resolved policy of `ndf.rs`) leave the answer
/// as accurate as a tight-tolerance reference allows at rtol 1e-3, and the
/// step costs close to one RHS evaluation.
#[test]
fn capped_steps_accept_first_corrections_without_losing_accuracy() {
    use integrators::test_models::SpringChain;
    let chain = SpringChain::bogie_like();
    let x0 = chain.x0();
    let (reference, _, _) = run(
        chain.clone(),
        &x0,
        0.2,
        SolverOptions::with_tolerances(1e-11, 1e-14),
    );
    let mut o = SolverOptions::default();
    o.max_step = 1e-4;
    let (y, st, _) = run(chain, &x0, 0.2, o);
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = y
        .iter()
        .zip(&reference)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    let per_step = st.rhs_evals as f64 / st.steps as f64;
    eprintln!("capped chain: relative error {err:e}, {per_step:.3} RHS/step, {st:?}");
    // Measured: 1.07e-4 (1.05 RHS/step); with the capped policy on every step
    // 9.6e-5 (1.44 RHS/step).
    assert!(err < 3e-4, "relative error {err:e} at rtol 1e-3 ({st:?})");
    assert!(
        per_step < 1.2,
        "{per_step} RHS evaluations per step ({st:?})"
    );
}

/// The stability-aware order choice reads the same modes from a sparse
/// finite-difference Jacobian (scattered into a dense matrix for its
/// eigenvalues) as from the analytic dense one: the lightly damped chain
/// (damping ratio about 0.03, modes up to 630 rad/s) at a 5 ms maximum step,
/// where orders 3-5 amplify its fast modes, behaves alike on both paths and
/// takes fewer rejected steps than without the stability analysis.
#[test]
fn stability_limits_from_sparse_and_dense_jacobians_agree() {
    use integrators::LinearSolverChoice;
    use integrators::test_models::SpringChain;
    let chain = SpringChain::bogie_like();
    let x0 = chain.x0();
    let mut o = SolverOptions::default();
    o.max_step = 5e-3;
    let (y_dense, st_dense, _) = run(chain.clone(), &x0, 2.0, o.clone());
    let mut sparse = chain.clone();
    sparse.analytic_jacobian = false;
    let mut os = o.clone();
    os.linear_solver = LinearSolverChoice::Sparse;
    let (y_sparse, st_sparse, _) = run(sparse, &x0, 2.0, os);
    let mut off = o.clone();
    off.stability_max_dim = 0;
    let (_, st_off, _) = run(chain, &x0, 2.0, off);
    eprintln!("dense {st_dense:?}\nsparse {st_sparse:?}\noff {st_off:?}");
    assert!(st_dense.stability_limits > 0 && st_sparse.stability_limits > 0);
    let (a, b) = (st_dense.steps as f64, st_sparse.steps as f64);
    assert!((a / b - 1.0).abs() < 0.05, "{a} vs {b} steps");
    assert!(
        st_dense.rejected_steps < st_off.rejected_steps,
        "{st_dense:?} vs {st_off:?}"
    );
    let scale = y_dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = y_dense
        .iter()
        .zip(&y_sparse)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(diff < 1e-2 * scale.max(1e-6), "{diff} vs scale {scale}");
}
