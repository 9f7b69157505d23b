//! OctoMap `.bt` (binary, max-likelihood) and `.ot` (full log-odds) files.
//!
//! Writers produce the same bytes as OctoMap 1.10 (`writeBinary` / `write`);
//! `write_bt` computes OctoMap's `toMaxLikelihood(); prune();` view on the
//! fly without modifying the tree. Readers never trust the header's `size`
//! for allocation (nodes are only created for bytes actually read), reject
//! nodes below depth 16 and truncated input, and return errors, never panic.

use std::fs;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use crate::key::TREE_DEPTH;
use crate::tree::{Node, Octree, LEAF, MAX_SLOTS};
use crate::OctreeError;

/// First line of a `.bt` file.
pub const BT_HEADER: &str = "# Octomap OcTree binary file";
/// First line of a `.ot` file.
pub const OT_HEADER: &str = "# Octomap OcTree file";
const COMMENT: &str =
    "\n# (feel free to add / change comments, but leave the first line as it is!)\n#\n";
const MAX_HEADER_BYTES: usize = 1 << 16;

/// Format like C++ `ostream << double` with default flags (`%g`, precision 6).
pub fn format_g(v: f64) -> String {
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    if !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let e = format!("{v:.5e}");
    let (mant, exp) = e.split_once('e').unwrap_or((&e, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let strip = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    if !(-4..6).contains(&exp) {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{}e{}{:02}", strip(mant), sign, exp.abs())
    } else {
        strip(&format!("{:.*}", (5 - exp) as usize, v))
    }
}

fn header_text(first: &str, size: usize, res: f64) -> String {
    format!(
        "{first}{COMMENT}id OcTree\nsize {size}\nres {}\ndata\n",
        format_g(res)
    )
}

fn corrupt(msg: &str) -> OctreeError {
    OctreeError::Format(msg.to_string())
}

/// Bit flags of the virtual max-likelihood prune.
const WOULD_PRUNE: u8 = 1;
const ML_OCC: u8 = 2;

impl Octree {
    /// Max-likelihood view of one node: `Some(ml value)` if it would be a
    /// leaf after all prune passes, recording prunable nodes per depth.
    fn ml_rec(
        &self,
        n: usize,
        depth: u32,
        flags: &mut [u8],
        counts: &mut [usize; 17],
    ) -> Option<f32> {
        let node = self.nodes[n];
        if node.child == LEAF || depth >= TREE_DEPTH {
            return Some(self.model.max_likelihood(node.val));
        }
        let mut collapsible = self.mask_of(n) == 0xff;
        let mut first = 0.0f32;
        for (i, slot) in self.kids(n) {
            match self.ml_rec(slot, depth + 1, flags, counts) {
                None => collapsible = false,
                Some(v) => {
                    if i == 0 {
                        first = v;
                    } else if v != first {
                        collapsible = false;
                    }
                }
            }
        }
        if collapsible && depth >= 1 {
            flags[n] = WOULD_PRUNE
                | if self.model.is_occupied(first) {
                    ML_OCC
                } else {
                    0
                };
            counts[depth as usize] += 1;
            Some(first)
        } else {
            None
        }
    }

    /// Number of nodes and the flags of the tree after OctoMap's
    /// `toMaxLikelihood(); prune();`, plus the shallowest pruned depth.
    fn ml_view(&self) -> (usize, Vec<u8>, u32) {
        let mut flags = vec![0u8; self.nodes.len()];
        let mut counts = [0usize; 17];
        if !self.has_root() {
            return (0, flags, TREE_DEPTH);
        }
        self.ml_rec(0, 0, &mut flags, &mut counts);
        // prune() runs passes 15, 14, ... and stops after the first empty one
        let mut stop = 1;
        for d in (1..TREE_DEPTH).rev() {
            if counts[d as usize] == 0 {
                stop = d;
                break;
            }
        }
        let pruned: usize = (stop..TREE_DEPTH).map(|d| counts[d as usize]).sum();
        (self.num_nodes - 8 * pruned, flags, stop)
    }

    fn bt_rec(&self, n: usize, depth: u32, flags: &[u8], stop: u32, out: &mut Vec<u8>) {
        let mut bytes = [0u8; 2];
        let mut inner = [usize::MAX; 8];
        if depth < TREE_DEPTH {
            for (i, slot) in self.kids(n) {
                let c: Node = self.nodes[slot];
                let cd = depth + 1;
                let has_children = c.child != LEAF && cd < TREE_DEPTH;
                let pruned = has_children && cd >= stop && flags[slot] & WOULD_PRUNE != 0;
                let code = if has_children && !pruned {
                    inner[i] = slot;
                    3u8
                } else {
                    let occ = if pruned {
                        flags[slot] & ML_OCC != 0
                    } else {
                        self.model.is_occupied(self.model.max_likelihood(c.val))
                    };
                    if occ {
                        2
                    } else {
                        1
                    }
                };
                bytes[i / 4] |= code << (2 * (i % 4));
            }
        }
        out.extend_from_slice(&bytes);
        for slot in inner {
            if slot != usize::MAX {
                self.bt_rec(slot, depth + 1, flags, stop, out);
            }
        }
    }

    /// Number of nodes the `.bt` file of this tree declares (the size after
    /// OctoMap's max-likelihood conversion and pruning).
    pub fn bt_num_nodes(&self) -> usize {
        self.ml_view().0
    }

    /// Write OctoMap's `.bt` format (`writeBinary`) without modifying `self`.
    pub fn write_bt<W: Write>(&self, mut w: W) -> Result<(), OctreeError> {
        let (size, flags, stop) = self.ml_view();
        let mut out = header_text(BT_HEADER, size, self.coder.resolution).into_bytes();
        if self.has_root() {
            self.bt_rec(0, 0, &flags, stop, &mut out);
        }
        w.write_all(&out)?;
        w.flush()?;
        Ok(())
    }

    /// Write OctoMap's `.ot` format (`AbstractOcTree::write`): pre-order,
    /// per node 4 bytes of little-endian `f32` log-odds + a child bit mask.
    pub fn write_ot<W: Write>(&self, mut w: W) -> Result<(), OctreeError> {
        let mut out = header_text(OT_HEADER, self.num_nodes, self.coder.resolution).into_bytes();
        out.reserve(self.num_nodes * 5);
        if self.has_root() {
            self.walk(
                0,
                0,
                crate::key::OcTreeKey([0; 3]),
                &mut |_, d, node, leaf| {
                    out.extend_from_slice(&node.val.to_le_bytes());
                    let mask = if !leaf && d < TREE_DEPTH {
                        self.nodes[node.child as usize].child as u8
                    } else {
                        0
                    };
                    out.push(mask);
                },
            );
        }
        w.write_all(&out)?;
        w.flush()?;
        Ok(())
    }

    /// Read a `.bt` stream (current format only, not the pre-1.4 legacy one)
    /// into a new tree with the default sensor model.
    pub fn read_bt<R: Read>(r: R) -> Result<Octree, OctreeError> {
        let mut r = BufReader::new(r);
        expect_first_line(&mut r, BT_HEADER)?;
        let h = read_header(&mut r)?;
        let mut tree = Octree::new(h.res)?;
        if h.size > 0 {
            tree.nodes[0] = Node {
                val: tree.model.clamp_max,
                child: LEAF,
            };
            tree.root_exists = true;
            tree.num_nodes = 1;
            tree.read_bt_node(&mut r, 0, 0)?;
        }
        if tree.num_nodes as u64 != h.size {
            return Err(OctreeError::Format(format!(
                "tree size mismatch: read {} nodes, header says {}",
                tree.num_nodes, h.size
            )));
        }
        Ok(tree)
    }

    fn read_bt_node<R: BufRead>(
        &mut self,
        r: &mut R,
        n: usize,
        depth: u32,
    ) -> Result<(), OctreeError> {
        let mut b = [0u8; 2];
        r.read_exact(&mut b)
            .map_err(|_| corrupt("truncated .bt data"))?;
        if self.nodes.len() + 9 >= MAX_SLOTS {
            return Err(OctreeError::CapacityExceeded);
        }
        let mut mask = 0u8;
        let mut vals = [0.0f32; 8];
        let mut inner = [false; 8];
        for i in 0..8 {
            let code = (b[i / 4] >> (2 * (i % 4))) & 3;
            if code == 0 {
                continue;
            }
            mask |= 1 << i;
            vals[i] = match code {
                1 => self.model.clamp_min,
                2 => self.model.clamp_max,
                _ => {
                    inner[i] = true;
                    -200.0
                }
            };
        }
        if mask == 0 {
            return Ok(());
        }
        if depth >= TREE_DEPTH {
            return Err(corrupt(".bt node below depth 16"));
        }
        let g = self.alloc_group(mask);
        let mut slot = g + 1;
        let mut slots = [usize::MAX; 8];
        for i in 0..8 {
            if (mask >> i) & 1 == 1 {
                self.nodes[slot] = Node {
                    val: vals[i],
                    child: LEAF,
                };
                slots[i] = slot;
                slot += 1;
            }
        }
        self.nodes[n].child = g as u32;
        self.num_nodes += mask.count_ones() as usize;
        for i in 0..8 {
            if inner[i] {
                if depth + 1 >= TREE_DEPTH {
                    return Err(corrupt(".bt inner node at depth 16"));
                }
                self.read_bt_node(r, slots[i], depth + 1)?;
                // getMaxChildLogOdds (-FLT_MAX without children)
                self.set_max_child(slots[i]);
            }
        }
        Ok(())
    }

    /// Read a `.ot` stream of type `OcTree` into a new tree with the default
    /// sensor model. Rejects NaN log-odds and a `size` that does not match.
    pub fn read_ot<R: Read>(r: R) -> Result<Octree, OctreeError> {
        let mut r = BufReader::new(r);
        expect_first_line(&mut r, OT_HEADER)?;
        let h = read_header(&mut r)?;
        if h.id != "OcTree" && h.id != "1" {
            return Err(OctreeError::Format(format!(
                "unsupported tree type {:?}",
                h.id
            )));
        }
        let mut tree = Octree::new(h.res)?;
        if h.size > 0 {
            tree.nodes[0] = Node {
                val: 0.0,
                child: LEAF,
            };
            tree.root_exists = true;
            tree.num_nodes = 1;
            tree.read_ot_node(&mut r, 0, 0)?;
        }
        if tree.num_nodes as u64 != h.size {
            return Err(OctreeError::Format(format!(
                "tree size mismatch: read {} nodes, header says {}",
                tree.num_nodes, h.size
            )));
        }
        Ok(tree)
    }

    fn read_ot_node<R: BufRead>(
        &mut self,
        r: &mut R,
        n: usize,
        depth: u32,
    ) -> Result<(), OctreeError> {
        let mut b = [0u8; 5];
        r.read_exact(&mut b)
            .map_err(|_| corrupt("truncated .ot data"))?;
        let val = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        if val.is_nan() {
            return Err(corrupt("NaN log-odds in .ot data"));
        }
        self.nodes[n].val = val;
        let mask = b[4];
        if mask == 0 {
            return Ok(());
        }
        if depth >= TREE_DEPTH {
            return Err(corrupt(".ot node below depth 16"));
        }
        if self.nodes.len() + 9 >= MAX_SLOTS {
            return Err(OctreeError::CapacityExceeded);
        }
        let g = self.alloc_group(mask);
        let k = mask.count_ones() as usize;
        self.nodes[g + 1..g + 1 + k].fill(Node {
            val: 0.0,
            child: LEAF,
        });
        self.nodes[n].child = g as u32;
        self.num_nodes += k;
        for slot in g + 1..g + 1 + k {
            self.read_ot_node(r, slot, depth + 1)?;
        }
        Ok(())
    }

    /// Write a `.bt` file atomically (temporary file in the same folder, then rename).
    pub fn write_bt_path<P: AsRef<Path>>(&self, path: P) -> Result<(), OctreeError> {
        write_atomic(path.as_ref(), |f| self.write_bt(f))
    }

    /// Write a `.ot` file atomically (temporary file in the same folder, then rename).
    pub fn write_ot_path<P: AsRef<Path>>(&self, path: P) -> Result<(), OctreeError> {
        write_atomic(path.as_ref(), |f| self.write_ot(f))
    }

    /// Read a `.bt` file.
    pub fn read_bt_path<P: AsRef<Path>>(path: P) -> Result<Octree, OctreeError> {
        Octree::read_bt(fs::File::open(path)?)
    }

    /// Read a `.ot` file.
    pub fn read_ot_path<P: AsRef<Path>>(path: P) -> Result<Octree, OctreeError> {
        Octree::read_ot(fs::File::open(path)?)
    }
}

fn write_atomic<F: FnOnce(&mut fs::File) -> Result<(), OctreeError>>(
    path: &Path,
    f: F,
) -> Result<(), OctreeError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| OctreeError::InvalidArgument("path has no file name".into()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".tmp{}.{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = path.with_file_name(tmp_name);
    let res = (|| {
        let mut file = fs::File::create(&tmp)?;
        f(&mut file)?;
        file.sync_all()?;
        fs::rename(&tmp, path)?;
        Ok(())
    })();
    if res.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    res
}

fn expect_first_line<R: BufRead>(r: &mut R, header: &str) -> Result<(), OctreeError> {
    let mut line = Vec::new();
    r.take(4096).read_until(b'\n', &mut line)?;
    if !line.starts_with(header.as_bytes()) {
        return Err(OctreeError::Format(format!(
            "first line does not start with {header:?}"
        )));
    }
    Ok(())
}

struct Header {
    id: String,
    size: u64,
    res: f64,
}

/// Byte reader with a budget so a hostile header cannot make us read forever.
struct HeaderReader<'a, R: BufRead> {
    r: &'a mut R,
    budget: usize,
}

impl<R: BufRead> HeaderReader<'_, R> {
    fn byte(&mut self) -> Result<Option<u8>, OctreeError> {
        if self.budget == 0 {
            return Err(corrupt("header too long"));
        }
        self.budget -= 1;
        let mut b = [0u8; 1];
        match self.r.read(&mut b)? {
            0 => Ok(None),
            _ => Ok(Some(b[0])),
        }
    }

    /// Next whitespace-delimited token (`istream >> std::string`) and the
    /// whitespace byte that ended it; `None` at EOF.
    fn token(&mut self) -> Result<Option<(String, Option<u8>)>, OctreeError> {
        let mut tok = Vec::new();
        let mut delim = None;
        loop {
            match self.byte()? {
                None => break,
                Some(c) if c.is_ascii_whitespace() || c == 0x0b => {
                    if !tok.is_empty() {
                        delim = Some(c);
                        break;
                    }
                }
                Some(c) => tok.push(c),
            }
        }
        if tok.is_empty() {
            Ok(None)
        } else {
            Ok(Some((String::from_utf8_lossy(&tok).into_owned(), delim)))
        }
    }

    /// Skip to the end of the line unless the token's delimiter already was '\n'.
    fn skip_rest(&mut self, delim: Option<u8>) -> Result<(), OctreeError> {
        if delim == Some(b'\n') || delim.is_none() {
            return Ok(());
        }
        self.skip_line()
    }

    fn skip_line(&mut self) -> Result<(), OctreeError> {
        while let Some(c) = self.byte()? {
            if c == b'\n' {
                break;
            }
        }
        Ok(())
    }
}

/// `AbstractOcTree::readHeader`: keys in any order, `#` comments, unknown
/// keys skipped, terminated by `data`.
fn read_header<R: BufRead>(r: &mut R) -> Result<Header, OctreeError> {
    let mut h = HeaderReader {
        r,
        budget: MAX_HEADER_BYTES,
    };
    let mut id = String::new();
    let mut size = 0u64;
    let mut res = 0.0f64;
    loop {
        let (tok, delim) = h
            .token()?
            .ok_or_else(|| corrupt("header ended before \"data\""))?;
        if tok == "data" {
            h.skip_rest(delim)?;
            break;
        } else if tok.starts_with('#') {
            h.skip_rest(delim)?;
        } else if tok == "id" {
            id = h.token()?.ok_or_else(|| corrupt("missing id"))?.0;
        } else if tok == "res" {
            let t = h.token()?.ok_or_else(|| corrupt("missing res"))?.0;
            res = t.parse().map_err(|_| corrupt("bad res"))?;
        } else if tok == "size" {
            let t = h.token()?.ok_or_else(|| corrupt("missing size"))?.0;
            size = t.parse().map_err(|_| corrupt("bad size"))?;
        } else {
            h.skip_rest(delim)?;
        }
    }
    if id.is_empty() {
        return Err(corrupt("header has no id"));
    }
    if !(res > 0.0 && res.is_finite()) {
        return Err(corrupt("header res must be > 0"));
    }
    Ok(Header { id, size, res })
}
