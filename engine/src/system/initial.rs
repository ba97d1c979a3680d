//! Consistent initialisation and quasi-static equilibrium (set-up only:
//! these allocate).

use integrators::OdeProblem;
use integrators::linalg::{lu_factor_in_place, lu_solve_in_place};

use super::{System, invalid};
use crate::error::EngineError;

impl System {
    /// Consistent initialisation at time `t0`: solves the dependent coordinates
    /// (Newton from the current values) and velocities of every cluster,
    /// evaluates accelerations and multipliers, stores them as the accepted
    /// step, and returns the integrator's initial state.
    pub fn initial_state(&mut self, t0: f64) -> Result<Vec<f64>, EngineError> {
        let mut x = vec![0.0; self.dim()];
        self.solve_clusters(t0, self.options.init_max_iter, false)?;
        self.state_from_coordinates_in_place(&mut x);
        let mut dx = vec![0.0; x.len()];
        // Internal states start at rest for the initial configuration.
        self.relax_states = true;
        let r = self.evaluate(t0, &x, &mut dx, false);
        self.relax_states = false;
        r?;
        x[2 * self.state_coords.len()..].copy_from_slice(&self.z);
        self.accept_current(t0);
        // The evaluation above was at exactly this state.
        self.notify_accepted(t0, &x, true)?;
        Ok(x)
    }

    /// Quasi-static equilibrium: adjusts the coordinates `coords` (global
    /// indices of independent coordinates, e.g. a frame's z, roll, pitch) so
    /// that their accelerations vanish at time `t` with the current
    /// velocities, by Newton's method with a finite-difference Jacobian
    /// (set-up only; allocates). Returns the final max-norm of those
    /// accelerations. Follow with [`Self::initial_state`].
    pub fn static_equilibrium(
        &mut self,
        t: f64,
        coords: &[usize],
        tol: f64,
        max_iter: usize,
    ) -> Result<f64, EngineError> {
        let nc = coords.len();
        if nc == 0 {
            return Ok(0.0);
        }
        let ns = self.state_coords.len();
        let pos: Vec<usize> = coords
            .iter()
            .map(|&g| {
                self.state_coords
                    .iter()
                    .position(|&c| c == g)
                    .ok_or_else(|| {
                        invalid(
                            format!("static equilibrium coordinate {g}"),
                            "is not an independent coordinate",
                        )
                    })
            })
            .collect::<Result<_, _>>()?;
        let mut x = vec![0.0; self.dim()];
        let mut dx = vec![0.0; self.dim()];
        self.solve_clusters(t, self.options.init_max_iter, false)?;
        self.state_from_coordinates_in_place(&mut x);
        // Internal states at rest for each trial configuration.
        let mut acc = |sys: &mut Self, x: &[f64], out: &mut Vec<f64>| -> Result<(), EngineError> {
            sys.relax_states = true;
            let r = sys.evaluate(t, x, &mut dx, false);
            sys.relax_states = false;
            r?;
            out.clear();
            out.extend(pos.iter().map(|&p| dx[ns + p]));
            Ok(())
        };
        let mut f = Vec::with_capacity(nc);
        let mut fp = Vec::with_capacity(nc);
        let mut jac = vec![0.0; nc * nc];
        let mut piv = vec![0; nc];
        for _ in 0..max_iter {
            acc(self, &x, &mut f)?;
            let norm = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if norm <= tol {
                break;
            }
            for (j, &pj) in pos.iter().enumerate() {
                let h = 1e-7 * (1.0 + x[pj].abs());
                let old = x[pj];
                x[pj] = old + h;
                acc(self, &x, &mut fp)?;
                x[pj] = old;
                for i in 0..nc {
                    jac[i + j * nc] = (fp[i] - f[i]) / h;
                }
            }
            if lu_factor_in_place(&mut jac, nc, &mut piv).is_err() {
                return Err(EngineError::Singular {
                    time: t,
                    constraint: "static equilibrium".into(),
                    what: "acceleration Jacobian".into(),
                });
            }
            let mut d: Vec<f64> = f.iter().map(|v| -v).collect();
            lu_solve_in_place(&jac, nc, &piv, &mut d);
            for (j, &pj) in pos.iter().enumerate() {
                x[pj] += d[j];
            }
        }
        acc(self, &x, &mut f)?;
        Ok(f.iter().fold(0.0f64, |a, v| a.max(v.abs())))
    }
}
