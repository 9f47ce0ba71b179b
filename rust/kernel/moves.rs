//! The move physics shared by every scheduler: a fall of δ, a roll of one step over the
//! one support, and the support rules (`docs/reference/model.md`, "Supports").

use super::fast::FreeFall;
use super::{Deposition, Sizes, radius_in};
use crate::bodies::AT_END;
use crate::contact::wrap;
use crate::error::{Error, Result};
use crate::geometry::{CONTACT_TOL, FallSearch, Hit, LEVEL_TOL, Roll, ZERO_MOVE, roll_to_contact};
use crate::math::Point;
use crate::packing::{Packing, UNIT_RADIUS};
use crate::rng::Rng;
use crate::rules::{ExitRule, SupportLoss};
use crate::support::Support;
use crate::wall::straight_to_circle;

impl<S: Sizes> Deposition<'_, S> {
    pub(super) fn move_disk(&mut self, i: usize, rng: &mut Rng) -> Result<()> {
        self.stats.moves += 1;
        self.moves_of[i] += 1;
        if self.moves_of[i] > self.cap {
            let p = self.packing.positions[i];
            return Err(Error::Stuck { disk: i, moves: self.moves_of[i], cap: self.cap, x: p.x, y: p.y });
        }
        self.moved_in_lockstep = false;
        match self.packing.supports[i][0] {
            Support::None => self.fall(i),
            pivot @ (Support::Disk(_) | Support::Obstacle(_)) => self.roll(i, pivot, rng),
            Support::Wall(k) => self.on_wall(i, k, rng),
            // Not reached: a wall is never left as a sole support (see `lose_support`).
            _ => {
                self.set_supports(i, Support::None, Support::None);
                self.fall(i)
            }
        }
        // A free fall of δ keeps the disk in lockstep with the lazy disks: its gaps to
        // them are unchanged, so only other moves need to wake them.
        if let Some(ff) = self.free_fall.as_mut() {
            if !self.moved_in_lockstep {
                ff.after_move(i, &self.packing.positions, &self.grid);
            }
        }
        Ok(())
    }

    pub(super) fn fall(&mut self, i: usize) {
        let p = self.packing.positions[i];
        let ri = self.radius(i);
        // The farthest centre a disk can touch: `ri + r_max` (1 among equal disks).
        let reach = ri + self.largest();
        let delta = self.delta;
        // Under `exit_rule = "fall_through"` there is no base over the opening: the
        // disk falls on through it.
        let through = self.rules.exit_rule == ExitRule::FallThrough && self.over_opening(p.x);
        let positions = &self.packing.positions;
        let radii = &self.packing.radii;
        let free_fall = &self.free_fall;
        // `fall_to_contact`, fed by the cell search itself: no buffer of candidates.
        let mut search = FallSearch::new(p, ri, delta, !through);
        self.grid.for_each_in(p.x - reach, p.x + reach, p.y - delta - reach, p.y, |k| {
            if k as usize != i && !is_lazy(free_fall, k) {
                search.consider(k, positions[k as usize], radius_in::<S>(radii, k as usize));
            }
        });
        // The fixed bodies' primitives the fall can meet (none in the paper's box).
        for (k, part) in self.packing.bodies.parts_near(p.x, p.x, p.y - delta, p.y, ri) {
            search.consider_part(k, part);
        }
        let hit = search.hit();
        match hit {
            None if through && p.y - delta <= -ri => {
                // Wholly below the base: it has left the box.
                self.stats.falls += 1;
                self.exit(i);
            }
            None => {
                self.stats.falls += 1;
                self.moved_in_lockstep = true;
                self.displace(i, Point::new(p.x, p.y - delta));
            }
            Some(hit) if hit.obstacle == Support::Base && self.over_opening(p.x) => {
                self.stats.falls += 1;
                self.exit(i);
            }
            Some(hit) => {
                if hit.travel > ZERO_MOVE {
                    self.stats.falls += 1;
                    let y = match hit.obstacle {
                        Support::Disk(j) => {
                            let q = self.packing.positions[j as usize];
                            let d = ri + self.radius(j as usize);
                            let dx = p.x - q.x;
                            q.y + (d * d - dx * dx).sqrt()
                        }
                        Support::Base => ri,
                        // A fixed body's primitive places it on its contact exactly.
                        _ => self.packing.bodies.parts()[hit.part as usize].landing_after_fall(p, ri, hit.travel),
                    };
                    self.displace(i, Point::new(p.x, y));
                } else {
                    self.stats.zero_moves += 1;
                }
                // A disk passing through the opening supports nothing: the disk that met
                // it stays in contact and falls on behind it.
                if !self.is_passing_through(hit.obstacle) {
                    self.set_supports(i, hit.obstacle, Support::None);
                }
            }
        }
    }

    /// One move of disk `i` whose one support is wall `k`: a slide down its face, or a
    /// roll over one of its ends (`docs/reference/model.md`, "Inclined walls"). Out of
    /// line: the paper's box never comes here.
    #[inline(never)]
    fn on_wall(&mut self, i: usize, k: u32, rng: &mut Rng) {
        let w = *self.packing.bodies.wall(k);
        let p = self.packing.positions[i];
        if w.nearest(p).y >= p.y - LEVEL_TOL {
            // The face does not hold it from below (a vertical face, or an end level with
            // or above its centre, to round-off: `LEVEL_TOL`). An end below its centre
            // that it touches does (a disk beside a vertical face at its lower end, put
            // there to round-off): it rolls over that end, away from the face (a fall would
            // meet that end at once, and the two rules would hand the disk to each other
            // forever). Otherwise it falls.
            let ri = self.radius(i);
            let touching = |e: Point| e.y < p.y - LEVEL_TOL && (p - e).norm() <= ri + CONTACT_TOL;
            if touching(w.a) || touching(w.b) {
                self.roll_on(i, Support::Wall(k), Some((touching(w.a), false)), rng);
                return;
            }
            self.set_supports(i, Support::None, Support::None);
            self.fall(i);
            return;
        }
        let u = w.along_of(p);
        if w.a.y == w.b.y {
            // A horizontal face (a polygon's): on it the disk rests
            // (`FixedBodies::holds_alone`, which `Packing::is_stable` asks, so it is not
            // moved again); beyond an end it rolls over the end, away from the face.
            if self.packing.bodies.holds_alone(k, p) {
                self.stats.zero_moves += 1;
                self.set_supports(i, Support::Wall(k), Support::None);
            } else {
                self.roll_on(i, Support::Wall(k), Some((u < 0.0, false)), rng);
            }
            return;
        }
        let forward = w.downhill() == w.along;
        // On the face, away from its ends by more than 1e-9 (a disk placed at an end by
        // a slide or an end roll is there to round-off, and goes on from the end).
        let on_face =
            if forward { u >= -AT_END && u < w.length - AT_END } else { u > AT_END && u <= w.length + AT_END };
        if on_face {
            self.slide(i, k, &w, u, forward);
        } else {
            let at_a = if forward { u < -AT_END } else { u <= AT_END };
            self.roll_on(i, Support::Wall(k), Some((at_a, at_a == forward)), rng);
        }
    }

    /// One slide step of disk `i` down the face of wall `k` (`u` its position along it):
    /// its centre moves δ along the parallel to the face at distance `r_i` (1/2 among
    /// equal disks), at most to the end, and stops at its first contact on the way.
    #[inline(never)]
    fn slide(&mut self, i: usize, k: u32, w: &crate::wall::Wall, u: f64, forward: bool) {
        let p = self.packing.positions[i];
        let ri = self.radius(i);
        // The farthest centre a disk can touch: `r_i + r_max` (1 among equal disks).
        let reach = ri + self.largest();
        let d = w.downhill();
        let to_end = if forward { w.length - u } else { u };
        let max_t = self.delta.min(to_end);
        let mut best: Option<Hit> = None;
        let mut take = |travel: Option<f64>, obstacle: Support, part: u32| {
            if let Some(travel) = travel.filter(|&t| t <= max_t) {
                best = Hit::earliest(best, Hit { travel, obstacle, part });
            }
        };
        let width = self.packing.width;
        // The box: its walls ahead and the base.
        if d.x > 0.0 {
            take(Some(((width - ri - p.x) / d.x).max(0.0)), Support::RightWall, Hit::NO_PART);
        } else if d.x < 0.0 {
            take(Some(((ri - p.x) / d.x).max(0.0)), Support::LeftWall, Hit::NO_PART);
        }
        take(Some(((p.y - ri) / -d.y).max(0.0)), Support::Base, Hit::NO_PART);
        let end = Point::new(p.x + max_t * d.x, p.y + max_t * d.y);
        let (x0, x1, y0, y1) = (p.x.min(end.x), p.x.max(end.x), p.y.min(end.y), p.y.max(end.y));
        let positions = &self.packing.positions;
        let radii = &self.packing.radii;
        let free_fall = &self.free_fall;
        self.grid.for_each_in(x0 - reach, x1 + reach, y0 - reach, y1 + reach, |j| {
            if j as usize != i && !is_lazy(free_fall, j) {
                let d_ij = ri + radius_in::<S>(radii, j as usize);
                take(straight_to_circle(p, d, positions[j as usize], d_ij), Support::Disk(j), Hit::NO_PART);
            }
        });
        // The primitives ahead, but wall `k`'s own (its face is slid on, its ends are
        // where the slide ends) and any other end at one of its ends (a vertex it shares
        // with another wall or face: the same point, which the slide leaves along its
        // tangent, where round-off alone would decide whether it "moves in").
        for (m, part) in self.packing.bodies.parts_near(x0, x1, y0, y1, ri) {
            if part.owner != Support::Wall(k) && !part.is_point_at(w.a) && !part.is_point_at(w.b) {
                take(part.ray(p, d, ri), part.owner, m);
            }
        }
        let dir = if d.x > 0.0 { -1.0 } else { 1.0 };
        let along = |t: f64| if forward { u + t } else { u - t };
        match best {
            None => {
                self.stats.rolls += 1;
                let to = if max_t == to_end {
                    w.on_face(if forward { w.length } else { 0.0 }, ri)
                } else {
                    w.on_face(along(max_t), ri)
                };
                self.displace(i, self.clamp_sized(to, ri));
            }
            Some(hit) => {
                // Placed exactly on the face's parallel at `r_i`, and on the box's edge it
                // met (at `y = r_i`, `x = r_i` or `W − r_i`).
                let to = match hit.obstacle {
                    Support::Base => {
                        let n = w.normal;
                        Point::new(w.a.x + (ri - n.y * (ri - w.a.y)) / n.x, ri)
                    }
                    Support::LeftWall | Support::RightWall => {
                        let x = if hit.obstacle == Support::LeftWall { ri } else { width - ri };
                        let n = w.normal;
                        Point::new(x, w.a.y + (ri - n.x * (x - w.a.x)) / n.y)
                    }
                    _ => w.on_face(along(hit.travel), ri),
                };
                let to = self.clamp_sized(to, ri);
                if hit.obstacle == Support::Base && self.over_opening(to.x) {
                    self.stats.rolls += 1;
                    self.exit(i);
                    return;
                }
                if hit.travel > ZERO_MOVE {
                    self.stats.rolls += 1;
                    self.displace(i, to);
                } else {
                    self.stats.zero_moves += 1;
                }
                if hit.obstacle == Support::Base {
                    // In the corner of the wall and the base: the base holds it.
                    self.set_supports(i, Support::Base, Support::None);
                } else {
                    self.second_contact(i, Support::Wall(k), dir, hit.obstacle);
                }
            }
        }
    }

    /// One roll step of disk `i` on its one support `on`, a disk or a fixed obstacle.
    pub(super) fn roll(&mut self, i: usize, on: Support, rng: &mut Rng) {
        self.roll_on(i, on, None, rng)
    }

    /// One roll step of disk `i` on `on`: a disk, an obstacle, or (with `end = Some((at_a,
    /// uphill))`) an end of the wall `on`, `a` or `b`, the uphill one if `uphill`. Inlined
    /// into both callers, so that the roll on a disk stays in the move's code, as before
    /// walls (the paper's box's speed).
    #[inline(always)]
    fn roll_on(&mut self, i: usize, on: Support, end: Option<(bool, bool)>, rng: &mut Rng) {
        let p = self.packing.positions[i];
        let ri = self.radius(i);
        // The pivot's centre, the radius of the circle rolled on, the angle of a step,
        // and the pivot's disk index (never a candidate of its own roll). Among equal
        // disks the circle's radius is `0.5 + 0.5 = 1.0` and the angles are the ones
        // computed once; among disks of several sizes they are made for each pair.
        let (pivot, radius, angle, j) = match (on, end) {
            (Support::Obstacle(k), _) => {
                let o = self.packing.bodies.obstacle(k);
                let angle = if S::EQUAL {
                    self.obstacle_roll_angles[k as usize]
                } else {
                    self.rules.roll_angle_about(self.delta, ri, o.radius)
                };
                (o.center, o.contact_distance(ri), angle, usize::MAX)
            }
            (Support::Disk(j), _) => {
                let rj = self.radius(j as usize);
                let angle = if S::EQUAL { self.roll_angle } else { self.rules.roll_angle_about(self.delta, ri, rj) };
                (self.packing.positions[j as usize], ri + rj, angle, j as usize)
            }
            // An end is a point: a step is δ of the centre's path, on the circle of the
            // disk's radius about it (1/2 among equal disks: an angle 2δ).
            (Support::Wall(k), Some((at_a, _))) => {
                let w = self.packing.bodies.wall(k);
                (if at_a { w.a } else { w.b }, ri, self.delta / ri, usize::MAX)
            }
            _ => unreachable!("a roll is made on a disk, an obstacle or a wall's end"),
        };
        if pivot.y >= p.y {
            // At or below the height of its support's centre: it cannot rest on it.
            self.set_supports(i, Support::None, Support::None);
            self.fall(i);
            return;
        }
        let dx = p.x - pivot.x;
        let dir = if dx > 0.0 {
            -1.0
        } else if dx < 0.0 {
            1.0
        } else if rng.coin() {
            -1.0
        } else {
            1.0
        };
        let mut roll = Roll::new(pivot, radius, p, dir, angle, ri);
        // Over the uphill end of a wall the roll goes onto its face: it stops where the
        // centre comes onto the face's parallel (and slides from there).
        let mut onto_face = None;
        if let (Support::Wall(k), Some((at_a, true))) = (on, end) {
            let w = self.packing.bodies.wall(k);
            let to_face = wrap(dir * (w.normal.y.atan2(w.normal.x) - roll.theta0));
            if to_face > 0.0 && to_face <= roll.max_angle {
                roll.max_angle = to_face;
                onto_face = Some(w.on_face(if at_a { 0.0 } else { w.length }, ri));
            }
        }
        // The farthest centre a disk can touch: `ri + r_max` (1 among equal disks).
        let contact = ri + self.largest();
        let reach = contact + roll.radius * roll.max_angle;
        // Only the disks that the step can reach are handed to `roll_to_contact`
        // ([`Roll::reach`]); the others give no contact within the step, so the result is
        // the same, without their `acos` and `atan2`.
        let near = roll.reach(p, contact);
        let near2 = near * near;
        let positions = &self.packing.positions;
        let radii = &self.packing.radii;
        let free_fall = &self.free_fall;
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.clear();
        self.grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, p.y + reach, |k| {
            if k as usize != i && k as usize != j && !is_lazy(free_fall, k) {
                let q = positions[k as usize];
                if (q - p).norm_squared() < near2 {
                    candidates.push((k, q, radius_in::<S>(radii, k as usize)));
                }
            }
        });
        let width = self.packing.width;
        // The primitives in reach, but the pivot's own: the circle rolled on; about a
        // wall's end, that end and the wall's face (whose parallel is the roll's stop).
        let bodies = &self.packing.bodies;
        let (skip_a, skip_b) = match (on, end) {
            (Support::Obstacle(k), _) => (bodies.obstacle_part(k), Hit::NO_PART),
            (Support::Wall(k), Some((at_a, _))) => {
                let face = bodies.wall_part(k);
                (face, if at_a { face + 1 } else { face + 2 })
            }
            _ => (Hit::NO_PART, Hit::NO_PART),
        };
        let parts = bodies.parts_near(p.x - near, p.x + near, p.y - near, p.y + near, ri);
        let parts = parts.filter(|&(m, _)| m != skip_a && m != skip_b);
        // Among equal disks the radius 0.5 is a constant here, not a load.
        let disks = candidates.iter().map(|&(k, q, r)| (k, q, if S::EQUAL { UNIT_RADIUS } else { r }));
        let hit = roll_to_contact(&roll, width, parts, disks);
        self.candidates = candidates;
        match hit {
            None if onto_face.is_some() => {
                self.stats.rolls += 1;
                let to = self.clamp_sized(onto_face.expect("checked"), ri);
                self.displace(i, to);
            }
            None if roll.reaches_horizontal() => {
                self.stats.rolls += 1;
                self.displace(i, roll.horizontal_position());
                self.set_supports(i, Support::None, Support::None);
            }
            None => {
                self.stats.rolls += 1;
                let to = self.clamp_sized(roll.position(roll.max_angle), ri);
                self.displace(i, to);
            }
            Some(hit) => {
                if hit.obstacle == Support::Base {
                    // A disk larger than its pivot rolls down onto the base: placed on it
                    // exactly (or it leaves, over an opening).
                    self.roll_onto_base(i, &roll, hit.travel);
                    return;
                }
                if hit.travel > ZERO_MOVE {
                    self.stats.rolls += 1;
                    let to = match hit.obstacle {
                        Support::LeftWall | Support::RightWall => {
                            let x = if hit.obstacle == Support::LeftWall { ri } else { width - ri };
                            let c = x - pivot.x;
                            Point::new(x, pivot.y + (radius * radius - c * c).max(0.0).sqrt())
                        }
                        _ => self.clamp_sized(roll.position(hit.travel), ri),
                    };
                    self.displace(i, to);
                } else {
                    self.stats.zero_moves += 1;
                }
                // A disk passing through the opening only blocks the roll, which goes on
                // once it has moved away.
                if !self.is_passing_through(hit.obstacle) {
                    self.second_contact(i, on, dir, hit.obstacle);
                }
            }
        }
    }

    /// The rolling disk `i` on pivot `on` (a disk, an obstacle or a wall), rolling in
    /// direction `dir`, has touched `contact`.
    #[inline(always)]
    pub(super) fn second_contact(&mut self, i: usize, on: Support, dir: f64, contact: Support) {
        let p = self.packing.positions[i];
        let x = p.x;
        let pivot = self.packing.support_point(on, p).expect("a roll is made on a disk, an obstacle or a wall");
        let side_of = |s: Support, packing: &Packing| match s {
            Support::LeftWall => -1.0,
            Support::RightWall => 1.0,
            Support::Disk(_) | Support::Obstacle(_) | Support::Wall(_) => {
                packing.support_point(s, p).expect("a body").x - x
            }
            _ => 0.0,
        };
        let y = p.y;
        // A disk exactly above its pivot rolls the way the coin chose, so the pivot is
        // behind it: a contact that stops the roll is on the other side. Without this a
        // disk balanced on a pivot between two touching neighbours would roll into one
        // of them forever.
        let side_pivot = if pivot.x == x { dir } else { pivot.x - x };
        let side_contact = side_of(contact, self.packing);
        // A contact reached just as the disk comes level with its pivot leaves the pivot
        // beside it, not below: the pair then holds the disk only if the new contact is
        // below its centre (no disk rests on supports that are all above or level).
        let held_from_below = pivot.y < y || self.packing.support_point(contact, p).is_some_and(|c| c.y < y);
        let opposite = side_pivot * side_contact < 0.0;
        if opposite && held_from_below {
            self.set_supports(i, on, contact);
            return;
        }
        // Both contacts on one side. Between disks the lower one carries the disk, which
        // rolls on: a same-side disk a roll moves into lies ahead of it and is lower than
        // the pivot. With an obstacle of another radius, ahead is not always lower, and
        // ahead is what matters: the contact stops the roll about the pivot, and the pivot
        // is behind the roll about the contact, so the contact carries the disk.
        // Among disks of several sizes the same holds of disks: a contact ahead may lie above
        // the pivot (a large disk rolling on a large one into a small one below it), and the
        // lower of the two would hand the disk back to the pivot, which rolls it into the
        // contact again, forever; so the contact carries it, as an obstacle does.
        match contact {
            Support::Disk(k) if S::EQUAL && on.disk().is_some() => {
                if self.packing.positions[k as usize].y <= pivot.y {
                    self.set_supports(i, contact, Support::None)
                } else {
                    self.set_supports(i, on, Support::None)
                }
            }
            Support::Disk(_) | Support::Obstacle(_) | Support::Wall(_) => self.set_supports(i, contact, Support::None),
            _ => self.set_supports(i, on, Support::None),
        }
    }

    /// A centre kept inside the box by the radius `r` (against round-off at the walls
    /// and the base).
    #[inline]
    pub(super) fn clamp_sized(&self, p: Point, r: f64) -> Point {
        Point::new(p.x.clamp(r, self.packing.width - r), p.y.max(r))
    }

    /// Disk `i`, rolling by `roll`, meets the base after `travel`: it is put on it
    /// exactly, at height `r_i`, on the rolling circle, and the base holds it alone; over
    /// an opening it leaves the box instead (under either exit rule: it has come down to
    /// the base level there). Out of line: among equal disks no roll meets the base.
    #[cold]
    #[inline(never)]
    fn roll_onto_base(&mut self, i: usize, roll: &Roll, travel: f64) {
        let ri = self.radius(i);
        let c = ri - roll.pivot.y;
        let x = roll.pivot.x - roll.dir * (roll.radius * roll.radius - c * c).max(0.0).sqrt();
        let to = self.clamp_sized(Point::new(x, ri), ri);
        if self.over_opening(to.x) {
            self.stats.rolls += 1;
            self.exit(i);
            return;
        }
        if travel > ZERO_MOVE {
            self.stats.rolls += 1;
            self.displace(i, to);
        } else {
            self.stats.zero_moves += 1;
        }
        self.set_supports(i, Support::Base, Support::None);
    }

    pub(super) fn over_opening(&self, x: f64) -> bool {
        // One opening in the paper's box; a short list when several are open at once.
        self.openings.iter().any(|&(lo, hi)| x >= lo && x <= hi)
    }

    /// True when `s` is a disk falling through the opening (`exit_rule =
    /// "fall_through"`): its centre over the opening and below the base level (its
    /// radius above the base).
    pub(super) fn is_passing_through(&self, s: Support) -> bool {
        match s {
            Support::Disk(k) if self.rules.exit_rule == ExitRule::FallThrough => {
                let q = self.packing.positions[k as usize];
                q.y < self.radius(k as usize) && self.over_opening(q.x)
            }
            _ => false,
        }
    }

    /// Disk `i` leaves the box through the opening: the disks it supported lose it.
    /// Under continuous recirculation it comes back above the free surface at once
    /// ([`super::recirculation`]).
    pub(super) fn exit(&mut self, i: usize) {
        self.exit_positions.push(self.packing.positions[i]);
        if self.reinsertion.as_ref().is_some_and(|r| !r.closed) {
            self.release_dependents(i);
            self.exited.push(i as u32);
            self.reinsert(i);
            return;
        }
        self.grid.remove(i as u32);
        self.release_dependents(i);
        // Marked as resting on the base: never moved again.
        self.replace_supports(i, Support::Base, Support::None);
        self.exited.push(i as u32);
    }

    /// Moves disk `i` to `to`; the disks it supported lose it.
    pub(super) fn displace(&mut self, i: usize, to: Point) {
        self.packing.positions[i] = to;
        self.grid.update(i as u32, &to);
        self.release_dependents(i);
    }

    /// Every disk that disk `i` supported loses it (and moves again).
    pub(super) fn release_dependents(&mut self, i: usize) {
        let mut dependents = std::mem::take(&mut self.dependents[i]);
        for &m in &dependents {
            self.lose_support(m as usize, i as u32);
        }
        // `lose_support` only removes supports, so nothing was added meanwhile; the
        // emptied list goes back to keep its allocation.
        debug_assert!(self.dependents[i].is_empty());
        dependents.clear();
        self.dependents[i] = dependents;
    }

    /// Disk `m` loses disk `gone` as a support.
    pub(super) fn lose_support(&mut self, m: usize, gone: u32) {
        let [s1, s2] = self.packing.supports[m];
        let gone = Support::Disk(gone);
        let mut first = if s1 == gone { s2 } else { s1 };
        let second = if s1 == gone || s2 == gone { Support::None } else { s2 };
        if self.rules.support_loss == SupportLoss::Fall && first != Support::Base {
            first = Support::None;
        }
        // A sole support must be a disk strictly below the centre; anything else
        // leaves the disk falling.
        if second == Support::None {
            let y = self.packing.positions[m].y;
            match first {
                Support::Disk(k) if self.packing.positions[k as usize].y < y => {}
                Support::Obstacle(k) if self.packing.bodies.obstacle(k).center.y < y => {}
                Support::Wall(k) if self.packing.wall_point(k, self.packing.positions[m]).y < y => {}
                Support::Base => {}
                _ => first = Support::None,
            }
        }
        // The first support keeps its dependents entry only if it stays a support.
        let keep = [first, second];
        for s in [s1, s2] {
            if let Support::Disk(k) = s {
                if s != gone && !keep.contains(&s) {
                    remove_item(&mut self.dependents[k as usize], m as u32);
                }
            }
        }
        self.packing.supports[m] = keep;
        self.woken.push(m as u32);
    }

    /// Sets the supports of disk `i`; with the fast kernel, a disk that comes to rest
    /// moves forward the wake of the lazy disks falling towards it.
    pub(super) fn set_supports(&mut self, i: usize, first: Support, second: Support) {
        let was_stable = self.packing.is_stable(i);
        self.replace_supports(i, first, second);
        if !was_stable && self.packing.is_stable(i) {
            if let Some(ff) = self.free_fall.as_mut() {
                ff.after_rest(i, &self.packing.positions, &self.grid);
            }
        }
    }

    pub(super) fn replace_supports(&mut self, i: usize, first: Support, second: Support) {
        let old = self.packing.supports[i];
        let new = [first, second];
        for s in old {
            if let Support::Disk(k) = s {
                if !new.contains(&s) {
                    remove_item(&mut self.dependents[k as usize], i as u32);
                }
            }
        }
        for s in new {
            if let Support::Disk(k) = s {
                if !old.contains(&s) {
                    self.dependents[k as usize].push(i as u32);
                }
            }
        }
        self.packing.supports[i] = new;
    }
}

/// True when disk `k` falls lazily: nothing can touch it, and its cell is stale.
#[inline]
fn is_lazy<S: Sizes>(free_fall: &Option<FreeFall<S>>, k: u32) -> bool {
    free_fall.as_ref().is_some_and(|ff| ff.is_lazy(k as usize))
}

fn remove_item(list: &mut Vec<u32>, item: u32) {
    if let Some(at) = list.iter().position(|&k| k == item) {
        list.swap_remove(at);
    }
}
