//! The scenario file schema (documented field by field in `docs/scenario.md`).
//!
//! A scenario describes a vehicle built from parts (rigid bodies, wheelsets,
//! suspension elements), a track, the contact model and the integrator. It is
//! read with [`crate::scenario::reader`], which collects every problem at
//! once; values here are in the file's units (mm, mrad, kN are named so) and
//! converted to SI by the model builder.

use std::path::{Path, PathBuf};

use wheel_rail::hertz::ElasticMaterial;

use super::reader::{Diagnostic, Document, Override, Range, Table};

/// A whole scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it was read from (relative paths inside are resolved against its folder).
    pub file: PathBuf,
    /// Short name (used in reports).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Simulated time, s.
    pub end_time_s: f64,
    /// Gravitational acceleration, m/s^2 (downward).
    pub gravity_m_s2: f64,
    /// Track.
    pub track: TrackSpec,
    /// Wheel and rail profiles and their placement (shared by all wheelsets).
    pub wheel_rail: WheelRailSpec,
    /// Contact model and its parameters.
    pub contact: ContactSpec,
    /// Bodies, in file order.
    pub bodies: Vec<BodySpec>,
    /// Suspension elements.
    pub suspensions: Vec<SuspensionSpec>,
    /// The train the file's vehicle is repeated into, if `[consist]` is
    /// given (then `bodies` and `suspensions` hold the whole train).
    pub consist: Option<ConsistSpec>,
    /// Prescribed motion.
    pub motion: MotionSpec,
    /// Integrator and its options.
    pub integrator: IntegratorSpec,
    /// Outputs.
    pub output: OutputSpec,
}

/// One track segment.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentSpec {
    /// Straight track.
    Tangent {
        /// Length, m.
        length_m: f64,
    },
    /// Clothoid: curvature and cant vary linearly from the previous segment's
    /// end values to the next segment's start values.
    Transition {
        /// Length, m.
        length_m: f64,
    },
    /// Circular curve.
    Curve {
        /// Length, m.
        length_m: f64,
        /// Radius, m (> 0).
        radius_m: f64,
        /// `true` for a left-hand curve (centre on +Y).
        left: bool,
        /// Superelevation (cant) of the outer rail, mm over the gauge.
        cant_mm: f64,
    },
}

/// Track description.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSpec {
    /// Segments in order.
    pub segments: Vec<SegmentSpec>,
    /// Optional irregularity file (CSV), resolved against the scenario's folder.
    pub irregularities: Option<PathBuf>,
}

/// A profile reference: a built-in name or a file.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileSpec {
    /// Built-in name (`s1002`, `uic60`) or a file path.
    pub source: String,
    /// Whether z in the file points down (the SIMPACK/CONTACT convention);
    /// `None` leaves it to the file's header.
    pub z_down: Option<bool>,
    /// Length unit of the file, `mm` or `m`; `None` leaves it to the file's header.
    pub units: Option<String>,
}

/// Profiles and their placement in the track cross-section.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelRailSpec {
    /// Wheel profile.
    pub wheel: ProfileSpec,
    /// Rail profile.
    pub rail: ProfileSpec,
    /// Nominal rolling radius r0, mm.
    pub r0_mm: f64,
    /// Back-to-back distance of the wheels, mm.
    pub back_to_back_mm: f64,
    /// Flange-back position in the wheel profile's own coordinate, mm.
    pub flange_back_mm: f64,
    /// Track gauge, mm.
    pub gauge_mm: f64,
    /// Depth below the rail top at which the gauge is measured, mm.
    pub gauge_depth_mm: f64,
    /// Rail inclination 1:N (N, e.g. 40); 0 means upright rails.
    pub rail_cant_1_in: f64,
}

/// Which contact model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMethod {
    /// Knife-edge equivalent contact constraints (the paper's method).
    Kec,
    /// 3D elastic contact with the paper's Eq. 14.
    Elastic,
}

/// Contact model parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSpec {
    /// The method.
    pub method: ContactMethod,
    /// The preset name as written (`kec`, `elastic-1`, `elastic-2`, `elastic`).
    pub preset: String,
    /// KEC transition length at the forbidden area (Table 2, Delta-bar-s), mm.
    pub kec_forbidden_transition_mm: f64,
    /// KEC transition length to reach the forbidden area (Table 2, Delta-hat-s), mm.
    pub kec_approach_transition_mm: f64,
    /// KEC Delta-bar-s of jumps on the tread (both points below 15 deg), mm;
    /// NaN: the same as every jump's (`kec_forbidden_transition_mm`).
    pub kec_tread_forbidden_transition_mm: f64,
    /// KEC Delta-hat-s of jumps on the tread, mm; NaN: the same as every jump's.
    pub kec_tread_approach_transition_mm: f64,
    /// Eq. 14 stiffness k_h, N/m^1.5.
    pub k_h: f64,
    /// Eq. 14 damping c_h, N s/m^2.
    pub c_h: f64,
    /// Polach: static friction coefficient mu0 (-).
    pub mu0: f64,
    /// Polach 2005: ratio of limit friction at infinite slip velocity to mu0, A (-).
    pub polach_a: f64,
    /// Polach 2005: exponential friction decrease rate B, s/m.
    pub polach_b_s_per_m: f64,
    /// Polach 2005: reduction factor in the area of adhesion kA (-).
    pub polach_ka: f64,
    /// Polach 2005: reduction factor in the area of slip kS (-).
    pub polach_ks: f64,
    /// Young's modulus of wheel and rail, GPa.
    pub young_gpa: f64,
    /// Poisson's ratio of wheel and rail (-).
    pub poisson: f64,
    /// KEC: full rounding length 2h of every slope kink of the equivalent
    /// profile f^k, mm (0 disables the rounding).
    pub kec_kink_rounding_mm: f64,
    /// KEC: whether the regularisation zones are clipped at the centred
    /// position (the tread jump near y = 0).
    pub kec_clip_at_centre: bool,
    /// KEC: jump recognition threshold on the real wheel contact coordinate
    /// between neighbouring table samples, mm.
    pub kec_jump_threshold_mm: f64,
    /// KEC: tension of a wheel's vertical reaction (the constraint's
    /// multipliers) at which the wheel lifts off (its constraint rows are
    /// released until it lands), kN.
    pub kec_lift_off_kn: f64,
    /// KEC: coefficient of restitution of a lifted wheel's landing (0 =
    /// plastic).
    pub kec_landing_restitution: f64,
    /// KEC: how a two-point zone's normal force is shared between tread and
    /// flange (`paper` = Eq. 11/12, `reaction`).
    pub kec_split: contact_kec::TwoPointSplit,
    /// Both models: floor on the Hertz lateral relative curvature
    /// B = (k_wheel + k_rail) / 2, 1/m.
    pub hertz_min_b_per_m: f64,
    /// Both models: smallest rolling speed used to normalise creepages, m/s.
    pub min_speed_m_s: f64,
    /// Elastic: the contact search's rescan interval
    /// ([`contact_elastic::SearchSettings::rescan_interval`]): 0 = a full
    /// coarse scan at every evaluation; N > 0 = warm start from the last
    /// accepted step, a full scan at least every N accepted steps (default
    /// [`crate::contact::ELASTIC_RESCAN_INTERVAL`], 200).
    pub elastic_rescan_interval: u32,
}

/// Kind of body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// A wheelset in contact with the rails (uses `[wheel_rail]` and `[contact]`).
    Wheelset,
    /// A rigid body (bogie frame, car body, ...).
    Rigid,
}

/// One body.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySpec {
    /// Unique name (used in outputs, e.g. `front_wheelset`).
    pub name: String,
    /// Kind.
    pub kind: BodyKind,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia about body x (roll), y (pitch), z (yaw), kg m^2.
    pub inertia_kg_m2: [f64; 3],
    /// Longitudinal position of the centre of mass ahead of the vehicle reference, m.
    pub x_m: f64,
    /// Height of the centre of mass above the plane of the rail tops, m
    /// (wheelsets: defaults to r0).
    pub height_m: f64,
    /// Initial lateral displacement (track frame, + left), mm.
    pub y_mm: f64,
    /// Initial yaw angle, mrad.
    pub yaw_mrad: f64,
}

/// One suspension element between `body1` and `body2` (a body, or `track`
/// for the track frame at body1's arc length). On a wheelset, points and
/// axes are in its non-rotating axle-box frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SuspensionSpec {
    /// Name (used in outputs).
    pub name: String,
    /// First body.
    pub body1: String,
    /// Attachment point in body1's frame, m (unused by an anti-roll bar).
    pub point1_m: [f64; 3],
    /// Second body, or `track` for the track frame at body1's arc length.
    pub body2: String,
    /// Attachment point in body2's frame (or the track frame), m.
    pub point2_m: [f64; 3],
    /// The element and its parameters.
    pub element: ElementSpec,
}

/// Element axes in body1's frame: columns x, y, z (orthonormal, right-handed).
pub type AxesSpec = [[f64; 3]; 3];

/// The kind of a suspension element and its parameters (file units).
#[derive(Debug, Clone, PartialEq)]
pub enum ElementSpec {
    /// Six-component linear bushing.
    Bushing(BushingSpec),
    /// Spring in series with a damper along the line between the points (Maxwell element).
    SeriesSpringDamper {
        /// Series stiffness, N/m (> 0).
        k_n_per_m: f64,
        /// Damping, N s/m (> 0).
        c_n_s_per_m: f64,
    },
    /// Clearance and nonlinear stop along one axis.
    BumpStop {
        /// Unit direction in body1's frame.
        axis: [f64; 3],
        /// Points (deflection mm, force kN): free to the first, monotone.
        table_mm_kn: Vec<[f64; 2]>,
        /// `both`, `positive` or `negative`.
        sides: String,
    },
    /// Torsion spring-damper about the element x axis between two frames.
    AntiRollBar {
        /// Torsional stiffness, N m/rad.
        k_n_m_per_rad: f64,
        /// Torsional damping, N m s/rad.
        c_n_m_s_per_rad: f64,
        /// Element axes (x is the torsion axis).
        axes: AxesSpec,
    },
    /// Rod with ball joints: axial spring-damper between the points.
    TractionLink {
        /// Axial stiffness, N/m.
        k_n_per_m: f64,
        /// Axial damping, N s/m.
        c_n_s_per_m: f64,
        /// Free length, m (from `free_length_mm`, or the design distance of the points).
        free_length_m: f64,
    },
}

/// A six-component bushing in element axes (x, y, z; roll, pitch, yaw).
#[derive(Debug, Clone, PartialEq)]
pub struct BushingSpec {
    /// Stiffness along x, y, z, N/m.
    pub k_n_per_m: [f64; 3],
    /// Damping along x, y, z, N s/m.
    pub c_n_s_per_m: [f64; 3],
    /// Rotational stiffness about x, y, z, N m/rad.
    pub k_rot_n_m_per_rad: [f64; 3],
    /// Rotational damping about x, y, z, N m s/rad.
    pub c_rot_n_m_s_per_rad: [f64; 3],
    /// Element axes in body1's frame.
    pub axes: AxesSpec,
    /// Force on body1 at zero deflection (element axes), kN: the static load
    /// at the design position.
    pub preload_kn: [f64; 3],
    /// Relative displacement of point2 from point1 at which the spring force
    /// is zero (element axes), mm: the free position.
    pub free_offset_mm: [f64; 3],
    /// `paper` (the original bushing law) or `consistent` (frame-rotation
    /// terms included: exactly conservative and moment-balanced).
    pub formulation: String,
}

/// A train of `count` copies of the file's vehicle (its bodies and
/// suspension elements), each `spacing_m` behind the previous one and
/// coupled to it by a bushing.
#[derive(Debug, Clone, PartialEq)]
pub struct ConsistSpec {
    /// Number of vehicles (1..=1000).
    pub count: usize,
    /// Distance between the reference points of consecutive vehicles, m.
    pub spacing_m: f64,
    /// The coupler between consecutive vehicles.
    pub coupler: CouplerSpec,
}

/// The coupler between vehicle k and k+1: a bushing from `rear_body` of
/// vehicle k to `front_body` of vehicle k+1, attached at the midpoint
/// between the two vehicles' reference points at `height_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplerSpec {
    /// Body (of the file's vehicle) at the rear of each vehicle.
    pub rear_body: String,
    /// Body at the front of each vehicle.
    pub front_body: String,
    /// Height of the coupling point above the rail tops, m.
    pub height_m: f64,
    /// Axial direction in the rear body's frame: `x`, `y` or `z`.
    pub axis: char,
    /// Axial stiffness, N/m.
    pub k_axial_n_per_m: f64,
    /// Shear stiffness, N/m.
    pub k_shear_n_per_m: f64,
    /// Axial damping, N s/m.
    pub c_axial_n_s_per_m: f64,
    /// Shear damping, N s/m.
    pub c_shear_n_s_per_m: f64,
}

/// Prescribed motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSpec {
    /// Constant forward speed, m/s (> 0).
    pub speed_m_s: f64,
    /// Which bodies get the driving constraint s = s0 + V t: `wheelsets`, `all` or `none`.
    pub drive: String,
    /// Arc length of the vehicle reference at t = 0, m (body i starts at start_s_m + x_m).
    pub start_s_m: f64,
}

/// Integrator choice and options.
#[derive(Debug, Clone, PartialEq)]
pub struct IntegratorSpec {
    /// `ndf` (ode15s default), `bdf`, or `dopri5`.
    pub method: String,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Maximum step, s.
    pub max_step_s: f64,
    /// Maximum order (1..5) for NDF/BDF.
    pub max_order: usize,
    /// Initial step, s (automatic when absent).
    pub initial_step_s: Option<f64>,
}

/// Output options.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSpec {
    /// Output interval of the time series, s.
    pub interval_s: f64,
    /// Whether PNG plots are drawn.
    pub plots: bool,
    /// Averaging window at the end of the run for `summary.json`'s stationary values, s.
    pub summary_window_s: f64,
}

/// Reads and validates a scenario file, returning every problem at once.
pub fn read_scenario(path: &Path) -> Result<Scenario, Vec<Diagnostic>> {
    read_scenario_with(path, &[])
}

/// As [`read_scenario`] with `overrides` applied to the file's values before
/// validation (so a command-line `--end-time` or a sweep's value is checked
/// exactly as the file's own).
pub fn read_scenario_with(
    path: &Path,
    overrides: &[Override],
) -> Result<Scenario, Vec<Diagnostic>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        vec![Diagnostic {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
            field: "(file)".to_string(),
            message: format!("cannot read: {e}"),
        }]
    })?;
    parse_scenario_with(path, &text, overrides)
}

/// Parses and validates scenario text (`path` names it in messages and
/// anchors relative file names).
pub fn parse_scenario(path: &Path, text: &str) -> Result<Scenario, Vec<Diagnostic>> {
    parse_scenario_with(path, text, &[])
}

/// As [`parse_scenario`] with `overrides` applied first.
pub fn parse_scenario_with(
    path: &Path,
    text: &str,
    overrides: &[Override],
) -> Result<Scenario, Vec<Diagnostic>> {
    let doc = Document::parse_with(path, text, overrides)?;
    let scenario = {
        let root = doc.root();
        let s = read_root(&doc, &root);
        root.finish();
        s
    };
    if doc.has_errors() {
        Err(doc.into_diagnostics())
    } else {
        Ok(scenario)
    }
}

fn read_root(doc: &Document<'_>, root: &Table<'_, '_>) -> Scenario {
    let (name, description, end_time_s, gravity_m_s2) = match root.table_opt("scenario") {
        Some(t) => {
            let v = (
                t.str_req("name", "a short scenario name"),
                t.str_opt("description").unwrap_or_default(),
                t.f64_req("end_time_s", "the simulated time in s", Range::Positive),
                t.f64_or("gravity_m_s2", 9.81, Range::NonNegative),
            );
            t.finish();
            v
        }
        None => {
            root.report("scenario", "missing [scenario] table (name, end_time_s)");
            (String::new(), String::new(), f64::NAN, 9.81)
        }
    };
    let track = read_track(doc, root);
    let wheel_rail = read_wheel_rail(root);
    let contact = read_contact(root);
    let bodies = read_bodies(root, &wheel_rail);
    let suspensions = read_suspensions(root, &bodies);
    let (consist, bodies, suspensions) = read_consist(root, bodies, suspensions);
    let motion = match root.table_opt("motion") {
        Some(t) => {
            let m = MotionSpec {
                speed_m_s: t.f64_req("speed_m_s", "the forward speed in m/s", Range::Positive),
                drive: t.choice_or("drive", "wheelsets", &["wheelsets", "all", "none"]),
                start_s_m: t.f64_or("start_s_m", 0.0, Range::NonNegative),
            };
            t.finish();
            m
        }
        None => {
            root.report("motion", "missing [motion] table (speed_m_s)");
            MotionSpec {
                speed_m_s: f64::NAN,
                drive: "wheelsets".into(),
                start_s_m: 0.0,
            }
        }
    };
    let integrator = {
        let t = root.table_opt("integrator");
        let get = |f: &dyn Fn(&Table<'_, '_>) -> f64, d: f64| t.as_ref().map_or(d, f);
        let spec = IntegratorSpec {
            method: t.as_ref().map_or("ndf".into(), |t| {
                t.choice_or("method", "ndf", &["ndf", "bdf", "dopri5"])
            }),
            rtol: get(&|t| t.f64_or("rtol", 1e-3, Range::Within(1e-14, 0.5)), 1e-3),
            atol: get(&|t| t.f64_or("atol", 1e-6, Range::Positive), 1e-6),
            max_step_s: get(&|t| t.f64_or("max_step_s", 5e-4, Range::Positive), 5e-4),
            max_order: t.as_ref().map_or(5, |t| t.usize_or("max_order", 5, 1, 5)),
            initial_step_s: t
                .as_ref()
                .and_then(|t| t.f64_opt("initial_step_s", Range::Positive)),
        };
        if let Some(t) = &t {
            t.finish();
        }
        spec
    };
    let output = {
        let t = root.table_opt("output");
        let spec = OutputSpec {
            interval_s: t
                .as_ref()
                .map_or(0.01, |t| t.f64_or("interval_s", 0.01, Range::Positive)),
            plots: t.as_ref().is_none_or(|t| t.bool_or("plots", true)),
            summary_window_s: t
                .as_ref()
                .map_or(1.0, |t| t.f64_or("summary_window_s", 1.0, Range::Positive)),
        };
        if let Some(t) = &t {
            t.finish();
        }
        spec
    };
    let track_length: f64 = track
        .segments
        .iter()
        .map(|s| match s {
            SegmentSpec::Tangent { length_m }
            | SegmentSpec::Transition { length_m }
            | SegmentSpec::Curve { length_m, .. } => *length_m,
        })
        .sum();
    for b in &bodies {
        let s0 = motion.start_s_m + b.x_m;
        let s_end = s0 + motion.speed_m_s * end_time_s;
        if s0 < 0.0 {
            root.report(
                "motion",
                format!("body \"{}\" starts at s = {s0} m, before the track begins (raise motion.start_s_m)", b.name),
            );
        } else if s_end.is_finite() && track_length > 0.0 && s_end > track_length {
            root.report(
                "track",
                format!(
                    "body \"{}\" would reach s = {s_end:.1} m by end_time_s but the track is {track_length:.1} m long",
                    b.name
                ),
            );
        }
    }
    // A window longer than the run averages the whole run (a shortened run,
    // `--end-time`, keeps the file's window this way).
    let mut output = output;
    if end_time_s.is_finite() && output.summary_window_s > end_time_s {
        output.summary_window_s = end_time_s;
    }
    Scenario {
        file: doc.file().to_path_buf(),
        name,
        description,
        end_time_s,
        gravity_m_s2,
        track,
        wheel_rail,
        contact,
        bodies,
        suspensions,
        consist,
        motion,
        integrator,
        output,
    }
}

fn resolve(doc: &Document<'_>, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        doc.file().parent().unwrap_or(Path::new(".")).join(p)
    }
}

fn read_track(doc: &Document<'_>, root: &Table<'_, '_>) -> TrackSpec {
    let Some(t) = root.table_opt("track") else {
        root.report(
            "track",
            "missing [track] table with [[track.segment]] entries",
        );
        return TrackSpec {
            segments: Vec::new(),
            irregularities: None,
        };
    };
    let mut segments = Vec::new();
    let segs = t.tables("segment");
    if segs.is_empty() {
        t.report(
            "segment",
            "missing; expected at least one [[track.segment]]",
        );
    }
    for s in &segs {
        let kind = s.choice_or("type", "", &["tangent", "transition", "curve"]);
        let length_m = s.f64_req("length_m", "the segment length in m", Range::Positive);
        match kind.as_str() {
            "tangent" => segments.push(SegmentSpec::Tangent { length_m }),
            "transition" => segments.push(SegmentSpec::Transition { length_m }),
            "curve" => {
                let radius_m = s.f64_req("radius_m", "the curve radius in m", Range::Positive);
                let dir = s.choice_or("direction", "left", &["left", "right"]);
                let cant_mm = s.f64_or("cant_mm", 0.0, Range::Within(-250.0, 250.0));
                segments.push(SegmentSpec::Curve {
                    length_m,
                    radius_m,
                    left: dir == "left",
                    cant_mm,
                });
            }
            _ => {
                if !s.has("type") {
                    s.report(
                        "type",
                        "missing; expected \"tangent\", \"transition\" or \"curve\"",
                    );
                }
            }
        }
        s.finish();
    }
    // A transition joins two segments: it may not be first or last, nor follow another.
    for (i, seg) in segments.iter().enumerate() {
        if matches!(seg, SegmentSpec::Transition { .. }) {
            let ok_prev = i > 0 && !matches!(segments[i - 1], SegmentSpec::Transition { .. });
            let ok_next = i + 1 < segments.len()
                && !matches!(segments[i + 1], SegmentSpec::Transition { .. });
            if !(ok_prev && ok_next) {
                segs[i].report(
                    "type",
                    "a transition must lie between two non-transition segments (its curvature runs from the previous segment's to the next one's)",
                );
            }
        }
    }
    let irregularities = t.str_opt("irregularities").map(|p| {
        let path = resolve(doc, &p);
        if !path.exists() {
            t.report(
                "irregularities",
                format!("file {} does not exist", path.display()),
            );
        }
        path
    });
    t.finish();
    TrackSpec {
        segments,
        irregularities,
    }
}

fn read_profile(t: &Table<'_, '_>, key: &'static str, default: &str) -> ProfileSpec {
    let (zkey, ukey): (&'static str, &'static str) = match key {
        "wheel" => ("wheel_z", "wheel_units"),
        _ => ("rail_z", "rail_units"),
    };
    ProfileSpec {
        source: t.str_opt(key).unwrap_or_else(|| default.to_string()),
        z_down: t
            .has(zkey)
            .then(|| t.choice_or(zkey, "down", &["down", "up"]) == "down"),
        units: t.has(ukey).then(|| t.choice_or(ukey, "mm", &["mm", "m"])),
    }
}

fn read_wheel_rail(root: &Table<'_, '_>) -> WheelRailSpec {
    let t = root.table_opt("wheel_rail");
    let d = |key: &'static str, default: f64, r: Range| {
        t.as_ref().map_or(default, |t| t.f64_or(key, default, r))
    };
    let default_profile = |s: &str| ProfileSpec {
        source: s.to_string(),
        z_down: None,
        units: None,
    };
    let spec = WheelRailSpec {
        wheel: t.as_ref().map_or(default_profile("s1002"), |t| {
            read_profile(t, "wheel", "s1002")
        }),
        rail: t.as_ref().map_or(default_profile("uic60"), |t| {
            read_profile(t, "rail", "uic60")
        }),
        r0_mm: d("r0_mm", 460.0, Range::Within(100.0, 1000.0)),
        back_to_back_mm: d("back_to_back_mm", 1360.0, Range::Within(500.0, 2000.0)),
        flange_back_mm: d("flange_back_mm", -70.0, Range::Within(-200.0, 0.0)),
        gauge_mm: d("gauge_mm", 1435.0, Range::Within(500.0, 2000.0)),
        gauge_depth_mm: d("gauge_depth_mm", 14.0, Range::Within(0.0, 30.0)),
        rail_cant_1_in: d("rail_cant_1_in", 40.0, Range::NonNegative),
    };
    if let Some(t) = &t {
        t.finish();
    }
    spec
}

/// The `[contact]` defaults (KEC, Table 2 lengths, Polach 2000 with mu = 0.3, steel).
pub fn default_contact() -> ContactSpec {
    ContactSpec {
        method: ContactMethod::Kec,
        preset: "kec".into(),
        kec_forbidden_transition_mm: 1.0,
        kec_approach_transition_mm: 0.5,
        kec_tread_forbidden_transition_mm: f64::NAN,
        kec_tread_approach_transition_mm: f64::NAN,
        k_h: f64::NAN,
        c_h: f64::NAN,
        mu0: 0.3,
        polach_a: 1.0,
        polach_b_s_per_m: 0.0,
        polach_ka: 1.0,
        polach_ks: 1.0,
        young_gpa: ElasticMaterial::STEEL.youngs_modulus * 1e-9,
        poisson: ElasticMaterial::STEEL.poisson_ratio,
        kec_kink_rounding_mm: 1.0,
        kec_clip_at_centre: true,
        kec_jump_threshold_mm: 0.5,
        kec_lift_off_kn: 0.5,
        kec_landing_restitution: 0.0,
        kec_split: contact_kec::TwoPointSplit::Paper,
        hertz_min_b_per_m: 1.0,
        min_speed_m_s: 0.1,
        elastic_rescan_interval: crate::contact::ELASTIC_RESCAN_INTERVAL,
    }
}

fn read_contact(root: &Table<'_, '_>) -> ContactSpec {
    let t = root.table_opt("contact");
    let preset = t.as_ref().map_or("kec".to_string(), |t| {
        t.choice_or(
            "method",
            "kec",
            &["kec", "elastic-1", "elastic-2", "elastic"],
        )
    });
    let method = if preset == "kec" {
        ContactMethod::Kec
    } else {
        ContactMethod::Elastic
    };
    // Paper Table 3 presets (one definition: contact_elastic::NormalLaw).
    let (pk, pc) = contact_elastic::NormalLaw::preset(&preset)
        .map_or((f64::NAN, f64::NAN), |n| (n.k_h, n.c_h));
    let f = |key: &'static str, default: f64, r: Range| {
        t.as_ref().map_or(default, |t| t.f64_or(key, default, r))
    };
    // The presets set Table 3's values; the file's k_h and c_h are checked
    // always and used with method = "elastic" only.
    let (k_h, c_h) = (
        f("k_h", pk, Range::Positive),
        f("c_h", pc, Range::NonNegative),
    );
    let (k_h, c_h) = if pk.is_nan() { (k_h, c_h) } else { (pk, pc) };
    if preset == "elastic"
        && (k_h.is_nan() || c_h.is_nan())
        && let Some(t) = &t
    {
        t.report(
            "method",
            "method \"elastic\" needs k_h (N/m^1.5) and c_h (N s/m^2); or use \"elastic-1\"/\"elastic-2\" (paper Table 3)",
        );
    }
    let (tread_bar, tread_hat) = (
        f(
            "tread_forbidden_transition_mm",
            f64::NAN,
            Range::Within(0.0, 10.0),
        ),
        f(
            "tread_approach_transition_mm",
            f64::NAN,
            Range::Within(0.0, 10.0),
        ),
    );
    if tread_bar.is_nan() != tread_hat.is_nan()
        && let Some(t) = &t
    {
        t.report(
            if tread_bar.is_nan() {
                "tread_forbidden_transition_mm"
            } else {
                "tread_approach_transition_mm"
            },
            "tread_forbidden_transition_mm and tread_approach_transition_mm (mm) go together: give both or neither",
        );
    }
    let spec = ContactSpec {
        method,
        preset: preset.clone(),
        kec_forbidden_transition_mm: f("forbidden_transition_mm", 1.0, Range::Within(0.0, 10.0)),
        kec_approach_transition_mm: f("approach_transition_mm", 0.5, Range::Within(0.0, 10.0)),
        kec_tread_forbidden_transition_mm: tread_bar,
        kec_tread_approach_transition_mm: tread_hat,
        k_h,
        c_h,
        mu0: f("friction", 0.3, Range::PositiveAtMost(2.0)),
        polach_a: f("polach_a", 1.0, Range::PositiveAtMost(1.0)),
        polach_b_s_per_m: f("polach_b_s_per_m", 0.0, Range::NonNegative),
        polach_ka: f("polach_ka", 1.00, Range::PositiveAtMost(10.0)),
        polach_ks: f("polach_ks", 1.0, Range::PositiveAtMost(10.0)),
        young_gpa: f(
            "young_gpa",
            ElasticMaterial::STEEL.youngs_modulus * 1e-9,
            Range::Positive,
        ),
        poisson: f(
            "poisson",
            ElasticMaterial::STEEL.poisson_ratio,
            Range::Within(0.0, 0.49),
        ),
        kec_kink_rounding_mm: f("kink_rounding_mm", 1.0, Range::Within(0.0, 10.0)),
        kec_clip_at_centre: t.as_ref().is_none_or(|t| t.bool_or("clip_at_centre", true)),
        kec_jump_threshold_mm: f("jump_threshold_mm", 0.5, Range::Within(0.01, 10.0)),
        kec_lift_off_kn: f("lift_off_kn", 0.5, Range::NonNegative),
        kec_landing_restitution: f("landing_restitution", 0.0, Range::Within(0.0, 1.0)),
        kec_split: match t
            .as_ref()
            .map_or("paper".to_string(), |t| {
                t.choice_or("split", "paper", &["paper", "reaction"])
            })
            .as_str()
        {
            "reaction" => contact_kec::TwoPointSplit::Reaction,
            _ => contact_kec::TwoPointSplit::Paper,
        },
        hertz_min_b_per_m: f("hertz_min_b_per_m", 1.0, Range::Positive),
        min_speed_m_s: f("min_speed_m_s", 0.1, Range::Positive),
        elastic_rescan_interval: {
            let d = crate::contact::ELASTIC_RESCAN_INTERVAL;
            t.as_ref().map_or(d as usize, |t| {
                t.usize_or("rescan_interval", d as usize, 0, 1_000_000)
            }) as u32
        },
    };
    if let Some(t) = &t {
        t.finish();
    }
    spec
}

fn read_bodies(root: &Table<'_, '_>, wr: &WheelRailSpec) -> Vec<BodySpec> {
    let tables = root.tables("body");
    if tables.is_empty() {
        root.report(
            "body",
            "missing; expected at least one [[body]] (a wheelset)",
        );
    }
    let mut out: Vec<BodySpec> = Vec::new();
    for t in &tables {
        let name = t.str_req("name", "a unique body name");
        if out.iter().any(|b| b.name == name) {
            t.report("name", format!("duplicate body name \"{name}\""));
        }
        if name == "track" {
            t.report("name", "\"track\" is reserved for the track frame");
        }
        let kind = match t
            .choice_or("type", "rigid", &["wheelset", "rigid"])
            .as_str()
        {
            "wheelset" => BodyKind::Wheelset,
            _ => BodyKind::Rigid,
        };
        let default_height = if kind == BodyKind::Wheelset {
            wr.r0_mm * 1e-3
        } else {
            f64::NAN
        };
        let height_m = if kind == BodyKind::Rigid {
            t.f64_req(
                "height_m",
                "the centre-of-mass height above the rail tops in m",
                Range::Positive,
            )
        } else {
            t.f64_or("height_m", default_height, Range::Positive)
        };
        out.push(BodySpec {
            name,
            kind,
            mass_kg: t.f64_req("mass_kg", "the mass in kg", Range::Positive),
            inertia_kg_m2: t.vec_req("inertia_kg_m2", "[Ix, Iy, Iz] in kg m^2", Range::Positive),
            x_m: t.f64_or("x_m", 0.0, Range::Any),
            height_m,
            y_mm: t.f64_or("y_mm", 0.0, Range::Within(-50.0, 50.0)),
            yaw_mrad: t.f64_or("yaw_mrad", 0.0, Range::Within(-100.0, 100.0)),
        });
        t.finish();
    }
    if !tables.is_empty() && !out.iter().any(|b| b.kind == BodyKind::Wheelset) {
        root.report(
            "body",
            "no body has type = \"wheelset\"; a vehicle needs at least one",
        );
    }
    out
}

/// Element axes from `x_axis`/`z_axis` (unit, orthogonal; y = z x x) or
/// `rotation_deg = [roll, pitch, yaw]` (`Rz(yaw) Rx(roll) Ry(pitch)`, like a
/// body's angles); identity when none is given.
fn read_axes(t: &Table<'_, '_>) -> AxesSpec {
    let has_vectors = t.has("x_axis") || t.has("z_axis");
    if let Some(r) = t
        .has("rotation_deg")
        .then(|| t.vec_or("rotation_deg", [0.0; 3], Range::Within(-360.0, 360.0)))
    {
        if has_vectors {
            t.report(
                "rotation_deg",
                "give either rotation_deg or x_axis/z_axis, not both",
            );
        }
        let m = engine::body::relative_rotation(
            r[0].to_radians(),
            r[1].to_radians(),
            r[2].to_radians(),
        );
        return std::array::from_fn(|j| std::array::from_fn(|i| m[(i, j)]));
    }
    let x = t.direction_or("x_axis", [1.0, 0.0, 0.0]);
    let z = t.direction_or("z_axis", [0.0, 0.0, 1.0]);
    let dot = x[0] * z[0] + x[1] * z[1] + x[2] * z[2];
    if dot.abs() > 1e-6 {
        t.report(
            if t.has("z_axis") { "z_axis" } else { "x_axis" },
            format!("x_axis {x:?} and z_axis {z:?} are not orthogonal (dot product {dot})"),
        );
    }
    let y = [
        z[1] * x[2] - z[2] * x[1],
        z[2] * x[0] - z[0] * x[2],
        z[0] * x[1] - z[1] * x[0],
    ];
    [x, y, z]
}

/// Design position of a point (vehicle frame on straight track, m): the
/// body's `(x_m, 0, height_m)` plus the point, or for the track the point
/// at body1's `x_m`.
fn design_point(bodies: &[BodySpec], body: &str, body1: &str, p: [f64; 3]) -> Option<[f64; 3]> {
    let pos = |name: &str| bodies.iter().find(|b| b.name == name);
    if body == "track" {
        let b1 = pos(body1)?;
        Some([b1.x_m + p[0], p[1], p[2]])
    } else {
        let b = pos(body)?;
        Some([b.x_m + p[0], p[1], b.height_m + p[2]])
    }
}

fn read_suspensions(root: &Table<'_, '_>, bodies: &[BodySpec]) -> Vec<SuspensionSpec> {
    let mut out = Vec::new();
    let names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
    let candidates: Vec<&str> = names.iter().copied().chain(["track"]).collect();
    for t in root.tables("suspension") {
        let check_body = |key: &'static str| {
            let n = t.str_req(key, "a body name or \"track\"");
            if !n.is_empty() && n != "track" && !names.contains(&n.as_str()) {
                let hint = super::reader::nearest(&n, &candidates)
                    .map(|x| format!(" (did you mean \"{x}\"?)"))
                    .unwrap_or_default();
                t.report(key, format!("no body named \"{n}\"{hint}"));
            }
            n
        };
        let kind = t.choice_or(
            "type",
            "bushing",
            &[
                "bushing",
                "series_spring_damper",
                "bump_stop",
                "anti_roll_bar",
                "traction_link",
            ],
        );
        let body1 = check_body("body1");
        let body2 = check_body("body2");
        if body1 == "track" {
            t.report("body1", "body1 must be a body; put \"track\" in body2");
        }
        if !body1.is_empty() && body1 == body2 {
            t.report("body2", "body2 is the same as body1");
        }
        let name = t
            .str_opt("name")
            .unwrap_or_else(|| format!("suspension{}", out.len() + 1));
        let (point1_m, point2_m) = if kind == "anti_roll_bar" {
            ([0.0; 3], [0.0; 3])
        } else {
            (
                t.vec_req("point1_m", "[x, y, z] in body1's frame in m", Range::Any),
                t.vec_req("point2_m", "[x, y, z] in body2's frame in m", Range::Any),
            )
        };
        let nn = Range::NonNegative;
        let rod_length = || {
            let a = design_point(bodies, &body1, &body1, point1_m)?;
            let b = design_point(bodies, &body2, &body1, point2_m)?;
            let d: f64 = (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt();
            d.is_finite().then_some(d)
        };
        let element = match kind.as_str() {
            "series_spring_damper" | "traction_link" => {
                let positive = kind == "series_spring_damper";
                let r = if positive { Range::Positive } else { nn };
                let k = t.f64_req("k_n_per_m", "the axial stiffness in N/m", r);
                let c = if positive {
                    t.f64_req("c_n_s_per_m", "the damping in N s/m", r)
                } else {
                    t.f64_or("c_n_s_per_m", 0.0, r)
                };
                let length = rod_length();
                if let Some(l) = length
                    && l < 1e-3
                {
                    t.report(
                        "point2_m",
                        format!(
                            "the two points are {:.3} mm apart in the design position; a rod needs a length (its line of action)",
                            l * 1e3
                        ),
                    );
                }
                if positive {
                    ElementSpec::SeriesSpringDamper {
                        k_n_per_m: k,
                        c_n_s_per_m: c,
                    }
                } else {
                    let free = t.f64_opt("free_length_mm", Range::Positive);
                    ElementSpec::TractionLink {
                        k_n_per_m: k,
                        c_n_s_per_m: c,
                        free_length_m: free.map_or(length.unwrap_or(f64::NAN), |f| f * 1e-3),
                    }
                }
            }
            "bump_stop" => {
                let axis = t.direction_or("axis", [f64::NAN; 3]);
                if !t.has("axis") {
                    t.report("axis", "missing; expected the stop's direction in body1's frame (\"y\" or a unit vector)");
                }
                let table_mm_kn = t.pairs_req(
                    "table_mm_kn",
                    "the force table [[deflection_mm, force_kn], ...]",
                    Range::Any,
                );
                if table_mm_kn.iter().all(|p| p.iter().all(|v| v.is_finite()))
                    && t.has("table_mm_kn")
                {
                    // The checks do not depend on units: run them on the file's mm and kN.
                    let pts: Vec<(f64, f64)> = table_mm_kn.iter().map(|p| (p[0], p[1])).collect();
                    if let Err(m) = engine::ForceTable::new(&pts) {
                        t.report(
                            "table_mm_kn",
                            format!("{m} (deflections in mm, forces in kN)"),
                        );
                    }
                }
                ElementSpec::BumpStop {
                    axis,
                    table_mm_kn,
                    sides: t.choice_or("sides", "both", &["both", "positive", "negative"]),
                }
            }
            "anti_roll_bar" => ElementSpec::AntiRollBar {
                k_n_m_per_rad: t.f64_req("k_n_m_per_rad", "the torsional stiffness in N m/rad", nn),
                c_n_m_s_per_rad: t.f64_or("c_n_m_s_per_rad", 0.0, nn),
                axes: read_axes(&t),
            },
            _ => read_bushing(&t),
        };
        out.push(SuspensionSpec {
            name,
            body1,
            point1_m,
            body2,
            point2_m,
            element,
        });
        t.finish();
    }
    out
}

/// A bushing: per-axis values (`kx_n_per_m` ... `c_yaw_n_m_s_per_rad`,
/// default 0) or the original axial/shear form (`axis`, `k_axial_n_per_m`,
/// `k_shear_n_per_m`, `c_axial_n_s_per_m`, `c_shear_n_s_per_m`).
fn read_bushing(t: &Table<'_, '_>) -> ElementSpec {
    let nn = Range::NonNegative;
    const PER_AXIS: [&str; 6] = [
        "kx_n_per_m",
        "ky_n_per_m",
        "kz_n_per_m",
        "cx_n_s_per_m",
        "cy_n_s_per_m",
        "cz_n_s_per_m",
    ];
    let per_axis = PER_AXIS.iter().any(|k| t.has(k));
    let legacy = [
        "axis",
        "k_axial_n_per_m",
        "k_shear_n_per_m",
        "c_axial_n_s_per_m",
        "c_shear_n_s_per_m",
    ]
    .iter()
    .any(|k| t.has(k));
    let (k, c) = if legacy {
        if per_axis {
            t.report(
                "k_axial_n_per_m",
                "give either the axial/shear values (axis, k_axial_n_per_m, ...) or the per-axis values (kx_n_per_m, ...), not both",
            );
        }
        let axis = match t.choice_or("axis", "z", &["x", "y", "z"]).as_str() {
            "x" => 0,
            "y" => 1,
            _ => 2,
        };
        let ka = t.f64_req("k_axial_n_per_m", "the axial stiffness in N/m", nn);
        let ks = t.f64_req("k_shear_n_per_m", "the shear stiffness in N/m", nn);
        let ca = t.f64_or("c_axial_n_s_per_m", 0.0, nn);
        let cs = t.f64_or("c_shear_n_s_per_m", 0.0, nn);
        let mut k = [ks; 3];
        let mut c = [cs; 3];
        k[axis] = ka;
        c[axis] = ca;
        (k, c)
    } else {
        let v: Vec<f64> = PER_AXIS.iter().map(|key| t.f64_or(key, 0.0, nn)).collect();
        ([v[0], v[1], v[2]], [v[3], v[4], v[5]])
    };
    let k_rot = [
        t.f64_or("k_roll_n_m_per_rad", 0.0, nn),
        t.f64_or("k_pitch_n_m_per_rad", 0.0, nn),
        t.f64_or("k_yaw_n_m_per_rad", 0.0, nn),
    ];
    let c_rot = [
        t.f64_or("c_roll_n_m_s_per_rad", 0.0, nn),
        t.f64_or("c_pitch_n_m_s_per_rad", 0.0, nn),
        t.f64_or("c_yaw_n_m_s_per_rad", 0.0, nn),
    ];
    ElementSpec::Bushing(BushingSpec {
        k_n_per_m: k,
        c_n_s_per_m: c,
        k_rot_n_m_per_rad: k_rot,
        c_rot_n_m_s_per_rad: c_rot,
        axes: read_axes(t),
        preload_kn: t.vec_or("preload_kn", [0.0; 3], Range::Any),
        free_offset_mm: t.vec_or("free_offset_mm", [0.0; 3], Range::Any),
        formulation: t.choice_or("formulation", "paper", &["paper", "consistent"]),
    })
}

/// The coupler's axial/shear values as a bushing in body1's axes (the
/// axial direction `axis`, the shear value on the other two).
fn coupler_bushing(c: &CouplerSpec) -> BushingSpec {
    let a = match c.axis {
        'x' => 0,
        'y' => 1,
        _ => 2,
    };
    let mut k = [c.k_shear_n_per_m; 3];
    let mut d = [c.c_shear_n_s_per_m; 3];
    k[a] = c.k_axial_n_per_m;
    d[a] = c.c_axial_n_s_per_m;
    BushingSpec {
        k_n_per_m: k,
        c_n_s_per_m: d,
        k_rot_n_m_per_rad: [0.0; 3],
        c_rot_n_m_s_per_rad: [0.0; 3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        preload_kn: [0.0; 3],
        free_offset_mm: [0.0; 3],
        formulation: "paper".into(),
    }
}

/// `[consist]`: repeats the file's vehicle `count` times, `spacing_m`
/// apart, bodies and suspension elements named `NAME_1`, `NAME_2`, ...
/// (front to back), couplers `coupler_1` (between vehicles 1 and 2), ...
/// Without `[consist]` the vehicle is returned as it is.
fn read_consist(
    root: &Table<'_, '_>,
    bodies: Vec<BodySpec>,
    suspensions: Vec<SuspensionSpec>,
) -> (Option<ConsistSpec>, Vec<BodySpec>, Vec<SuspensionSpec>) {
    let Some(t) = root.table_opt("consist") else {
        return (None, bodies, suspensions);
    };
    let names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
    let rigid: Vec<&str> = bodies
        .iter()
        .filter(|b| b.kind == BodyKind::Rigid)
        .map(|b| b.name.as_str())
        .collect();
    let count = t.usize_or("count", 1, 1, 1000);
    let spacing_m = t.f64_req(
        "spacing_m",
        "the distance between consecutive vehicles' reference points in m",
        Range::Positive,
    );
    let coupler = match t.table_opt("coupler") {
        Some(c) => {
            let body = |key: &'static str, default: Option<&str>| -> String {
                let n = c
                    .str_opt(key)
                    .or_else(|| default.map(|d| d.to_string()))
                    .unwrap_or_default();
                if n.is_empty() {
                    c.report(
                        key,
                        "missing; the vehicle has no rigid body to couple (a coupler on a wheelset would turn with the axle)",
                    );
                } else if !names.contains(&n.as_str()) {
                    let hint = super::reader::nearest(&n, &names)
                        .map(|x| format!(" (did you mean \"{x}\"?)"))
                        .unwrap_or_default();
                    c.report(key, format!("no body named \"{n}\"{hint}"));
                } else if !rigid.contains(&n.as_str()) {
                    c.report(
                        key,
                        format!("\"{n}\" is a wheelset; couple rigid bodies (a point on a wheelset turns with the axle)"),
                    );
                }
                n
            };
            let rear_body = body("rear_body", rigid.last().copied());
            let front_body = body("front_body", rigid.first().copied());
            let rear_height = bodies
                .iter()
                .find(|b| b.name == rear_body)
                .map_or(f64::NAN, |b| b.height_m);
            let spec = CouplerSpec {
                height_m: c.f64_or("height_m", rear_height, Range::Positive),
                axis: c
                    .choice_or("axis", "x", &["x", "y", "z"])
                    .chars()
                    .next()
                    .unwrap_or('x'),
                k_axial_n_per_m: c.f64_req(
                    "k_axial_n_per_m",
                    "the coupler's axial stiffness in N/m",
                    Range::NonNegative,
                ),
                k_shear_n_per_m: c.f64_req(
                    "k_shear_n_per_m",
                    "the coupler's shear stiffness in N/m",
                    Range::NonNegative,
                ),
                c_axial_n_s_per_m: c.f64_or("c_axial_n_s_per_m", 0.0, Range::NonNegative),
                c_shear_n_s_per_m: c.f64_or("c_shear_n_s_per_m", 0.0, Range::NonNegative),
                rear_body,
                front_body,
            };
            c.finish();
            spec
        }
        None => {
            t.report(
                "coupler",
                "missing [consist.coupler] table (k_axial_n_per_m, k_shear_n_per_m)",
            );
            return (None, bodies, suspensions);
        }
    };
    t.finish();
    let consist = ConsistSpec {
        count,
        spacing_m,
        coupler,
    };
    let name_in = |n: &str, k: usize| -> String {
        if n == "track" {
            n.to_string()
        } else {
            format!("{n}_{k}")
        }
    };
    let mut train_bodies = Vec::with_capacity(bodies.len() * count);
    let mut train_susp = Vec::with_capacity((suspensions.len() + 1) * count);
    for k in 1..=count {
        let dx = (k - 1) as f64 * spacing_m;
        for b in &bodies {
            train_bodies.push(BodySpec {
                name: name_in(&b.name, k),
                x_m: b.x_m - dx,
                ..b.clone()
            });
        }
        for sp in &suspensions {
            train_susp.push(SuspensionSpec {
                name: name_in(&sp.name, k),
                body1: name_in(&sp.body1, k),
                body2: name_in(&sp.body2, k),
                ..sp.clone()
            });
        }
    }
    let find = |n: &str| bodies.iter().find(|b| b.name == n);
    if let (Some(rear), Some(front)) = (
        find(&consist.coupler.rear_body),
        find(&consist.coupler.front_body),
    ) {
        let c = &consist.coupler;
        // The coupling point lies midway between the reference points of
        // vehicle k (x = -spacing/2 in its frame) and k+1 (x = +spacing/2).
        let half = 0.5 * spacing_m;
        for k in 1..count {
            train_susp.push(SuspensionSpec {
                name: format!("coupler_{k}"),
                body1: name_in(&rear.name, k),
                point1_m: [-half - rear.x_m, 0.0, c.height_m - rear.height_m],
                body2: name_in(&front.name, k + 1),
                point2_m: [half - front.x_m, 0.0, c.height_m - front.height_m],
                element: ElementSpec::Bushing(coupler_bushing(c)),
            });
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for b in &train_bodies {
        if seen.contains(&b.name.as_str()) {
            root.report(
                "consist",
                format!(
                    "the train's body name \"{}\" is taken twice (a body of the file already ends in _N)",
                    b.name
                ),
            );
        }
        seen.push(&b.name);
    }
    (Some(consist), train_bodies, train_susp)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scenario::test_support::{WHEELSET, assert_reported};

    #[test]
    fn minimal_wheelset_reads_with_defaults() {
        let s = parse_scenario(Path::new("w.toml"), WHEELSET).expect("valid");
        assert_eq!(s.bodies.len(), 1);
        assert_eq!(s.bodies[0].kind, BodyKind::Wheelset);
        assert!((s.bodies[0].height_m - 0.46).abs() < 1e-12);
        assert_eq!(s.track.segments.len(), 3);
        assert_eq!(s.contact.method, ContactMethod::Kec);
        assert_eq!(s.integrator.max_step_s, 5e-4);
        assert_eq!(s.wheel_rail.rail_cant_1_in, 40.0);
    }

    #[test]
    fn every_problem_is_listed() {
        let bad = WHEELSET
            .replace("mass_kg = 1109.0", "mass_kg = -1109.0")
            .replace("speed_m_s = 10.0", "sped_m_s = 10.0")
            .replace("radius_m = 100.0", "radius_m = nan");
        let d = parse_scenario(Path::new("w.toml"), &bad).expect_err("invalid");
        let text: Vec<String> = d.iter().map(|x| x.to_string()).collect();
        for (field, says) in [
            ("body[1].mass_kg", "> 0"),
            ("motion.speed_m_s", "missing"),
            ("motion.sped_m_s", "did you mean \"speed_m_s\""),
            ("track.segment[3].radius_m", "finite"),
        ] {
            assert_reported(&text, field, says);
        }
        assert!(text.iter().all(|m| m.starts_with("w.toml:")), "{text:#?}");
    }

    /// The KEC/creep settings of issue 17 part 3: defaults equal the
    /// library's, values are read, bad ones name the field.
    #[test]
    fn contact_settings_have_library_defaults_and_named_errors() {
        let s = parse_scenario(Path::new("w.toml"), WHEELSET).expect("valid");
        let lib = contact_kec::EquivalentProfileOptions::default();
        let creep = contact_kec::CreepSettings::steel(
            wheel_rail::creep::PolachCreep::new(
                wheel_rail::creep::PolachParameters::constant_friction(0.3),
            )
            .unwrap(),
        );
        assert_eq!(s.contact.kec_kink_rounding_mm * 1e-3, lib.rounding_length);
        assert_eq!(s.contact.kec_jump_threshold_mm * 1e-3, lib.jump_threshold);
        assert_eq!(
            s.contact.kec_clip_at_centre,
            lib.regularization.clip_at_centre
        );
        let kec = crate::KecSettings::default();
        assert_eq!(s.contact.kec_lift_off_kn * 1e3, kec.lift_off_force);
        assert_eq!(s.contact.kec_landing_restitution, kec.landing_restitution);
        assert_eq!(kec.lift(), contact_kec::LiftSettings::default());
        assert_eq!(
            s.contact.hertz_min_b_per_m,
            creep.min_relative_lateral_curvature
        );
        assert_eq!(s.contact.min_speed_m_s, creep.min_speed);
        assert_eq!(s.contact.kec_split, contact_kec::TwoPointSplit::default());
        let set = WHEELSET.replace(
            "[motion]",
            "[contact]\nkink_rounding_mm = 2.0\nclip_at_centre = false\njump_threshold_mm = 0.3\n\
             lift_off_kn = 1.5\nsplit = \"reaction\"\nhertz_min_b_per_m = 0.5\nmin_speed_m_s = 0.2\n\n[motion]",
        );
        let c = parse_scenario(Path::new("w.toml"), &set)
            .expect("valid")
            .contact;
        assert_eq!(
            (
                c.kec_kink_rounding_mm,
                c.kec_clip_at_centre,
                c.kec_jump_threshold_mm,
                c.kec_lift_off_kn
            ),
            (2.0, false, 0.3, 1.5)
        );
        assert_eq!(c.kec_split, contact_kec::TwoPointSplit::Reaction);
        assert_eq!((c.hertz_min_b_per_m, c.min_speed_m_s), (0.5, 0.2));
        let bad = WHEELSET.replace(
            "[motion]",
            "[contact]\nkink_rounding_mm = -1.0\nsplit = \"papr\"\nhertz_min_b_per_m = 0.0\n\
             min_speed_m_s = -0.1\nlift_off_kn = -2.0\njump_threshold_mm = 0.0\nclip_at_centre = 1\n\n[motion]",
        );
        let d = parse_scenario(Path::new("w.toml"), &bad).expect_err("invalid");
        let text: Vec<String> = d.iter().map(|x| x.to_string()).collect();
        for f in [
            "contact.kink_rounding_mm",
            "contact.split",
            "contact.hertz_min_b_per_m",
            "contact.min_speed_m_s",
            "contact.lift_off_kn",
            "contact.jump_threshold_mm",
            "contact.clip_at_centre",
        ] {
            assert_reported(&text, f, "");
        }
        // The tread-jump lengths: absent = the same as every jump's; both or
        // neither; mapped to the library's regularisation in m.
        assert!(s.contact.kec_tread_forbidden_transition_mm.is_nan());
        assert_eq!(lib.regularization.tread_jump_lengths, None);
        let one = WHEELSET.replace(
            "[motion]",
            "[contact]\ntread_forbidden_transition_mm = 0.02\n\n[motion]",
        );
        let d = parse_scenario(Path::new("w.toml"), &one).expect_err("invalid");
        assert!(
            d.iter()
                .any(|x| x.field == "contact.tread_approach_transition_mm"),
            "{d:#?}"
        );
        let both = WHEELSET.replace(
            "[motion]",
            "[contact]\ntread_forbidden_transition_mm = 0.02\ntread_approach_transition_mm = 0.01\n\n[motion]",
        );
        let c = parse_scenario(Path::new("w.toml"), &both)
            .expect("valid")
            .contact;
        let Ok(crate::ContactModel::Kec(k)) = crate::scenario::build::contact_model(&c) else {
            panic!("a KEC contact model");
        };
        assert_eq!(
            k.profile.regularization.tread_jump_lengths,
            Some((0.02e-3, 0.01e-3))
        );
    }

    #[test]
    fn transition_must_join_two_segments() {
        let bad = WHEELSET.replacen("type = \"tangent\"", "type = \"transition\"", 1);
        let d = parse_scenario(Path::new("w.toml"), &bad).expect_err("invalid");
        assert!(
            d.iter().any(|x| x.field == "track.segment[1].type"),
            "{d:#?}"
        );
    }

    #[test]
    fn suspension_names_unknown_body() {
        let s = format!(
            "{WHEELSET}\n[[suspension]]\nbody1 = \"wheelset\"\nbody2 = \"frame\"\npoint1_m = [0,1,0]\npoint2_m = [0,1,0]\nk_axial_n_per_m = 1e6\nk_shear_n_per_m = 1e6\n"
        );
        let d = parse_scenario(Path::new("w.toml"), &s).expect_err("invalid");
        assert!(
            d.iter()
                .any(|x| x.message.contains("no body named \"frame\"")),
            "{d:#?}"
        );
    }

    /// Bad suspension data is reported with its field and line, all at once.
    #[test]
    fn bad_suspension_elements_name_field_and_line() {
        // Five bad elements (testdata/bad_suspensions.toml), appended after
        // an empty line: errors are reported at line base + 1 + line in that file.
        let s = format!(
            "{WHEELSET}\n{}",
            include_str!("testdata/bad_suspensions.toml")
        );
        let d = parse_scenario(Path::new("w.toml"), &s).expect_err("invalid");
        let find = |field: &str, msg: &str| {
            d.iter()
                .find(|x| x.field == field && x.message.contains(msg))
                .unwrap_or_else(|| panic!("no {field} / {msg} in {d:#?}"))
                .line
        };
        let base = WHEELSET.lines().count();
        assert_eq!(find("suspension[1].kx_n_per_m", ">= 0"), base + 8);
        assert_eq!(find("suspension[1].ky_n_per_m", "finite"), base + 9);
        assert_eq!(
            find("suspension[2].axis", "not a unit direction"),
            base + 17
        );
        assert_eq!(
            find("suspension[2].table_mm_kn", "must not decrease"),
            base + 18
        );
        find("suspension[3].table_mm_kn", "at least 2");
        find("suspension[4].body2", "did you mean \"track\"");
        find("suspension[4].z_axis", "not orthogonal");
        find("suspension[5].k_axial_n_per_m", "not both");
    }

    /// The original axial/shear form keeps working, now for any axis.
    #[test]
    fn axial_shear_bushing_on_any_axis() {
        let s = format!(
            "{WHEELSET}\n[[suspension]]\nbody1 = \"wheelset\"\nbody2 = \"track\"\npoint1_m = [0,1,0]\npoint2_m = [0,1,0.46]\naxis = \"y\"\nk_axial_n_per_m = 8e6\nk_shear_n_per_m = 1e6\nc_axial_n_s_per_m = 3e3\n"
        );
        let sc = parse_scenario(Path::new("w.toml"), &s).expect("valid");
        match &sc.suspensions[0].element {
            ElementSpec::Bushing(b) => {
                assert_eq!(b.k_n_per_m, [1e6, 8e6, 1e6]);
                assert_eq!(b.c_n_s_per_m, [0.0, 3e3, 0.0]);
                assert_eq!(b.formulation, "paper");
            }
            e => panic!("{e:?}"),
        }
    }
}

#[cfg(test)]
mod shipped {
    use super::*;

    #[test]
    fn shipped_scenarios_are_valid() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        for name in ["wheelset_r100.toml", "bogie_r1000.toml"] {
            let s = read_scenario(&dir.join(name)).unwrap_or_else(|d| {
                panic!(
                    "{name}: {}",
                    d.iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join("\n")
                )
            });
            assert!(!s.bodies.is_empty());
        }
    }
}

#[cfg(test)]
mod consist {
    use super::*;
    use crate::scenario::test_support::assert_reported;

    fn train(extra: &[Override]) -> Result<Scenario, Vec<Diagnostic>> {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/train_r1000.toml");
        read_scenario_with(&file, extra)
    }

    #[test]
    fn train_repeats_the_shipped_bogie_verbatim() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let bogie = read_scenario(&dir.join("bogie_r1000.toml")).expect("bogie");
        let t = train(&[Override::new("consist.count", "3")]).expect("train");
        assert_eq!(t.bodies.len(), 3 * bogie.bodies.len());
        // Vehicle k is the bogie with names NAME_k, spacing_m further back.
        let spacing = t.consist.as_ref().unwrap().spacing_m;
        for k in 1..=3 {
            for b in &bogie.bodies {
                let tb = t
                    .bodies
                    .iter()
                    .find(|x| x.name == format!("{}_{k}", b.name))
                    .unwrap_or_else(|| panic!("{}_{k}", b.name));
                let want = BodySpec {
                    name: tb.name.clone(),
                    x_m: b.x_m - (k - 1) as f64 * spacing,
                    ..b.clone()
                };
                assert_eq!(tb, &want);
            }
            for s in &bogie.suspensions {
                let ts = t
                    .suspensions
                    .iter()
                    .find(|x| x.name == format!("{}_{k}", s.name))
                    .unwrap();
                assert_eq!(ts.body1, format!("{}_{k}", s.body1));
                assert_eq!(ts.body2, format!("{}_{k}", s.body2));
                assert_eq!(ts.point1_m, s.point1_m);
                assert_eq!(ts.element, s.element);
            }
        }
        assert_eq!(t.suspensions.len(), 3 * bogie.suspensions.len() + 2);
    }

    #[test]
    fn coupler_points_coincide_in_the_design_position() {
        let t = train(&[Override::new("consist.count", "4")]).expect("train");
        let body = |n: &str| t.bodies.iter().find(|b| b.name == n).unwrap();
        for k in 1..4 {
            let c = t
                .suspensions
                .iter()
                .find(|s| s.name == format!("coupler_{k}"))
                .unwrap();
            assert_eq!(c.body1, format!("bogie_frame_{k}"));
            assert_eq!(c.body2, format!("bogie_frame_{}", k + 1));
            let (b1, b2) = (body(&c.body1), body(&c.body2));
            // Points in the vehicle's longitudinal frame (x ahead, z above the rails).
            let p1 = [
                b1.x_m + c.point1_m[0],
                c.point1_m[1],
                b1.height_m + c.point1_m[2],
            ];
            let p2 = [
                b2.x_m + c.point2_m[0],
                c.point2_m[1],
                b2.height_m + c.point2_m[2],
            ];
            for i in 0..3 {
                assert!(
                    (p1[i] - p2[i]).abs() < 1e-12,
                    "coupler_{k}: {p1:?} vs {p2:?}"
                );
            }
            // Midway between the two frames.
            assert!((p1[0] - 0.5 * (b1.x_m + b2.x_m)).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_consists_name_their_fields() {
        let msgs = |o: &[Override]| -> Vec<String> {
            train(o)
                .expect_err("invalid")
                .iter()
                .map(|d| d.to_string())
                .collect()
        };
        let m = msgs(&[Override::new(
            "consist.coupler.rear_body",
            "\"rear_wheelset\"",
        )]);
        assert_reported(&m, "consist.coupler.rear_body", "wheelset");
        let m = msgs(&[Override::new(
            "consist.coupler.front_body",
            "\"bogie_frme\"",
        )]);
        assert_reported(
            &m,
            "consist.coupler.front_body",
            "did you mean \"bogie_frame\"",
        );
        let m = msgs(&[Override::new("consist.count", "0")]);
        assert_reported(&m, "consist.count", "");
        // A train that does not fit behind the start point is named.
        let m = msgs(&[
            Override::new("consist.count", "40"),
            Override::new("motion.start_s_m", "80.0"),
        ]);
        assert_reported(&m, "bogie_frame_40", "before the track begins");
        let m = msgs(&[Override::new("consist.spacing_m", "-5.0")]);
        assert_reported(&m, "consist.spacing_m", "");
    }
}
