//! Driving directions read off a path's poses, for paths that do not carry their own (a path
//! from another planner, a smoothed or hand-made one).

/// The driving direction into each pose of `poses` (`[x, y, θ]`): `1` forward, `-1` reverse,
/// `0` turning on the spot, as in [`crate::Plan::directions`].
///
/// The motion into pose `i` is forward when its displacement points along pose `i − 1`'s
/// heading (a positive dot product), reverse when against it; a pose that does not move but
/// turns is on the spot, one that neither moves nor turns keeps the previous direction.
/// `directions[0]` repeats `directions[1]` (`1` for a single pose).
pub fn infer_directions(poses: &[[f64; 3]]) -> Vec<i8> {
    let mut d = vec![1i8; poses.len()];
    for i in 1..poses.len() {
        let (a, b) = (poses[i - 1], poses[i]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        d[i] = if dx.hypot(dy) < 1e-9 {
            if (b[2] - a[2]).abs() > 1e-9 {
                0
            } else {
                d[i - 1]
            }
        } else if dx * a[2].cos() + dy * a[2].sin() < 0.0 {
            -1
        } else {
            1
        };
    }
    if poses.len() > 1 {
        d[0] = d[1];
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn forward_reverse_and_on_the_spot() {
        // drive 1 m along +x, turn on the spot to face +y, then back up 1 m along −y
        let poses = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 0.0, FRAC_PI_2],
            [1.0, -1.0, FRAC_PI_2],
            [1.0, -1.0, FRAC_PI_2],
        ];
        assert_eq!(infer_directions(&poses), vec![1, 1, 0, -1, -1]);
    }

    #[test]
    fn the_first_pose_repeats_the_second() {
        let poses = [[0.0, 0.0, 0.0], [-0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]];
        assert_eq!(infer_directions(&poses), vec![-1, -1, -1]);
        assert_eq!(infer_directions(&[[3.0, 4.0, 1.0]]), vec![1]);
        assert!(infer_directions(&[]).is_empty());
    }

    #[test]
    fn agrees_with_a_sampled_reeds_shepp_path() {
        // a sideways shift needs a cusp; away from it the samples carry their own direction
        let rs = crate::ReedsShepp::new(1.0).unwrap();
        let samples = rs.sample([0.0, 0.0, 0.0], [0.0, 2.0, 0.0], 0.05).unwrap();
        let poses: Vec<[f64; 3]> = samples.iter().map(|s| s.pose).collect();
        let d = infer_directions(&poses);
        assert!(samples.iter().any(|s| s.direction < 0) && samples.iter().any(|s| s.direction > 0));
        for i in 1..samples.len() {
            if samples[i].direction == samples[i - 1].direction {
                assert_eq!(d[i], samples[i].direction, "pose {i}");
            }
        }
    }
}
