//! Benchmark: a synthetic 40-ring x 1800-azimuth street scan inserted at
//! 0.1 m and 0.2 m, serial and parallel. Optionally writes the scan as raw
//! little-endian f32 triples so other tools can insert the same points.
//!
//! `cargo run --release --example street_bench -- [scan_out.bin] [repeats]`

use std::time::Instant;

use octopath_octree::Octree;

/// Sensor at (0, 0, 1.8) in a street: ground z = 0, facades at y = +-8 m
/// (12 m tall), end walls at x = +-80 m; beams that hit nothing are dropped.
fn street_scan() -> (Vec<[f32; 3]>, [f32; 3]) {
    let origin = [0.0f32, 0.0, 1.8];
    let mut pts = Vec::with_capacity(72_000);
    let mut rng: u64 = 0x1234_5678_9abc_def0;
    let mut noise = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 40) as f64 / (1u64 << 24) as f64 - 0.5) * 0.04
    };
    for ring in 0..40 {
        let elev = (-25.0 + 40.0 * ring as f64 / 39.0).to_radians();
        for az in 0..1800 {
            let a = (az as f64 * 0.2).to_radians();
            let d = [elev.cos() * a.cos(), elev.cos() * a.sin(), elev.sin()];
            let mut t = f64::INFINITY;
            if d[2] < 0.0 {
                t = t.min(-1.8 / d[2]);
            }
            for (axis, lim) in [(1usize, 8.0f64), (0usize, 80.0f64)] {
                if d[axis] != 0.0 {
                    let tw = lim.copysign(d[axis]) / d[axis];
                    let z = 1.8 + tw * d[2];
                    if (0.0..=12.0).contains(&z) {
                        t = t.min(tw);
                    }
                }
            }
            if t.is_finite() && t < 100.0 {
                let t = t + noise();
                pts.push([
                    (origin[0] as f64 + t * d[0]) as f32,
                    (origin[1] as f64 + t * d[1]) as f32,
                    (origin[2] as f64 + t * d[2]) as f32,
                ]);
            }
        }
    }
    (pts, origin)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let (pts, origin) = street_scan();
    println!(
        "scan: {} points (40 x 1800 beams, misses dropped)",
        pts.len()
    );
    if let Some(path) = args.get(1).filter(|p| !p.is_empty()) {
        let mut bytes = Vec::with_capacity(pts.len() * 12);
        for p in &pts {
            for c in p {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        std::fs::write(path, bytes).expect("write scan");
        println!("wrote {path}");
    }
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    for res in [0.1, 0.2] {
        for threads in [1, cores] {
            let mut times = Vec::new();
            let mut tree = Octree::new(res).expect("resolution");
            for _ in 0..repeats {
                tree = Octree::new(res).expect("resolution");
                tree.set_threads(threads).expect("threads");
                let t0 = Instant::now();
                tree.insert_point_cloud(&pts, origin, -1.0, false, false)
                    .expect("insert");
                times.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(|a, b| a.total_cmp(b));
            println!(
                "res {res}: threads {threads:2}: median {:.1} ms, best {:.1} ms | nodes {} leaves {} | {:.2} bytes/node",
                times[times.len() / 2],
                times[0],
                tree.num_nodes(),
                tree.num_leaves(),
                tree.memory_bytes() as f64 / tree.num_nodes() as f64
            );
        }
    }
}
