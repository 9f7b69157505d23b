//! Turning the goal node's chain (and an analytic shot) into the output path.

use super::primitives::compose;
use super::search::{Search, NO_PARENT};
use super::Plan;
use crate::curves::CurvePath;

impl Search<'_> {
    pub(super) fn reconstruct(&mut self, last: usize, shot: Option<CurvePath>) -> Plan {
        let mut chain = Vec::new();
        let mut i = last as u32;
        while i != NO_PARENT {
            chain.push(i as usize);
            i = self.nodes[i as usize].parent;
        }
        chain.reverse();
        let mut poses = vec![self.start];
        let mut dirs: Vec<i8> = vec![0];
        let mut length = 0.0;
        let out_step = self.cfg.output_step;
        for w in chain.windows(2) {
            let (a, b) = (self.nodes[w[0]], self.nodes[w[1]]);
            let prim = &self.prims[b.prim as usize];
            let base = a.pose;
            for d in &prim.out {
                poses.push(compose(base, *d));
                dirs.push(prim.dir);
            }
            length += prim.length;
        }
        let end = self.nodes[last];
        let mut cost = end.g;
        if let Some(path) = shot {
            let samples = path.sample(end.pose, out_step);
            for s in samples.iter().skip(1) {
                poses.push(s.pose);
                dirs.push(s.direction);
            }
            length += path.length();
            // the min-reverse rule is off here when the shot passed it anyway: cost only
            let saved = self.min_reverse;
            self.min_reverse = 0.0;
            cost += self.shot_cost(end.dir, 0.0, &path).unwrap_or(0.0);
            self.min_reverse = saved;
        }
        if dirs.len() > 1 {
            dirs[0] = dirs[1];
        }
        self.stats.nodes = self.nodes.len();
        self.stats.elapsed = self.t0.elapsed();
        Plan {
            poses,
            directions: dirs,
            length,
            cost,
            stats: self.stats,
        }
    }
}
