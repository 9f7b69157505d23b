//! The checker against brute force.

use super::*;

fn checker(cells: &[(usize, usize)], cfg: CollisionConfig) -> CollisionChecker {
    let g = GridGeometry::new(40, 40, [0.0, 0.0], 0.1).unwrap();
    let mut grid = OccupancyGrid::new(g, vec![CellState::Free; 1600]).unwrap();
    for &(r, c) in cells {
        grid.set(r, c, CellState::Occupied);
    }
    CollisionChecker::new(grid, cfg).unwrap()
}

/// Brute force: does the rectangle overlap a blocked cell? (same strict SAT, all cells)
fn brute(ch: &CollisionChecker, x: f64, y: f64, th: f64) -> bool {
    let g = ch.geometry();
    let cfg = ch.config();
    let [hx, hy] = cfg.half_extents();
    let (s, c) = th.sin_cos();
    let [ox, oy] = cfg.footprint.center_offset;
    let (pcx, pcy) = (x + c * ox - s * oy, y + s * ox + c * oy);
    let hc = 0.5 * g.resolution;
    for r in -30..g.rows as i64 + 30 {
        for col in -30..g.cols as i64 + 30 {
            if !ch.is_blocked(r, col) {
                continue;
            }
            let qx = (col as f64 + 0.5) * g.resolution;
            let qy = (r as f64 + 0.5) * g.resolution;
            let (dx, dy) = (pcx - qx, pcy - qy);
            let (ac, as_) = (c.abs(), s.abs());
            if dx.abs() < hx * ac + hy * as_ + hc
                && dy.abs() < hx * as_ + hy * ac + hc
                && (dx * c + dy * s).abs() < hx + hc * (ac + as_)
                && (-dx * s + dy * c).abs() < hy + hc * (ac + as_)
            {
                return true;
            }
        }
    }
    false
}

#[test]
fn staged_test_equals_brute_force() {
    // a short robot (two covering discs) among sparse cells, and a car-like one (four
    // discs, rotating about its rear) among dense ones
    let cases = [
        ([0.9, 0.5, 0.2, 0.05, 0.03], 60usize),
        ([1.2, 0.3, 0.4, 0.0, 0.0], 25usize),
    ];
    for ([length, width, cx, cy, margin], count) in cases {
        let cfg = CollisionConfig {
            footprint: Footprint {
                length,
                width,
                center_offset: [cx, cy],
            },
            safety_margin: margin,
            ..CollisionConfig::default()
        };
        let obstacles: Vec<(usize, usize)> = (0..count)
            .map(|i| ((i * 17 + i / 40) % 40, (i * 29) % 40))
            .collect();
        let ch = checker(&obstacles, cfg);
        assert!(ch.discs.count >= 2);
        let mut rng = crate::rng::Rng::new(3);
        let mut n_coll = 0;
        for _ in 0..20000 {
            let (x, y, th) = (
                rng.range(-0.5, 4.5),
                rng.range(-0.5, 4.5),
                rng.range(-7.0, 7.0),
            );
            let a = ch.collides(x, y, th);
            assert_eq!(a, brute(&ch, x, y, th), "{x} {y} {th}");
            n_coll += usize::from(a);
        }
        assert!(n_coll > 1000 && n_coll < 19000, "{n_coll}");
    }
}

/// Brute force: every lattice point within `max_distance`, sorted by distance.
fn brute_nearest(ch: &CollisionChecker, p: [f64; 3], max_distance: f64) -> Option<[f64; 3]> {
    if ch.check_pose(p[0], p[1], p[2]) {
        return Some(p);
    }
    let res = ch.geometry().resolution;
    let rad = (max_distance / res).floor() as i64;
    let mut cands = Vec::new();
    for dr in -rad..=rad {
        for dc in -rad..=rad {
            let d2 = dr * dr + dc * dc;
            if (d2 as f64).sqrt() * res <= max_distance {
                cands.push((d2, dr, dc));
            }
        }
    }
    cands.sort();
    for (_, dr, dc) in cands {
        let (px, py) = (p[0] + dc as f64 * res, p[1] + dr as f64 * res);
        for k in 0..16 {
            let th = p[2] + PI * (k as f64 / 8.0);
            if ch.check_pose(px, py, th) {
                return Some([px, py, th]);
            }
        }
    }
    None
}

#[test]
fn nearest_free_pose_equals_brute_force() {
    let mut rng = crate::rng::Rng::new(11);
    for outside in [true, false] {
        let cfg = CollisionConfig {
            footprint: Footprint {
                length: 0.6,
                width: 0.4,
                center_offset: [0.15, 0.0],
            },
            outside_is_occupied: outside,
            ..CollisionConfig::default()
        };
        // dense clutter so that many queries start in collision
        let obstacles: Vec<(usize, usize)> = (0..500)
            .map(|i| ((i * 7) % 40, (i * 13 + i / 40) % 40))
            .collect();
        let ch = checker(&obstacles, cfg);
        let mut searched = 0;
        for _ in 0..300 {
            let p = [
                rng.range(-1.0, 5.0),
                rng.range(-1.0, 5.0),
                rng.range(-3.0, 3.0),
            ];
            let d = rng.range(0.0, 2.5);
            searched += usize::from(ch.collides(p[0], p[1], p[2]));
            assert_eq!(
                ch.nearest_free_pose(p[0], p[1], p[2], d),
                brute_nearest(&ch, p, d)
            );
        }
        assert!(
            searched > 100,
            "only {searched} queries started in collision"
        );
    }
}

#[test]
fn nearest_free_pose_huge_radius_is_bounded() {
    // the whole grid blocked: the search must give up after the grid, not after 1e9 m
    let cfg = CollisionConfig::default();
    let all: Vec<(usize, usize)> = (0..1600).map(|i| (i / 40, i % 40)).collect();
    let ch = checker(&all, cfg);
    assert_eq!(ch.nearest_free_pose(2.0, 2.0, 0.0, 1e9), None);
    let free = CollisionConfig {
        outside_is_occupied: false,
        ..cfg
    };
    let ch = checker(&all, free);
    let p = ch.nearest_free_pose(2.0, 2.0, 0.0, 1e9).unwrap();
    // the nearest pose whose footprint clears the 4 m grid lies just past its edge
    let edge = (2.0f64 - p[0]).abs().max((2.0 - p[1]).abs());
    assert!(edge > 2.0 && edge < 3.5, "{p:?}");
    assert_eq!(Some(p), brute_nearest(&ch, [2.0, 2.0, 0.0], 5.0));
}

#[test]
fn footprint_table_refuses_huge_footprints() {
    let cfg = CollisionConfig {
        footprint: Footprint {
            length: 1e5,
            width: 1e5,
            center_offset: [0.0, 0.0],
        },
        ..CollisionConfig::default()
    };
    let err = FootprintTable::new(cfg, 0.1).unwrap_err();
    assert!(matches!(
        err,
        PlannerError::InvalidParameter {
            name: "footprint",
            ..
        }
    ));
    // the same footprint is fine at a resolution that makes it a few cells wide
    assert!(FootprintTable::new(cfg, 2e4).is_ok());
}

#[test]
fn unknown_and_outside_settings() {
    let g = GridGeometry::new(20, 20, [-1.0, -1.0], 0.1).unwrap();
    let mut grid = OccupancyGrid::new(g, vec![CellState::Free; 400]).unwrap();
    grid.set(10, 10, CellState::Unknown);
    let mut cfg = CollisionConfig {
        footprint: Footprint {
            length: 0.3,
            width: 0.3,
            center_offset: [0.0, 0.0],
        },
        safety_margin: 0.0,
        ..CollisionConfig::default()
    };
    let ch = CollisionChecker::new(grid.clone(), cfg).unwrap();
    assert!(ch.collides(0.05, 0.05, 0.0));
    cfg.unknown_is_occupied = false;
    let ch = CollisionChecker::new(grid.clone(), cfg).unwrap();
    assert!(ch.check_pose(0.05, 0.05, 0.0));
    assert!(ch.collides(0.95, 0.0, 0.0)); // sticks out of the grid
    cfg.outside_is_occupied = false;
    let ch = CollisionChecker::new(grid, cfg).unwrap();
    assert!(ch.check_pose(0.95, 0.0, 0.0));
    assert!(ch.check_pose(5.0, 5.0, 0.0));
}
