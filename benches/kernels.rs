//! Criterion benches of the tap, discharge and arch-finding kernels on the paper's box
//! (N = 1500, W = 24.78, δ = 0.0062), each with the plain and the fast kernel.

use criterion::{Criterion, criterion_group, criterion_main};
use granjam::{
    DepositParams, Kernel, NeverInterrupt, Opening, Packing, Rng, TapParams, deposit, discharge, find_arches,
    random_initial, tap,
};
use std::hint::black_box;

const WIDTH: f64 = 24.78;
const DELTA: f64 = 0.0062;

fn tap_params(gamma: f64, kernel: Kernel) -> TapParams {
    let mut params = TapParams::from_gamma(gamma, 20, DELTA).unwrap();
    params.deposit.kernel = kernel;
    params
}

/// A packing tapped 60 times at `gamma` (fast kernel) after a pour: close to the steady
/// state at that intensity, which is what a tap in a study starts from.
fn tapped_packing(gamma: f64) -> Packing {
    let mut rng = Rng::new(11);
    let pos = random_initial(1500, WIDTH, 0.35, &mut rng).unwrap();
    let mut p = Packing::unsupported(WIDTH, pos).unwrap();
    let mut params = DepositParams::new(DELTA).unwrap();
    params.kernel = Kernel::Fast;
    deposit(&mut p, &params, &mut rng, &NeverInterrupt).unwrap();
    let params = tap_params(gamma, Kernel::Fast);
    for _ in 0..60 {
        tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap();
    }
    p
}

fn kernel_name(kernel: Kernel) -> &'static str {
    match kernel {
        Kernel::Plain => "plain",
        Kernel::Fast => "fast",
    }
}

fn taps(c: &mut Criterion) {
    let mut group = c.benchmark_group("tap");
    group.sample_size(10);
    for gamma in [0.447, 1.0, 1.414] {
        let start = tapped_packing(gamma);
        for kernel in [Kernel::Plain, Kernel::Fast] {
            let params = tap_params(gamma, kernel);
            group.bench_function(format!("1500 disks, gamma {gamma}, {}", kernel_name(kernel)), |b| {
                b.iter(|| {
                    let mut p = start.clone();
                    black_box(tap(&mut p, &params, &mut Rng::new(3), &NeverInterrupt).unwrap())
                })
            });
        }
    }
    group.finish();
}

fn discharges(c: &mut Criterion) {
    // Five successive steady-state packings at Γ = 1.0, two seeds each: a mix of short
    // and long avalanches, as in a study.
    let mut p = tapped_packing(1.0);
    let params = tap_params(1.0, Kernel::Fast);
    let mut rng = Rng::new(5);
    let packings: Vec<Packing> = (0..5)
        .map(|_| {
            tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap();
            p.clone()
        })
        .collect();
    let opening = Opening { aperture: 2.5, center: WIDTH / 2.0 };
    let mut group = c.benchmark_group("discharge");
    group.sample_size(10);
    for kernel in [Kernel::Plain, Kernel::Fast] {
        let mut params = DepositParams::new(DELTA).unwrap();
        params.kernel = kernel;
        group.bench_function(format!("D=2.5, 5 gamma 1.0 packings x 2 seeds, {}", kernel_name(kernel)), |b| {
            b.iter(|| {
                for start in &packings {
                    for seed in 0..2 {
                        black_box(discharge(start, &opening, &params, &mut Rng::new(seed), &NeverInterrupt).unwrap());
                    }
                }
            })
        });
    }
    group.bench_function("find arches, 1500 disks", |b| b.iter(|| black_box(find_arches(&packings[0]))));
    group.finish();
}

criterion_group!(benches, taps, discharges);
criterion_main!(benches);
