//! The fast kernel: every deposit, tap and discharge terminates and leaves a valid
//! packing (debug builds also check the lazy-fall invariant at every sweep).

use granjam::{
    DepositParams, Kernel, NeverInterrupt, Opening, Packing, Rng, TapParams, deposit, discharge, random_initial, tap,
};

fn fast(delta: f64) -> DepositParams {
    DepositParams { kernel: Kernel::Fast, ..DepositParams::new(delta).unwrap() }
}

#[test]
fn fast_taps_and_discharges_leave_valid_packings() {
    let width = 12.0;
    for seed in 0..4 {
        let mut rng = Rng::new(seed);
        let pos = random_initial(300, width, 0.35, &mut rng).unwrap();
        let mut p = Packing::unsupported(width, pos).unwrap();
        deposit(&mut p, &fast(0.0062), &mut rng, &NeverInterrupt).unwrap();
        p.check_deposited().unwrap();
        for (t, gamma) in [0.173, 0.447, 1.0, 1.414, 0.316, 0.447, 0.447, 0.7].iter().cycle().take(24).enumerate() {
            let params = TapParams { deposit: fast(0.0062), ..TapParams::from_gamma(*gamma, 20, 0.0062).unwrap() };
            tap(&mut p, &params, &mut rng, &NeverInterrupt).unwrap_or_else(|e| panic!("seed {seed} tap {t}: {e}"));
            p.check_deposited().unwrap_or_else(|e| panic!("seed {seed} tap {t} (gamma {gamma}): {e}"));
        }
        let r = discharge(&p, &Opening { aperture: 2.5, center: width / 2.0 }, &fast(0.0062), &mut rng, &NeverInterrupt)
            .unwrap();
        r.packing.check_deposited().unwrap();
    }
}
