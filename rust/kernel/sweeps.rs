//! [`MoveOrder::Sweeps`](crate::MoveOrder::Sweeps): lockstep sweeps over the unstable
//! disks, with the fast kernel's lazy falls woven in when it runs.

use super::{Deposition, Sizes};
use crate::error::{Error, Result};
use crate::interrupt::Poller;
use crate::rng::Rng;

impl<S: Sizes> Deposition<'_, S> {
    /// [`MoveOrder::Sweeps`]. With the fast kernel, each sweep starts by putting back
    /// the lazy disks due to wake and making lazy the disks that may fall freely for a
    /// while; sweeps in which only lazy disks would move are skipped.
    ///
    /// The interrupt is polled by work done, not by moves: a sweep that only wakes lazy
    /// disks and starts their next lazy fall moves nothing, and a deposit can run through
    /// millions of those (issue 11, F9).
    pub(super) fn run_sweeps(&mut self, rng: &mut Rng, poller: &mut Poller) -> Result<()> {
        let n = self.packing.len();
        let mut sweep: Vec<u32> = (0..n as u32).filter(|&i| !self.packing.is_stable(i as usize)).collect();
        let mut queued = vec![false; n];
        // Scratch lists, reused by every sweep.
        let (mut order, mut next, mut extra): (Vec<u32>, Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new(), Vec::new());
        // Sweeps since the start, skipped ones included: the lazy disks' clock.
        let mut clock: u64 = 0;
        loop {
            if let Some(ff) = self.free_fall.as_mut() {
                // The book-keeping below visits every disk of the sweep and every lazy
                // disk woken: one unit of work each.
                poller.work(1 + sweep.len() as u64)?;
                if sweep.is_empty() {
                    match ff.next_wake() {
                        Some(t) => {
                            if let Some(frames) = self.frames.as_mut() {
                                // The skipped sweeps move only lazy disks; a snapshot
                                // falls due in them all the same.
                                let first = (clock / frames.every + 1) * frames.every;
                                for at in (first..=t).step_by(frames.every as usize) {
                                    frames.record(&ff.positions_at(&self.packing.positions, at), self.exited.len());
                                }
                            }
                            clock = clock.max(t)
                        }
                        None => break,
                    }
                }
                let before = sweep.len();
                let moves_of = &mut self.moves_of;
                ff.wake_due(clock, &mut self.packing.positions, &mut self.grid, |i, steps| {
                    moves_of[i as usize] += steps;
                    sweep.push(i);
                });
                if sweep.len() > before {
                    poller.work((sweep.len() - before) as u64)?;
                    // A lazy fall's steps count as moves: the cap applies to them too.
                    for &i in &sweep[before..] {
                        if self.moves_of[i as usize] > self.cap {
                            let (i, p) = (i as usize, self.packing.positions[i as usize]);
                            return Err(Error::Stuck {
                                disk: i,
                                moves: self.moves_of[i],
                                cap: self.cap,
                                x: p.x,
                                y: p.y,
                            });
                        }
                    }
                    // The sweep is sorted and the woken disks are not in it (a lazy disk
                    // left it): sort them and merge.
                    sweep[before..].sort_unstable();
                    merge_sorted(&sweep[..before], &sweep[before..], &mut next);
                    std::mem::swap(&mut sweep, &mut next);
                }
                let (dependents, packing) = (&self.dependents, &*self.packing);
                ff.start_lazy_falls(
                    clock,
                    &mut sweep,
                    &packing.positions,
                    &packing.supports,
                    |k| packing.is_stable(k),
                    |k| !dependents[k].is_empty(),
                    &self.grid,
                );
                #[cfg(debug_assertions)]
                ff.check_invariant(clock, &self.packing.positions, &self.grid);
                if sweep.is_empty() {
                    continue;
                }
            } else if sweep.is_empty() {
                break;
            }
            self.stats.sweeps += 1;
            // The sweep stays in increasing index; its moves follow a shuffled copy (the
            // same permutation of the same list as shuffling it in place), so that the
            // next sweep is a merge of two sorted lists instead of a sort.
            order.clear();
            order.extend_from_slice(&sweep);
            rng.shuffle(&mut order);
            for &i in &order {
                if !self.packing.is_stable(i as usize) {
                    self.move_disk(i as usize, rng)?;
                    poller.work(1)?;
                }
            }
            clock += 1;
            // The disks that left in this sweep left at its clock (a flow's exit times).
            self.exit_sweeps.resize(self.exited.len(), clock);
            if let Some(frames) = self.frames.as_mut() {
                if clock % frames.every == 0 {
                    match &self.free_fall {
                        Some(ff) => frames.record(&ff.positions_at(&self.packing.positions, clock), self.exited.len()),
                        None => frames.record(&self.packing.positions, self.exited.len()),
                    }
                }
            }
            // The next sweep: this sweep's disks still unstable and the disks woken
            // meanwhile, each once, in increasing index (no allocation per sweep).
            next.clear();
            for &i in &sweep {
                if !self.packing.is_stable(i as usize) {
                    queued[i as usize] = true;
                    next.push(i);
                }
            }
            extra.clear();
            for i in self.woken.drain(..) {
                if !queued[i as usize] && !self.packing.is_stable(i as usize) {
                    queued[i as usize] = true;
                    extra.push(i);
                }
            }
            extra.sort_unstable();
            merge_sorted(&next, &extra, &mut sweep);
            for &i in &sweep {
                queued[i as usize] = false;
            }
        }
        self.elapsed_sweeps = clock;
        Ok(())
    }
}

/// Writes into `out` the union of `a` and `b`, both increasing and disjoint, in
/// increasing order.
fn merge_sorted(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    out.clear();
    out.reserve(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i] < b[j] {
            out.push(a[i]);
            i += 1;
        } else {
            out.push(b[j]);
            j += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

#[cfg(test)]
mod tests {
    use super::merge_sorted;

    #[test]
    fn merge_is_the_sorted_union() {
        let mut out = vec![99];
        merge_sorted(&[1, 4, 5, 9], &[0, 2, 10, 11], &mut out);
        assert_eq!(out, vec![0, 1, 2, 4, 5, 9, 10, 11]);
        merge_sorted(&[], &[3], &mut out);
        assert_eq!(out, vec![3]);
        merge_sorted(&[2, 3], &[], &mut out);
        assert_eq!(out, vec![2, 3]);
    }
}
