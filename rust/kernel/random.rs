//! [`MoveOrder::RandomPick`](crate::MoveOrder::RandomPick): one random unstable disk at a time.

use super::{Deposition, Sizes};
use crate::error::Result;
use crate::interrupt::Poller;
use crate::rng::Rng;

impl<S: Sizes> Deposition<'_, S> {
    /// [`MoveOrder::RandomPick`]: the unstable disks are kept in a pool (initially in
    /// increasing index; a disk that becomes stable is swap-removed, a woken disk
    /// appended); each move draws `below(pool size)`.
    pub(super) fn run_random_picks(&mut self, rng: &mut Rng, poller: &mut Poller) -> Result<()> {
        let n = self.packing.len();
        const OUT: u32 = u32::MAX;
        let mut pool: Vec<u32> = (0..n as u32).filter(|&i| !self.packing.is_stable(i as usize)).collect();
        let mut slot = vec![OUT; n];
        for (k, &i) in pool.iter().enumerate() {
            slot[i as usize] = k as u32;
        }
        while !pool.is_empty() {
            let i = pool[rng.below(pool.len() as u64) as usize] as usize;
            self.move_disk(i, rng)?;
            poller.work(1)?;
            if self.packing.is_stable(i) {
                let k = slot[i] as usize;
                pool.swap_remove(k);
                if k < pool.len() {
                    slot[pool[k] as usize] = k as u32;
                }
                slot[i] = OUT;
            }
            for m in self.woken.drain(..) {
                if slot[m as usize] == OUT && !self.packing.is_stable(m as usize) {
                    slot[m as usize] = pool.len() as u32;
                    pool.push(m);
                }
            }
        }
        Ok(())
    }
}
