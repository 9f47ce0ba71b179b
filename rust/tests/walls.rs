//! Inclined walls: analytic contacts and valid deposits, taps and discharges in hoppers
//! (`docs/reference/model.md`, "Inclined walls").

use granjam::{
    DischargeOptions, FixedBodies, Kernel, Model, NeverInterrupt, Opening, Packing, Point, Rng, Support, Wall, deposit,
    discharge, random_initial, tap,
};

fn params(kernel: Kernel, delta: f64) -> granjam::DepositParams {
    Model { delta, kernel, ..Model::default() }.deposit_params().unwrap()
}

fn one_disk(width: f64, walls: Vec<Wall>, at: Point, kernel: Kernel) -> Packing {
    let mut p = Packing::new(width, FixedBodies::of(vec![], walls), vec![at], None, None).unwrap();
    deposit(&mut p, &params(kernel, 0.0062), &mut Rng::new(1), &NeverInterrupt).unwrap();
    p.check_deposited().unwrap();
    p
}

#[test]
fn a_disk_on_an_incline_rolls_to_the_corner_with_the_base() {
    for kernel in [Kernel::Plain, Kernel::Fast] {
        let wall = Wall::new(0.0, 5.0, 5.0, 0.0);
        let p = one_disk(10.0, vec![wall], Point::new(2.0, 8.0), kernel);
        let c = p.positions[0];
        assert_eq!(p.supports[0], [Support::Base, Support::None]);
        // On the base and 1/2 from the wall: x = 5 + 0.5 tan(22.5°) · ... = 4.5 + 0.5 √2.
        assert!((c.y - 0.5).abs() < 1e-15, "{c:?}");
        assert!((c.x - (4.5 + 0.5 * 2f64.sqrt())).abs() < 1e-12, "{c:?}");
        assert!((wall.distance(c) - 0.5).abs() < 1e-12);
    }
}

#[test]
fn a_disk_in_a_v_rests_at_the_bottom_touching_both_walls() {
    for (kernel, x) in [(Kernel::Plain, 4.0), (Kernel::Fast, 6.3), (Kernel::Plain, 5.0)] {
        let walls = vec![Wall::new(2.0, 6.0, 5.0, 1.0), Wall::new(5.0, 1.0, 8.0, 6.0)];
        let p = one_disk(10.0, walls.clone(), Point::new(x, 9.0), kernel);
        let c = p.positions[0];
        let expected = 1.0 + 0.5 * 1.36f64.sqrt() / 0.6;
        assert!((c.x - 5.0).abs() < 1e-12 && (c.y - expected).abs() < 1e-12, "{c:?}");
        for w in &walls {
            assert!((w.distance(c) - 0.5).abs() < 1e-12);
        }
        let mut s = p.supports[0];
        s.sort_by_key(|s| s.code());
        assert_eq!(s, [Support::Wall(1), Support::Wall(0)]);
    }
}

#[test]
fn a_disk_rolls_over_the_end_of_a_wall_and_falls() {
    // A short incline in the air: the disk slides to its lower end, rolls over it and
    // falls to the base below.
    let wall = Wall::new(2.0, 6.0, 4.0, 4.0);
    let p = one_disk(10.0, vec![wall], Point::new(2.5, 9.0), Kernel::Plain);
    let c = p.positions[0];
    assert_eq!(p.supports[0], [Support::Base, Support::None]);
    assert!((c.x - 4.5).abs() < 1e-9 && c.y == 0.5, "{c:?}");
}

/// The two walls of a hopper of `angles` (degrees from the horizontal) whose feet are the
/// edges of an opening `d` wide in the middle of a box `width` wide.
fn hopper(width: f64, d: f64, angles: (f64, f64)) -> Vec<Wall> {
    let (l, r) = (0.5 * (width - d), 0.5 * (width + d));
    let (tl, tr) = (angles.0.to_radians().tan(), angles.1.to_radians().tan());
    vec![Wall::new(0.0, l * tl, l, 0.0), Wall::new(r, 0.0, width, (width - r) * tr)]
}

fn check_valid(p: &Packing) {
    p.check_deposited().unwrap();
    for c in &p.positions {
        for w in p.bodies.walls() {
            assert!(w.distance(*c) >= 0.5 - 1e-9, "{c:?} overlaps {w:?}");
        }
    }
}

#[test]
fn deposits_taps_and_discharges_in_hoppers_end_valid() {
    let width = 12.0;
    for (case, angles) in [(30.0, 30.0), (45.0, 45.0), (60.0, 60.0), (75.0, 75.0), (45.0, 70.0)].into_iter().enumerate()
    {
        let walls = hopper(width, 3.0, angles);
        let bodies = FixedBodies::of(vec![], walls);
        for kernel in [Kernel::Plain, Kernel::Fast] {
            for seed in 0..3u64 {
                let model = Model { delta: 0.02, kernel, ..Model::default() };
                let mut rng = Rng::new(seed + 10 * case as u64);
                let start = random_initial(80, width, &bodies, 0.35, None, &mut rng, &NeverInterrupt).unwrap();
                let mut p = Packing::new(width, bodies.clone(), start, None, None).unwrap();
                deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt).unwrap();
                check_valid(&p);
                tap(&mut p, &model.tap_params(1.0 + 0.7 * 0.7).unwrap(), &mut rng, &NeverInterrupt).unwrap();
                check_valid(&p);
                let opening = Opening { aperture: 3.0, center: 0.5 * width };
                let out = discharge(
                    &p,
                    &[opening],
                    &model.discharge_params().unwrap(),
                    &mut rng,
                    &NeverInterrupt,
                    DischargeOptions::default(),
                )
                .unwrap();
                assert!(!out.exited.is_empty(), "{angles:?} {kernel:?} {seed}");
                check_valid(&out.packing);
            }
        }
    }
}

/// Disk 0 of radius `r` (with a second, resting disk of radius 1 far away on the base,
/// so that the packing has several sizes and takes their path) deposited by the plain kernel.
fn sized_disk(width: f64, walls: Vec<Wall>, at: Point, r: f64) -> Packing {
    let positions = vec![at, Point::new(width - 1.0, 1.0)];
    let supports = vec![[Support::None; 2], [Support::Base, Support::None]];
    let bodies = FixedBodies::of(vec![], walls);
    let mut p = Packing::new(width, bodies, positions, Some(supports), Some(vec![r, 1.0])).unwrap();
    deposit(&mut p, &params(Kernel::Plain, 0.0062), &mut Rng::new(1), &NeverInterrupt).unwrap();
    p.check_deposited().unwrap();
    p
}

#[test]
fn a_disk_of_any_radius_touches_walls_at_its_own_radius() {
    for r in [0.35, 0.7, 1.5] {
        // The corner of a 45° incline and the base: y = r, (x + r − 5) / √2 = r.
        let wall = Wall::new(0.0, 5.0, 5.0, 0.0);
        let c = sized_disk(12.0, vec![wall], Point::new(2.0, 8.0), r).positions[0];
        assert_eq!(c.y, r, "{r}");
        assert!((c.x - (5.0 - r + r * 2f64.sqrt())).abs() < 1e-12, "{r} {c:?}");
        assert!((wall.distance(c) - r).abs() < 1e-12);
        // A 45° V with its apex at (5, 2): on the bisector, r √2 above the apex.
        let walls = vec![Wall::new(1.0, 6.0, 5.0, 2.0), Wall::new(5.0, 2.0, 9.0, 6.0)];
        let p = sized_disk(12.0, walls.clone(), Point::new(4.0, 9.0), r);
        let c = p.positions[0];
        assert!((c.x - 5.0).abs() < 1e-12 && (c.y - (2.0 + r * 2f64.sqrt())).abs() < 1e-12, "{r} {c:?}");
        for w in &walls {
            assert!((w.distance(c) - r).abs() < 1e-12);
        }
        // Over a wall's lower end on the circle of radius r, then straight down.
        let c = sized_disk(12.0, vec![Wall::new(2.0, 6.0, 4.0, 4.0)], Point::new(2.5, 9.0), r).positions[0];
        assert!((c.x - (4.0 + r)).abs() < 1e-9 && c.y == r, "{r} {c:?}");
    }
}

#[test]
fn a_wall_end_below_the_largest_radius_is_refused() {
    let bodies = FixedBodies::of(vec![], vec![Wall::new(0.0, 3.0, 3.0, 0.6)]);
    let sized = |r: f64| {
        Packing::new(8.0, bodies.clone(), vec![Point::new(6.0, 5.0)], Some(vec![[Support::None; 2]]), Some(vec![r]))
    };
    assert!(sized(0.6).is_ok());
    let message = sized(0.7).unwrap_err().to_string();
    assert!(message.contains("below the largest disk's radius 0.7"), "{message}");
}

#[test]
fn mixtures_deposit_tap_and_discharge_in_hoppers_into_valid_packings() {
    let width = 12.0;
    for (case, angles) in [(30.0, 30.0), (60.0, 60.0), (30.0, 60.0)].into_iter().enumerate() {
        let bodies = FixedBodies::of(vec![], hopper(width, 3.0, angles));
        for ratio in [1.2, 1.4, 3.0] {
            let radii: Vec<f64> = (0..70).map(|k| if k % 2 == 0 { 0.5 } else { 0.5 * ratio }).collect();
            for seed in 0..2u64 {
                let model = Model { delta: 0.02, kernel: Kernel::Plain, ..Model::default() };
                let mut rng = Rng::new(seed + 10 * case as u64);
                let start =
                    granjam::random_initial(70, width, &bodies, 0.35, Some(&radii), &mut rng, &NeverInterrupt).unwrap();
                let supports = vec![[Support::None; 2]; 70];
                let mut p = Packing::new(width, bodies.clone(), start, Some(supports), Some(radii.clone())).unwrap();
                let valid = |p: &Packing| {
                    p.check_deposited().unwrap();
                    for (c, r) in p.positions.iter().zip(&p.radii) {
                        for w in p.bodies.walls() {
                            assert!(w.distance(*c) >= r - 1e-9, "{c:?} of radius {r} overlaps {w:?}");
                        }
                    }
                };
                deposit(&mut p, &model.deposit_params().unwrap(), &mut rng, &NeverInterrupt).unwrap();
                valid(&p);
                tap(&mut p, &model.tap_params(1.0 + 0.7 * 0.7).unwrap(), &mut rng, &NeverInterrupt).unwrap();
                valid(&p);
                let opening = Opening { aperture: 3.0, center: 0.5 * width };
                let out = discharge(
                    &p,
                    &[opening],
                    &model.discharge_params().unwrap(),
                    &mut rng,
                    &NeverInterrupt,
                    DischargeOptions::default(),
                )
                .unwrap();
                valid(&out.packing);
            }
        }
    }
}
