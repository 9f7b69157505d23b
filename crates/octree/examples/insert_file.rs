//! Time `insert_point_cloud` on a raw scan file (little-endian `f32`
//! triples), for profiling: `cargo run --release --example insert_file --
//! SCAN RES THREADS REPEATS [MAX_RANGE] [OX OY OZ]`.

use std::time::Instant;

use octopath_octree::Octree;

/// CPU time of this thread in seconds (Linux; 0 elsewhere): steadier than
/// wall time on a shared machine, and exact for one thread.
fn thread_cpu() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        eprintln!("usage: insert_file SCAN RES THREADS REPEATS [MAX_RANGE] [OX OY OZ]");
        std::process::exit(2);
    }
    let bytes = std::fs::read(&a[1]).expect("read scan");
    let f: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let pts: Vec<[f32; 3]> = f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let res: f64 = a[2].parse().expect("RES");
    let threads: usize = a[3].parse().expect("THREADS");
    let repeats: usize = a[4].parse().expect("REPEATS");
    let max_range: f64 = a.get(5).map_or(-1.0, |s| s.parse().expect("MAX_RANGE"));
    let o: Vec<f32> = a[6.min(a.len())..]
        .iter()
        .map(|s| s.parse().expect("origin"))
        .collect();
    let origin = if o.len() == 3 {
        [o[0], o[1], o[2]]
    } else {
        [0.0; 3]
    };
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut nodes = 0;
    for _ in 0..repeats {
        let mut t = Octree::new(res).expect("resolution");
        t.set_threads(threads).expect("threads");
        let (t0, c0) = (Instant::now(), thread_cpu());
        let s = t
            .insert_point_cloud(&pts, origin, max_range, false, false)
            .expect("insert");
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(thread_cpu() - c0);
        nodes = s.num_nodes;
        if repeats == 1 {
            println!("{s:?}");
        }
    }
    println!(
        "{} points @ {res} m, {threads} thread(s): best {:.1} ms wall, {:.1} ms CPU of the calling thread, {nodes} nodes",
        pts.len(),
        best * 1e3,
        best_cpu * 1e3
    );
}
