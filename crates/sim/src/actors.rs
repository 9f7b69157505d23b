//! Moving actors (pedestrians, cars) following fixed paths with smoothly varying speed.
//!
//! An actor's pose is a pure function of time: its travelled distance is
//! `s(t) = s0 + v (t + a/ω (cos φ − cos(ω t + φ)))`, the integral of the speed
//! `v (1 + a sin(ω t + φ))` with `0 ≤ a < 1`, so speed stays positive. The distance is mapped onto
//! the path either around a loop or back and forth ("ping-pong"). Actors do not react to the
//! robot; because the whole future is known, the expert driver can look ahead exactly.

use crate::geometry::{Cylinder, OrientedBox, Shape};

/// What an actor is; decides its shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActorKind {
    /// A walking person: a vertical cylinder.
    Pedestrian,
    /// A car: an oriented box aligned with its direction of travel.
    Car,
}

/// How the travelled distance maps onto the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathMode {
    /// Around and around (the path's end joins its start).
    Loop,
    /// To the end, then back to the start, and so on.
    PingPong,
}

/// A moving actor. All fields are plain data, so the scene can be exported as it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Actor {
    /// Pedestrian or car.
    pub kind: ActorKind,
    /// Path vertices (world x, y in m); at least two.
    pub path: Vec<[f64; 2]>,
    /// Loop or ping-pong.
    pub mode: PathMode,
    /// Mean speed `v` (m/s).
    pub speed: f64,
    /// Relative speed variation `a` in `[0, 1)`.
    pub speed_variation: f64,
    /// Period of the speed variation (s).
    pub speed_period: f64,
    /// Phase `φ` of the speed variation (rad).
    pub phase: f64,
    /// Distance along the path at `t = 0` (m).
    pub s0: f64,
    /// Length, width and height (m); a pedestrian's radius is half its width.
    pub size: [f64; 3],
    cumulative: Vec<f64>,
}

/// An actor's state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActorPose {
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// Direction of travel (rad).
    pub yaw: f64,
    /// Speed (m/s).
    pub speed: f64,
}

impl Actor {
    /// An actor on `path`. Parameters are those of the fields of the same name; the caller (scene
    /// generation) keeps them valid.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        kind: ActorKind,
        path: Vec<[f64; 2]>,
        mode: PathMode,
        speed: f64,
        speed_variation: f64,
        speed_period: f64,
        phase: f64,
        s0: f64,
        size: [f64; 3],
    ) -> Self {
        let mut cumulative = Vec::with_capacity(path.len() + 1);
        let mut acc = 0.0;
        cumulative.push(0.0);
        for w in path.windows(2) {
            acc += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            cumulative.push(acc);
        }
        if mode == PathMode::Loop && path.len() > 1 {
            let (f, l) = (path[0], path[path.len() - 1]);
            acc += (f[0] - l[0]).hypot(f[1] - l[1]);
            cumulative.push(acc);
        }
        Self {
            kind,
            path,
            mode,
            speed,
            speed_variation: speed_variation.clamp(0.0, 0.95),
            speed_period: speed_period.max(1e-3),
            phase,
            s0,
            size,
            cumulative,
        }
    }

    /// Length of the path (m), the closing segment included for loops.
    pub fn path_length(&self) -> f64 {
        *self.cumulative.last().unwrap_or(&0.0)
    }

    /// Distance travelled along the path by time `t` (s), before wrapping.
    pub fn distance_at(&self, t: f64) -> f64 {
        let w = std::f64::consts::TAU / self.speed_period;
        let a = self.speed_variation;
        self.s0 + self.speed * (t + a / w * (self.phase.cos() - (w * t + self.phase).cos()))
    }

    /// Speed at time `t` (m/s).
    pub fn speed_at(&self, t: f64) -> f64 {
        let w = std::f64::consts::TAU / self.speed_period;
        self.speed * (1.0 + self.speed_variation * (w * t + self.phase).sin())
    }

    /// Pose at time `t` (s): a pure function of the actor and `t`.
    pub fn pose_at(&self, t: f64) -> ActorPose {
        let len = self.path_length();
        let n = self.path.len();
        if n < 2 || len <= 0.0 {
            let p = self.path.first().copied().unwrap_or([0.0, 0.0]);
            return ActorPose {
                x: p[0],
                y: p[1],
                yaw: 0.0,
                speed: 0.0,
            };
        }
        let s = self.distance_at(t);
        let (u, backwards) = match self.mode {
            PathMode::Loop => (s.rem_euclid(len), false),
            PathMode::PingPong => {
                let m = s.rem_euclid(2.0 * len);
                if m <= len {
                    (m, false)
                } else {
                    (2.0 * len - m, true)
                }
            }
        };
        let segs = self.cumulative.len() - 1;
        let i = match self.cumulative.binary_search_by(|v| v.total_cmp(&u)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        }
        .min(segs - 1);
        let a = self.path[i];
        let b = self.path[(i + 1) % n];
        let seg = self.cumulative[i + 1] - self.cumulative[i];
        let f = if seg > 0.0 {
            ((u - self.cumulative[i]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut yaw = (b[1] - a[1]).atan2(b[0] - a[0]);
        if backwards {
            yaw += std::f64::consts::PI;
        }
        ActorPose {
            x: a[0] + f * (b[0] - a[0]),
            y: a[1] + f * (b[1] - a[1]),
            yaw,
            speed: self.speed_at(t),
        }
    }

    /// The actor's shape at time `t`.
    pub fn shape_at(&self, t: f64) -> Shape {
        let p = self.pose_at(t);
        self.shape_from_pose(&p)
    }

    /// The actor's shape at a given pose.
    pub fn shape_from_pose(&self, p: &ActorPose) -> Shape {
        match self.kind {
            ActorKind::Pedestrian => Shape::Cylinder(Cylinder {
                center: [p.x, p.y],
                radius: 0.5 * self.size[1],
                z_min: 0.0,
                z_max: self.size[2],
            }),
            ActorKind::Car => Shape::Box(OrientedBox {
                center: [p.x, p.y],
                half_extents: [0.5 * self.size[0], 0.5 * self.size[1]],
                yaw: p.yaw,
                z_min: 0.0,
                z_max: self.size[2],
            }),
        }
    }

    /// Radius of a circle around the actor's centre that holds its footprint (m).
    pub fn bounding_radius(&self) -> f64 {
        match self.kind {
            ActorKind::Pedestrian => 0.5 * self.size[1],
            ActorKind::Car => 0.5 * self.size[0].hypot(self.size[1]),
        }
    }

    /// Highest speed the actor reaches (m/s).
    pub fn max_speed(&self) -> f64 {
        self.speed * (1.0 + self.speed_variation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ping_pong_turns_back() {
        let a = Actor::new(
            ActorKind::Pedestrian,
            vec![[0.0, 0.0], [4.0, 0.0]],
            PathMode::PingPong,
            1.0,
            0.0,
            5.0,
            0.0,
            0.0,
            [0.5, 0.5, 1.7],
        );
        assert_relative_eq!(a.pose_at(3.0).x, 3.0, epsilon = 1e-12);
        let back = a.pose_at(5.0);
        assert_relative_eq!(back.x, 3.0, epsilon = 1e-12);
        assert_relative_eq!(back.yaw, std::f64::consts::PI, epsilon = 1e-12);
    }

    #[test]
    fn speed_is_the_derivative_of_distance() {
        let a = Actor::new(
            ActorKind::Car,
            vec![[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]],
            PathMode::Loop,
            5.0,
            0.4,
            7.0,
            0.3,
            2.0,
            [4.5, 1.8, 1.5],
        );
        for t in [0.0, 1.3, 4.0, 11.0] {
            let h = 1e-5;
            let ds = (a.distance_at(t + h) - a.distance_at(t - h)) / (2.0 * h);
            assert_relative_eq!(ds, a.speed_at(t), epsilon = 1e-6);
        }
        assert_relative_eq!(a.distance_at(0.0), 2.0, epsilon = 1e-12);
    }
}
