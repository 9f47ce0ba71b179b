//! Continuous recirculation (issue 32): a discharge that puts every disk out back above
//! the free surface while it flows keeps its N disks, ends at rest in a valid packing
//! (jammed, or with its openings closed after `stop_after` disks out), is the plain
//! discharge until its first disk out, and keeps the fast kernel's lazy-fall invariant
//! (asserted at every sweep in debug builds), in every scene kind and among disks of two
//! sizes.

use granjam::{
    DepositParams, DischargeOptions, DischargeResult, ExitRule, FixedBodies, Kernel, Model, NeverInterrupt, Obstacle,
    Opening, Packing, Point, Polygon, Recirculation, Rng, Wall, deposit, discharge, random_initial,
};

fn params(kernel: Kernel, delta: f64) -> DepositParams {
    Model { delta, kernel, ..Model::default() }.deposit_params().unwrap()
}

fn silo(n: usize, width: f64, bodies: FixedBodies, radii: Option<Vec<f64>>, seed: u64) -> Packing {
    let mut rng = Rng::new(seed);
    let pos = random_initial(n, width, &bodies, 0.35, radii.as_deref(), &mut rng, &NeverInterrupt).unwrap();
    let mut p = Packing::new(width, bodies, pos, None, radii).unwrap();
    deposit(&mut p, &params(Kernel::Fast, 0.0062), &mut rng, &NeverInterrupt).unwrap();
    p
}

fn recirculating(
    p: &Packing,
    opening: Opening,
    params: &DepositParams,
    seed: u64,
    stop_after: Option<u64>,
    remove: &[u32],
) -> DischargeResult {
    let recirculation = Some(Recirculation { seed: 77, stop_after });
    let options = DischargeOptions { recirculation, remove, ..DischargeOptions::default() };
    discharge(p, &[opening], params, &mut Rng::new(seed), &NeverInterrupt, options).unwrap()
}

/// What every recirculating discharge must be: all disks still in under their indices,
/// at rest in a valid packing, jammed or stopped, with the disks out counted.
fn check(p: &Packing, r: &DischargeResult, stop_after: Option<u64>, what: &str) {
    assert_eq!(r.packing.len(), p.len(), "{what}: N changed");
    assert_eq!(r.kept, (0..p.len() as u32).collect::<Vec<_>>(), "{what}");
    assert_eq!(r.packing.radii, p.radii, "{what}: a disk came back with another radius");
    r.packing.check_deposited().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(r.exit_positions.len(), r.exited.len(), "{what}");
    assert_eq!(r.exit_sweeps.len(), r.exited.len(), "{what}");
    assert!(r.exit_sweeps.windows(2).all(|w| w[0] <= w[1]), "{what}");
    match stop_after {
        Some(m) if r.stopped => {
            assert_eq!(r.exited.len() as u64, m, "{what}: stopped before or after its last disk out");
            assert!(!r.jammed && r.blocking.is_empty(), "{what}: a stopped flow names no arch");
        }
        _ => {
            assert!(!r.stopped, "{what}");
            assert!(r.jammed, "{what}: a recirculating silo never runs out here");
            assert!(!r.blocking.is_empty(), "{what}");
        }
    }
}

#[test]
fn a_recirculating_box_keeps_its_disks_and_ends_valid() {
    // At D = 5 a silo of 200 rarely jams before 250 disks out: most flows stop.
    let mut stopped = 0;
    for kernel in [Kernel::Plain, Kernel::Fast] {
        let params = params(kernel, 0.02);
        for seed in 0..4 {
            let p = silo(200, 10.0, FixedBodies::none(), None, seed);
            let opening = Opening { aperture: 3.0, center: 5.0 };
            let jammed = recirculating(&p, opening, &params, seed, None, &[]);
            check(&p, &jammed, None, &format!("{kernel:?} seed {seed}"));
            // A wide opening flows on until the openings close.
            let wide = Opening { aperture: 5.0, center: 5.0 };
            let r = recirculating(&p, wide, &params, seed, Some(250), &[]);
            check(&p, &r, Some(250), &format!("{kernel:?} seed {seed}, D = 5"));
            if r.stopped {
                stopped += 1;
                // More disks out than the silo holds: disks left again.
                let mut seen = r.exited.clone();
                seen.sort_unstable();
                seen.dedup();
                assert!(seen.len() < r.exited.len(), "{kernel:?} seed {seed}: no disk left twice");
            }
        }
    }
    assert!(stopped >= 5, "only {stopped} of 8 flows at D = 5 reached 250 disks out");
}

#[test]
fn until_its_first_disk_out_it_is_the_plain_discharge() {
    // The recirculation draws from its own stream, so the dynamics' stream is the
    // same: the first disk out leaves at the same sweep, from the same place.
    for kernel in [Kernel::Plain, Kernel::Fast] {
        let params = params(kernel, 0.02);
        for seed in 0..6 {
            let p = silo(200, 10.0, FixedBodies::none(), None, 10 + seed);
            let opening = Opening { aperture: 2.5, center: 5.0 };
            let plain =
                discharge(&p, &[opening], &params, &mut Rng::new(seed), &NeverInterrupt, DischargeOptions::default())
                    .unwrap();
            let r = recirculating(&p, opening, &params, seed, None, &[]);
            if plain.exited.is_empty() {
                assert!(r.exited.is_empty());
                assert_eq!(r.packing, plain.packing);
                continue;
            }
            assert_eq!(r.exited[0], plain.exited[0], "{kernel:?} seed {seed}");
            assert_eq!(r.exit_sweeps[0], plain.exit_sweeps[0], "{kernel:?} seed {seed}");
            assert_eq!(r.exit_positions[0], plain.exit_positions[0], "{kernel:?} seed {seed}");
        }
    }
}

#[test]
fn the_same_seeds_give_the_same_flow() {
    let p = silo(200, 10.0, FixedBodies::none(), None, 3);
    let opening = Opening { aperture: 4.0, center: 5.0 };
    let params = params(Kernel::Fast, 0.0062);
    let a = recirculating(&p, opening, &params, 5, Some(150), &[]);
    let b = recirculating(&p, opening, &params, 5, Some(150), &[]);
    assert_eq!(a, b);
    // Another recirculation stream puts the disks back elsewhere.
    let options = DischargeOptions {
        recirculation: Some(Recirculation { seed: 78, stop_after: Some(150) }),
        ..DischargeOptions::default()
    };
    let c = discharge(&p, &[opening], &params, &mut Rng::new(5), &NeverInterrupt, options).unwrap();
    assert_ne!(a.packing.positions, c.packing.positions);
}

#[test]
fn disks_removed_first_come_back_too() {
    let p = silo(200, 10.0, FixedBodies::none(), None, 4);
    let opening = Opening { aperture: 3.0, center: 5.0 };
    let params = params(Kernel::Fast, 0.02);
    let lowest = (0..p.len() as u32)
        .filter(|&i| (p.positions[i as usize].x - 5.0).abs() <= 1.5)
        .min_by(|&a, &b| p.positions[a as usize].y.total_cmp(&p.positions[b as usize].y))
        .unwrap();
    let r = recirculating(&p, opening, &params, 1, None, &[lowest]);
    check(&p, &r, None, "removed first");
    assert!(!r.exited.is_empty() || r.packing.positions[lowest as usize] != p.positions[lowest as usize]);
}

#[test]
fn every_scene_kind_and_two_sizes_keep_the_invariant() {
    // Walls (a hopper), an obstacle over the opening, a polygon, and a 1.4 mixture:
    // the returns enter above every fixed body, and the fast kernel's debug invariant
    // holds at every sweep.
    let width = 12.0;
    let hopper = vec![Wall::new(0.0, 4.0, 4.0, 0.0), Wall::new(8.0, 0.0, 12.0, 4.0)];
    let triangle = Polygon::new(vec![Point::new(5.0, 3.0), Point::new(7.0, 3.0), Point::new(6.0, 4.0)]);
    let scenes = [
        ("hopper", FixedBodies::of(vec![], hopper)),
        ("obstacle", FixedBodies::of_obstacles(vec![Obstacle::new(6.0, 3.0, 0.5)])),
        ("polygon", FixedBodies::with_polygons(vec![], vec![], vec![triangle])),
        ("box", FixedBodies::none()),
    ];
    for (name, bodies) in scenes {
        for mixture in [false, true] {
            let n = 150;
            let radii = mixture.then(|| (0..n).map(|k| if k % 2 == 0 { 0.5 } else { 0.7 }).collect::<Vec<_>>());
            let p = silo(n, width, bodies.clone(), radii, 7);
            for kernel in [Kernel::Plain, Kernel::Fast] {
                let params = params(kernel, 0.02);
                let opening = Opening { aperture: 3.5, center: 6.0 };
                let r = recirculating(&p, opening, &params, 2, Some(200), &[]);
                check(&p, &r, Some(200), &format!("{name}, mixture {mixture}, {kernel:?}"));
            }
        }
    }
}

#[test]
fn bad_recirculations_are_refused_by_name() {
    let p = silo(100, 8.0, FixedBodies::none(), None, 1);
    let opening = Opening { aperture: 3.0, center: 4.0 };
    let zero = DischargeOptions {
        recirculation: Some(Recirculation { seed: 1, stop_after: Some(0) }),
        ..DischargeOptions::default()
    };
    let e = discharge(&p, &[opening], &params(Kernel::Plain, 0.02), &mut Rng::new(1), &NeverInterrupt, zero)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stop_after"), "{e}");
    let through = Model { delta: 0.02, kernel: Kernel::Plain, exit_rule: ExitRule::FallThrough, ..Model::default() }
        .deposit_params()
        .unwrap();
    let options = DischargeOptions {
        recirculation: Some(Recirculation { seed: 1, stop_after: None }),
        ..DischargeOptions::default()
    };
    let e = discharge(&p, &[opening], &through, &mut Rng::new(1), &NeverInterrupt, options).unwrap_err().to_string();
    assert!(e.contains("at_base"), "{e}");
}
