//! Insert one scan (raw little-endian f32 x,y,z triples, or a binary PCD
//! with x y z float fields first) and write `.bt`/`.ot` files; prints node
//! and leaf counts and the insertion time. Used for parity checks.
//!
//! `scan_to_bt IN RES OX OY OZ MAXRANGE DISCRETIZE(0|1) OUT.bt [OUT.ot]`

use std::time::Instant;

use octopath_octree::Octree;

fn read_points(path: &str) -> Result<Vec<[f32; 3]>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let (data, stride) = if path.ends_with(".pcd") {
        // minimal binary PCD: header lines until "DATA binary"
        let pos = bytes
            .windows(12)
            .position(|w| w == b"DATA binary\n")
            .ok_or("not a binary pcd")?;
        let header = String::from_utf8_lossy(&bytes[..pos]).to_string();
        let fields: usize = header
            .lines()
            .find(|l| l.starts_with("FIELDS"))
            .map(|l| l.split_whitespace().count() - 1)
            .ok_or("no FIELDS")?;
        (&bytes[pos + 12..], fields * 4)
    } else {
        (&bytes[..], 12)
    };
    let f = |c: &[u8], i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
    Ok(data
        .chunks_exact(stride)
        .map(|c| [f(c, 0), f(c, 4), f(c, 8)])
        .collect())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 9 {
        eprintln!("usage: scan_to_bt IN RES OX OY OZ MAXRANGE DISCRETIZE OUT.bt [OUT.ot]");
        std::process::exit(2);
    }
    let pts = read_points(&a[1])?;
    let res: f64 = a[2].parse()?;
    let origin = [a[3].parse()?, a[4].parse()?, a[5].parse()?];
    let maxrange: f64 = a[6].parse()?;
    let discretize = a[7] == "1";
    let pts: Vec<[f32; 3]> = pts
        .into_iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    let mut tree = Octree::new(res)?;
    let t0 = Instant::now();
    tree.insert_point_cloud(&pts, origin, maxrange, discretize, false)?;
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    println!(
        "points {} nodes {} leaves {} insert_ms {:.2}",
        pts.len(),
        tree.num_nodes(),
        tree.num_leaves(),
        ms
    );
    tree.write_bt_path(&a[8])?;
    if let Some(ot) = a.get(9) {
        tree.write_ot_path(ot)?;
    }
    Ok(())
}
