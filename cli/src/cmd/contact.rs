//! `railkec contact`: one wheelset's wheel-rail contact at a prescribed pose
//! (or a sweep of poses), as contact benchmarks pose it (Manchester contact
//! benchmark style); per patch position, angle, normal force, Hertz ellipse,
//! creepages and Polach creep forces. The solver is
//! [`contact_elastic::prescribed`]; docs/contact.md has the conventions.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use contact_elastic::{
    ElasticGeometry, NormalLaw, NormalModel, PitchSpec, PoseSolution, PoseSpec, PrescribedContact,
    PrescribedSettings, VerticalSpec,
};
use wheel_rail::creep::{PolachCreep, PolachParameters};
use wheel_rail::hertz::ElasticMaterial;
use wheel_rail::placement::Side;

use super::common::{PlacementArgs, ProfileArgs, pair};

/// Normal-force model of `railkec contact`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NormalChoice {
    /// Hertz: N = K(A, B, E*) delta^1.5 from each patch's principal curvatures.
    Hertz,
    /// The paper's Eq. 14 with a fixed k_h (`--k-h`).
    Eq14,
}

/// Options of `railkec contact`.
///
/// Frames and signs: track frame X forward, Y left, Z up (as `railkec clt`).
/// y > 0 shifts the wheelset to the left; yaw > 0 turns its nose to the left
/// (about +Z); roll > 0 lifts the left wheel. Wheel and rail positions are in
/// each profile's own coordinate, positive toward the field side; the
/// contact angle is from the track vertical, positive toward the flange on
/// either wheel. Creepages and creep forces are in patch axes: x along the
/// track X projected on the tangent plane, normal out of the rail into the
/// wheel, y = normal x x (on both wheels about track +Y); forces and the spin
/// moment act on the wheel. Creepage = (wheel - rail) velocity / V at the
/// deepest wheel point, spin = wheel angular velocity . normal / V.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Conventions: track frame X forward, Y left, Z up (as railkec clt). \
y > 0 = wheelset shifted left, yaw > 0 = nose to the left, roll > 0 = left wheel up. \
Wheel/rail positions in each profile's own coordinate, + toward the field side; \
contact angle from the track vertical, + toward the flange on either wheel. \
Creepages and forces in patch axes (x forward in the tangent plane, normal out of the rail, \
y = normal x x, i.e. about track +Y on both wheels), forces and spin moment ON THE WHEEL. \
See docs/contact.md."
)]
pub struct ContactArgs {
    #[command(flatten)]
    profiles: ProfileArgs,
    #[command(flatten)]
    placement: PlacementArgs,
    /// Lateral shift of the wheelset of a single pose, mm (positive left).
    #[arg(long, allow_negative_numbers = true)]
    y: Option<f64>,
    /// Sweep: smallest lateral shift, mm.
    #[arg(long, allow_negative_numbers = true)]
    y_min: Option<f64>,
    /// Sweep: largest lateral shift, mm.
    #[arg(long, allow_negative_numbers = true)]
    y_max: Option<f64>,
    /// Sweep: lateral step, mm.
    #[arg(long)]
    dy: Option<f64>,
    /// Yaw angle, mrad (positive: nose to the left); with --yaw-per-mm an offset.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw_mrad: f64,
    /// Yaw tied to the shift, mrad per mm: yaw = yaw-mrad + yaw-per-mm * y
    /// (the Manchester benchmark's 0..24 mrad over 0..10 mm is 2.4).
    #[arg(long, allow_negative_numbers = true)]
    yaw_per_mm: Option<f64>,
    /// Roll, mrad (positive: left wheel up). Default: the rigid-contact roll
    /// at this y (both wheels touching). With --equal-load the starting value.
    #[arg(long, allow_negative_numbers = true)]
    roll_mrad: Option<f64>,
    /// Vertical position instead of a load: rise of the axle above r0, mm
    /// (as `railkec clt`'s z_mm; negative values press the wheels into the rails).
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["load_n", "equal_load"])]
    z_mm: Option<f64>,
    /// Vertical load per wheel, N (track Z component of the contact forces
    /// on each wheel; default 10000 unless --z-mm is given). The axle height
    /// is solved.
    #[arg(long, allow_negative_numbers = true)]
    load_n: Option<f64>,
    /// Also solve the roll so that each wheel carries --load-n (to 1e-7).
    #[arg(long)]
    equal_load: bool,
    /// Solve the pitch rate for which the moment of the contact forces about
    /// the axle vanishes.
    #[arg(long, conflicts_with = "pitch_rate")]
    free_rolling: bool,
    /// Pitch rate about the axle, rad/s (positive: rolling forward). Default
    /// V / r0 (pure rolling of the nominal radius).
    #[arg(long, allow_negative_numbers = true)]
    pitch_rate: Option<f64>,
    /// Forward speed V, m/s.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    speed: f64,
    /// Lateral velocity of the wheelset, m/s (positive left).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lateral_velocity: f64,
    /// Yaw rate of the wheelset, rad/s (positive: about +Z).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw_rate: f64,
    /// Friction coefficient (Polach, constant friction, kA = kS = 1).
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    mu: f64,
    /// Normal-force model.
    #[arg(long, value_enum, default_value = "hertz")]
    normal: NormalChoice,
    /// k_h of --normal eq14, N/m^1.5 (paper Table 3: 1e10 elastic-1, 1e12 elastic-2).
    #[arg(long, default_value_t = 1e10, allow_negative_numbers = true)]
    k_h: f64,
    /// Shear modulus of wheel and rail, GPa.
    #[arg(long, default_value_t = 82.0, allow_negative_numbers = true)]
    shear_modulus_gpa: f64,
    /// Poisson's ratio of wheel and rail.
    #[arg(long, default_value_t = 0.28, allow_negative_numbers = true)]
    poisson: f64,
    /// Smallest relative lateral curvature B of a Hertz ellipse, 1/m: where
    /// the profiles are (nearly) conformal, B is raised to this so the patch
    /// stays elliptic (the dynamic elastic contact uses 1.0; here the default
    /// 0.01 only guards B <= 0, so the ellipse is Hertz's from the actual
    /// principal curvatures wherever those are Hertzian).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    min_lateral_curvature: f64,
    /// CSV output, one row per patch: the 20 columns (y_mm, yaw_mrad,
    /// wheel, patch, track_y_mm, ..., fx_n, fy_n, mz_nm), then the solved
    /// pose, penetration, Hertz A/B, patch and wheel forces (docs/contact.md).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Do not print the table on the terminal.
    #[arg(long)]
    quiet: bool,
}

/// The CSV columns, in order: the first 20 are the fixed list, then
/// the solved pose, the penetration, the relative curvatures, the patch
/// force in track axes and the wheel totals in track axes.
pub const COLUMNS: [&str; 37] = [
    "y_mm",
    "yaw_mrad",
    "wheel",
    "patch",
    "track_y_mm",
    "wheel_y_mm",
    "rail_y_mm",
    "angle_rad",
    "radius_mm",
    "approach_mm",
    "fn_n",
    "a_mm",
    "b_mm",
    "pmax_mpa",
    "cx",
    "cy",
    "spin_rad_per_m",
    "fx_n",
    "fy_n",
    "mz_nm",
    "z_mm",
    "roll_mrad",
    "pitch_rate_rad_s",
    "penetration_mm",
    "track_x_mm",
    "track_z_mm",
    "a_coef_1pm",
    "b_coef_1pm",
    "force_x_n",
    "force_y_n",
    "force_z_n",
    "wheel_fx_n",
    "wheel_fy_n",
    "wheel_fz_n",
    "wheel_mx_nm",
    "wheel_my_nm",
    "wheel_mz_nm",
];

fn finite(name: &str, v: f64) -> anyhow::Result<()> {
    if !v.is_finite() {
        bail!("{name} must be a finite number, got {v}");
    }
    Ok(())
}

/// The lateral shifts (mm) of the run.
fn shifts(args: &ContactArgs) -> anyhow::Result<Vec<f64>> {
    match (args.y, args.y_min, args.y_max, args.dy) {
        (Some(y), None, None, None) => {
            finite("--y", y)?;
            Ok(vec![y])
        }
        (None, Some(lo), Some(hi), Some(d)) => {
            finite("--y-min", lo)?;
            finite("--y-max", hi)?;
            finite("--dy", d)?;
            if !(d > 0.0 && hi >= lo) {
                bail!("need --y-min <= --y-max and --dy > 0 (got {lo}, {hi}, {d})");
            }
            let n = ((hi - lo) / d + 1e-9).floor() as usize;
            if n > 100_000 {
                bail!("the sweep has {} poses; at most 100000", n + 1);
            }
            Ok((0..=n).map(|k| lo + k as f64 * d).collect())
        }
        (Some(_), ..) => {
            bail!("give either --y (single pose) or --y-min/--y-max/--dy (sweep), not both")
        }
        _ => bail!("give --y (single pose, mm) or all three of --y-min, --y-max, --dy (sweep, mm)"),
    }
}

fn settings(args: &ContactArgs) -> anyhow::Result<PrescribedSettings> {
    for (n, v) in [
        ("--mu", args.mu),
        ("--k-h", args.k_h),
        ("--shear-modulus-gpa", args.shear_modulus_gpa),
        ("--poisson", args.poisson),
        ("--min-lateral-curvature", args.min_lateral_curvature),
    ] {
        finite(n, v)?;
    }
    if args.mu <= 0.0 {
        bail!("--mu must be positive, got {}", args.mu);
    }
    if args.shear_modulus_gpa <= 0.0 {
        bail!(
            "--shear-modulus-gpa must be positive, got {}",
            args.shear_modulus_gpa
        );
    }
    let steel = ElasticMaterial::from_shear_modulus(args.shear_modulus_gpa * 1e9, args.poisson)
        .context("--shear-modulus-gpa / --poisson")?;
    let normal = match args.normal {
        NormalChoice::Hertz => NormalModel::Hertz,
        NormalChoice::Eq14 => NormalModel::Eq14(NormalLaw::new(args.k_h, 0.0).context("--k-h")?),
    };
    Ok(PrescribedSettings {
        normal,
        wheel: steel,
        rail: steel,
        polach: PolachCreep::new(PolachParameters::constant_friction(args.mu)).context("--mu")?,
        min_relative_lateral_curvature: args.min_lateral_curvature,
        ..PrescribedSettings::default()
    })
}

/// Runs the subcommand.
pub fn run(args: &ContactArgs) -> anyhow::Result<()> {
    let ys = shifts(args)?;
    for (n, v) in [
        ("--yaw-mrad", args.yaw_mrad),
        ("--speed", args.speed),
        ("--lateral-velocity", args.lateral_velocity),
        ("--yaw-rate", args.yaw_rate),
    ] {
        finite(n, v)?;
    }
    for (n, v) in [
        ("--yaw-per-mm", args.yaw_per_mm),
        ("--roll-mrad", args.roll_mrad),
        ("--z-mm", args.z_mm),
        ("--pitch-rate", args.pitch_rate),
    ] {
        if let Some(v) = v {
            finite(n, v)?;
        }
    }
    if args.speed == 0.0 && args.free_rolling {
        bail!("--free-rolling needs a non-zero --speed");
    }
    if args.equal_load && args.z_mm.is_some() {
        bail!("--equal-load solves the vertical position; do not give --z-mm");
    }
    let load = match (args.z_mm, args.load_n) {
        (Some(_), Some(_)) => bail!("give either --z-mm or --load-n, not both"),
        (Some(_), None) => None,
        (None, l) => {
            let l = l.unwrap_or(1e4);
            if !(l.is_finite() && l > 0.0) {
                bail!("--load-n must be a positive load per wheel in N, got {l}");
            }
            Some(l)
        }
    };
    let settings = settings(args)?;
    let pair = pair(&args.profiles, &args.placement)?;
    let params = args.placement.params()?;
    let r0 = params.r0;
    let geometry = ElasticGeometry::new(pair.wheel().clone(), pair.rail().clone(), params)
        .context("placing the wheelset for the elastic contact")?;
    let mut solver = PrescribedContact::new(geometry, settings).context("contact settings")?;
    let t0 = Instant::now();
    let mut csv = COLUMNS.join(",");
    csv.push('\n');
    let mut table = String::new();
    for &y_mm in &ys {
        let yaw_mrad = args.yaw_mrad + args.yaw_per_mm.unwrap_or(0.0) * y_mm;
        let y = y_mm * 1e-3;
        // Rigid (planar) contact at this y: the starting height and the default roll.
        let (z_rigid, roll_rigid) = match pair.solve(y) {
            Ok(c) => (r0 + c.pose.z, c.pose.roll),
            Err(_) => (r0, 0.0),
        };
        let roll = args.roll_mrad.map_or(roll_rigid, |r| r * 1e-3);
        let vertical = match (load, args.equal_load) {
            (None, _) => VerticalSpec::Fixed {
                z: r0 + args.z_mm.unwrap_or(0.0) * 1e-3,
                roll,
            },
            (Some(load), false) => VerticalSpec::Load { load, roll },
            (Some(load), true) => VerticalSpec::EqualLoad {
                load,
                roll_guess: roll,
            },
        };
        let spec = PoseSpec {
            y,
            yaw: yaw_mrad * 1e-3,
            vertical,
            z_guess: z_rigid,
            speed: args.speed,
            pitch: if args.free_rolling {
                PitchSpec::FreeRolling
            } else {
                PitchSpec::Rate(args.pitch_rate.unwrap_or(args.speed / r0))
            },
            lateral_velocity: args.lateral_velocity,
            yaw_rate: args.yaw_rate,
        };
        let sol = solver
            .solve_pose(&spec)
            .with_context(|| format!("pose y = {y_mm} mm, yaw = {yaw_mrad} mrad"))?;
        write_rows(&mut csv, y_mm, yaw_mrad, r0, &sol);
        if !args.quiet {
            write_table(&mut table, y_mm, yaw_mrad, r0, &sol);
        }
    }
    let elapsed = t0.elapsed();
    if let Some(path) = &args.out {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        std::fs::write(path, &csv).with_context(|| format!("writing {}", path.display()))?;
    }
    if !args.quiet {
        print!("{table}");
    }
    eprintln!(
        "railkec contact: {} on {}, {} pose(s) in {:.1} ms",
        pair.wheel().name(),
        pair.rail().name(),
        ys.len(),
        elapsed.as_secs_f64() * 1e3
    );
    Ok(())
}

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// A patch's values in the CSV's (and the terminal table's) order and units:
/// contact point, wheel and rail y (mm), contact angle (rad), rolling radius,
/// approach (mm), normal force (N), semi-axes (mm), peak pressure (MPa),
/// creepages (-, -, 1/m), creep forces (N) and spin moment (N m).
fn patch_values(p: &contact_elastic::PatchSolution) -> [f64; 16] {
    let (g, h) = (&p.geometry, &p.hertz);
    [
        g.point.y * 1e3,
        g.wheel_y * 1e3,
        g.rail_y * 1e3,
        g.angle,
        g.rolling_radius * 1e3,
        h.approach * 1e3,
        p.normal_force,
        h.a * 1e3,
        h.b * 1e3,
        h.max_pressure * 1e-6,
        p.creepages.longitudinal,
        p.creepages.lateral,
        p.creepages.spin,
        p.tangential.fx,
        p.tangential.fy,
        p.tangential.mz,
    ]
}

/// Appends one CSV row per patch of `sol`.
fn write_rows(s: &mut String, y_mm: f64, yaw_mrad: f64, r0: f64, sol: &PoseSolution) {
    for p in &sol.patches {
        let g = &p.geometry;
        let t = sol.wheel(p.side);
        let _ = write!(
            s,
            "{y_mm:.9},{yaw_mrad:.9},{},{}",
            side_name(p.side),
            p.index
        );
        let patch = patch_values(p);
        let vals = [
            (sol.pose.z - r0) * 1e3,
            sol.pose.roll * 1e3,
            sol.pitch_rate,
            g.penetration * 1e3,
            g.point.x * 1e3,
            g.point.z * 1e3,
            p.relative_curvature.0,
            p.relative_curvature.1,
            p.force.x,
            p.force.y,
            p.force.z,
            t.force.x,
            t.force.y,
            t.force.z,
            t.moment.x,
            t.moment.y,
            t.moment.z,
        ];
        for v in patch.iter().chain(&vals) {
            let _ = write!(s, ",{v:.9e}");
        }
        s.push('\n');
    }
}

/// Appends the readable table of one pose.
fn write_table(s: &mut String, y_mm: f64, yaw_mrad: f64, r0: f64, sol: &PoseSolution) {
    let _ = writeln!(
        s,
        "y = {y_mm:+.3} mm, yaw = {yaw_mrad:+.3} mrad: z - r0 = {:+.4} mm, roll = {:+.4} mrad, \
         pitch rate = {:.5} rad/s ({} Newton iterations)",
        (sol.pose.z - r0) * 1e3,
        sol.pose.roll * 1e3,
        sol.pitch_rate,
        sol.iterations
    );
    let _ = writeln!(
        s,
        "  {:<5} {:>2} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6} {:>7} {:>9} {:>9} {:>8} {:>9} {:>9} {:>8}",
        "wheel",
        "#",
        "track_y",
        "wheel_y",
        "rail_y",
        "angle",
        "radius",
        "approach",
        "Fn",
        "a",
        "b",
        "pmax",
        "cx",
        "cy",
        "spin",
        "Fx",
        "Fy",
        "Mz"
    );
    let _ = writeln!(
        s,
        "  {:<5} {:>2} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>9} {:>6} {:>6} {:>7} {:>9} {:>9} {:>8} {:>9} {:>9} {:>8}",
        "",
        "",
        "mm",
        "mm",
        "mm",
        "rad",
        "mm",
        "mm",
        "N",
        "mm",
        "mm",
        "MPa",
        "-",
        "-",
        "1/m",
        "N",
        "N",
        "N m"
    );
    for p in &sol.patches {
        let v = patch_values(p);
        let _ = writeln!(
            s,
            "  {:<5} {:>2} {:>9.3} {:>9.3} {:>9.3} {:>8.4} {:>8.2} {:>8.4} {:>9.1} {:>6.2} {:>6.2} {:>7.0} {:>9.2e} {:>9.2e} {:>8.4} {:>9.1} {:>9.1} {:>8.3}",
            side_name(p.side),
            p.index,
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5],
            v[6],
            v[7],
            v[8],
            v[9],
            v[10],
            v[11],
            v[12],
            v[13],
            v[14],
            v[15]
        );
    }
    for side in Side::BOTH {
        let t = sol.wheel(side);
        let _ = writeln!(
            s,
            "  {:<5} total (track axes, on the wheel): Fx = {:+.1} N, Fy = {:+.1} N, Fz = {:+.1} N; \
             moment about the wheelset centre Mx = {:+.2} N m, My = {:+.2} N m, Mz = {:+.2} N m",
            side_name(side),
            t.force.x,
            t.force.y,
            t.force.z,
            t.moment.x,
            t.moment.y,
            t.moment.z
        );
    }
}
