//! The analytic expansion: Reeds-Shepp (Dubins) shots to the goal, their cost and their
//! collision check.

/// Analytic candidates (cheapest first) collision-checked per shot.
const SHOTS_PER_EXPANSION: usize = 3;

/// A shot's poses are checked every this many first (see `curve_free`): on the bench's 20 %
/// box maps a colliding candidate's first colliding pose is its 32nd of 209 on average.
const SHOT_STRIDE: usize = 8;

use super::search::{Node, Search};
use crate::curves::{advance, advance_sc, CurvePath, Dubins, ReedsShepp, Steer};
use crate::lut::{CurveKind, LengthTable};

impl Search<'_> {
    /// The search cost of driving `path` from a node that arrived with direction `dir`:
    /// length (reverse multiplied), steering on the arcs and a switch penalty per change of
    /// direction, including the change at the join. `None` when the path holds a reversing run
    /// shorter than the minimum (a run carried in from the node counts, `run` metres).
    pub(super) fn shot_cost(&self, dir: i8, run: f64, path: &CurvePath) -> Option<f64> {
        let c = &self.cfg.costs;
        let (mut cost, mut prev, mut rev) = (0.0, dir, if dir < 0 { run } else { 0.0 });
        for seg in path.segments.iter().filter(|s| s.length.abs() > 1e-12) {
            let d: i8 = if seg.length < 0.0 { -1 } else { 1 };
            let l = seg.length.abs();
            cost += l * if d < 0 { c.reverse } else { 1.0 };
            if seg.steer != Steer::Straight {
                cost += c.steering * l;
            }
            if prev != 0 && prev != d {
                cost += c.direction_switch;
            }
            if d < 0 {
                rev += l;
            } else {
                if !self.reverse_run_ok(rev) {
                    return None;
                }
                rev = 0.0;
            }
            prev = d;
        }
        self.reverse_run_ok(rev).then_some(cost)
    }

    /// Whether a curve of `length` metres could be collision-free when the 2-D distance from
    /// its start to the goal over the inflated grid is `lower`: the 8-connected grid path
    /// through the cells a free curve crosses is at most about 1.08 times as long (octile
    /// against Euclidean) plus a few cells, so a curve shorter than that must cut through an
    /// obstacle (the shot is then not worth its dense check).
    fn may_be_free(&self, length: f64, lower: f64) -> bool {
        let res = self.checker.geometry().resolution;
        1.1 * length + 3.0 * res >= lower
    }

    /// The cheapest collision-free analytic path from `node` to the goal among the
    /// [`SHOTS_PER_EXPANSION`] cheapest candidates (by [`Self::shot_cost`]) that are long
    /// enough to go round the obstacles (`lower`: the node's 2-D obstacle distance), if any.
    pub(super) fn analytic_shot(&self, node: &Node, lower: f64) -> Option<CurvePath> {
        let p = node.pose;
        // the shortest candidate is about the table's length (Reeds-Shepp lengths are
        // continuous, so interpolating them is close; Dubins lengths jump): if that cannot be
        // free, none can
        if self.curve == CurveKind::ReedsShepp {
            let shortest = LengthTable::get(self.curve).length(self.in_goal_frame(p), self.radius);
            if !self.may_be_free(0.95 * shortest, lower) {
                return None;
            }
        }
        let mut cands: Vec<(f64, CurvePath)> = match self.curve {
            CurveKind::ReedsShepp => ReedsShepp::new(self.radius)
                .ok()?
                .all_paths(p, self.goal)
                .ok()?,
            CurveKind::Dubins => vec![Dubins::new(self.radius)
                .ok()?
                .shortest_unchecked(p, self.goal)],
        }
        .into_iter()
        .filter(|c| self.may_be_free(c.length(), lower))
        .filter_map(|c| Some((self.shot_cost(node.dir, f64::from(node.run), &c)?, c)))
        .collect();
        cands.sort_by(|a, b| a.0.total_cmp(&b.0));
        cands
            .into_iter()
            .take(SHOTS_PER_EXPANSION)
            .map(|(_, c)| c)
            .find(|c| !c.segments.is_empty() && self.curve_free(p, c))
    }

    /// Collision check along `path` from `p`; the goal itself was checked with the nominal
    /// footprint, the poses before it with the swept one. The verdict is that of checking every
    /// pose; only the order differs, to find a collision sooner: every [`SHOT_STRIDE`]th pose
    /// first, in driving order, then the others: an obstacle that a path crosses usually
    /// blocks a run of consecutive poses (on arcs they are the check spacing apart, a fraction
    /// of a cell), so the first of them checked is seldom far past the run's start.
    fn curve_free(&self, p: [f64; 3], path: &CurvePath) -> bool {
        let last_seg = path.segments.iter().rposition(|s| s.length.abs() > 1e-12);
        let collides = |&(r, (s, c), straight): &([f64; 3], (f64, f64), bool)| {
            let checker = if straight { self.nominal } else { self.checker };
            checker.collides_sc(r[0], r[1], r[2], s, c)
        };
        // the poses, with (sin, cos) of their headings and whether they are on a straight
        let steps = |seg: &crate::curves::Segment| {
            let kappa = if seg.steer == Steer::Straight {
                0.0
            } else {
                1.0 / self.radius
            };
            self.spacing.steps(seg.length.abs(), kappa)
        };
        let mut poses: Vec<([f64; 3], (f64, f64), bool)> =
            Vec::with_capacity(path.segments.iter().map(steps).sum());
        let mut q = p;
        for (si, seg) in path.segments.iter().enumerate() {
            let l = seg.length.abs();
            if l <= 1e-12 {
                continue;
            }
            let straight = seg.steer == Steer::Straight;
            let n = steps(seg);
            let sc0 = q[2].sin_cos();
            for k in 1..=n {
                if Some(si) == last_seg && k == n {
                    break;
                }
                let s = seg.length * k as f64 / n as f64;
                let (r, sc) = advance_sc(q, sc0, seg.steer, s, self.radius);
                poses.push((r, sc, straight));
                if poses.len().is_multiple_of(SHOT_STRIDE) && collides(&(r, sc, straight)) {
                    return false;
                }
            }
            q = advance(q, seg.steer, seg.length, self.radius);
        }
        !poses
            .iter()
            .enumerate()
            .any(|(i, pose)| !(i + 1).is_multiple_of(SHOT_STRIDE) && collides(pose))
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;
    use crate::collision::CollisionChecker;
    use crate::heuristic::ObstacleHeuristic;
    use crate::{maps, Footprint, HybridAStar, HybridAStarConfig};

    /// `curve_free`'s verdict, pose by pose in driving order as before its reordering.
    fn free_in_driving_order(s: &Search, p: [f64; 3], path: &CurvePath) -> bool {
        let last_seg = path.segments.iter().rposition(|s| s.length.abs() > 1e-12);
        let mut q = p;
        for (si, seg) in path.segments.iter().enumerate() {
            let l = seg.length.abs();
            if l <= 1e-12 {
                continue;
            }
            let straight = seg.steer == Steer::Straight;
            let n = s
                .spacing
                .steps(l, if straight { 0.0 } else { 1.0 / s.radius });
            for k in 1..=n {
                if Some(si) == last_seg && k == n {
                    break;
                }
                let r = advance(q, seg.steer, seg.length * k as f64 / n as f64, s.radius);
                let checker = if straight { s.nominal } else { s.checker };
                if checker.collides(r[0], r[1], r[2]) {
                    return false;
                }
            }
            q = advance(q, seg.steer, seg.length, s.radius);
        }
        true
    }

    #[test]
    fn shot_check_order_keeps_the_verdict() {
        let fp = Footprint {
            length: 4.3,
            width: 2.0,
            center_offset: [0.0, 0.0],
        };
        let mut cfg = HybridAStarConfig::car(fp, 4.39);
        cfg.collision.safety_margin = 0.0;
        let planner = HybridAStar::new(cfg.clone()).unwrap();
        let (mut free, mut blocked) = (0, 0);
        for seed in 0..3 {
            let m = maps::random_boxes(0.2, seed);
            let nominal = CollisionChecker::new(m.grid.clone(), cfg.collision).unwrap();
            let motion = planner
                .sweep_checker_until(&nominal, None)
                .unwrap()
                .unwrap();
            let mut heur = ObstacleHeuristic::new(&nominal, [m.goal[0], m.goal[1]]);
            let s = Search::new(
                &cfg,
                (&motion, &nominal),
                &mut heur,
                m.start,
                m.goal,
                Instant::now(),
                0,
                1,
            );
            let rs = ReedsShepp::new(s.radius).unwrap();
            let mut rng = crate::rng::Rng::new(seed + 40);
            for _ in 0..150 {
                let p = [
                    rng.range(50.0, 99.0),
                    rng.range(50.0, 99.0),
                    rng.range(-3.2, 3.2),
                ];
                for path in rs.all_paths(p, m.goal).unwrap().iter().take(4) {
                    let want = free_in_driving_order(&s, p, path);
                    assert_eq!(s.curve_free(p, path), want, "{seed} {p:?}");
                    if want {
                        free += 1;
                    } else {
                        blocked += 1;
                    }
                }
            }
        }
        // both verdicts exercised
        assert!(
            free >= 10 && blocked >= 100,
            "{free} free, {blocked} blocked"
        );
    }
}
