//! Add a custom force element to a model: a constant lateral wind force on a
//! body held by a bushing to the track, on the paper's R = 100 m track. The
//! stationary lateral deflection must be F / k_shear.
//!
//! `cargo run --release -p railkec --example custom_force`

use std::path::Path;

use engine::{
    BodyHandle, BodyWrenches, Bushing, BushingEnd, ElementFrame, EngineError, ForceContext,
    ForceElement, PrescribedCoordinate, RigidBody, SimulationOptions, SolverChoice, SystemBuilder,
};
use nalgebra::Vector3;

/// A force of `lateral_n` newtons along the track's lateral axis (+ left),
/// applied at the body's centre of mass.
struct Wind {
    body: BodyHandle,
    lateral_n: f64,
}

impl ForceElement for Wind {
    fn name(&self) -> &str {
        "wind"
    }
    /// The one body it acts on (the engine couples an element's bodies in
    /// the Jacobian's sparsity pattern).
    fn bodies(&self) -> &[BodyHandle] {
        std::slice::from_ref(&self.body)
    }
    fn add_forces_in_place(
        &mut self,
        ctx: &ForceContext,
        out: &mut BodyWrenches,
    ) -> Result<(), EngineError> {
        let f = ctx.kinematics(self.body).track_rotation * Vector3::new(0.0, self.lateral_n, 0.0);
        out.add_force_at_offset(self.body, &Vector3::zeros(), &f);
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/wheelset_r100.toml");
    let scenario = railkec::cmd::run::load(&file)?;
    let (k_shear, wind) = (1e6, 1000.0);
    let mut b = SystemBuilder::new(vehicle::scenario::build::track(&scenario)?);
    let h = b.add_body(
        RigidBody::new("mass", 1109.0, [605.9, 61.6, 605.9]),
        [0.0; 6],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    b.add_force(Bushing::new(
        "spring",
        h,
        Vector3::zeros(),
        BushingEnd::Track(Vector3::zeros()),
        ElementFrame::TrackAt(h),
        1e6,
        k_shear,
        2e4,
        2e4,
    ));
    b.add_force(Wind {
        body: h,
        lateral_n: wind,
    });
    b.add_constraint(PrescribedCoordinate::driving(h, 0.0, 1.0));
    let mut opts = SimulationOptions::new(
        3.0,
        0.01,
        integrators::SolverOptions::with_tolerances(1e-8, 1e-10),
    );
    opts.solver = SolverChoice::Ndf;
    let r = engine::simulate(b.build()?, &opts).map_err(|f| anyhow::anyhow!("{}", f.error))?;
    let y = *r
        .series
        .coordinate("mass.y")
        .expect("y")
        .last()
        .expect("rows");
    println!(
        "stationary lateral deflection {:.4} mm (F / k_shear = {:.4} mm)",
        y * 1e3,
        wind / k_shear * 1e3
    );
    Ok(())
}
