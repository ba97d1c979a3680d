//! The normal force of the elastic contact is a continuous function of the
//! pose (issue 16 item 3; `search` module docs, "Persistence: zones minus
//! saddles"), its effective-penetration derivatives and rate match finite
//! differences, and a centred wheelset has no flange force.
//!
//! # The continuity bound
//!
//! The penetration `D(u)` of a wheel (the overlap at wheel profile
//! coordinate `u`, maximised over the angular and rail parameters) changes
//! with the pose at the rate `-n . (dP/dpose)`, so between two poses a step
//! `(dy, dz, droll, dyaw)` apart every value of `D` moves by at most
//! `L = hypot(dy, dz) + A (|droll| + |dyaw|)` (`|n| = 1`; `A` = 0.9 m bounds
//! the distance of a contact from the wheelset centre, 0.75 m lateral and
//! 0.46 m radial). Zone depths (maxima of `D`) and saddle depths (minima
//! between them) are then each `L`-Lipschitz. An effective depth is a
//! combination of such raw depths whose linearisation has weights `w_k`
//! (`EffectiveDepth`: 1 for the zone alone; zone, neighbour and saddle with
//! the split's weights when a saddle is shared), so it moves by at most
//! `W L` with `W = sum |w_k|`, and a zone appears or vanishes at zero
//! effective depth. With `F = k_h delta^1.5` and `delta <= D_max` (the
//! deepest zone of the two poses), a wheel with at most `N` carrying zones
//! in the two poses changes its normal force by at most
//!
//! ```text
//! |dF| <= N * 1.5 k_h sqrt(D_max) * W * L,
//! ```
//!
//! `W` the largest of the two poses' zones (a local bound: `W` is taken at
//! the ends of the step, and grows without limit where both zones and
//! their saddle meet at once). For the old per-zone sum of
//! every touching zone's `k_h D^1.5` (evaluated from the same searches)
//! `W = 1`. At 3 um steps and 0.33 mm (57.5 kN at elastic-1) that is about
//! 0.8 kN per zone, while a zone lost at finite depth steps by tens of kN.
//! The test asserts the bound for the effective forces and that the old
//! sum breaks it on the same sweeps (it does, by up to 132 kN). The bound is
//! exact (ratio 1) for one zone pressed straight down.
//!
//! The force vector of a wheel, `sum_i f_i n_i`, is checked too, where two
//! poses have the same touching zones: `|dF_vec| <= sum_i |df_i| + f_i
//! |dn_i|`, each `|df_i|` within one zone's share of the bound above. The
//! persistence pairing (the deeper zone keeps `D`, the other `D - s`) keeps
//! the scalar sum continuous but swaps the zones' forces where their depths
//! cross: it breaks this bound (by up to 11.5 kN at 75 kN), and the coach's
//! elastic-1 run locked on such a swap.

mod common;

use contact_elastic::{
    ElasticWheelsetContact, NormalLaw, PatchClass, WheelsetContactForces, WheelsetMotion,
    WheelsetPose3d,
};
use engine::{BodyHandle, RigidBody, SystemBuilder};
use nalgebra::Vector3;
use wheel_rail::irregularity::RailIrregularitySample;
use wheel_rail::placement::Side;
use wheel_rail::planar::WheelRailPair;
use wheel_rail::track::Track;

/// Bound on the distance of a contact point from the wheelset centre, m.
const ARM: f64 = 0.9;

/// Per-wheel totals of one evaluation: (persistence force, old per-zone
/// sum, deepest raw penetration, carrying zones, touching zones, largest
/// sum of |weights| of a carrying zone's effective depth).
fn totals(r: &WheelsetContactForces, law: NormalLaw, side: Side) -> Totals {
    let z = r.zones.side(side);
    let w = z
        .carrying()
        .map(|g| {
            g.effective
                .terms()
                .iter()
                .map(|t| t.weight.abs())
                .sum::<f64>()
        })
        .fold(1.0, f64::max);
    let old = z
        .touching()
        .map(|g| law.k_h * g.penetration.powf(1.5))
        .sum();
    let deep = z.touching().map(|g| g.penetration).fold(0.0, f64::max);
    (
        r.side_normal_force(side),
        old,
        deep,
        z.carrying().count(),
        z.touching_count(),
        w,
    )
}

type Totals = (f64, f64, f64, usize, usize, f64);

/// Outcome of one sweep.
#[derive(Debug, Default, Clone, Copy)]
struct SweepResult {
    steps: usize,
    /// Largest |dF| / bound of the persistence force, and |dF| there (N).
    worst_ratio: f64,
    worst_step: f64,
    worst_at: f64,
    /// Largest |dF| of the persistence force anywhere (N).
    largest_step: f64,
    /// Steps where the old per-zone sum breaks its bound, its worst |dF| (N).
    old_violations: usize,
    old_worst_step: f64,
    /// Evaluations with a saddle subtracted.
    with_saddle: usize,
    /// Force vectors (see [`zone_forces`]): largest |dF_vec| / bound of the
    /// shared split, steps checked, and for the persistence pairing (deeper
    /// zone F(D), the other F(D - s)) the steps over the same bound and its
    /// largest |dF_vec| there (N).
    vector_ratio: f64,
    vector_steps: usize,
    pairing_violations: usize,
    pairing_worst: f64,
}

/// Per touching zone of one wheel: (wheel y, force of the shared split,
/// force of the persistence pairing, normal, weight sum W of its effective
/// depth). `None` for the pairing where a zone has saddles on both sides.
type ZoneForces = Vec<(f64, f64, Option<f64>, Vector3<f64>, f64)>;

/// The touching zones' normal forces of one wheel (at rest) with the
/// shared saddle (the element's) and with the persistence pairing of the
/// same searches.
fn zone_forces(r: &WheelsetContactForces, law: NormalLaw, side: Side) -> ZoneForces {
    let zs = r.zones.side(side).all();
    let mut out = Vec::new();
    for (i, z) in zs.iter().enumerate() {
        if z.penetration <= 0.0 {
            continue;
        }
        let f_new = r
            .side_patches(side)
            .find(|p| p.geometry.wheel_y == z.wheel_y)
            .map_or(0.0, |p| p.normal_force);
        // Neighbours sharing a positive saddle.
        let partners: Vec<usize> = [i.wrapping_sub(1), i + 1]
            .into_iter()
            .filter(|&j| j < zs.len())
            .filter(|&j| {
                let (a, b) = (&zs[i], &zs[j]);
                a.saddle.is_some_and(|s| {
                    b.saddle.is_some_and(|t| t.wheel_y == s.wheel_y) && s.penetration > 0.0
                })
            })
            .collect();
        let f_pair = match partners.as_slice() {
            [] => Some(law.force(z.penetration, 0.0)),
            [j] => {
                let s = z.saddle.unwrap().penetration;
                let o = &zs[*j];
                let deeper =
                    z.penetration > o.penetration || (z.penetration == o.penetration && i < *j);
                Some(if deeper {
                    law.force(z.penetration, 0.0)
                } else {
                    law.force(z.penetration - s, 0.0)
                })
            }
            _ => None,
        };
        let w = z
            .effective
            .terms()
            .iter()
            .map(|t| t.weight.abs())
            .sum::<f64>();
        out.push((z.wheel_y, f_new, f_pair, z.normal, w.max(1.0)));
    }
    out
}

/// Evaluates `poses` (sweep parameter, pose) in order, both wheels at
/// rest, and measures every step against the bound of the module docs.
fn sweep(
    c: &mut ElasticWheelsetContact,
    law: NormalLaw,
    poses: impl Iterator<Item = (f64, WheelsetPose3d)>,
) -> SweepResult {
    let rails = RailIrregularitySample::default();
    let rest = WheelsetMotion::default();
    let mut res = SweepResult::default();
    let mut prev: Option<(WheelsetPose3d, [Totals; 2], [ZoneForces; 2])> = None;
    for (param, pose) in poses {
        let r = *c.evaluate_in_place(&pose, &rails, &rest).unwrap();
        let now = [totals(&r, law, Side::Left), totals(&r, law, Side::Right)];
        let zf = [
            zone_forces(&r, law, Side::Left),
            zone_forces(&r, law, Side::Right),
        ];
        if Side::BOTH
            .iter()
            .any(|&s| r.zones.side(s).all().iter().any(|z| z.saddle.is_some()))
        {
            res.with_saddle += 1;
        }
        if let Some((p, before, zf0)) = &prev {
            let (p, before) = (*p, *before);
            let l = (pose.y - p.y).hypot(pose.z - p.z)
                + ARM * ((pose.roll - p.roll).abs() + (pose.yaw - p.yaw).abs());
            for k in 0..2 {
                let (a, b) = (before[k], now[k]);
                let d_max = a.2.max(b.2);
                let n = a.3.max(b.3) as f64;
                let bound = n * 1.5 * law.k_h * d_max.sqrt() * a.5.max(b.5) * l;
                let step = (b.0 - a.0).abs();
                res.largest_step = res.largest_step.max(step);
                if bound > 0.0 && step / bound > res.worst_ratio {
                    res.worst_ratio = step / bound;
                    res.worst_step = step;
                    res.worst_at = param;
                }
                let n_old = a.4.max(b.4) as f64;
                let old_bound = n_old * 1.5 * law.k_h * d_max.sqrt() * l;
                let old_step = (b.1 - a.1).abs();
                if old_step > old_bound {
                    res.old_violations += 1;
                    res.old_worst_step = res.old_worst_step.max(old_step);
                }
            }
            // Force vectors of the two poses' zones, matched in order where
            // both have the same touching zones (within 1 mm): |dF_vec| <=
            // sum_i |df_i| + f_i |dn_i|, each |df_i| within the scalar bound
            // of one zone.
            for k in 0..2 {
                let (a, b) = (&zf0[k], &zf[k]);
                if a.len() != b.len() || a.iter().zip(b).any(|(x, y)| (x.0 - y.0).abs() > 1e-3) {
                    continue;
                }
                let d_max = before[k].2.max(now[k].2);
                let per_zone = 1.5 * law.k_h * d_max.sqrt() * l;
                let (mut fa, mut fb, mut bound) = (Vector3::zeros(), Vector3::zeros(), 0.0);
                let (mut pa, mut pb, mut pbound, mut pairing_ok) =
                    (Vector3::zeros(), Vector3::zeros(), 0.0, true);
                for (x, y) in a.iter().zip(b) {
                    fa += x.3 * x.1;
                    fb += y.3 * y.1;
                    bound += per_zone * x.4.max(y.4) + x.1 * (y.3 - x.3).norm();
                    match (x.2, y.2) {
                        (Some(u), Some(v)) => {
                            pa += x.3 * u;
                            pb += y.3 * v;
                            pbound += per_zone * 2.0 + u * (y.3 - x.3).norm();
                        }
                        _ => pairing_ok = false,
                    }
                }
                if bound > 0.0 {
                    res.vector_ratio = res.vector_ratio.max((fb - fa).norm() / bound);
                    res.vector_steps += 1;
                }
                let pstep = (pb - pa).norm();
                if pairing_ok && pstep > pbound {
                    res.pairing_violations += 1;
                    res.pairing_worst = res.pairing_worst.max(pstep);
                }
            }
            res.steps += 1;
        }
        prev = Some((pose, now, zf));
    }
    res
}

/// Lateral sweep along the rigid contact path: at each y the planar rigid
/// solution's height and roll, lowered by the static penetration of `load`
/// (so each wheel carries about `load` on the tread), with `yaw`.
fn lateral_poses(
    pair: &WheelRailPair,
    law: NormalLaw,
    load: f64,
    yaw: f64,
    (y0, y1, step): (f64, f64, f64),
) -> impl Iterator<Item = (f64, WheelsetPose3d)> + '_ {
    let delta = law.static_penetration(load);
    let n = ((y1 - y0) / step).round() as usize;
    (0..=n).map(move |k| {
        let y = y0 + step * k as f64;
        let rigid = pair.solve(y).unwrap();
        (
            y,
            WheelsetPose3d {
                y,
                z: 0.46 + rigid.pose.z - delta,
                roll: rigid.pose.roll,
                yaw,
            },
        )
    })
}

fn report(label: &str, r: &SweepResult) {
    eprintln!(
        "{label}: {} steps, worst {:.3} of the bound ({:.1} N at {:.4}), largest step {:.1} N, \
         {} with a saddle; old per-zone sum: {} steps over its bound, worst {:.1} N; \
         force vector: worst {:.3} of its bound ({} steps), pairing {} steps over it, worst {:.1} N",
        r.steps,
        r.worst_ratio,
        r.worst_step,
        r.worst_at * 1e3,
        r.largest_step,
        r.with_saddle,
        r.old_violations,
        r.old_worst_step,
        r.vector_ratio,
        r.vector_steps,
        r.pairing_violations,
        r.pairing_worst
    );
}

/// Lateral sweeps from -9 to +9 mm (both wheels: tread, both tread zones of
/// the centred wheelset, the root and the flank) in 3 um steps at 40, 57.5
/// and 75 kN per wheel (elastic-1), yaw 0 and +-5 mrad; a roll sweep
/// through the unloading of each wheel and vertical sweeps (through the
/// birth of the second zone by depth) at lateral positions with two zones.
/// Every step of the persistence force obeys the bound (module docs); the
/// old per-zone sum of the same searches breaks it.
#[test]
fn normal_force_is_continuous_along_pose_sweeps() {
    let pair = common::pair();
    let law = NormalLaw::ELASTIC_1;
    let mut c = common::contact(law, false);
    let mut all = Vec::new();
    for load in [40e3, 57.5e3, 75e3] {
        for yaw in [0.0, 5e-3, -5e-3] {
            let r = sweep(
                &mut c,
                law,
                lateral_poses(&pair, law, load, yaw, (-9e-3, 9e-3, 3e-6)),
            );
            report(
                &format!(
                    "y sweep (mm), {:.1} kN, yaw {:.0} mrad",
                    load * 1e-3,
                    yaw * 1e3
                ),
                &r,
            );
            all.push(r);
        }
    }
    // Roll through the unloading of either wheel at the centre, 57.5 kN.
    let delta = law.static_penetration(57.5e3);
    let rigid = pair.solve(0.0).unwrap();
    let r = sweep(
        &mut c,
        law,
        (0..=3000).map(|k| {
            let roll = -0.6e-3 + 0.4e-6 * k as f64;
            (
                roll,
                WheelsetPose3d {
                    y: 0.0,
                    z: 0.46 + rigid.pose.z - delta,
                    roll: rigid.pose.roll + roll,
                    yaw: 0.0,
                },
            )
        }),
    );
    report("roll sweep (mrad), 57.5 kN", &r);
    all.push(r);
    // Depth: from 50 um clear to 75 kN at lateral positions where a second
    // zone (tread or root) is born by depth.
    let deep = law.static_penetration(75e3);
    for y in [-0.48e-3, 0.22e-3, -4.12e-3, -5.59e-3] {
        let rigid = pair.solve(y).unwrap();
        let r = sweep(
            &mut c,
            law,
            (0..=2000).map(|k| {
                let d = -50e-6 + (deep + 50e-6) * k as f64 / 2000.0;
                (
                    d,
                    WheelsetPose3d {
                        y,
                        z: 0.46 + rigid.pose.z - d,
                        roll: rigid.pose.roll,
                        yaw: 0.0,
                    },
                )
            }),
        );
        report(&format!("z sweep (mm) at y = {:.2} mm", y * 1e3), &r);
        all.push(r);
    }
    let worst = all.iter().map(|r| r.worst_ratio).fold(0.0, f64::max);
    let old = all.iter().map(|r| r.old_violations).sum::<usize>();
    let old_worst = all.iter().map(|r| r.old_worst_step).fold(0.0, f64::max);
    let saddles = all.iter().map(|r| r.with_saddle).sum::<usize>();
    let vector = all.iter().map(|r| r.vector_ratio).fold(0.0, f64::max);
    let pairing = all.iter().map(|r| r.pairing_violations).sum::<usize>();
    let pairing_worst = all.iter().map(|r| r.pairing_worst).fold(0.0, f64::max);
    eprintln!(
        "worst step {worst:.3} of the bound; force vector {vector:.3}; old sum {old} steps over (worst {old_worst:.1} N); \
         pairing {pairing} steps over its vector bound (worst {pairing_worst:.1} N)"
    );
    assert!(
        vector <= 1.0 + 1e-9,
        "a step of a wheel's normal-force vector exceeds its bound: {vector:.3} of it"
    );
    // The persistence pairing (search module docs) keeps the scalar sum but
    // swaps the two zones' forces where their depths cross.
    assert!(
        pairing > 0 && pairing_worst > 5e3,
        "the persistence pairing should break the vector bound: {pairing} steps, worst {pairing_worst:.1} N"
    );
    // The bound is tight for a single zone pressed straight down (ratio
    // 1 up to rounding); 1e-9 is rounding.
    assert!(
        worst <= 1.0 + 1e-9,
        "a step of the persistence normal force exceeds its continuity bound: {worst:.3} of it"
    );
    assert!(saddles > 1000, "only {saddles} evaluations with a saddle");
    assert!(
        old > 0 && old_worst > 10e3,
        "the old per-zone sum should break the bound on these sweeps: {old} steps, worst {old_worst:.1} N"
    );
}

/// Elastic-2 (k_h = 1e12, 14-20 um deep): the same bound on a lateral sweep
/// at 57.5 kN with 5 mrad yaw, 1 um steps over the tread and the root.
#[test]
fn normal_force_is_continuous_at_elastic_2() {
    let pair = common::pair();
    let law = NormalLaw::ELASTIC_2;
    let mut c = common::contact(law, false);
    let r = sweep(
        &mut c,
        law,
        lateral_poses(&pair, law, 57.5e3, 5e-3, (-7e-3, 1e-3, 1e-6)),
    );
    report("elastic-2 y sweep (mm), 57.5 kN, yaw 5 mrad", &r);
    assert!(r.worst_ratio <= 1.0 + 1e-9, "{r:?}");
}

/// Effective penetration (zone minus saddle) and its derivatives: at every
/// pose of a coarse lateral sweep (57.5 kN, yaw 2 mrad, roll offset 0.05
/// mrad) where a zone has a saddle subtracted, `effective_dpen` matches
/// central differences of `effective_penetration` in y, z, roll and yaw; the
/// patch's `penetration_rate` for a motion with pose rates (plus the wheel
/// spinning about its axle) matches the directional difference of the
/// effective penetration along that motion, and its normal force is Eq. 14
/// of the effective penetration and rate.
#[test]
fn effective_depth_derivatives_match_finite_differences() {
    let pair = common::pair();
    let law = NormalLaw::ELASTIC_1;
    let mut c = common::contact(law, false);
    let rails = RailIrregularitySample::default();
    let rest = WheelsetMotion::default();
    let (mut checked, mut rates) = (0, 0);
    let mut worst: f64 = 0.0;
    let poses: Vec<_> = lateral_poses(&pair, law, 57.5e3, 2e-3, (-6.2e-3, 6.2e-3, 0.02e-3))
        .map(|(_, mut p)| {
            p.roll += 0.05e-3;
            p
        })
        .collect();
    // The effective penetration of the zone of one wheel nearest to wheel
    // profile coordinate `u`.
    let eff_at = |c: &mut ElasticWheelsetContact, p: &WheelsetPose3d, side: Side, u: f64| {
        let r = c.evaluate_in_place(p, &rails, &rest).unwrap();
        r.zones
            .side(side)
            .all()
            .iter()
            .min_by(|a, b| (a.wheel_y - u).abs().total_cmp(&(b.wheel_y - u).abs()))
            .map(|z| (z.wheel_y, z.effective_penetration, z.saddle.is_some()))
            .unwrap()
    };
    for pose in &poses {
        let r = *c.evaluate_in_place(pose, &rails, &rest).unwrap();
        for side in Side::BOTH {
            for z in r.zones.side(side).all() {
                if z.saddle.is_none() {
                    continue;
                }
                let d = z.effective_dpen();
                let h = 1e-8;
                let mut ok = true;
                let mut num = [0.0; 4];
                for (k, n) in num.iter_mut().enumerate() {
                    let shift = |s: f64| {
                        let mut p = *pose;
                        match k {
                            0 => p.y += s,
                            1 => p.z += s,
                            2 => p.roll += s,
                            _ => p.yaw += s,
                        }
                        p
                    };
                    let a = eff_at(&mut c, &shift(h), side, z.wheel_y);
                    let b = eff_at(&mut c, &shift(-h), side, z.wheel_y);
                    // The same zone with a saddle on both sides of the step.
                    if !(a.2 && b.2)
                        || (a.0 - z.wheel_y).abs() > 1e-5
                        || (b.0 - z.wheel_y).abs() > 1e-5
                    {
                        ok = false;
                        break;
                    }
                    *n = (a.1 - b.1) / (2.0 * h);
                }
                if !ok {
                    continue;
                }
                for k in 0..4 {
                    let err = (num[k] - d[k]).abs();
                    worst = worst.max(err);
                    assert!(
                        err < 1e-6 + 1e-4 * d[k].abs(),
                        "{side:?} y = {:.3} mm, zone at {:.3} mm: d eff/d pose[{k}] = {:e}, finite difference {:e}",
                        pose.y * 1e3,
                        z.wheel_y * 1e3,
                        d[k],
                        num[k]
                    );
                }
                checked += 1;
                // Rate along a motion: pose rates (y, z, roll, yaw) plus
                // the spin about the axle.
                let rate = [0.02, -0.01, 0.03, -0.02];
                let (sr, cr) = pose.roll.sin_cos();
                let (sy, cy) = pose.yaw.sin_cos();
                let roll_axis = Vector3::new(cy, sy, 0.0);
                let axle = Vector3::new(-sy * cr, cy * cr, sr);
                let motion = WheelsetMotion {
                    velocity: Vector3::new(10.0, rate[0], rate[1]),
                    angular_velocity: roll_axis * rate[2]
                        + Vector3::z() * rate[3]
                        + axle * (10.0 / 0.46),
                };
                let rm = *c.evaluate_in_place(pose, &rails, &motion).unwrap();
                let Some(p) = rm
                    .side_patches(side)
                    .find(|p| (p.geometry.wheel_y - z.wheel_y).abs() < 1e-9)
                else {
                    continue;
                };
                let ht = 1e-6;
                let along = |s: f64| WheelsetPose3d {
                    y: pose.y + s * rate[0],
                    z: pose.z + s * rate[1],
                    roll: pose.roll + s * rate[2],
                    yaw: pose.yaw + s * rate[3],
                };
                let a = eff_at(&mut c, &along(ht), side, z.wheel_y);
                let b = eff_at(&mut c, &along(-ht), side, z.wheel_y);
                let num_rate = (a.1 - b.1) / (2.0 * ht);
                let ana: f64 = (0..4).map(|k| d[k] * rate[k]).sum();
                assert!(
                    (p.penetration_rate - num_rate).abs() < 1e-7 + 1e-4 * num_rate.abs()
                        && (p.penetration_rate - ana).abs() < 1e-7 + 1e-5 * ana.abs(),
                    "{side:?} y = {:.3} mm: rate {:e}, finite difference {num_rate:e}, from the derivatives {ana:e}",
                    pose.y * 1e3,
                    p.penetration_rate
                );
                let expect = law.force(z.effective_penetration, p.penetration_rate);
                assert!((p.normal_force - expect).abs() <= 1e-9 * expect.max(1.0));
                rates += 1;
            }
        }
    }
    eprintln!(
        "{checked} zones with a saddle checked ({rates} rates), worst derivative error {worst:e}"
    );
    assert!(checked >= 20, "only {checked} zones with a saddle checked");
    assert!(rates >= 20, "only {rates} rates checked");
}

/// A centred wheelset on tangent track (40-75 kN per wheel, elastic-1 and
/// elastic-2) has no flange force: every patch, including the second tread
/// zone, is tread (`flange_fn`, `root_fn`, `flank_fn` outputs zero, `tread_fn
/// = fn`). Off-centre into the flange the outputs label the root and flank.
#[test]
fn centred_wheelset_has_no_flange_force() {
    let pair = common::pair();
    for law in [NormalLaw::ELASTIC_1, NormalLaw::ELASTIC_2] {
        for (y, load) in [(0.0, 40e3), (0.0, 57.5e3), (0.0, 75e3), (-7e-3, 57.5e3)] {
            let rigid = pair.solve(y).unwrap();
            let q0 = [
                0.0,
                y,
                0.46 + rigid.pose.z - law.static_penetration(load),
                rigid.pose.roll,
                0.0,
                0.0,
            ];
            let mut b = SystemBuilder::new(Track::straight());
            let ws = b.add_body(
                RigidBody::new("wheelset", 1813.0, [1120.0, 112.0, 1120.0]),
                q0,
                [0.0; 6],
            );
            assert_eq!(ws, BodyHandle(0));
            b.add_force(common::contact(law, false));
            let mut sys = b.build().unwrap();
            let x = sys.initial_state(0.0).unwrap();
            sys.evaluate_for_output(0.0, &x).unwrap();
            let names = sys.output_names();
            let mut out = vec![0.0; names.len()];
            sys.outputs_in_place(&mut out);
            let get = |n: &str| {
                out[names
                    .iter()
                    .position(|o| o.name == format!("contact.{n}"))
                    .unwrap_or_else(|| panic!("no output {n}"))]
            };
            for side in ["left", "right"] {
                let (f, t, fl) = (
                    get(&format!("{side}.fn")),
                    get(&format!("{side}.tread_fn")),
                    get(&format!("{side}.flange_fn")),
                );
                let (root, flank) = (
                    get(&format!("{side}_root_fn")),
                    get(&format!("{side}_flank_fn")),
                );
                eprintln!(
                    "k_h {:e}, y {:.1} mm, {side}: fn {:.2} kN, tread {:.2}, flange {:.2} (root {:.2}, flank {:.2}), {} patches",
                    law.k_h,
                    y * 1e3,
                    f * 1e-3,
                    t * 1e-3,
                    fl * 1e-3,
                    root * 1e-3,
                    flank * 1e-3,
                    get(&format!("{side}_patches"))
                );
                assert!(y != 0.0 || f > 0.5 * load, "{side} carries {f} N");
                assert!((fl - root - flank).abs() < 1e-9 * f);
                assert!((t + fl - f).abs() < 1e-9 * f);
                if y == 0.0 {
                    assert_eq!(fl, 0.0, "centred: {side} flange_fn {fl} N");
                    assert_eq!(t, f);
                } else if side == "right" {
                    // 7 mm toward the right flange: the right wheel is on
                    // its flange root or flank.
                    assert!(fl > 0.0, "right flange_fn at y = -7 mm: {fl} N");
                }
            }
        }
    }
    // The class boundaries.
    assert_eq!(PatchClass::of(0.0), PatchClass::Tread);
    assert_eq!(PatchClass::of(-0.1), PatchClass::Tread);
    assert_eq!(PatchClass::of(0.2), PatchClass::Tread);
    assert_eq!(PatchClass::of(0.27), PatchClass::Root);
    assert_eq!(PatchClass::of(1.0), PatchClass::Root);
    assert_eq!(PatchClass::of(1.22), PatchClass::Flank);
}
