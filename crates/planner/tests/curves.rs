//! Properties of the Reeds-Shepp and Dubins paths.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use octopath_planner::rng::Rng;
use octopath_planner::{CurvePath, Dubins, ReedsShepp};

fn random_pair(rng: &mut Rng, span: f64) -> ([f64; 3], [f64; 3]) {
    (
        [
            rng.range(-span, span),
            rng.range(-span, span),
            rng.range(-PI, PI),
        ],
        [
            rng.range(-span, span),
            rng.range(-span, span),
            rng.range(-PI, PI),
        ],
    )
}

fn pose_err(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dth = (a[2] - b[2])
        .sin()
        .abs()
        .max(((a[2] - b[2]).cos() - 1.0).abs());
    (a[0] - b[0]).abs().max((a[1] - b[1]).abs()).max(dth)
}

fn sampled_length(path: &CurvePath, start: [f64; 3], step: f64) -> f64 {
    let s = path.sample(start, step);
    s.windows(2)
        .map(|w| {
            ((w[1].pose[0] - w[0].pose[0]).powi(2) + (w[1].pose[1] - w[0].pose[1]).powi(2)).sqrt()
        })
        .sum()
}

/// The 48 words of Reeds & Shepp's table: 12 bases under time-flip and reflection.
fn all_48_words() -> BTreeSet<String> {
    let bases = [
        "L+R-L+",
        "L+R+L-",
        "L+R-L-",
        "L+S+L+",
        "L+S+R+",
        "L+R+L-R-",
        "L+R-L-R+",
        "L+R-S-L-",
        "L+R-S-R-",
        "L+S+R+L-",
        "R+S+R+L-",
        "L+R-S-L-R+",
    ];
    let mut out = BTreeSet::new();
    for b in bases {
        for flip in [false, true] {
            for reflect in [false, true] {
                let w: String = b
                    .chars()
                    .map(|c| match c {
                        '+' if flip => '-',
                        '-' if flip => '+',
                        'L' if reflect => 'R',
                        'R' if reflect => 'L',
                        c => c,
                    })
                    .collect();
                out.insert(w);
            }
        }
    }
    out
}

#[test]
fn reeds_shepp_properties() {
    let mut rng = Rng::new(1);
    for &r in &[0.5, 1.0, 2.5] {
        let rs = ReedsShepp::new(r).unwrap();
        for _ in 0..3000 {
            let (a, b) = random_pair(&mut rng, 4.0 * r);
            let p = rs.shortest(a, b).unwrap();
            let len = p.length();
            let d = rs.distance(a, b).unwrap();
            assert!((len - d).abs() < 1e-12 * (1.0 + d));
            let eu = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            assert!(len >= eu - 1e-9, "length {len} < euclid {eu}");
            // the shortest path is reversible: the reverse query has the same length
            let back = rs.distance(b, a).unwrap();
            assert!((back - len).abs() < 1e-9 * (1.0 + len), "{len} vs {back}");
            // mirror symmetry: reflecting both poses about the x-axis keeps the length
            let m = rs
                .distance([a[0], -a[1], -a[2]], [b[0], -b[1], -b[2]])
                .unwrap();
            assert!((m - len).abs() < 1e-9 * (1.0 + len));
            // the sampled end reaches the goal
            let samples = p.sample(a, 0.05);
            let end = samples.last().unwrap().pose;
            assert!(
                pose_err(end, b) < 1e-9,
                "end {end:?} goal {b:?} word {}",
                p.word()
            );
            // the sampled length equals the length (chords of arcs at 1 mm)
            let sl = sampled_length(&p, a, 0.001);
            assert!((sl - len).abs() < 1e-6 * (1.0 + len), "{sl} vs {len}");
            assert!((samples.last().unwrap().s - len).abs() < 1e-9 * (1.0 + len));
        }
    }
    assert!(ReedsShepp::new(0.0).is_err());
    assert!(ReedsShepp::new(1.0)
        .unwrap()
        .shortest([f64::NAN, 0.0, 0.0], [0.0; 3])
        .is_err());
}

#[test]
fn reeds_shepp_every_word_realised() {
    let want = all_48_words();
    assert_eq!(want.len(), 48);
    let rs = ReedsShepp::new(1.0).unwrap();
    let mut rng = Rng::new(7);
    let mut seen_any = BTreeSet::new();
    let mut seen_shortest = BTreeSet::new();
    for _ in 0..60000 {
        let (a, b) = random_pair(&mut rng, 3.0);
        for p in rs.all_paths(a, b).unwrap() {
            let end = p.end_pose(a);
            assert!(
                pose_err(end, b) < 1e-9,
                "word {} misses the goal: {end:?} {b:?}",
                p.word()
            );
            seen_any.insert(p.word());
        }
        seen_shortest.insert(rs.shortest(a, b).unwrap().word());
    }
    let missing: Vec<_> = want.difference(&seen_any).collect();
    assert!(missing.is_empty(), "words never realised: {missing:?}");
    let missing_short: Vec<_> = want.difference(&seen_shortest).collect();
    // Every word is also the shortest path somewhere; report which were not met here.
    eprintln!(
        "{} of 48 words were the shortest path on some query; not: {missing_short:?}",
        48 - missing_short.len()
    );
    assert!(missing_short.len() <= 4, "{missing_short:?}");
}

#[test]
fn dubins_properties_and_words() {
    let mut rng = Rng::new(2);
    let mut words = BTreeSet::new();
    for &r in &[0.5, 1.0, 2.0] {
        let du = Dubins::new(r).unwrap();
        let rs = ReedsShepp::new(r).unwrap();
        for _ in 0..3000 {
            let (a, b) = random_pair(&mut rng, 3.0 * r);
            let p = du.shortest(a, b).unwrap();
            let len = p.length();
            assert!(p.segments.iter().all(|s| s.length >= 0.0));
            let eu = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            assert!(len >= eu - 1e-9);
            // forward-only paths are never shorter than Reeds-Shepp paths
            assert!(len >= rs.distance(a, b).unwrap() - 1e-9);
            // reversing the query and the headings gives the mirrored path of the same length
            let back = du
                .distance([b[0], b[1], b[2] + PI], [a[0], a[1], a[2] + PI])
                .unwrap();
            assert!((back - len).abs() < 1e-9 * (1.0 + len));
            let samples = p.sample(a, 0.05);
            assert!(pose_err(samples.last().unwrap().pose, b) < 1e-9);
            let sl = sampled_length(&p, a, 0.001);
            assert!((sl - len).abs() < 1e-6 * (1.0 + len));
            for q in du.all_paths(a, b).unwrap() {
                assert!(pose_err(q.end_pose(a), b) < 1e-9, "{}", q.word());
            }
            words.insert(
                p.segments
                    .iter()
                    .map(|s| s.steer.letter())
                    .collect::<String>(),
            );
        }
    }
    assert_eq!(words.len(), 6, "{words:?}");
}
