//! Bindings of `octopath-lidar`: `PandarDecoder`, a Pandar40/40P packet decoder and
//! revolution assembler, `PandarReceiver`, the same fed live from a UDP socket by a Rust
//! thread, and `RangeCodec`, lossless range images of its revolutions.

use std::cell::RefCell;
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use octopath_lidar::chunk::{self, ChunkCodec, ChunkStore};
use octopath_lidar::{
    AssemblerConfig, Calibration, ColumnModel, DecodeStats, Decoder, DecoderConfig, Next,
    PointCloud, RangeCodec, RangeImageError, Received, Receiver, ReceiverConfig, ReceiverError,
    ScanAssembler, StreamEnd, LASER_COUNT,
};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::arrays::{as_points, into_numpy, points_f32};
use crate::errors::{value_error, CoreError};

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPandarDecoder>()?;
    m.add_class::<PyPandarReceiver>()?;
    m.add_class::<PyRangeCodec>()
}

/// Moves a point cloud into NumPy: `xyz` `(N, 3)` float32 (interleaved once here, so the
/// octree can take it as it is), `intensity` uint8, `time` float64 (s), `ring` uint16.
fn cloud_dict(py: Python<'_>, cloud: PointCloud) -> PyResult<Bound<'_, PyDict>> {
    let n = cloud.len();
    let mut xyz = Vec::with_capacity(3 * n);
    for i in 0..n {
        xyz.extend_from_slice(&[cloud.x[i], cloud.y[i], cloud.z[i]]);
    }
    let d = PyDict::new(py);
    d.set_item("xyz", into_numpy(py, xyz, vec![n, 3])?)?;
    d.set_item("intensity", into_numpy(py, cloud.intensity, vec![n])?)?;
    d.set_item("time", into_numpy(py, cloud.time, vec![n])?)?;
    d.set_item("ring", into_numpy(py, cloud.ring, vec![n])?)?;
    Ok(d)
}

fn stats_dict<'py>(py: Python<'py>, s: &DecodeStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let rejected = PyDict::new(py);
    for (name, n) in [
        ("length", s.rejected_length),
        ("block_marker", s.rejected_block_marker),
        ("azimuth", s.rejected_azimuth),
        ("return_mode", s.rejected_return_mode),
        ("dual_pair_azimuth", s.rejected_dual_pair_azimuth),
        ("date_time", s.rejected_date_time),
        ("timestamp", s.rejected_timestamp),
    ] {
        rejected.set_item(name, n)?;
    }
    d.set_item("packets_accepted", s.packets_accepted)?;
    d.set_item("packets_rejected", s.packets_rejected())?;
    d.set_item("rejected", rejected)?;
    d.set_item("points_kept", s.points.kept)?;
    d.set_item("points_zero_distance", s.points.zero_distance)?;
    d.set_item("points_out_of_range", s.points.out_of_range)?;
    d.set_item("points_duplicate", s.points.duplicate)?;
    d.set_item("points_late", s.points_late)?;
    d.set_item("revolutions_complete", s.revolutions_complete)?;
    d.set_item("revolutions_partial_dropped", s.revolutions_partial_dropped)?;
    d.set_item("azimuth_gaps", s.azimuth_gaps)?;
    Ok(d)
}

/// The assembler of a calibration CSV and the decoder's settings, errors named for Python.
fn assembler(
    calibration: &Path,
    min_range: f64,
    max_range: f64,
    cut_azimuth: f64,
    emit_partial: bool,
) -> PyResult<ScanAssembler> {
    let text = std::fs::read_to_string(calibration)
        .map_err(|e| PyOSError::new_err(format!("{}: {e}", calibration.display())))?;
    let cal = Calibration::from_csv(&text).map_err(|e| CoreError::from(e).in_file(calibration))?;
    let decoder = Decoder::new(
        cal,
        DecoderConfig {
            min_range_m: min_range,
            max_range_m: max_range,
        },
    )
    .map_err(CoreError::from)?;
    let config = AssemblerConfig {
        cut_azimuth_deg: cut_azimuth,
        emit_partial,
        ..AssemblerConfig::default()
    };
    Ok(ScanAssembler::new(decoder, config).map_err(CoreError::from)?)
}

/// Hesai Pandar40 / Pandar40P decoder: UDP payloads in, whole revolutions of points out.
///
/// `calibration` is the vendor's CSV (laser id, elevation, azimuth offset in degrees); one that
/// does not parse raises `octopath.FormatError` naming the file and line.
///
/// Points are in the sensor's frame as Hesai's drivers give it: y towards azimuth 0, x towards
/// azimuth 90°, z up (metres). Bad packets never raise from `push`: they are counted in
/// `stats` by reason and skipped.
///
/// Thread-safe: calls from several threads are serialised by a lock (taken with the GIL
/// released), so a capture thread may `push` while another `pop`s.
#[pyclass(name = "PandarDecoder", module = "octopath", frozen)]
pub struct PyPandarDecoder {
    assembler: Mutex<ScanAssembler>,
}

impl PyPandarDecoder {
    /// Runs `f` on the assembler under its lock, the GIL released while waiting and working.
    fn with<R: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut ScanAssembler) -> R + Send) -> R {
        py.detach(|| f(&mut self.locked()))
    }

    // No decoder call panics on packet data, so a poisoned lock holds a usable assembler.
    fn locked(&self) -> MutexGuard<'_, ScanAssembler> {
        self.assembler.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl PyPandarDecoder {
    #[new]
    #[pyo3(signature = (calibration, *, min_range = 0.3, max_range = 200.0, cut_azimuth = 0.0,
        emit_partial = false))]
    fn new(
        calibration: PathBuf,
        min_range: f64,
        max_range: f64,
        cut_azimuth: f64,
        emit_partial: bool,
    ) -> PyResult<Self> {
        let assembler = assembler(
            &calibration,
            min_range,
            max_range,
            cut_azimuth,
            emit_partial,
        )?;
        Ok(Self {
            assembler: Mutex::new(assembler),
        })
    }

    /// Decodes one packet on its own (no assembly); raises `ValueError` saying why a packet
    /// is rejected. Returns a dict of arrays: `xyz`, `intensity`, `time`, `ring`.
    fn decode_packet<'py>(
        &self,
        py: Python<'py>,
        payload: &Bound<'py, PyBytes>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let bytes = payload.as_bytes();
        let cloud = self
            .with(py, |a| {
                let mut cloud = PointCloud::new();
                a.decoder().decode_bytes(bytes, &mut cloud).map(|_| cloud)
            })
            .map_err(CoreError::from)?;
        cloud_dict(py, cloud)
    }

    /// Feeds packets in arrival order; returns how many whole revolutions are ready.
    fn push(&self, py: Python<'_>, payloads: Vec<Vec<u8>>) -> usize {
        self.with(py, |asm| {
            for p in &payloads {
                let _ = asm.push_bytes(p); // rejections are counted in the stats
            }
            asm.ready()
        })
    }

    /// The next whole revolution as a dict (`xyz`, `intensity`, `time`, `ring`, `index`,
    /// `complete`, `packets`, `azimuth_gaps`), or None.
    fn pop<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(rev) = self.with(py, |a| a.pop_revolution()) else {
            return Ok(None);
        };
        let d = cloud_dict(py, rev.points)?;
        d.set_item("index", rev.index)?;
        d.set_item("complete", rev.complete)?;
        d.set_item("packets", rev.packets)?;
        d.set_item("azimuth_gaps", rev.azimuth_gaps)?;
        Ok(Some(d))
    }

    /// Ends the stream: the revolution in progress becomes ready if partial ones are kept.
    fn finish(&self, py: Python<'_>) -> usize {
        self.with(py, |a| a.finish())
    }

    /// Forgets the revolution in progress (after a jump in the stream).
    fn reset(&self, py: Python<'_>) {
        self.with(py, |a| a.reset());
    }

    /// Counts of packets accepted and rejected (by reason), points kept and dropped.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let stats = self.with(py, |a| *a.stats());
        stats_dict(py, &stats)
    }

    /// Calibration elevations (deg) per laser.
    #[getter]
    fn elevations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.with(py, |a| {
            let lasers = a.decoder().calibration().lasers();
            lasers.iter().map(|l| l.elevation_deg).collect()
        });
        let n = v.len();
        into_numpy(py, v, vec![n])
    }

    /// Calibration azimuth offsets (deg) per laser.
    #[getter]
    fn azimuth_offsets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let v: Vec<f64> = self.with(py, |a| {
            let lasers = a.decoder().calibration().lasers();
            lasers.iter().map(|l| l.azimuth_offset_deg).collect()
        });
        let n = v.len();
        into_numpy(py, v, vec![n])
    }

    fn __repr__(&self) -> String {
        let a = self.locked();
        let c = a.decoder().config();
        format!(
            "PandarDecoder(min_range={}, max_range={}, cut_azimuth={})",
            c.min_range_m,
            c.max_range_m,
            a.config().cut_azimuth_deg
        )
    }
}

/// Seconds as a `Duration`, or a `ValueError` naming the argument.
fn seconds(v: f64, name: &str) -> PyResult<Duration> {
    if !(v.is_finite() && (0.0..=86_400.0).contains(&v)) {
        return Err(value_error(format!(
            "`{name}` must be finite and in [0, 86400] s, got {v}"
        )));
    }
    Ok(Duration::from_secs_f64(v))
}

/// A live Pandar40 / Pandar40P stream: a UDP socket read by a Rust thread (no GIL), packets
/// decoded and assembled into whole revolutions, each stamped with the host clock on arrival.
/// Bad datagrams are counted and skipped; the stream ends after `timeout` seconds without
/// datagrams, on `stop()`, or on a socket error.
#[pyclass(name = "PandarReceiver", module = "octopath", frozen)]
pub struct PyPandarReceiver {
    receiver: Receiver,
}

#[pymethods]
impl PyPandarReceiver {
    #[new]
    #[pyo3(signature = (calibration, port = 2368, *, host = "0.0.0.0", timeout = 1.0,
        queue = 4, recv_buffer = 4_194_304, min_range = 0.3, max_range = 200.0, cut_azimuth = 0.0,
        emit_partial = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        calibration: PathBuf,
        port: u16,
        host: &str,
        timeout: f64,
        queue: usize,
        recv_buffer: usize,
        min_range: f64,
        max_range: f64,
        cut_azimuth: f64,
        emit_partial: bool,
    ) -> PyResult<Self> {
        let ip: IpAddr = host
            .parse()
            .map_err(|_| value_error(format!("`host` must be an IP address, got {host:?}")))?;
        let assembler = assembler(
            &calibration,
            min_range,
            max_range,
            cut_azimuth,
            emit_partial,
        )?;
        let config = ReceiverConfig {
            bind: SocketAddr::new(ip, port),
            idle_timeout: seconds(timeout, "timeout")?,
            queue,
            recv_buffer,
        };
        let receiver = Receiver::bind(assembler, config).map_err(|e| match e {
            ReceiverError::Config(c) => value_error(c),
            e @ ReceiverError::Socket { .. } => PyOSError::new_err(e.to_string()),
        })?;
        Ok(Self { receiver })
    }

    /// The port bound (the system's choice when `port` was 0).
    #[getter]
    fn port(&self) -> u16 {
        self.receiver.local_addr().port()
    }

    /// The address bound, as text.
    #[getter]
    fn host(&self) -> String {
        self.receiver.local_addr().ip().to_string()
    }

    /// The next revolution (a dict like `PandarDecoder.pop()`'s plus `host_time`, the arrival
    /// of its first datagram, and `host_time_completed`, of the one that completed it; UNIX
    /// seconds), waiting up to `wait` seconds (None: until one comes or the stream ends) with
    /// the GIL released. None when the wait elapsed or the stream is over (see `ended`).
    #[pyo3(signature = (wait = None))]
    fn next<'py>(
        &self,
        py: Python<'py>,
        wait: Option<f64>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let wait = wait.map(|w| seconds(w, "wait")).transpose()?;
        let receiver = &self.receiver;
        let Next::Revolution(r) = py.detach(|| receiver.next(wait)) else {
            return Ok(None);
        };
        let Received {
            revolution: rev,
            first_arrival,
            completed_arrival,
        } = *r;
        let d = cloud_dict(py, rev.points)?;
        d.set_item("index", rev.index)?;
        d.set_item("complete", rev.complete)?;
        d.set_item("packets", rev.packets)?;
        d.set_item("azimuth_gaps", rev.azimuth_gaps)?;
        d.set_item("host_time", first_arrival)?;
        d.set_item("host_time_completed", completed_arrival)?;
        Ok(Some(d))
    }

    /// Why the stream ended: None while it runs, else `"timeout"`, `"stopped"` or
    /// `"error: <the system's message>"`. Revolutions may still be waiting in `next()`.
    #[getter]
    fn ended(&self) -> Option<String> {
        self.receiver.ended().map(|e| match e {
            StreamEnd::IdleTimeout => "timeout".to_string(),
            StreamEnd::Stopped => "stopped".to_string(),
            StreamEnd::SocketError(m) => format!("error: {m}"),
        })
    }

    /// Counts: `datagrams`, `bytes`, the decoder's (`packets_accepted`, `packets_rejected`,
    /// `rejected` by reason, points, `azimuth_gaps`, ...), the sequence numbers' (`numbered`,
    /// `lost`, `out_of_order`, `duplicates`, `sequence_restarts`, `first_sequence` and
    /// `last_sequence`, None before any), `revolutions` queued and
    /// `revolutions_dropped` from a full queue.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.receiver.stats();
        let d = stats_dict(py, &s.decode)?;
        d.set_item("datagrams", s.datagrams)?;
        d.set_item("bytes", s.bytes)?;
        d.set_item("numbered", s.sequence.numbered)?;
        d.set_item("lost", s.sequence.lost)?;
        d.set_item("out_of_order", s.sequence.out_of_order)?;
        d.set_item("duplicates", s.sequence.duplicates)?;
        d.set_item("sequence_restarts", s.sequence.restarts)?;
        d.set_item("first_sequence", s.sequence.first)?;
        d.set_item("last_sequence", s.sequence.highest)?;
        d.set_item("revolutions", s.revolutions)?;
        d.set_item("revolutions_dropped", s.revolutions_dropped)?;
        Ok(d)
    }

    /// Stops the receive thread and closes the socket (queued revolutions stay readable).
    fn stop(&self, py: Python<'_>) {
        let receiver = &self.receiver;
        py.detach(|| receiver.stop());
    }

    fn __repr__(&self) -> String {
        format!("PandarReceiver({})", self.receiver.local_addr())
    }
}

/// A NumPy array handed to Python.
type Array<'py, T> = Bound<'py, PyArrayDyn<T>>;

thread_local! {
    /// Each thread's zstd contexts and chunk buffer, kept between frames.
    static CHUNKS: RefCell<ChunkStore> = RefCell::new(ChunkStore::new());
}

/// A decoded chunk as Python gets it: points, rings, intensities (or `None`).
type DecodedChunk<'py> = (Array<'py, f32>, Array<'py, u16>, Option<Array<'py, f32>>);

/// A stored chunk as Python gets it: `(data, columns, codec, raw_bytes, crc32)`.
type ChunkTuple<'py> = (Bound<'py, PyBytes>, usize, u8, usize, u32);

/// A `u16` array as a contiguous slice, or a `ValueError` naming it.
fn u16_slice<'a>(a: &'a PyReadonlyArrayDyn<'_, u16>, name: &str) -> PyResult<&'a [u16]> {
    a.as_slice()
        .map_err(|_| value_error(format!("`{name}` must be a C-contiguous uint16 array")))
}

/// Lossless range images of one sensor: 40 rings × `C` columns of ranges in 4 mm units
/// (0 = no return). With `azimuth_step` the columns are the simulator's grid (`360 / step`
/// of them); without, each column is one firing with its raw azimuth (0.01°), as decoded.
#[pyclass(name = "RangeCodec", module = "octopath", frozen)]
pub struct PyRangeCodec {
    codec: RangeCodec,
}

#[pymethods]
impl PyRangeCodec {
    #[new]
    #[pyo3(signature = (elevation_deg, azimuth_offset_deg, *, azimuth_step = None))]
    fn new(
        elevation_deg: Vec<f64>,
        azimuth_offset_deg: Vec<f64>,
        azimuth_step: Option<f64>,
    ) -> PyResult<Self> {
        let cal = Calibration::from_angles(&elevation_deg, &azimuth_offset_deg)
            .map_err(CoreError::from)?;
        let codec = match azimuth_step {
            Some(step) => RangeCodec::grid(cal, step).map_err(CoreError::from)?,
            None => RangeCodec::firing(cal),
        };
        Ok(Self { codec })
    }

    /// Columns of a grid codec; `None` for firings.
    #[getter]
    fn columns(&self) -> Option<usize> {
        match self.codec.model() {
            ColumnModel::Grid { columns, .. } => Some(columns),
            ColumnModel::Firing => None,
        }
    }

    /// The range image `(range (40, C) uint16, azimuth (C,) uint16)` of points `(N, 3)` float32
    /// with their rings, or `None` when the image would not give back the same points to the
    /// bit (then keep the points). `column` is each point's grid column where known.
    #[pyo3(signature = (points, ring, column = None))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        ring: PyReadonlyArrayDyn<'py, u16>,
        column: Option<PyReadonlyArrayDyn<'py, u16>>,
    ) -> PyResult<Option<(Array<'py, u16>, Array<'py, u16>)>> {
        let points = points_f32(points, "points")?;
        let xyz = as_points(&points)?;
        let ring = u16_slice(&ring, "ring")?;
        let column = column
            .as_ref()
            .map(|c| u16_slice(c, "column"))
            .transpose()?;
        if ring.len() != xyz.len() || column.is_some_and(|c| c.len() != xyz.len()) {
            return Err(value_error("`ring` and `column` need one value per point"));
        }
        let codec = &self.codec;
        let Some(image) = py.detach(|| codec.encode(xyz, ring, column)) else {
            return Ok(None);
        };
        let c = image.columns;
        Ok(Some((
            into_numpy(py, image.range, vec![LASER_COUNT, c])?,
            into_numpy(py, image.azimuth.clone(), vec![image.azimuth.len()])?,
        )))
    }

    /// Points `(N, 3)` float32 and rings `(N,)` uint16 of a range image, column by column and
    /// rings ascending; `ValueError` for an image that does not fit the codec.
    #[pyo3(signature = (range, azimuth = None))]
    fn decode<'py>(
        &self,
        py: Python<'py>,
        range: PyReadonlyArrayDyn<'py, u16>,
        azimuth: Option<PyReadonlyArrayDyn<'py, u16>>,
    ) -> PyResult<(Array<'py, f32>, Array<'py, u16>)> {
        let shape = range.shape();
        if shape.len() != 2 || shape[0] != LASER_COUNT {
            return Err(value_error(format!(
                "`range` must have shape (40, C), got {shape:?}"
            )));
        }
        let c = shape[1];
        let range = u16_slice(&range, "range")?;
        let azimuth = match &azimuth {
            Some(a) => u16_slice(a, "azimuth")?,
            None => &[],
        };
        let codec = &self.codec;
        let (xyz, ring) = py
            .detach(|| {
                let (mut xyz, mut ring) = (Vec::new(), Vec::new());
                codec
                    .decode_slices(c, range, azimuth, &mut xyz, &mut ring)
                    .map(|()| (xyz, ring))
            })
            .map_err(CoreError::from)?;
        let n = xyz.len();
        Ok((
            into_numpy(py, xyz.into_flattened(), vec![n, 3])?,
            into_numpy(py, ring, vec![n])?,
        ))
    }

    /// The stored chunk of a recording frame (``frame_store``'s layout) of points `(N, 3)`
    /// float32 with their rings (and grid columns where known, and `intensity` uint8 per
    /// point): `(data, columns, codec, raw_bytes, crc32)`, or `None` when the points are not
    /// exactly a range image of this codec (then keep the points). zstd level 1 when
    /// `compress` and smaller. With `units` (uint16 per point: each range in 4 mm units, as
    /// the simulator hands them over, `column` then needed) the cells are taken from them and
    /// only checked against the points: the same image, without deriving it.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (points, ring, column = None, intensity = None, compress = true, units = None))]
    fn encode_chunk<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        ring: PyReadonlyArrayDyn<'py, u16>,
        column: Option<PyReadonlyArrayDyn<'py, u16>>,
        intensity: Option<PyReadonlyArrayDyn<'py, u8>>,
        compress: bool,
        units: Option<PyReadonlyArrayDyn<'py, u16>>,
    ) -> PyResult<Option<ChunkTuple<'py>>> {
        let points = points_f32(points, "points")?;
        let xyz = as_points(&points)?;
        let ring = u16_slice(&ring, "ring")?;
        let column = column
            .as_ref()
            .map(|c| u16_slice(c, "column"))
            .transpose()?;
        let intensity = intensity
            .as_ref()
            .map(|a| {
                a.as_slice()
                    .map_err(|_| value_error("`intensity` must be a C-contiguous uint8 array"))
            })
            .transpose()?;
        let units = units.as_ref().map(|u| u16_slice(u, "units")).transpose()?;
        let n = xyz.len();
        if ring.len() != n
            || column.is_some_and(|c| c.len() != n)
            || intensity.is_some_and(|i| i.len() != n)
            || units.is_some_and(|u| u.len() != n)
        {
            return Err(value_error(
                "`ring`, `column`, `intensity` and `units` need one value per point",
            ));
        }
        if units.is_some() && column.is_none() {
            return Err(value_error("`units` need the points' `column`"));
        }
        let codec = &self.codec;
        let stored = py.detach(|| {
            if let (Some(u), Some(c), None) = (units, column, intensity) {
                // The simulator's frames: checked cells straight into the chunk's planes.
                return CHUNKS
                    .with_borrow_mut(|st| {
                        st.store_filled(compress, |raw| {
                            codec.encode_units_planes(xyz, ring, c, u, raw)
                        })
                    })
                    .map(|(columns, st)| (st, columns));
            }
            let image = match (units, column) {
                (Some(u), Some(c)) => codec.encode_units(xyz, ring, c, u)?,
                _ => codec.encode(xyz, ring, column)?,
            };
            let plane = match intensity {
                Some(i) => chunk::intensity_plane(&image.range, image.columns, i)?,
                None => Vec::new(),
            };
            let raw = chunk::image_bytes(&image.range, &image.azimuth, &plane);
            let stored = CHUNKS.with_borrow_mut(|st| st.store(raw, compress));
            Some((stored, image.columns))
        });
        Ok(stored.map(|(st, columns)| {
            (
                PyBytes::new(py, &st.data),
                columns,
                st.codec as u8,
                st.raw_bytes,
                st.crc32,
            )
        }))
    }

    /// Points `(N, 3)` float32, rings `(N,)` uint16 and intensities `(N,)` float32 (or `None`
    /// without them) of a stored chunk (`stored`, a uint8 array: a slice of the mapped
    /// ``scans.bin``), checked first against its CRC-32, codec and sizes; `count` is the
    /// number of points the frame table promises. `ValueError` saying what is wrong.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (stored, *, codec, raw_bytes, crc32, columns, count, has_intensity))]
    fn decode_chunk<'py>(
        &self,
        py: Python<'py>,
        stored: PyReadonlyArrayDyn<'py, u8>,
        codec: i64,
        raw_bytes: usize,
        crc32: u32,
        columns: usize,
        count: usize,
        has_intensity: bool,
    ) -> PyResult<DecodedChunk<'py>> {
        let stored = stored
            .as_slice()
            .map_err(|_| value_error("`stored` must be a C-contiguous uint8 array"))?;
        let kind = ChunkCodec::from_id(codec).map_err(CoreError::from)?;
        let this = &self.codec;
        let firing = matches!(this.model(), ColumnModel::Firing);
        // Bounded before anything is allocated: an image holds at most one point per cell.
        if columns > chunk::MAX_COLUMNS || count > columns * LASER_COUNT {
            return Err(value_error(format!(
                "a chunk of {columns} columns cannot hold {count} points \
                 (at most {} columns of {LASER_COUNT} cells)",
                chunk::MAX_COLUMNS
            )));
        }
        // The points go straight into fresh NumPy arrays: no Rust-side buffer, no zeroing.
        // SAFETY: the arrays are not yet visible to Python; `decode_into` writes every element
        // when it succeeds (it never reads them), and when it fails they are dropped unread.
        let xyz = unsafe { PyArrayDyn::<f32>::new(py, IxDyn(&[count, 3]), false) };
        let ring = unsafe { PyArrayDyn::<u16>::new(py, IxDyn(&[count]), false) };
        let inten = {
            let (mut xyz_w, mut ring_w) = (xyz.readwrite(), ring.readwrite());
            let contiguous = |_| value_error("internal: a fresh array is not contiguous");
            let xyz_s = xyz_w.as_slice_mut().map_err(contiguous)?;
            let ring_s = ring_w.as_slice_mut().map_err(contiguous)?;
            py.detach(|| {
                CHUNKS.with_borrow_mut(|st| {
                    let (range, azimuth, plane) = st.load_image(
                        stored,
                        kind,
                        raw_bytes,
                        crc32,
                        columns,
                        firing,
                        has_intensity,
                    )?;
                    let xyz_s = xyz_s.as_chunks_mut::<3>().0;
                    this.decode_into(columns, range, &azimuth, xyz_s, ring_s)?;
                    let inten =
                        has_intensity.then(|| chunk::return_intensity(range, columns, plane));
                    Ok::<_, RangeImageError>(inten)
                })
            })
            .map_err(CoreError::from)?
        };
        let n = count;
        Ok((
            xyz,
            ring,
            inten.map(|v| into_numpy(py, v, vec![n])).transpose()?,
        ))
    }

    fn __repr__(&self) -> String {
        match self.codec.model() {
            ColumnModel::Grid {
                azimuth_step_deg, ..
            } => format!("RangeCodec(grid, azimuth_step={azimuth_step_deg})"),
            ColumnModel::Firing => "RangeCodec(firing)".into(),
        }
    }
}
