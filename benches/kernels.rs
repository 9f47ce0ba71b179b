//! Criterion benches of the tap, discharge and arch-finding kernels on the paper's box
//! (N = 1500, W = 24.78, δ = 0.0062).

use criterion::{Criterion, criterion_group, criterion_main};
use granjam::{
    DepositParams, NeverInterrupt, Opening, Packing, Rng, TapParams, deposit, discharge, find_arches, random_initial, tap,
};
use std::hint::black_box;

const WIDTH: f64 = 24.78;

/// A packing after a few taps at Γ = 0.447 (not a steady state, but a tapped deposit).
fn tapped_packing() -> Packing {
    let mut rng = Rng::new(11);
    let pos = random_initial(1500, WIDTH, 0.35, &mut rng).unwrap();
    let mut p = Packing::unsupported(WIDTH, pos).unwrap();
    deposit(&mut p, &DepositParams::new(0.0062).unwrap(), &mut rng, &NeverInterrupt).unwrap();
    let params = TapParams::from_gamma(0.447, 20, 0.0062).unwrap();
    for _ in 0..5 {
        tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap();
    }
    p
}

fn kernels(c: &mut Criterion) {
    let start = tapped_packing();
    let mut group = c.benchmark_group("kernels");
    group.sample_size(10);
    for gamma in [0.447, 1.0] {
        let params = TapParams::from_gamma(gamma, 20, 0.0062).unwrap();
        group.bench_function(format!("tap 1500 disks, gamma {gamma}"), |b| {
            b.iter(|| {
                let mut p = start.clone();
                black_box(tap(&mut p, &params, &mut Rng::new(3), &NeverInterrupt).unwrap())
            })
        });
    }
    let params = DepositParams::new(0.0062).unwrap();
    let opening = Opening { aperture: 2.5, center: WIDTH / 2.0 };
    group.bench_function("discharge D=2.5 (10 seeds)", |b| {
        b.iter(|| {
            for seed in 0..10 {
                black_box(discharge(&start, &opening, &params, &mut Rng::new(seed), &NeverInterrupt).unwrap());
            }
        })
    });
    group.bench_function("find arches, 1500 disks", |b| b.iter(|| black_box(find_arches(&start))));
    group.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
