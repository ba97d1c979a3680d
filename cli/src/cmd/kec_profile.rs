//! `railkec kec-profile`: the KEC equivalent wheel profiles and the Eq. 10
//! correspondences of a wheel-rail pair, as CSV (and a PNG like the paper's
//! Figs. 7, 9 and 14).

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use clap::Args;

use super::common::{PlacementArgs, ProfileArgs, pair};

/// Options of `railkec kec-profile`.
#[derive(Debug, Args)]
pub struct KecProfileArgs {
    #[command(flatten)]
    profiles: ProfileArgs,
    #[command(flatten)]
    placement: PlacementArgs,
    /// Transition length at the forbidden area, Delta-bar-s (paper Table 2), mm.
    #[arg(long, default_value_t = 1.0)]
    forbidden_transition_mm: f64,
    /// Transition length to reach the forbidden area, Delta-hat-s (paper Table 2), mm.
    #[arg(long, default_value_t = 0.5)]
    approach_transition_mm: f64,
    /// Sampling step of the equivalent-profile parameter s^k in the CSV, mm.
    #[arg(long, default_value_t = 0.05)]
    step_mm: f64,
    /// Output CSV (columns with units; datums stated in the header comments).
    #[arg(long, default_value = "kec_profile.csv")]
    out: PathBuf,
    /// PNG plot: equivalent vs real wheel profile (paper Fig. 7) and the
    /// real-wheel contact parameter against the equivalent one, raw and
    /// regularised (paper Figs. 9, 10, 14).
    #[arg(long)]
    plot: Option<PathBuf>,
}

/// Runs `railkec kec-profile`.
pub fn run(args: &KecProfileArgs) -> Result<()> {
    for (name, v) in [
        ("--forbidden-transition-mm", args.forbidden_transition_mm),
        ("--approach-transition-mm", args.approach_transition_mm),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(anyhow!("{name}: found {v}, expected a length in mm >= 0"));
        }
    }
    if !(args.step_mm.is_finite() && args.step_mm > 0.0) {
        return Err(anyhow!(
            "--step-mm: found {}, expected a step in mm > 0",
            args.step_mm
        ));
    }
    let pair = pair(&args.profiles, &args.placement)?;
    let settings = vehicle::KecSettings::with_regularization(
        args.forbidden_transition_mm * 1e-3,
        args.approach_transition_mm * 1e-3,
    );
    let wr = vehicle::WheelRail::from_pair(pair);
    let ws = wr.kec_geometry(&settings)?;
    let pair = wr.pair();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    contact_kec::write_profiles_csv_file(&args.out, &ws, args.step_mm * 1e-3)
        .map_err(|e| anyhow!("writing {}: {e}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    if let Some(p) = &args.plot {
        plot(&ws, pair.wheel(), p, args.step_mm * 1e-3)?;
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn plot(
    ws: &contact_kec::KecWheelset,
    wheel: &wheel_rail::profile::Profile,
    path: &std::path::Path,
    step: f64,
) -> Result<()> {
    use crate::plot::{Panel, Series, draw_panels};
    use contact_kec::{RealContact, Side};
    use plotters::style::RGBColor;
    let (blue, red, green, grey) = (
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(120, 120, 120),
    );
    let p = ws.profile(Side::Left);
    let (lo, hi) = p.s_range();
    let n = ((hi - lo) / step).ceil().max(2.0) as usize;
    let s: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let fk: Vec<(f64, f64)> = s.iter().map(|&x| (x * 1e3, p.eval(x).f * 1e3)).collect();
    // The real wheel in the same datum: s^k shares the tape-circle origin
    // (L = 750 mm) and direction (+ to the field side); like f^k the real
    // wheel is drawn as its radius increase r(y) - r0 = -z(y).
    let (wlo, whi) = wheel.y_range();
    let real: Vec<(f64, f64)> = (0..=400)
        .map(|i| wlo + (whi - wlo) * i as f64 / 400.0)
        .map(|y| (y * 1e3, -wheel.height(y) * 1e3))
        .collect();
    let raw: Vec<(f64, f64)> = s
        .iter()
        .map(|&x| (x * 1e3, p.real_contact_raw(x).wheel_y * 1e3))
        .collect();
    let reg: Vec<(f64, f64)> = s
        .iter()
        .map(|&x| {
            let w = match p.real_contact(x) {
                RealContact::Single(r) => r.wheel_y,
                RealContact::TwoPoint { fictitious, .. } => fictitious.wheel_y,
            };
            (x * 1e3, w * 1e3)
        })
        .collect();
    let panels = [
        Panel {
            title: "Left equivalent (KEC) and real wheel profiles (paper Fig. 7)".into(),
            x_label: "s^k, and y of the real wheel [mm] (tape-circle datum)".into(),
            y_label: "f^k, and real radius increase r - r0 [mm]".into(),
            series: vec![
                Series::new("equivalent f^k(s^k)", fk, blue),
                Series::new("real wheel S1002", real, grey),
            ],
        },
        Panel {
            title: "Real contact parameter vs equivalent one (paper Figs. 9, 10, 14)".into(),
            x_label: "s^lk [mm]".into(),
            y_label: "s^lw, real wheel [mm]".into(),
            series: vec![
                Series::new("raw (with jumps)", raw, red),
                Series::new("regularised (Sect. 5.1)", reg, green),
            ],
        },
    ];
    draw_panels(path, &panels, 2, (1400, 550))
}
