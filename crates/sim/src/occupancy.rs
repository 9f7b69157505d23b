//! Ground-truth occupancy: the scene rasterised onto an axis-aligned grid, for judging planned
//! trajectories against what is really there (the evaluation's collision rate).
//!
//! A cell is occupied when a shape whose height range meets the band `z_band` overlaps the
//! cell's square (exactly, touching counts: [`Shape::overlaps_rect`]); moving actors count at
//! their pose at the requested time. Cells follow the planners' layout: `cells[iy * nx + ix]`
//! is the square `[x0 + ix·res, x0 + (ix+1)·res) × [y0 + iy·res, y0 + (iy+1)·res)`.

use crate::error::{check_positive, SimError};
use crate::geometry::{Rect2, Shape};
use crate::scene::Scene;

/// An axis-aligned grid window in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridWindow {
    /// World `(x, y)` of the outer corner of cell (0, 0) (m).
    pub origin: [f64; 2],
    /// Cells along y (rows) and x (columns).
    pub shape: [usize; 2],
    /// Cell edge (m).
    pub resolution: f64,
}

impl GridWindow {
    fn validate(&self) -> Result<(), SimError> {
        if !(self.origin[0].is_finite() && self.origin[1].is_finite()) {
            return Err(SimError::NonFinite("origin"));
        }
        check_positive("resolution", self.resolution)?;
        let cells = self.shape[0].checked_mul(self.shape[1]);
        if cells.is_none_or(|n| n == 0 || n > 1 << 26) {
            return Err(SimError::InvalidParameter {
                name: "shape",
                reason: format!("must hold 1 to 2^26 cells, got {:?}", self.shape),
            });
        }
        Ok(())
    }
}

/// Marks in `cells` every cell of `win` that `shape` overlaps.
fn rasterise(shape: &Shape, win: &GridWindow, cells: &mut [bool]) {
    let [ny, nx] = win.shape;
    let r = win.resolution;
    let [x0, y0, x1, y1] = shape.aabb();
    // cells meeting [lo, hi]; a bound on a cell edge touches the cells on both sides
    let span = |lo: f64, hi: f64, o: f64, n: usize| {
        let a = (((lo - o) / r).ceil() - 1.0).max(0.0);
        let b = ((hi - o) / r).floor().min(n as f64 - 1.0);
        (a <= b).then_some((a as usize, b as usize))
    };
    let (Some((ix0, ix1)), Some((iy0, iy1))) = (
        span(x0, x1, win.origin[0], nx),
        span(y0, y1, win.origin[1], ny),
    ) else {
        return;
    };
    for iy in iy0..=iy1 {
        for ix in ix0..=ix1 {
            let cell = &mut cells[iy * nx + ix];
            if *cell {
                continue;
            }
            let square = Rect2 {
                center: [
                    win.origin[0] + (ix as f64 + 0.5) * r,
                    win.origin[1] + (iy as f64 + 0.5) * r,
                ],
                half_extents: [0.5 * r, 0.5 * r],
                yaw: 0.0,
            };
            *cell = shape.overlaps_rect(&square);
        }
    }
}

impl Scene {
    /// The ground truth at time `t` on `win`: `shape[0] · shape[1]` cells, true where a static
    /// shape or an actor meeting the height band `z_band` (m, `[low, high]`) overlaps the cell.
    pub fn occupancy(
        &self,
        t: f64,
        win: &GridWindow,
        z_band: [f64; 2],
    ) -> Result<Vec<bool>, SimError> {
        win.validate()?;
        if !t.is_finite() {
            return Err(SimError::NonFinite("t"));
        }
        if !(z_band[0].is_finite() && z_band[1].is_finite() && z_band[0] < z_band[1]) {
            return Err(SimError::InvalidParameter {
                name: "z_band",
                reason: format!("must be finite and increasing, got {z_band:?}"),
            });
        }
        let mut cells = vec![false; win.shape[0] * win.shape[1]];
        let meets = |s: &Shape| s.z_min() < z_band[1] && s.z_max() > z_band[0];
        for s in self.shapes().iter().filter(|s| meets(s)) {
            rasterise(s, win, &mut cells);
        }
        for s in self.actor_shapes_at(t).iter().filter(|s| meets(s)) {
            rasterise(s, win, &mut cells);
        }
        Ok(cells)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Cylinder;

    fn win(n: usize, r: f64) -> GridWindow {
        GridWindow {
            origin: [-0.5 * n as f64 * r, -0.5 * n as f64 * r],
            shape: [n, n],
            resolution: r,
        }
    }

    #[test]
    fn cylinder_cells_are_those_within_its_radius() {
        let c = Shape::Cylinder(Cylinder {
            center: [0.3, -0.2],
            radius: 1.13,
            z_min: 0.0,
            z_max: 1.0,
        });
        let w = win(40, 0.1);
        let mut cells = vec![false; 1600];
        rasterise(&c, &w, &mut cells);
        for iy in 0..40 {
            for ix in 0..40 {
                // closed form: the nearest point of the square to the centre within the radius
                let (x0, y0) = (-2.0 + ix as f64 * 0.1, -2.0 + iy as f64 * 0.1);
                let dx = (0.3f64 - 0.3f64.clamp(x0, x0 + 0.1)).abs();
                let dy = (-0.2f64 - (-0.2f64).clamp(y0, y0 + 0.1)).abs();
                let inside = dx.hypot(dy) <= 1.13;
                assert_eq!(cells[iy * 40 + ix], inside, "cell {iy} {ix}");
            }
        }
    }

    #[test]
    fn shapes_outside_the_window_or_band_leave_it_free() {
        let c = Shape::Cylinder(Cylinder {
            center: [30.0, 0.0],
            radius: 1.0,
            z_min: 0.0,
            z_max: 1.0,
        });
        let mut cells = vec![false; 100];
        rasterise(&c, &win(10, 0.1), &mut cells);
        assert!(cells.iter().all(|c| !c));
    }

    #[test]
    fn generated_scenes_agree_with_the_collision_queries() {
        use crate::scene::{Family, SceneParams};
        for family in [Family::Indoor, Family::Streets] {
            let scene = Scene::generate(&SceneParams::new(family), 5).unwrap();
            let (p, _) = scene.route.at(scene.start_s + 6.0);
            let w = GridWindow {
                origin: [p[0] - 8.0, p[1] - 8.0],
                shape: [64, 64],
                resolution: 0.25,
            };
            for t in [0.0, 7.5] {
                let cells = scene.occupancy(t, &w, [-1e3, 1e3]).unwrap();
                let mut occupied = 0;
                for iy in 0..64 {
                    for ix in 0..64 {
                        let square = Rect2 {
                            center: [
                                w.origin[0] + (ix as f64 + 0.5) * 0.25,
                                w.origin[1] + (iy as f64 + 0.5) * 0.25,
                            ],
                            half_extents: [0.125, 0.125],
                            yaw: 0.0,
                        };
                        let truth = scene.static_collision(&square).is_some()
                            || scene.actor_collision(&square, t).is_some();
                        assert_eq!(
                            cells[iy * 64 + ix],
                            truth,
                            "{family:?} t={t} cell {iy} {ix}"
                        );
                        occupied += truth as usize;
                    }
                }
                assert!(occupied > 0, "{family:?}: the window should hold something");
            }
        }
    }

    #[test]
    fn bad_windows_are_errors() {
        let mut w = win(10, 0.1);
        w.resolution = 0.0;
        assert!(w.validate().is_err());
        let mut w = win(10, 0.1);
        w.shape = [0, 10];
        assert!(w.validate().is_err());
        let mut w = win(10, 0.1);
        w.origin[0] = f64::NAN;
        assert!(w.validate().is_err());
    }
}
