//! Moving actors: pedestrians walking along or across the route, cars on their lanes.

use std::f64::consts::TAU;

use super::Gen;
use crate::actors::{Actor, ActorKind, PathMode};

/// Width and depth of a pedestrian (m).
const PED_WIDTH: f64 = 0.55;

impl Gen {
    pub(super) fn actor_on(
        &mut self,
        kind: ActorKind,
        path: Vec<[f64; 2]>,
        mode: PathMode,
        speed: f64,
    ) {
        let variation = self.uniform(0.05, 0.3);
        let period = self.uniform(4.0, 12.0);
        let phase = self.uniform(0.0, TAU);
        let len: f64 = path
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        let s0 = self.uniform(
            0.0,
            len.max(1e-3) * if mode == PathMode::PingPong { 2.0 } else { 1.0 },
        );
        let size = match kind {
            ActorKind::Pedestrian => [PED_WIDTH, PED_WIDTH, self.uniform(1.55, 1.9)],
            ActorKind::Car => [
                self.uniform(4.0, 4.8),
                self.uniform(1.7, 1.9),
                self.uniform(1.4, 1.7),
            ],
        };
        self.actors.push(Actor::new(
            kind, path, mode, speed, variation, period, phase, s0, size,
        ));
    }

    /// A pedestrian walking back and forth along the route at offset `d`, over a stretch.
    pub(super) fn walker(&mut self, d: f64, stretch: [f64; 2]) {
        let len = self.route().length();
        let closed = self.route().closed;
        let span = self.uniform(stretch[0], stretch[1]).min(len * 0.9);
        let s0 = self.uniform(0.0, (len - span).max(0.0));
        let s0 = if closed { self.uniform(0.0, len) } else { s0 };
        let path = self.route().offset_polyline(s0, s0 + span, d, 1.0);
        let v = self.uniform(0.8, 1.4) * self.speed();
        self.actor_on(ActorKind::Pedestrian, path, PathMode::PingPong, v);
    }

    /// A pedestrian crossing the route back and forth between offsets `d0` and `d1`, away from
    /// the start.
    pub(super) fn crosser(&mut self, d0: f64, d1: f64) {
        let len = self.route().length();
        let closed = self.route().closed;
        let (lo, hi) = if closed {
            (self.start_s + 12.0, self.start_s + len - 6.0)
        } else {
            (12.0, (len - 5.0).max(12.5))
        };
        // Crossings at least 6 m apart, so the robot can always wait between two of them.
        let mut s = f64::NAN;
        for _ in 0..30 {
            let c = self.uniform(lo, hi);
            let far = self.crossings.iter().all(|&o| {
                let mut gap = (c - o).abs();
                if closed {
                    gap = gap.min(len - gap);
                }
                gap >= 6.0
            });
            if far {
                s = c;
                break;
            }
        }
        if s.is_nan() {
            // No room for another crossing: walk along the route instead.
            return self.walker(if d1 > 0.0 { 0.8 * d1 } else { 0.8 * d0 }, [8.0, 30.0]);
        }
        self.crossings.push(s);
        let a = self.route().offset_point(s, d0);
        let b = self.route().offset_point(s, d1);
        let v = self.uniform(0.8, 1.4) * self.speed();
        self.actor_on(ActorKind::Pedestrian, vec![a, b], PathMode::PingPong, v);
    }
}
