//! Time `insert_point_cloud` on a raw scan file (little-endian `f32`
//! triples), for profiling: `cargo run --release --example insert_file --
//! SCAN RES THREADS REPEATS [MAX_RANGE] [OX OY OZ]`.
//!
//! Besides wall time it reports CPU times, which a shared machine disturbs
//! far less: that of the calling thread (the serial part of an insert: the
//! workers of the pool do the parallel parts) and that of all threads of
//! the process. On an idle machine `serial + (all - serial) / threads`
//! is the wall time to expect, so it is printed as the "critical path".
//!
//! With `WARM=N` in the environment each timed insert goes into a map that
//! already holds `N` copies of the scan moved 0.4 m apart (as the planning
//! cycle's map), the timed one moved on by 0.01 m per repeat.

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

/// CPU time of each thread of this process in seconds, by thread id
/// (Linux; empty elsewhere).
fn threads_cpu() -> std::collections::HashMap<String, f64> {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return Default::default();
    };
    dir.filter_map(|e| {
        let e = e.ok()?;
        let s = std::fs::read_to_string(e.path().join("schedstat")).ok()?;
        let ns = s.split_whitespace().next()?.parse::<f64>().ok()?;
        Some((e.file_name().to_string_lossy().into_owned(), ns * 1e-9))
    })
    .collect()
}

/// CPU time all threads spent between two [`threads_cpu`] readings.
fn cpu_between(
    a: &std::collections::HashMap<String, f64>,
    b: &std::collections::HashMap<String, f64>,
) -> f64 {
    b.iter()
        .map(|(t, v)| v - a.get(t).copied().unwrap_or(0.0))
        .sum()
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
    let mut best_all = f64::INFINITY;
    let mut nodes = 0;
    let warm: usize = std::env::var("WARM").map_or(0, |s| s.parse().expect("WARM"));
    let moved = |dx: f32| -> (Vec<[f32; 3]>, [f32; 3]) {
        let p = pts.iter().map(|p| [p[0] + dx, p[1], p[2]]).collect();
        (p, [origin[0] + dx, origin[1], origin[2]])
    };
    let mut map = Octree::new(res).expect("resolution");
    map.set_threads(threads).expect("threads");
    for k in 0..warm {
        let (p, o) = moved(0.4 * k as f32);
        map.insert_point_cloud(&p, o, max_range, false, false)
            .expect("insert");
    }
    for r in 0..repeats {
        let mut t = if warm > 0 {
            map.clone()
        } else {
            Octree::new(res).expect("resolution")
        };
        t.set_threads(threads).expect("threads");
        let (p, o) = moved(if warm > 0 { 4.0 + 0.01 * r as f32 } else { 0.0 });
        let (t0, c0, a0) = (Instant::now(), thread_cpu(), threads_cpu());
        let s = t
            .insert_point_cloud(&p, o, max_range, false, false)
            .expect("insert");
        best = best.min(t0.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(thread_cpu() - c0);
        best_all = best_all.min(cpu_between(&a0, &threads_cpu()));
        nodes = s.num_nodes;
        if repeats == 1 {
            println!("{s:?}");
        }
    }
    let path = best_cpu + (best_all - best_cpu).max(0.0) / threads.max(1) as f64;
    println!(
        "{} points @ {res} m, {threads} thread(s): best {:.1} ms wall, CPU {:.1} ms serial \
         (calling thread), {:.1} ms all threads, critical path {:.1} ms, {nodes} nodes",
        pts.len(),
        best * 1e3,
        best_cpu * 1e3,
        best_all * 1e3,
        path * 1e3
    );
}
