//! The published values this project validates against: J. L. Escalona et
//! al., "Analysis of the two-point wheel-rail contact scenario using the
//! knife-edge-equivalent contact constraint method" (the project's paper).
//! Their rails are LB.140-AREA, ours UIC60, so absolute values are compared
//! as behaviour; see `docs/assumptions.md`.

/// Paper Table 2 (left wheel; right symmetric).
pub mod table2 {
    /// Delta-bar-s, transition length at the forbidden area, mm.
    pub const FORBIDDEN_TRANSITION_MM: f64 = 1.00;
    /// Delta-hat-s, transition length to reach the forbidden area, mm.
    pub const APPROACH_TRANSITION_MM: f64 = 0.50;
    /// s_f^lk, flange contact at the equivalent wheel profile, mm.
    pub const S_F_LK_MM: f64 = -12.30;
    /// s_f^lw, flange contact at the real wheel profile, mm.
    pub const S_F_LW_MM: f64 = -50.64;
    /// s_t^lw, tread contact at the real wheel profile, mm.
    pub const S_T_LW_MM: f64 = -20.37;
    /// Lateral displacement of the tread-to-flange jump (Sect. 7.1), mm.
    pub const JUMP_Y_MM: f64 = 12.30;
}

/// Paper Sect. 7.2: the single wheelset's stationary state in the R = 100 m curve.
pub mod wheelset {
    /// Lateral displacement, mm.
    pub const Y_MM: f64 = -12.13;
    /// Vertical displacement z-bar from the reference position, mm.
    pub const ZBAR_MM: f64 = 0.22;
    /// Tread normal force on the outer (right) wheel, kN.
    pub const TREAD_FN_KN: f64 = 4.96;
    /// Flange normal force on the outer (right) wheel, kN.
    pub const FLANGE_FN_KN: f64 = 0.96;
    /// Resultant normal reaction on the outer (right) wheel, kN.
    pub const RESULTANT_FN_KN: f64 = 5.41;
    /// Moment error of the Eq. 12 split (Fig. 19), percent.
    pub const MOMENT_ERROR_PCT: f64 = 6.55;
}

/// Paper Table 4: stationary positions in the R = 1000 m curve,
/// `(body, [KEC, elastic-1, elastic-2] lateral mm, [..] yaw mrad)`.
pub const TABLE4: [(&str, [f64; 3], [f64; 3]); 3] = [
    (
        "front_wheelset",
        [-12.11, -12.11, -11.85],
        [-2.525, -2.395, -2.230],
    ),
    (
        "rear_wheelset",
        [-7.94, -9.26, -8.91],
        [-0.035, 0.195, 0.135],
    ),
    (
        "bogie_frame",
        [-9.08, -9.69, -9.35],
        [-1.155, -0.785, -0.810],
    ),
];

/// Paper Table 5: the 8 s bogie run, `[KEC, elastic-1, elastic-2]`.
pub mod table5 {
    /// Total simulation time (MATLAB R2016b, i7-7700K), s.
    pub const WALL_S: [f64; 3] = [73.7, 1033.3, 927.1];
    /// Number of contact constraint evaluations.
    pub const CONTACT_EVALS: [f64; 3] = [7.37e4, 1.973e6, 1.708e6];
    /// Elastic/KEC ratio of the total time (fastest elastic).
    pub const TIME_RATIO: f64 = 12.6;
    /// Elastic/KEC ratio of the contact evaluations.
    pub const EVAL_RATIO: f64 = 23.2;
}

/// Largest KEC vs elastic-1 differences of the paper's Table 4 over the
/// three bodies, `(lateral mm, yaw mrad)`: 1.32 mm (rear wheelset), 0.37 mrad
/// (bogie frame).
pub fn table4_max_kec_elastic1_difference() -> (f64, f64) {
    TABLE4
        .iter()
        .fold((0.0f64, 0.0f64), |(dy, dyaw), (_, y, yaw)| {
            (
                dy.max((y[0] - y[1]).abs()),
                dyaw.max((yaw[0] - yaw[1]).abs()),
            )
        })
}

#[cfg(test)]
mod tests {
    #[test]
    fn table4_differences_are_the_papers() {
        let (dy, dyaw) = super::table4_max_kec_elastic1_difference();
        assert!(
            (dy - 1.32).abs() < 1e-9 && (dyaw - 0.37).abs() < 1e-9,
            "{dy} {dyaw}"
        );
    }
}
