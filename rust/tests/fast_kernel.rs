//! The fast kernel: every deposit, tap and discharge terminates and leaves a valid
//! packing (debug builds also check the lazy-fall invariant at every sweep), among equal
//! disks and among disks of several sizes.

use granjam::{
    DepositParams, DischargeOptions, ExitRule, FixedBodies, Kernel, Model, NeverInterrupt, Obstacle, Opening, Packing,
    Point, Polygon, Rng, RollArc, Support, Wall, deposit, discharge, random_initial, tap,
};

/// The fast kernel at step `delta` (the default model's kernel), the default rules
/// otherwise.
fn fast_model(delta: f64) -> Model {
    Model { delta, kernel: Kernel::Fast, ..Model::default() }
}

fn fast(delta: f64) -> DepositParams {
    fast_model(delta).deposit_params().unwrap()
}

#[test]
fn fast_taps_and_discharges_leave_valid_packings() {
    let width = 12.0;
    for seed in 0..4 {
        let mut rng = Rng::new(seed);
        let pos = random_initial(300, width, &FixedBodies::none(), 0.35, None, &mut rng, &NeverInterrupt).unwrap();
        let mut p = Packing::new(width, FixedBodies::none(), pos, None, None).unwrap();
        deposit(&mut p, &fast(0.0062), &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap();
        for (t, gamma) in [0.173, 0.447, 1.0, 1.414, 0.316, 0.447, 0.447, 0.7].iter().cycle().take(24).enumerate() {
            let params = fast_model(0.0062).tap_params(1.0 + gamma * gamma).unwrap();
            tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap_or_else(|e| panic!("seed {seed} tap {t}: {e}"));
            p.check_deposited().unwrap_or_else(|e| panic!("seed {seed} tap {t} (gamma {gamma}): {e}"));
        }
        let r = discharge(
            &p,
            &[Opening { aperture: 2.5, center: width / 2.0 }],
            &fast(0.0062),
            &mut rng,
            &NeverInterrupt,
            DischargeOptions::default(),
        )
        .unwrap();
        r.packing.check_deposited().unwrap();
        // Disks falling through the opening (below the base level) under the invariant.
        let through = Model { exit_rule: ExitRule::FallThrough, ..fast_model(0.0062) }.discharge_params().unwrap();
        let r = discharge(
            &p,
            &[Opening { aperture: 2.5, center: width / 2.0 }],
            &through,
            &mut rng,
            &NeverInterrupt,
            DischargeOptions::default(),
        )
        .unwrap();
        r.packing.check_deposited().unwrap();
        // Two openings at once, one at a wall, under both exit rules.
        let two = [Opening { aperture: 2.0, center: 0.5 }, Opening { aperture: 2.5, center: 7.0 }];
        for params in [fast(0.0062), through] {
            let r = discharge(&p, &two, &params, &mut rng, &NeverInterrupt, DischargeOptions::default()).unwrap();
            r.packing.check_deposited().unwrap();
            assert_eq!(r.exited.len() + r.packing.len(), p.len());
        }
    }
}

/// Taps `p` at each of `gammas` and discharges it once through `opening`, checking the
/// packing after each (debug builds assert the lazy-fall invariant at every sweep);
/// `case` names it in a failure. Returns the discharged packing.
fn taps_and_a_discharge(
    p: &mut Packing,
    model: &Model,
    gammas: &[f64],
    opening: Opening,
    rng: &mut Rng,
    case: &str,
) -> Packing {
    for (t, &gamma) in gammas.iter().enumerate() {
        let params = model.tap_params(1.0 + gamma * gamma).unwrap();
        tap(p, &params, rng, &NeverInterrupt).unwrap_or_else(|e| panic!("{case} tap {t}: {e}"));
        p.check_deposited().unwrap_or_else(|e| panic!("{case} tap {t} (gamma {gamma}): {e}"));
    }
    let r =
        discharge(p, &[opening], &model.discharge_params().unwrap(), rng, &NeverInterrupt, DischargeOptions::default())
            .unwrap();
    r.packing.check_deposited().unwrap_or_else(|e| panic!("{case} discharge: {e}"));
    r.packing
}

#[test]
fn fast_taps_and_discharges_in_hoppers_keep_the_invariant() {
    // Hoppers of 30° and 75° and an asymmetric one with an obstacle over the opening, at
    // Γ up to 2 (Monte Carlo steps longer than a diameter, which must not jump through a
    // wall). Debug builds assert the lazy-fall invariant, walls included, at every sweep.
    let width = 12.0;
    let hopper = |left: f64, right: f64| {
        let (l, r) = (4.5, 7.5);
        vec![
            Wall::new(0.0, l * left.to_radians().tan(), l, 0.0),
            Wall::new(r, 0.0, width, (width - r) * right.to_radians().tan()),
        ]
    };
    let scenes = [
        FixedBodies::of(vec![], hopper(30.0, 30.0)),
        FixedBodies::of(vec![], hopper(75.0, 75.0)),
        FixedBodies::of(vec![Obstacle::new(6.0, 3.0, 0.5)], hopper(45.0, 70.0)),
    ];
    for (s, bodies) in scenes.into_iter().enumerate() {
        let model = fast_model(0.0062);
        let mut rng = Rng::new(s as u64);
        let pos = random_initial(100, width, &bodies, 0.35, None, &mut rng, &NeverInterrupt).unwrap();
        let mut p = Packing::new(width, bodies.clone(), pos, None, None).unwrap();
        deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap();
        let opening = Opening { aperture: 3.0, center: width / 2.0 };
        let out = taps_and_a_discharge(&mut p, &model, &[0.447, 1.0, 2.0], opening, &mut rng, &format!("scene {s}"));
        assert_eq!(out.bodies, bodies);
    }
}

#[test]
fn fast_taps_and_discharges_among_polygons_keep_the_invariant() {
    // A flat plate and a triangle over the opening, a concave insert given clockwise and
    // one standing on the base against a wall, at Γ up to 2; equal disks and a ratio-1.4
    // mixture. Debug builds assert the lazy-fall invariant, the polygons' faces included.
    let width = 12.0;
    let poly = |v: &[(f64, f64)]| Polygon::new(v.iter().map(|&(x, y)| Point::new(x, y)).collect());
    let polygons = vec![
        poly(&[(4.5, 3.0), (7.5, 3.0), (7.5, 3.4), (4.5, 3.4)]),
        poly(&[(8.5, 5.0), (10.5, 5.0), (9.5, 6.5)]),
        poly(&[(5.0, 7.0), (5.0, 5.0), (3.0, 6.0), (1.0, 5.0), (1.0, 7.0)]),
        poly(&[(0.0, 0.0), (2.5, 0.0), (2.5, 1.5), (0.0, 2.5)]),
    ];
    let bodies = FixedBodies::with_polygons(vec![], vec![], polygons);
    bodies.check(width).unwrap();
    for (s, radii) in [None, Some(1.4)].into_iter().enumerate() {
        let model = fast_model(0.0062);
        let mut rng = Rng::new(40 + s as u64);
        let radii: Option<Vec<f64>> =
            radii.map(|ratio| (0..100).map(|k| if k % 2 == 0 { 0.5 } else { 0.5 * ratio }).collect());
        let pos = random_initial(100, width, &bodies, 0.35, radii.as_deref(), &mut rng, &NeverInterrupt).unwrap();
        let mut p = Packing::new(width, bodies.clone(), pos, None, radii).unwrap();
        deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap();
        let on_faces = p.supports.iter().flatten().filter(|s| matches!(s, Support::Wall(_))).count();
        assert!(on_faces > 0, "no disk rests on a polygon");
        let opening = Opening { aperture: 2.5, center: width / 2.0 };
        taps_and_a_discharge(&mut p, &model, &[0.447, 2.0], opening, &mut rng, &format!("case {s}"));
    }
}

#[test]
fn fast_taps_and_discharges_among_obstacles_keep_the_invariant() {
    // Obstacles above the opening, in a row, large and small, touching a wall and the
    // base; both roll arcs (the contact arc on a small obstacle is the longest move, which
    // sets the guard gap). Debug builds assert the lazy-fall invariant, obstacles
    // included, at every sweep; every packing is a valid deposit among the obstacles.
    let width = 12.0;
    let scenes = [
        vec![Obstacle::new(6.0, 3.0, 0.5)],
        vec![Obstacle::new(3.0, 3.0, 0.5), Obstacle::new(6.0, 3.0, 0.5), Obstacle::new(9.0, 3.0, 0.5)],
        vec![Obstacle::new(6.0, 4.0, 2.0)],
        vec![Obstacle::new(6.0, 2.0, 0.2)],
        vec![Obstacle::new(1.0, 3.0, 1.0), Obstacle::new(8.0, 1.0, 1.0)],
    ];
    for (s, obstacles) in scenes.into_iter().enumerate() {
        let bodies = FixedBodies::of_obstacles(obstacles);
        for (seed, roll_arc) in [(0, RollArc::Centre), (1, RollArc::Contact)] {
            let model = Model { roll_arc, ..fast_model(0.0062) };
            let mut rng = Rng::new(seed);
            let pos = random_initial(120, width, &bodies, 0.35, None, &mut rng, &NeverInterrupt).unwrap();
            let mut p = Packing::new(width, bodies.clone(), pos, None, None).unwrap();
            deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt).unwrap();
            p.check_deposited().unwrap();
            for (t, gamma) in [0.173, 0.447, 1.0, 1.414, 2.0].into_iter().enumerate() {
                let params = model.tap_params(1.0 + gamma * gamma).unwrap();
                tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap_or_else(|e| panic!("scene {s} tap {t}: {e}"));
                p.check_deposited().unwrap_or_else(|e| panic!("scene {s} tap {t} (gamma {gamma}): {e}"));
            }
            let opening = Opening { aperture: 2.5, center: width / 2.0 };
            let r = discharge(
                &p,
                &[opening],
                &model.discharge_params().unwrap(),
                &mut rng,
                &NeverInterrupt,
                DischargeOptions::default(),
            )
            .unwrap();
            r.packing.check_deposited().unwrap();
            assert_eq!(r.packing.bodies, bodies);
        }
    }
}

fn deposit_fast(width: f64, positions: Vec<Point>, delta: f64, seed: u64) -> Packing {
    let mut p = Packing::new(width, FixedBodies::none(), positions, None, None).unwrap();
    deposit(&mut p, &fast(delta), &mut Rng::new(seed), &NeverInterrupt).unwrap();
    p.check_deposited().unwrap();
    p
}

#[test]
fn fast_kernel_lands_a_lone_disk_exactly_on_the_base_and_stacks_a_column() {
    for delta in [1e-4, 0.0062, 0.05, 0.5, 5.0] {
        let p = deposit_fast(5.0, vec![Point::new(2.0, 70.3)], delta, 0);
        assert_eq!(p.positions[0], Point::new(2.0, 0.5), "delta {delta}");
        // A one-diameter-wide column of disks 1.5 apart: they stack at 0.5, 1.5, ...
        let column: Vec<Point> = (0..8).map(|k| Point::new(0.5, 0.5 + 1.5 * k as f64)).collect();
        let p = deposit_fast(1.0, column, delta, 1);
        let mut ys: Vec<f64> = p.positions.iter().map(|q| q.y).collect();
        ys.sort_by(f64::total_cmp);
        for (k, y) in ys.iter().enumerate() {
            assert!((y - (0.5 + k as f64)).abs() < 1e-9, "delta {delta}: {ys:?}");
        }
    }
}

#[test]
fn fast_kernel_handles_touching_rows_and_exact_columns_at_any_delta() {
    let width = 6.0;
    // Rows of touching disks far above the base, and exact columns of touching disks:
    // lockstep clusters with zero gaps.
    let mut rows = vec![];
    for r in 0..4 {
        for c in 0..6 {
            rows.push(Point::new(0.5 + c as f64, 20.0 + 3.0 * r as f64));
        }
    }
    let columns: Vec<Point> = (0..12).map(|k| Point::new(0.5 + 2.0 * (k % 3) as f64, 10.0 + (k / 3) as f64)).collect();
    for delta in [1e-3, 0.0062, 0.1, 1.0, 5.0] {
        for seed in 0..3 {
            deposit_fast(width, rows.clone(), delta, seed);
            deposit_fast(width, columns.clone(), delta, seed);
        }
    }
}

#[test]
fn fast_kernel_with_random_move_order_is_refused() {
    // By the model, and by the deposition when the parameters are built by hand.
    let random = granjam::MoveOrder::RandomPick;
    assert!(Model { move_order: random, ..fast_model(0.01) }.deposit_params().is_err());
    let mut params = fast(0.01);
    params.rules.move_order = random;
    let mut p = Packing::new(5.0, FixedBodies::none(), vec![Point::new(2.0, 3.0)], None, None).unwrap();
    let err = deposit(&mut p, &params, &mut Rng::new(0), &NeverInterrupt).unwrap_err();
    assert!(matches!(&err, granjam::Error::InvalidParameter(m) if m.contains("move_order='sweeps'")), "{err}");
    assert_eq!(p.positions[0], Point::new(2.0, 3.0), "refused before anything moved");
}

#[test]
fn tiny_steps_cost_no_memory() {
    // Issue 11, F1: the wake queue took 24/δ bytes (24 GB at δ = 1e-9, 24 TB at 1e-12)
    // and aborted the process. A lone disk at those steps lands at once.
    for delta in [1e-7, 1e-9, 1e-12] {
        let mut p =
            Packing::new(10.0, FixedBodies::none(), vec![Point::new(5.0, 1.5), Point::new(2.0, 4.0)], None, None)
                .unwrap();
        let stats = deposit(&mut p, &fast(delta), &mut Rng::new(0), &NeverInterrupt).unwrap();
        p.check_deposited().unwrap();
        // On the base, to within ZERO_MOVE (a shorter landing is a zero-length move).
        assert!(p.positions.iter().all(|q| (q.y - 0.5).abs() <= 1e-12), "delta {delta}: {:?}", p.positions);
        assert!(stats.lazy_falls > 0);
    }
}

#[test]
fn a_fall_of_any_length_is_one_long_lazy_fall() {
    // Issue 20, item 5: a lazy fall was at most a diameter long, so a disk dropped from
    // 1e9 took 1e9 wakes (3 minutes). From above `LONG_FALL_ABOVE` it now falls to a
    // diameter above the base in one step, whatever the height, and lands.
    for (y, delta) in [(2000.0, 0.0062), (1e9, 0.0062), (1e12, 0.0062), (1e9, 0.5), (1e6, 1e-5)] {
        let mut p = Packing::new(10.0, FixedBodies::none(), vec![Point::new(5.0, y)], None, None).unwrap();
        let stats = deposit(&mut p, &fast(delta), &mut Rng::new(0), &NeverInterrupt).unwrap();
        // On the base, to within ZERO_MOVE (a shorter landing is a zero-length move).
        let q = p.positions[0];
        assert!(q.x == 5.0 && (q.y - 0.5).abs() <= 1e-12, "y {y}, delta {delta}: {q:?}");
        assert_eq!(stats.long_falls, 1, "y {y}, delta {delta}: {stats:?}");
        assert!(stats.moves < 10, "y {y}, delta {delta}: {stats:?}");
    }
    // Below it, nothing changed: a lazy fall per diameter.
    let mut p = Packing::new(10.0, FixedBodies::none(), vec![Point::new(5.0, 1000.0)], None, None).unwrap();
    let stats = deposit(&mut p, &fast(0.0062), &mut Rng::new(0), &NeverInterrupt).unwrap();
    assert_eq!((p.positions[0], stats.long_falls), (Point::new(5.0, 0.5), 0));
}

#[test]
fn long_falls_onto_a_pile_and_among_each_other_keep_the_invariant() {
    // Disks far above a pile, alone, in touching pairs and rows (lockstep clusters, one
    // of which may start a long fall and the other not), at heights from just above
    // `LONG_FALL_ABOVE` to 1e9: they wake before they reach the pile or each other (the
    // debug build checks the invariant at every sweep) and land on the pile.
    let width = 10.0;
    for seed in 0..3 {
        let mut rng = Rng::new(seed);
        let mut pos = random_initial(120, width, &FixedBodies::none(), 0.35, None, &mut rng, &NeverInterrupt).unwrap();
        for k in 0..30 {
            let x = 0.5 + rng.uniform() * (width - 1.0);
            let y = [1030.0, 5e3, 1e5, 1e9][k % 4] * (1.0 + rng.uniform());
            pos.push(Point::new(x, y));
            if k % 3 == 0 && x + 1.0 <= width - 0.5 {
                pos.push(Point::new(x + 1.0 + 1e-7, y + 0.3));
            }
            if k % 5 == 0 {
                pos.push(Point::new(x, y + 1.0 + 1e-9));
            }
        }
        let n = pos.len();
        let mut p = Packing::new(width, FixedBodies::none(), pos, None, None).unwrap();
        let stats = deposit(&mut p, &fast(0.0062), &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(stats.long_falls >= 30, "seed {seed}: {stats:?}");
        assert!(p.positions.iter().all(|q| q.y < 2.0 * n as f64), "seed {seed}: all landed on the pile");
        // A strong tap of the result: every disk goes up by A = 1e6 + 1, MC loops and all.
        let params = fast_model(0.0062).tap_params(1.0 + 1e6).unwrap();
        let stats = tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap_or_else(|e| panic!("seed {seed}, tap: {e}"));
        assert!(stats.deposit.long_falls > 0);
    }
}

/// `n` disks of radii `radii` placed at random (largest first) in a box `width` wide
/// among `bodies`, unsupported.
fn mixture(width: f64, bodies: &FixedBodies, radii: &[f64], rng: &mut Rng) -> Packing {
    let pos = random_initial(radii.len(), width, bodies, 0.3, Some(radii), rng, &NeverInterrupt).unwrap();
    Packing::new(width, bodies.clone(), pos, Some(vec![[Support::None; 2]; radii.len()]), Some(radii.to_vec())).unwrap()
}

/// The radii of the mixtures below: bidisperse at ratios 1.2, 1.4, 3 and 10 (half large,
/// a tenth at 10, whose large disks fill the box otherwise), and two polydisperse
/// spreads of diameters, one about the unit (0.6 to 1.8, cells of 1.8) and one below it
/// (0.3 to 0.9: cells smaller than a unit, which the lazy cells must follow).
fn mixtures(n: usize, rng: &mut Rng) -> Vec<(String, Vec<f64>)> {
    let mut out = vec![];
    for ratio in [1.2, 1.4, 3.0, 10.0] {
        let large = if ratio >= 10.0 { n / 10 } else { n / 2 };
        out.push((
            format!("ratio {ratio}"),
            (0..n).map(|i| if i % (n / large) == 0 { 0.5 * ratio } else { 0.5 }).collect(),
        ));
    }
    for (lo, hi) in [(0.6, 1.8), (0.3, 0.9)] {
        out.push((format!("diameters {lo} to {hi}"), (0..n).map(|_| 0.5 * (lo + (hi - lo) * rng.uniform())).collect()));
    }
    out
}

#[test]
fn fast_taps_and_discharges_of_mixtures_in_hoppers_keep_the_invariant() {
    // Mixtures among inclined walls: a lazy fall's search for the walls it may meet reaches
    // the capsule of each disk's own radius. Hoppers of 30° and 60° and an asymmetric one,
    // ratios 1.4 and 3, taps up to Γ = 2; debug builds assert the invariant, walls and
    // radii included, at every sweep.
    let width = 14.0;
    let hopper = |left: f64, right: f64| {
        let (l, r) = (5.0, 9.0);
        vec![
            Wall::new(0.0, l * left.to_radians().tan(), l, 0.0),
            Wall::new(r, 0.0, width, (width - r) * right.to_radians().tan()),
        ]
    };
    for (s, (left, right)) in [(30.0, 30.0), (60.0, 60.0), (30.0, 60.0)].into_iter().enumerate() {
        let bodies = FixedBodies::of(vec![], hopper(left, right));
        for (ratio, seed) in [(1.4, 0u64), (3.0, 1u64)] {
            let mut rng = Rng::new(seed + 10 * s as u64);
            let n = 100;
            let radii: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 0.5 * ratio } else { 0.5 }).collect();
            let model = fast_model(0.0062);
            let mut p = mixture(width, &bodies, &radii, &mut rng);
            let name = format!("hopper ({left}, {right}), ratio {ratio}");
            let stats = deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            p.check_deposited().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(stats.lazy_falls > 0, "{name}: {stats:?}");
            for (t, gamma) in [0.447, 1.0, 2.0].into_iter().enumerate() {
                let params = model.tap_params(1.0 + gamma * gamma).unwrap();
                tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap_or_else(|e| panic!("{name}, tap {t}: {e}"));
                p.check_deposited().unwrap_or_else(|e| panic!("{name}, tap {t} (gamma {gamma}): {e}"));
                assert_eq!(p.radii, radii);
            }
            let opening = Opening { aperture: 4.0, center: 7.0 };
            let r = discharge(
                &p,
                &[opening],
                &model.discharge_params().unwrap(),
                &mut rng,
                &NeverInterrupt,
                DischargeOptions::default(),
            )
            .unwrap_or_else(|e| panic!("{name}, discharge: {e}"));
            r.packing.check_deposited().unwrap_or_else(|e| panic!("{name}, discharge: {e}"));
        }
    }
}

#[test]
fn fast_taps_and_discharges_of_mixtures_keep_the_invariant() {
    // Deposits, taps from Γ = 0.173 to 2 and discharges under both exit rules, both roll
    // arcs (the contact arc of a large disk on a small one is the longest move, (1 +
    // ratio) δ, which sets the guard gap). Debug builds assert the lazy-fall invariant,
    // with the radii, at every sweep; every packing is a valid deposit keeping its radii.
    let width = 14.0;
    for seed in 0..3u64 {
        let mut rng = Rng::new(seed);
        for (name, radii) in mixtures(120, &mut rng) {
            let roll_arc = if seed == 1 { RollArc::Contact } else { RollArc::Centre };
            let model = Model { roll_arc, ..fast_model(0.0062) };
            let mut p = mixture(width, &FixedBodies::none(), &radii, &mut rng);
            let stats = deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt)
                .unwrap_or_else(|e| panic!("{name}, seed {seed}: {e}"));
            p.check_deposited().unwrap_or_else(|e| panic!("{name}, seed {seed}: {e}"));
            assert!(stats.lazy_falls > stats.falls, "{name}, seed {seed}: {stats:?}");
            let mut lazy = 0;
            for (t, gamma) in [0.173, 0.447, 1.0, 2.0, 0.316].into_iter().enumerate() {
                let params = model.tap_params(1.0 + gamma * gamma).unwrap();
                let stats = tap(&mut p, &params, &mut rng, &NeverInterrupt)
                    .unwrap_or_else(|e| panic!("{name}, seed {seed}, tap {t}: {e}"));
                p.check_deposited().unwrap_or_else(|e| panic!("{name}, seed {seed}, tap {t} (gamma {gamma}): {e}"));
                assert_eq!(p.radii, radii);
                lazy += stats.deposit.lazy_falls;
            }
            assert!(lazy > 0, "{name}, seed {seed}: no lazy fall in the taps");
            for exit_rule in [ExitRule::AtBase, ExitRule::FallThrough] {
                let params = Model { exit_rule, ..model }.discharge_params().unwrap();
                let opening = Opening { aperture: 3.0, center: width / 2.0 };
                let r = discharge(&p, &[opening], &params, &mut rng, &NeverInterrupt, DischargeOptions::default())
                    .unwrap_or_else(|e| panic!("{name}, seed {seed}, {exit_rule:?}: {e}"));
                r.packing.check_deposited().unwrap_or_else(|e| panic!("{name}, seed {seed}, {exit_rule:?}: {e}"));
                let kept: Vec<f64> = r.kept.iter().map(|&k| radii[k as usize]).collect();
                assert_eq!(r.packing.radii, kept);
            }
        }
    }
}

#[test]
fn fast_deposits_of_mixtures_are_valid_on_many_seeds() {
    // Fresh pours of every mixture on many seeds, in a box and among obstacles, each a
    // valid deposit (no overlap beyond the tolerance, every disk on the base or on two
    // supports), with the invariant asserted at every sweep.
    let width = 10.0;
    let scenes = [FixedBodies::none(), FixedBodies::of_obstacles(vec![Obstacle::new(5.0, 3.0, 0.8)])];
    for seed in 0..12u64 {
        let mut rng = Rng::new(100 + seed);
        for (name, radii) in mixtures(60, &mut rng) {
            let bodies = &scenes[seed as usize % 2];
            let mut p = mixture(width, bodies, &radii, &mut rng);
            deposit(&mut p, &fast(0.0062), &mut rng, &NeverInterrupt)
                .unwrap_or_else(|e| panic!("{name}, seed {seed}: {e}"));
            p.check_deposited().unwrap_or_else(|e| panic!("{name}, seed {seed}: {e}"));
        }
    }
}

#[test]
fn lazy_falls_of_unequal_disks_stop_a_guard_gap_short() {
    // A large disk (diameter 3) falling onto a small one at rest, a small one onto a
    // large one, a large one onto a very small one: each falls lazily, lands at the sum of
    // the radii and rolls off onto the base; a long fall from high up lands on the base at
    // its own radius.
    for (r_low, r_high) in [(0.5, 1.5), (1.5, 0.5), (0.15, 1.5)] {
        let positions = vec![Point::new(4.0, r_low), Point::new(4.1, 40.0)];
        let mut p = Packing::new(
            8.0,
            FixedBodies::none(),
            positions,
            Some(vec![[Support::Base, Support::None], [Support::None; 2]]),
            Some(vec![r_low, r_high]),
        )
        .unwrap();
        let stats = deposit(&mut p, &fast(0.0062), &mut Rng::new(0), &NeverInterrupt).unwrap();
        assert!(stats.lazy_falls > 0);
        let q = p.positions[1];
        assert!(q.x > 4.1 && (q.y - r_high).abs() <= 1e-12, "{r_low}, {r_high}: {q:?}");
        assert_eq!(p.supports[1], [Support::Base, Support::None]);
        p.check_deposited().unwrap();
    }
    for (r, y) in [(1.5, 5e4), (0.2, 1e9)] {
        let mut p = Packing::new(
            8.0,
            FixedBodies::none(),
            vec![Point::new(4.0, y), Point::new(2.0, 0.5)],
            Some(vec![[Support::None; 2]; 2]),
            Some(vec![r, 0.5]),
        )
        .unwrap();
        let stats = deposit(&mut p, &fast(0.0062), &mut Rng::new(0), &NeverInterrupt).unwrap();
        assert_eq!(stats.long_falls, 1, "{stats:?}");
        assert!((p.positions[0].y - r).abs() <= 1e-12, "{:?}", p.positions[0]);
    }
}
