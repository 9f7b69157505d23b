//! Bindings of `octopath-sim`: `Simulator` (a validated configuration) and `Episode` (record
//! mode, the expert drives; drive mode, the caller gives `(v, ω)` every physics step).
//!
//! Frames: world REP-103 (x, y on the ground, z up, yaw counter-clockwise from +x); scan points
//! in the LiDAR's own REP-103 sensor frame (x = azimuth 0, y left, z up), the sensor sitting on
//! the robot at `Simulator.mount`. SI units throughout (m, s, rad, rad/s).

use std::path::PathBuf;
use std::str::FromStr;

use numpy::PyArrayDyn;
use octopath_lidar::Calibration;
use octopath_sim::{
    scan_seed, ActorKind, Collider, Episode, Family, Frame, GridWindow, LidarConfig, Mode, Mount,
    ObstacleKind, PathMode, Perturbation, Pose2, RouteShape, Scene, SceneParams, Shape, SimConfig,
    Simulator,
};
use pyo3::exceptions::{PyMemoryError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{into_numpy, vector};
use crate::errors::{value_error, CoreError};

/// Most cells (times × rows × cols) one `Episode.ground_truth_grid` call returns: 2³⁰ bools,
/// 1 GiB.
const MAX_GROUND_TRUTH_CELLS: usize = 1 << 30;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulator>()?;
    m.add_class::<PyEpisode>()
}

fn positive(name: &str, v: f64) -> PyResult<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "`{name}` must be finite and > 0, got {v}"
        )))
    }
}

fn seed_of(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    obj.extract::<u64>().map_err(|_| {
        PyValueError::new_err(format!(
            "`seed` must be an integer in [0, 2**64), got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })
}

fn kind_name(k: ObstacleKind) -> &'static str {
    match k {
        ObstacleKind::Wall => "wall",
        ObstacleKind::Building => "building",
        ObstacleKind::Barrier => "barrier",
        ObstacleKind::Box => "box",
        ObstacleKind::Pillar => "pillar",
        ObstacleKind::ParkedCar => "parked_car",
        ObstacleKind::Tree => "tree",
    }
}

/// A validated simulator configuration (scene family and parameters, Pandar40P LiDAR, Scout
/// 2.0 robot with noisy odometry, expert driver). Every parameter is checked here, so a bad one
/// raises `ValueError` before anything is simulated or written.
///
/// `calibration` is the Pandar40P's vendor CSV (elevations and azimuth offsets, deg); `None`
/// simulates no scans (fast expert-only episodes). `duration` (s), `obstacle_density` (static
/// obstacles per 100 m of route, [0, 20]), `on_route_fraction` ([0, 1]), `actor_count`
/// ([0, 200]), `actor_speed_scale` ((0, 3]), `size` (scene scale, [0.25, 4]), `route_shape`
/// (None: the family's default), `azimuth_step` (deg, 360/step whole), `range_noise` (σ, m),
/// `dropout` (probability), `min_range`/`max_range` (m), `mount_height` (sensor origin above
/// the ground, m; level and centred), `parallel` (cast columns on every core; identical
/// results either way). `perturb_rate` (per s; 0 = none), `perturb_duration` (s, a range) and
/// `perturb_yaw_rate` (rad/s) perturb the expert's drive in record mode so the data show
/// recoveries (the log's `perturbed` column marks the perturbed steps).
#[pyclass(name = "Simulator", module = "octopath", frozen)]
pub struct PySimulator {
    inner: Simulator,
    family: Family,
    route_shape: RouteShape,
    calibration: Option<PathBuf>,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (family = "indoor", calibration = None, *, duration = 30.0,
        obstacle_density = 6.0, on_route_fraction = 0.4, actor_count = 6,
        actor_speed_scale = 1.0, size = 1.0, route_shape = None, azimuth_step = 0.2,
        range_noise = 0.02, dropout = 0.0, min_range = 0.3, max_range = 200.0,
        mount_height = 0.9, parallel = true, perturb_rate = 0.0, perturb_duration = (0.5, 1.2),
        perturb_yaw_rate = 0.5))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        family: &str,
        calibration: Option<PathBuf>,
        duration: f64,
        obstacle_density: f64,
        on_route_fraction: f64,
        actor_count: i64,
        actor_speed_scale: f64,
        size: f64,
        route_shape: Option<&str>,
        azimuth_step: f64,
        range_noise: f64,
        dropout: f64,
        min_range: f64,
        max_range: f64,
        mount_height: f64,
        parallel: bool,
        perturb_rate: f64,
        perturb_duration: (f64, f64),
        perturb_yaw_rate: f64,
    ) -> PyResult<Self> {
        let fam = Family::from_str(family).map_err(CoreError::from)?;
        let shape = match route_shape {
            None => RouteShape::Default,
            Some(s) => RouteShape::from_str(s).map_err(CoreError::from)?,
        };
        positive("duration", duration)?;
        let max_actors = octopath_sim::scene::MAX_ACTORS;
        if !(0..=max_actors as i64).contains(&actor_count) {
            return Err(PyValueError::new_err(format!(
                "`actor_count` must be a whole number in [0, {max_actors}], got {actor_count}"
            )));
        }
        if !(mount_height.is_finite() && mount_height > 0.0 && mount_height <= 10.0) {
            return Err(PyValueError::new_err(format!(
                "`mount_height` must be within (0, 10] m, got {mount_height}"
            )));
        }
        let mut scene = SceneParams::new(fam);
        scene.route_shape = shape;
        scene.obstacle_density = obstacle_density;
        scene.on_route_fraction = on_route_fraction;
        scene.actor_count = actor_count as usize;
        scene.actor_speed_scale = actor_speed_scale;
        scene.size = size;
        let resolved = scene.validate().map_err(CoreError::from)?;
        let lidar = match &calibration {
            None => None,
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
                let cal = Calibration::from_csv(&text)
                    .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
                let mut l = LidarConfig::pandar40p(cal);
                l.azimuth_step_deg = azimuth_step;
                l.range_noise = range_noise;
                l.dropout = dropout;
                l.min_range = min_range;
                l.max_range = max_range;
                l.mount = Mount {
                    translation: [0.0, 0.0, mount_height],
                    rpy: [0.0; 3],
                };
                l.parallel = parallel;
                Some(l)
            }
        };
        let mut config = SimConfig::new(scene, lidar);
        config.duration = duration;
        config.perturbation = Perturbation {
            rate: perturb_rate,
            duration: [perturb_duration.0, perturb_duration.1],
            yaw_rate: perturb_yaw_rate,
            ..Perturbation::default()
        };
        let inner = Simulator::new(config).map_err(CoreError::from)?;
        Ok(Self {
            inner,
            family: fam,
            route_shape: resolved,
            calibration,
        })
    }

    /// Starts episode `seed` (an integer in [0, 2**64)): `mode="record"` (the expert drives;
    /// `next_frame`) or `"drive"` (the caller drives; `step_with`). The scene is generated
    /// from the seed; generation failures raise `ValueError`.
    #[pyo3(signature = (seed, mode = "record"))]
    fn episode(&self, py: Python<'_>, seed: &Bound<'_, PyAny>, mode: &str) -> PyResult<PyEpisode> {
        let seed = seed_of(seed)?;
        let mode = match mode {
            "record" => Mode::Record,
            "drive" => Mode::Drive,
            m => {
                return Err(PyValueError::new_err(format!(
                    "`mode` must be \"record\" or \"drive\", got {m:?}"
                )))
            }
        };
        let sim = &self.inner;
        let ep = py
            .detach(|| sim.episode(seed, mode))
            .map_err(CoreError::from)?;
        Ok(PyEpisode {
            inner: ep,
            sim: self.inner.clone(),
        })
    }

    /// The scene of episode `seed` without running it (see `Episode.scene`).
    fn scene<'py>(
        &self,
        py: Python<'py>,
        seed: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let seed = seed_of(seed)?;
        let sim = &self.inner;
        let scene = py.detach(|| sim.scene(seed)).map_err(CoreError::from)?;
        scene_dict(py, &scene)
    }

    /// Every parameter, by name (for a recording's manifest); `calibration` is the path given.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let s = &c.scene;
        let d = PyDict::new(py);
        d.set_item("family", self.family.name())?;
        d.set_item("route_shape", self.route_shape.name())?;
        d.set_item("duration", c.duration)?;
        d.set_item("obstacle_density", s.obstacle_density)?;
        d.set_item("on_route_fraction", s.on_route_fraction)?;
        d.set_item("actor_count", s.actor_count)?;
        d.set_item("actor_speed_scale", s.actor_speed_scale)?;
        d.set_item("size", s.size)?;
        d.set_item("physics_hz", c.robot.physics_hz)?;
        let p = &c.perturbation;
        d.set_item("perturb_rate", p.rate)?;
        d.set_item("perturb_duration", (p.duration[0], p.duration[1]))?;
        d.set_item("perturb_yaw_rate", p.yaw_rate)?;
        d.set_item(
            "calibration",
            self.calibration.as_ref().map(|p| p.display().to_string()),
        )?;
        if let Some(l) = &c.lidar {
            d.set_item("rate_hz", l.rate_hz)?;
            d.set_item("azimuth_step", l.azimuth_step_deg)?;
            d.set_item("range_noise", l.range_noise)?;
            d.set_item("dropout", l.dropout)?;
            d.set_item("min_range", l.min_range)?;
            d.set_item("max_range", l.max_range)?;
            d.set_item("mount_height", l.mount.translation[2])?;
        }
        Ok(d)
    }

    /// The sensor's pose on the robot `(x, y, z, roll, pitch, yaw)` (m, rad; base frame at
    /// ground level under the robot's centre), or None without a LiDAR.
    #[getter]
    fn mount(&self) -> Option<(f64, f64, f64, f64, f64, f64)> {
        self.inner.config().lidar.as_ref().map(|l| {
            let (t, r) = (l.mount.translation, l.mount.rpy);
            (t[0], t[1], t[2], r[0], r[1], r[2])
        })
    }

    /// Whether scans are simulated.
    #[getter]
    fn has_lidar(&self) -> bool {
        self.inner.lidar().is_some()
    }

    /// Beams per revolution (columns × 40), 0 without a LiDAR.
    #[getter]
    fn beams(&self) -> usize {
        self.inner.lidar().map_or(0, |l| l.beams())
    }

    /// Episode length (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.config().duration
    }

    /// The family's name.
    #[getter]
    fn family(&self) -> &'static str {
        self.family.name()
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "Simulator(family={:?}, route_shape={:?}, duration={}, lidar={})",
            self.family.name(),
            self.route_shape.name(),
            c.duration,
            c.lidar.is_some()
        )
    }
}

/// An episode in progress. Record mode: `next_frame()` lets the expert drive to the next LiDAR
/// frame. Drive mode: `step_with(v, omega)` advances one physics step (100 Hz). `log()` takes
/// the high-rate state log out; `stats()` and `scene()` describe the run.
#[pyclass(name = "Episode", module = "octopath")]
pub struct PyEpisode {
    inner: Episode,
    sim: Simulator,
}

/// A log column: its name and how to read it from a sample.
type LogColumn = (&'static str, fn(&octopath_sim::StateSample) -> f64);

fn pose3(p: &Pose2) -> Vec<f64> {
    vec![p.x, p.y, p.theta]
}

/// A scan's ranges in 4 mm units (uint16 per point), or `None` where the simulator does not
/// hand them over (another range unit).
fn units_array(py: Python<'_>, units: Vec<u16>, n: usize) -> PyResult<Option<Bound<'_, PyAny>>> {
    if units.len() != n {
        return Ok(None);
    }
    Ok(Some(into_numpy(py, units, vec![n])?.into_any()))
}

fn frame_dict(py: Python<'_>, f: Frame) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", f.index)?;
    d.set_item("t", f.time)?;
    let scan = f.scan.unwrap_or_default();
    let n = scan.points.len();
    d.set_item(
        "points",
        into_numpy(py, scan.points.into_flattened(), vec![n, 3])?,
    )?;
    d.set_item("ring", into_numpy(py, scan.ring, vec![n])?)?;
    d.set_item("column", into_numpy(py, scan.column, vec![n])?)?;
    d.set_item("units", units_array(py, scan.units, n)?)?;
    d.set_item("time", into_numpy(py, scan.time, vec![n])?)?;
    d.set_item("pose_true", into_numpy(py, pose3(&f.pose), vec![3])?)?;
    d.set_item("estimate", into_numpy(py, f.estimate.to_vec(), vec![5])?)?;
    d.set_item("wheels", into_numpy(py, f.wheels.to_vec(), vec![2])?)?;
    d.set_item("gyro", f.gyro)?;
    d.set_item("scan_seed", f.scan_seed)?;
    Ok(d)
}

fn frame_opt(py: Python<'_>, f: Option<Frame>) -> PyResult<Option<Bound<'_, PyDict>>> {
    f.map(|f| frame_dict(py, f)).transpose()
}

fn shape_z(s: &Shape) -> [f64; 2] {
    [s.z_min(), s.z_max()]
}

fn scene_dict<'py>(py: Python<'py>, scene: &Scene) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("family", scene.family.name())?;
    d.set_item("route_shape", scene.route_shape.name())?;
    d.set_item("seed", scene.seed)?;
    let r = &scene.route;
    let k = r.points.len();
    d.set_item(
        "route",
        into_numpy(py, r.points.clone().into_flattened(), vec![k, 2])?,
    )?;
    d.set_item("route_closed", r.closed)?;
    d.set_item("route_length", r.length())?;
    d.set_item("desired_speed", r.desired_speed)?;
    d.set_item("start_s", scene.start_s)?;
    d.set_item("bounds", into_numpy(py, scene.bounds.to_vec(), vec![4])?)?;
    d.set_item(
        "corridor",
        into_numpy(py, scene.corridor.to_vec(), vec![2])?,
    )?;
    d.set_item("ceiling", scene.ceiling)?;
    // Static obstacles, one table per primitive; `index` is the position in generation order
    // (what a collision's `index` refers to).
    let (mut walls, mut boxes, mut cyls) = (Vec::new(), Vec::new(), Vec::new());
    for (i, o) in scene.obstacles.iter().enumerate() {
        match o.shape {
            Shape::Wall(_) => walls.push(i),
            Shape::Box(_) => boxes.push(i),
            Shape::Cylinder(_) => cyls.push(i),
        }
    }
    let table = |idx: &[usize]| -> PyResult<Bound<'py, PyDict>> {
        let t = PyDict::new(py);
        let n = idx.len();
        let obs: Vec<_> = idx.iter().map(|&i| &scene.obstacles[i]).collect();
        t.set_item(
            "index",
            into_numpy(py, idx.iter().map(|&i| i as i64).collect(), vec![n])?,
        )?;
        let kinds: Vec<&str> = obs.iter().map(|o| kind_name(o.kind)).collect();
        t.set_item("kind", PyList::new(py, kinds)?)?;
        t.set_item(
            "on_route",
            into_numpy(py, obs.iter().map(|o| o.on_route).collect(), vec![n])?,
        )?;
        let z: Vec<f64> = obs.iter().flat_map(|o| shape_z(&o.shape)).collect();
        t.set_item("z", into_numpy(py, z, vec![n, 2])?)?;
        Ok(t)
    };
    let w = table(&walls)?;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for &i in &walls {
        if let Shape::Wall(s) = scene.obstacles[i].shape {
            a.extend_from_slice(&s.a);
            b.extend_from_slice(&s.b);
        }
    }
    w.set_item("a", into_numpy(py, a, vec![walls.len(), 2])?)?;
    w.set_item("b", into_numpy(py, b, vec![walls.len(), 2])?)?;
    let bx = table(&boxes)?;
    let (mut c, mut h, mut yaw) = (Vec::new(), Vec::new(), Vec::new());
    for &i in &boxes {
        if let Shape::Box(s) = scene.obstacles[i].shape {
            c.extend_from_slice(&s.center);
            h.extend_from_slice(&s.half_extents);
            yaw.push(s.yaw);
        }
    }
    bx.set_item("center", into_numpy(py, c, vec![boxes.len(), 2])?)?;
    bx.set_item("half_extents", into_numpy(py, h, vec![boxes.len(), 2])?)?;
    bx.set_item("yaw", into_numpy(py, yaw, vec![boxes.len()])?)?;
    let cy = table(&cyls)?;
    let (mut c, mut rad) = (Vec::new(), Vec::new());
    for &i in &cyls {
        if let Shape::Cylinder(s) = scene.obstacles[i].shape {
            c.extend_from_slice(&s.center);
            rad.push(s.radius);
        }
    }
    cy.set_item("center", into_numpy(py, c, vec![cyls.len(), 2])?)?;
    cy.set_item("radius", into_numpy(py, rad, vec![cyls.len()])?)?;
    let obstacles = PyDict::new(py);
    obstacles.set_item("walls", w)?;
    obstacles.set_item("boxes", bx)?;
    obstacles.set_item("cylinders", cy)?;
    d.set_item("obstacles", obstacles)?;
    let actors = PyList::empty(py);
    for a in &scene.actors {
        let ad = PyDict::new(py);
        let kind = match a.kind {
            ActorKind::Pedestrian => "pedestrian",
            ActorKind::Car => "car",
        };
        ad.set_item("kind", kind)?;
        let p = a.path.len();
        ad.set_item(
            "path",
            into_numpy(py, a.path.clone().into_flattened(), vec![p, 2])?,
        )?;
        ad.set_item("loop", a.mode == PathMode::Loop)?;
        ad.set_item("speed", a.speed)?;
        ad.set_item("size", into_numpy(py, a.size.to_vec(), vec![3])?)?;
        actors.append(ad)?;
    }
    d.set_item("actors", actors)?;
    Ok(d)
}

#[pymethods]
impl PyEpisode {
    /// Record mode: lets the expert drive until the next LiDAR frame is complete and returns
    /// it, or None once the episode is over. Keys: `index`, `t` (revolution start, s),
    /// `points` `(N, 3)` float32 (sensor frame, m), `ring` uint8 (laser 0..39), `column`
    /// uint16, `units` uint16 (ranges in 4 mm units, or None with another range unit),
    /// `time` float64 (s, per point), `pose_true` `(3,)` world x, y, yaw,
    /// `estimate` `(5,)` EKF x, y, θ, v, ω, `wheels` `(2,)` encoder ω_l, ω_r (rad/s),
    /// `gyro` (rad/s), `scan_seed`. Poses and readings are those at `t`.
    fn next_frame<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let ep = &mut self.inner;
        let f = py.detach(|| ep.next_frame()).map_err(CoreError::from)?;
        frame_opt(py, f)
    }

    /// Drive mode: one physics step under the command `v` (m/s), `omega` (rad/s), saturated by
    /// the robot's limits. Returns the frame this step completes, or None.
    fn step_with<'py>(
        &mut self,
        py: Python<'py>,
        v: f64,
        omega: f64,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let ep = &mut self.inner;
        let f = py
            .detach(|| ep.step_with(v, omega))
            .map_err(CoreError::from)?;
        frame_opt(py, f)
    }

    /// Whether the episode is over (duration reached, or the expert stopped at an open route's
    /// end).
    #[getter]
    fn done(&self) -> bool {
        self.inner.done()
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// The episode seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// The true pose `(3,)` world x, y, yaw now.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        into_numpy(py, pose3(&self.inner.robot().pose), vec![3])
    }

    /// The EKF estimate `(5,)` x, y, θ, v, ω now.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        into_numpy(py, self.inner.robot().estimate().to_vec(), vec![5])
    }

    /// Takes out the physics-rate (100 Hz) state log since the last call, as `(T,)` arrays:
    /// `t`; the EKF estimate `x, y, yaw, v, omega`; ground truth `gt_x, gt_y, gt_yaw,
    /// gt_v, gt_omega` (with slip); `cmd_v, cmd_omega` (command) and `control_v,
    /// control_omega` (after saturation); `wheel_l, wheel_r` (rad/s); `gyro` (rad/s);
    /// `in_collision` (bool).
    fn log<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let log = self.inner.take_log();
        let n = log.len();
        let d = PyDict::new(py);
        let cols: [LogColumn; 17] = [
            ("t", |s| s.time),
            ("x", |s| s.estimate[0]),
            ("y", |s| s.estimate[1]),
            ("yaw", |s| s.estimate[2]),
            ("v", |s| s.estimate[3]),
            ("omega", |s| s.estimate[4]),
            ("gt_x", |s| s.pose.x),
            ("gt_y", |s| s.pose.y),
            ("gt_yaw", |s| s.pose.theta),
            ("gt_v", |s| s.true_twist.0),
            ("gt_omega", |s| s.true_twist.1),
            ("cmd_v", |s| s.command.0),
            ("cmd_omega", |s| s.command.1),
            ("control_v", |s| s.control.0),
            ("control_omega", |s| s.control.1),
            ("wheel_l", |s| s.wheels[0]),
            ("wheel_r", |s| s.wheels[1]),
        ];
        for (name, f) in cols {
            d.set_item(name, into_numpy(py, log.iter().map(f).collect(), vec![n])?)?;
        }
        d.set_item(
            "gyro",
            into_numpy(py, log.iter().map(|s| s.gyro).collect(), vec![n])?,
        )?;
        let hit: Vec<bool> = log.iter().map(|s| s.in_collision).collect();
        d.set_item("in_collision", into_numpy(py, hit, vec![n])?)?;
        let perturbed: Vec<bool> = log.iter().map(|s| s.perturbed).collect();
        d.set_item("perturbed", into_numpy(py, perturbed, vec![n])?)?;
        Ok(d)
    }

    /// The robot's clearance (m) to the scene now, from its true pose, actors at the current
    /// time: `(static, actors)`, the signed distance of the two circles covering its footprint
    /// (conservative by up to about 0.1 m; negative in contact; static capped at a few metres).
    fn clearance(&self) -> (f64, f64) {
        self.inner.clearance()
    }

    /// Statistics so far: `collisions` (contacts, each counted once), `collision_events`
    /// (list of dicts: `t`, `with` "static"/"actor", `index`, `speed`, true `pose`),
    /// `collision_steps`, `collision_fraction` (share of physics steps in contact),
    /// `distance` (m driven, ground truth), `max_route_deviation` / `mean_route_deviation`
    /// (m, lateral), `steps`, `frames`, `infeasible_plans`, and the expert's `style`.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.stats();
        let d = PyDict::new(py);
        d.set_item("collisions", s.collisions.len())?;
        let events = PyList::empty(py);
        for c in &s.collisions {
            let e = PyDict::new(py);
            e.set_item("t", c.time)?;
            let (with, index) = match c.with {
                Collider::Static(i) => ("static", i),
                Collider::Actor(i) => ("actor", i),
            };
            e.set_item("with", with)?;
            e.set_item("index", index)?;
            e.set_item("speed", c.speed)?;
            e.set_item("pose", (c.pose.x, c.pose.y, c.pose.theta))?;
            events.append(e)?;
        }
        d.set_item("collision_events", events)?;
        d.set_item("collision_steps", s.collision_steps)?;
        let frac = if s.steps == 0 {
            0.0
        } else {
            s.collision_steps as f64 / s.steps as f64
        };
        d.set_item("collision_fraction", frac)?;
        d.set_item("distance", s.distance)?;
        d.set_item("max_route_deviation", s.max_route_deviation)?;
        d.set_item("mean_route_deviation", s.mean_route_deviation())?;
        d.set_item("steps", s.steps)?;
        d.set_item("frames", s.frames)?;
        d.set_item("infeasible_plans", s.infeasible_plans)?;
        match self.inner.style() {
            Some(st) => {
                let sd = PyDict::new(py);
                sd.set_item("speed_factor", st.speed_factor)?;
                sd.set_item("clearance", st.clearance)?;
                sd.set_item("reaction_delay", st.reaction_delay)?;
                sd.set_item("steering_gain", st.steering_gain)?;
                d.set_item("style", sd)?;
            }
            None => d.set_item("style", py.None())?,
        }
        Ok(d)
    }

    /// The scene, for pictures and ground truth: `route` `(K, 2)` (world, m), `route_closed`,
    /// `route_length`, `desired_speed`, `bounds` `[x0, y0, x1, y1]`, `corridor`, `ceiling`,
    /// `obstacles` (`walls`: `a`, `b` `(W, 2)`; `boxes`: `center`, `half_extents` `(B, 2)`,
    /// `yaw`; `cylinders`: `center` `(C, 2)`, `radius`; each with `index`, `kind`,
    /// `on_route`, `z` `(n, 2)` bottom and top) and `actors` (list: `kind`, `path` `(P, 2)`,
    /// `loop`, `speed`, `size`).
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        scene_dict(py, self.inner.scene())
    }

    /// The actors' poses at each time: `(A, T, 3)` world x, y, yaw (their tracks).
    fn actor_tracks<'py>(
        &self,
        py: Python<'py>,
        times: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        if times.iter().any(|t| !t.is_finite()) {
            return Err(PyValueError::new_err("`times` must be finite"));
        }
        let scene = self.inner.scene();
        let mut out = Vec::with_capacity(scene.actors.len() * times.len() * 3);
        for a in &scene.actors {
            for &t in &times {
                let p = a.pose_at(t);
                out.extend_from_slice(&[p.x, p.y, p.yaw]);
            }
        }
        into_numpy(py, out, vec![scene.actors.len(), times.len(), 3])
    }

    /// Ground truth for judging trajectories: `(T, ny, nx)` bools, true where a static shape or
    /// an actor (at each of `times`) whose height range meets `z_band` (m) overlaps the cell.
    /// The grid is world-aligned in the planners' layout: cell `[iy, ix]` spans
    /// `origin + ([ix, ix+1], [iy, iy+1]) · resolution`; `shape = (ny, nx)`.
    #[pyo3(signature = (times, origin, shape, resolution, z_band = (0.05, 1.0)))]
    fn ground_truth_grid<'py>(
        &self,
        py: Python<'py>,
        times: Vec<f64>,
        origin: &Bound<'py, PyAny>,
        shape: (usize, usize),
        resolution: f64,
        z_band: (f64, f64),
    ) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
        let win = GridWindow {
            origin: vector::<2>(origin, "origin")?,
            shape: [shape.0, shape.1],
            resolution,
        };
        // one bool per cell per time, counted before anything is allocated
        let cells = times
            .len()
            .checked_mul(shape.0)
            .and_then(|n| n.checked_mul(shape.1));
        if cells.is_none_or(|n| n > MAX_GROUND_TRUTH_CELLS) {
            return Err(PyMemoryError::new_err(format!(
                "{} `times` × `shape` {shape:?} is more than {MAX_GROUND_TRUTH_CELLS} cells \
                 (1 GiB); ask for fewer times or a smaller grid per call",
                times.len()
            )));
        }
        let scene = self.inner.scene();
        let grids = py
            .detach(|| {
                let mut out = Vec::new();
                for &t in &times {
                    out.extend(scene.occupancy(t, &win, [z_band.0, z_band.1])?);
                }
                Ok::<_, octopath_sim::SimError>(out)
            })
            .map_err(CoreError::from)?;
        into_numpy(py, grids, vec![times.len(), shape.0, shape.1])
    }

    /// Replay: the scan of this episode's scene from a robot at `pose` (world x, y, yaw)
    /// for the revolution starting at `t` (actors at `t`, world frozen), with frame `frame`'s
    /// noise (so a recorded frame is reproduced exactly). Same dict as `next_frame`'s scan keys.
    fn scan_at<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        t: f64,
        frame: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = vector::<3>(pose, "pose")?;
        if !t.is_finite() {
            return Err(PyValueError::new_err("`t` must be finite"));
        }
        let pose = Pose2::new(p[0], p[1], p[2]);
        let scene = self.inner.scene();
        let seed = scan_seed(self.inner.seed(), frame);
        let scan = py
            .detach(|| self.sim.scan_at(scene, pose, t, seed))
            .ok_or_else(|| PyValueError::new_err("the simulator has no LiDAR"))?;
        let d = PyDict::new(py);
        let n = scan.points.len();
        d.set_item(
            "points",
            into_numpy(py, scan.points.into_flattened(), vec![n, 3])?,
        )?;
        d.set_item("ring", into_numpy(py, scan.ring, vec![n])?)?;
        d.set_item("column", into_numpy(py, scan.column, vec![n])?)?;
        d.set_item("units", units_array(py, scan.units, n)?)?;
        d.set_item("time", into_numpy(py, scan.time, vec![n])?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Episode(seed={}, mode={:?}, t={:.2})",
            self.inner.seed(),
            self.inner.mode(),
            self.inner.time()
        )
    }
}
