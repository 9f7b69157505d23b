//! Benchmark: the synthetic street scan (40 rings x 1800 azimuths, sensor at (0, 0, 1.8))
//! inserted at 0.1 m and 0.2 m, serial and parallel. The scan is the Python package's one
//! definition, written as raw little-endian f32 `x, y, z` triples:
//!
//! ```text
//! python -c "from octopath.scans import street_scan, write_scan; write_scan('street.bin', street_scan())"
//! cargo run --release --example street_bench -- street.bin [repeats] [x y z]
//! ```
//!
//! An origin other than the street scan's (e.g. `0 0 0` for a sensor-frame scan) follows the
//! repeat count.

use std::error::Error;
use std::time::Instant;

use octopath_octree::Octree;

/// The sensor origin of `octopath.scans.street_scan()`'s default.
const ORIGIN: [f32; 3] = [0.0, 0.0, 1.8];

/// The points of a raw little-endian f32 triple file.
fn read_scan(path: &str) -> Result<Vec<[f32; 3]>, Box<dyn Error>> {
    let bytes = std::fs::read(path)?;
    if bytes.len() % 12 != 0 {
        return Err(format!(
            "{path}: {} bytes is not a whole number of f32 triples",
            bytes.len()
        )
        .into());
    }
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    Ok(bytes
        .chunks_exact(12)
        .map(|c| [f(&c[0..4]), f(&c[4..8]), f(&c[8..12])])
        .collect())
}

/// CPU time of the calling thread in ms (Linux `/proc/thread-self/schedstat`), which a loaded
/// machine disturbs less than wall time; `None` where it cannot be read.
fn thread_cpu_ms() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-6)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        return Err("usage: street_bench SCAN.bin [repeats] (see the example's docs)".into());
    };
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let origin = match args.get(3..6) {
        Some(c) => {
            let mut o = [0f32; 3];
            for (o, c) in o.iter_mut().zip(c) {
                *o = c
                    .parse()
                    .map_err(|_| format!("origin coordinate {c:?} is not a number"))?;
            }
            o
        }
        None => ORIGIN,
    };
    let pts = read_scan(path)?;
    println!("scan: {} points from {path}", pts.len());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    for res in [0.1, 0.2] {
        for threads in [1, cores] {
            let mut times = Vec::new();
            let mut cpu = Vec::new();
            let mut tree = Octree::new(res)?;
            for _ in 0..repeats.max(1) {
                tree = Octree::new(res)?;
                tree.set_threads(threads)?;
                let (t0, c0) = (Instant::now(), thread_cpu_ms());
                tree.insert_point_cloud(&pts, origin, -1.0, false, false)?;
                times.push(t0.elapsed().as_secs_f64() * 1e3);
                if let (Some(a), Some(b)) = (c0, thread_cpu_ms()) {
                    cpu.push(b - a);
                }
            }
            times.sort_by(|a, b| a.total_cmp(b));
            cpu.sort_by(|a, b| a.total_cmp(b));
            let thread_cpu = cpu.get(cpu.len() / 2).copied().unwrap_or(f64::NAN);
            println!(
                "res {res}: threads {threads:2}: median {:.1} ms, best {:.1} ms, calling thread's CPU {thread_cpu:.1} ms | nodes {} leaves {} | {:.2} bytes/node",
                times[times.len() / 2],
                times[0],
                tree.num_nodes(),
                tree.num_leaves(),
                tree.memory_bytes() as f64 / tree.num_nodes() as f64
            );
        }
    }
    Ok(())
}
