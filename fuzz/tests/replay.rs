//! The short, deterministic part of the fuzz suite, on stable Rust: every file of
//! `fuzz/corpus/<target>/` and a fixed number of seeded mutations of each (byte flips,
//! boundary values, truncations, splices) go through the same harnesses as the libFuzzer
//! targets. A panic fails the test and names the input's seed and mutation.

use std::path::PathBuf;

/// Mutations per corpus file: enough to reach the error paths near each seed, few enough
/// for a few seconds per target.
const MUTATIONS: u64 = 100;

/// xorshift64*: a tiny deterministic generator (the suite must give the same inputs forever).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut d = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        match rng.below(5) {
            0 if !d.is_empty() => {
                let i = rng.below(d.len());
                d[i] ^= 1 << rng.below(8);
            }
            1 if !d.is_empty() => {
                let i = rng.below(d.len());
                d[i] = [0x00, 0xff, 0x7f, 0x80, 0x01, 0xfe][rng.below(6)];
            }
            2 => d.truncate(rng.below(d.len() + 1)),
            3 if !d.is_empty() => {
                // copy a chunk over another place (repeats headers, counts and markers)
                let (a, b) = (rng.below(d.len()), rng.below(d.len()));
                let n = rng.below(64).min(d.len() - a.max(b));
                d.copy_within(a..a + n, b);
            }
            _ => {
                let i = rng.below(d.len() + 1);
                let junk: Vec<u8> = (0..rng.below(16)).map(|_| rng.next() as u8).collect();
                d.splice(i..i, junk);
            }
        }
    }
    d
}

fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("readable entry").path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} holds no seeds", dir.display());
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).expect("readable seed"))
        })
        .collect()
}

fn replay(target: &str, harness: fn(&[u8])) {
    for (k, (name, seed)) in corpus(target).into_iter().enumerate() {
        harness(&seed);
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ (k as u64 + 1));
        for m in 0..MUTATIONS {
            let input = mutate(&seed, &mut rng);
            let run = std::panic::catch_unwind(|| harness(&input));
            assert!(run.is_ok(), "{target}: seed {name}, mutation {m} panicked");
        }
    }
}

#[test]
fn pandar_packet_corpus() {
    replay("pandar_packet", octopath_fuzz::pandar_packet);
}

#[test]
fn calibration_csv_corpus() {
    replay("calibration_csv", octopath_fuzz::calibration_csv);
}

#[test]
fn octree_bt_corpus() {
    replay("octree_bt", octopath_fuzz::octree_bt);
}

#[test]
fn octree_ot_corpus() {
    replay("octree_ot", octopath_fuzz::octree_ot);
}

#[test]
fn planner_grid_corpus() {
    replay("planner_grid", octopath_fuzz::planner_grid);
}
