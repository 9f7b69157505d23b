//! The stored bytes of one range image in a recording (`scans.bin`, one chunk per frame; the
//! layout is documented in `python/octopath/data/frame_store.py`): the ranges as two byte
//! planes (all low bytes, then all high bytes: they compress far better apart), then for
//! firing columns the `u16` azimuths, then optionally one `u8` intensity per cell, all
//! little-endian; compressed with zstd when that makes it smaller, CRC-32 (IEEE, as zlib's)
//! of the stored bytes.
//!
//! zstd level 1: levels 1–3 differ by under 1 % in size on simulated and real scans while
//! level 1 is the fastest (`benches/bench_recording.py`).

use crate::calibration::LASER_COUNT;
use crate::error::RangeImageError;

/// The zstd level chunks are written at.
pub const ZSTD_LEVEL: i32 = 1;

/// The most columns a stored image may have: a 0.01° grid has 36,000. It bounds what a chunk
/// read may allocate (at most 40 × 65,536 × 3 bytes, about 8 MB) before anything is read.
pub const MAX_COLUMNS: usize = 1 << 16;

/// The most raw bytes one chunk may hold (256 MiB): checked before a read allocates them.
pub const MAX_RAW_BYTES: usize = 1 << 28;

/// The size of a chunk's raw bytes: an image of `columns` columns in the layout above.
pub fn image_size(
    columns: usize,
    firing: bool,
    has_intensity: bool,
) -> Result<usize, RangeImageError> {
    if columns > MAX_COLUMNS {
        return Err(RangeImageError::Shape("more than 65,536 columns"));
    }
    let cells = columns * LASER_COUNT;
    Ok(cells * (2 + usize::from(has_intensity)) + 2 * columns * usize::from(firing))
}

/// How a chunk's bytes are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCodec {
    /// As they are.
    Raw = 0,
    /// One zstd frame.
    Zstd = 1,
}

impl ChunkCodec {
    /// The codec of its number in a frame table.
    pub fn from_id(id: i64) -> Result<Self, RangeImageError> {
        match id {
            0 => Ok(Self::Raw),
            1 => Ok(Self::Zstd),
            _ => Err(RangeImageError::Chunk(format!("unknown codec {id}"))),
        }
    }
}

/// A chunk ready to be written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoredChunk {
    /// The stored bytes.
    pub data: Vec<u8>,
    /// How they are stored.
    pub codec: ChunkCodec,
    /// Their size once decompressed.
    pub raw_bytes: usize,
    /// CRC-32 of `data`.
    pub crc32: u32,
}

impl StoredChunk {
    /// `data` stored as it is.
    fn raw(data: Vec<u8>) -> Self {
        Self {
            crc32: crc32(&data),
            raw_bytes: data.len(),
            codec: ChunkCodec::Raw,
            data,
        }
    }
}

/// CRC-32 (IEEE 802.3, zlib's `crc32`) of some bytes.
pub fn crc32(data: &[u8]) -> u32 {
    crc32fast::hash(data)
}

/// The raw bytes of an image: range planes, then `azimuth`, then `intensity` (both may be
/// empty).
pub fn image_bytes(range: &[u16], azimuth: &[u16], intensity: &[u8]) -> Vec<u8> {
    let mut raw = Vec::with_capacity(2 * range.len() + 2 * azimuth.len() + intensity.len());
    raw.extend(range.iter().map(|&u| u as u8));
    raw.extend(range.iter().map(|&u| (u >> 8) as u8));
    raw.extend(azimuth.iter().flat_map(|a| a.to_le_bytes()));
    raw.extend_from_slice(intensity);
    raw
}

/// The `(40, C)` intensity plane of an image from one intensity per return, the returns in
/// decoding order (column by column, rings ascending); `None` unless there is one per return.
pub fn intensity_plane(range: &[u16], columns: usize, per_return: &[u8]) -> Option<Vec<u8>> {
    if range.len() != columns * LASER_COUNT {
        return None;
    }
    let mut plane = vec![0u8; range.len()];
    let mut values = per_return.iter();
    for k in 0..columns {
        for l in 0..LASER_COUNT {
            if range[l * columns + k] != 0 {
                plane[l * columns + k] = *values.next()?;
            }
        }
    }
    values.next().is_none().then_some(plane)
}

/// One intensity per return (decoding order) from an image's intensity plane.
pub fn return_intensity(range: &[u16], columns: usize, plane: &[u8]) -> Vec<f32> {
    let mut out = Vec::new();
    for k in 0..columns {
        for l in 0..LASER_COUNT {
            let c = l * columns + k;
            if range.get(c).is_some_and(|&u| u != 0) {
                out.push(plane.get(c).map_or(0.0, |&v| f32::from(v)));
            }
        }
    }
    out
}

/// An image's parts: `(range, azimuth, intensity)`.
pub type ImageParts<'a, R> = (R, Vec<u16>, &'a [u8]);

/// Stores and loads chunks, keeping its zstd contexts and buffer between calls (making a
/// context costs more than compressing a frame).
#[derive(Default)]
pub struct ChunkStore {
    compressor: Option<zstd::bulk::Compressor<'static>>,
    decompressor: Option<zstd::bulk::Decompressor<'static>>,
    buf: Vec<u8>,
    range: Vec<u16>,
    /// Raw bytes being stored ([`Self::store_filled`]).
    scratch: Vec<u8>,
}

impl std::fmt::Debug for ChunkStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChunkStore").finish_non_exhaustive()
    }
}

impl ChunkStore {
    /// A store with no contexts yet (made on first use).
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores raw bytes, zstd-compressed when `compress` and that makes them smaller.
    pub fn store(&mut self, raw: Vec<u8>, compress: bool) -> StoredChunk {
        self.compressed(&raw, compress)
            .unwrap_or_else(|| StoredChunk::raw(raw))
    }

    /// Stores the raw bytes that `fill` writes into this store's scratch buffer (kept between
    /// calls: no fresh allocation per frame), compressed as [`Self::store`] does; `None`, and
    /// nothing stored, when `fill` returns `None`. `fill`'s other result comes back with the
    /// chunk.
    pub fn store_filled<T>(
        &mut self,
        compress: bool,
        fill: impl FnOnce(&mut Vec<u8>) -> Option<T>,
    ) -> Option<(T, StoredChunk)> {
        let mut raw = std::mem::take(&mut self.scratch);
        let out = fill(&mut raw);
        let stored = out.map(|v| {
            let chunk = self.compressed(&raw, compress);
            (v, chunk.unwrap_or_else(|| StoredChunk::raw(raw.clone())))
        });
        self.scratch = raw;
        stored
    }

    /// `raw` zstd-compressed, when `compress` and that makes it smaller; `None` otherwise (the
    /// caller then stores the bytes raw).
    fn compressed(&mut self, raw: &[u8], compress: bool) -> Option<StoredChunk> {
        if !compress || raw.is_empty() {
            return None;
        }
        if self.compressor.is_none() {
            self.compressor = zstd::bulk::Compressor::new(ZSTD_LEVEL).ok();
        }
        // Compressing into memory fails only without memory: the bytes stay raw then.
        let packed = self.compressor.as_mut()?.compress(raw).ok()?;
        (packed.len() < raw.len()).then(|| StoredChunk {
            crc32: crc32(&packed),
            data: packed,
            codec: ChunkCodec::Zstd,
            raw_bytes: raw.len(),
        })
    }

    /// [`Self::load`] and [`image_parts`] in one: `(range, azimuth, intensity)` of a stored
    /// image chunk, the range kept in this store's buffer (a reader allocates nothing per
    /// frame but its output).
    #[allow(clippy::too_many_arguments)]
    pub fn load_image<'a>(
        &'a mut self,
        stored: &'a [u8],
        codec: ChunkCodec,
        raw_bytes: usize,
        crc: u32,
        columns: usize,
        firing: bool,
        has_intensity: bool,
    ) -> Result<ImageParts<'a, &'a [u16]>, RangeImageError> {
        let want = image_size(columns, firing, has_intensity)?;
        if raw_bytes != want {
            return Err(RangeImageError::Chunk(format!(
                "an image of {columns} columns has {want} bytes, not {raw_bytes}"
            )));
        }
        let mut range = std::mem::take(&mut self.range);
        let raw = self.load(stored, codec, raw_bytes, crc)?;
        let parts = split_image(raw, columns, firing, has_intensity, &mut range);
        match parts {
            Ok((azimuth, inten_at)) => {
                self.range = range;
                let raw: &[u8] = match codec {
                    ChunkCodec::Raw => stored,
                    ChunkCodec::Zstd => &self.buf,
                };
                Ok((&self.range, azimuth, &raw[inten_at..]))
            }
            Err(e) => {
                self.range = range;
                Err(e)
            }
        }
    }

    /// The raw bytes of a stored chunk, checked: its CRC-32 first, then that it decompresses
    /// to exactly `raw_bytes`. They live in this store's buffer until the next call.
    pub fn load<'a>(
        &'a mut self,
        stored: &'a [u8],
        codec: ChunkCodec,
        raw_bytes: usize,
        crc: u32,
    ) -> Result<&'a [u8], RangeImageError> {
        if raw_bytes > MAX_RAW_BYTES {
            return Err(RangeImageError::Chunk(format!(
                "a chunk of {raw_bytes} raw bytes (at most {MAX_RAW_BYTES})"
            )));
        }
        if crc32(stored) != crc {
            return Err(RangeImageError::Chunk(
                "checksum mismatch (corrupt or truncated)".into(),
            ));
        }
        let raw: &[u8] = match codec {
            ChunkCodec::Raw => stored,
            ChunkCodec::Zstd => {
                let d = match &mut self.decompressor {
                    Some(d) => d,
                    slot @ None => slot.insert(zstd::bulk::Decompressor::new().map_err(|e| {
                        RangeImageError::Chunk(format!("no zstd decompressor: {e}"))
                    })?),
                };
                self.buf.clear();
                self.buf.reserve(raw_bytes);
                let n = d
                    .decompress_to_buffer(stored, &mut self.buf)
                    .map_err(|e| RangeImageError::Chunk(format!("undecodable chunk: {e}")))?;
                &self.buf[..n]
            }
        };
        if raw.len() != raw_bytes {
            return Err(RangeImageError::Chunk(format!(
                "chunk holds {} bytes, not {raw_bytes}",
                raw.len()
            )));
        }
        Ok(raw)
    }
}

/// The parts of an image's raw bytes: `(range, azimuth, intensity)`, the range planes joined
/// again, azimuth empty unless `firing`, intensity empty unless `has_intensity`.
pub fn image_parts(
    raw: &[u8],
    columns: usize,
    firing: bool,
    has_intensity: bool,
) -> Result<ImageParts<'_, Vec<u16>>, RangeImageError> {
    let mut range = Vec::new();
    let (azimuth, inten_at) = split_image(raw, columns, firing, has_intensity, &mut range)?;
    Ok((range, azimuth, &raw[inten_at..]))
}

/// Joins the range planes into `range` (overwritten); returns the azimuths and where the
/// intensities start.
fn split_image(
    raw: &[u8],
    columns: usize,
    firing: bool,
    has_intensity: bool,
    range: &mut Vec<u16>,
) -> Result<(Vec<u16>, usize), RangeImageError> {
    let want = image_size(columns, firing, has_intensity)?;
    let cells = columns * LASER_COUNT;
    if raw.len() != want {
        return Err(RangeImageError::Chunk(format!(
            "an image of {columns} columns has {want} bytes, not {}",
            raw.len()
        )));
    }
    let (lo, rest) = raw.split_at(cells);
    let (hi, rest) = rest.split_at(cells);
    range.clear();
    range.extend(
        lo.iter()
            .zip(hi)
            .map(|(&l, &h)| u16::from(l) | (u16::from(h) << 8)),
    );
    let az_bytes = 2 * columns * usize::from(firing);
    let azimuth = rest[..az_bytes]
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    Ok((azimuth, 2 * cells + az_bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_round_trip_through_storage() {
        let range: Vec<u16> = (0..40 * 7).map(|i| (i * 977 % 65_536) as u16).collect();
        let azimuth = vec![1u16, 2, 300, 35_999, 0, 7, 8];
        let inten: Vec<u8> = (0..40 * 7).map(|i| (i % 251) as u8).collect();
        let mut st = ChunkStore::new();
        for compress in [false, true] {
            let chunk = st.store(image_bytes(&range, &azimuth, &inten), compress);
            assert_eq!(chunk.crc32, crc32(&chunk.data));
            let raw = st
                .load(&chunk.data, chunk.codec, chunk.raw_bytes, chunk.crc32)
                .expect("loads");
            let (r, a, i) = image_parts(raw, 7, true, true).expect("splits");
            assert_eq!(
                (r, a, i),
                (range.clone(), azimuth.clone(), inten.as_slice())
            );
        }
        let per_return: Vec<u8> = (0..crate::RangeCodec::count(&range))
            .map(|i| i as u8)
            .collect();
        let plane = intensity_plane(&range, 7, &per_return).expect("one per return");
        let back: Vec<u8> = return_intensity(&range, 7, &plane)
            .iter()
            .map(|&v| v as u8)
            .collect();
        assert_eq!(back, per_return);
        assert!(intensity_plane(&range, 7, &per_return[1..]).is_none());
    }

    #[test]
    fn damaged_chunks_are_errors() {
        let range = vec![0u16; 40 * 100];
        let mut st = ChunkStore::new();
        let chunk = st.store(image_bytes(&range, &[], &[]), true);
        assert_eq!(chunk.codec, ChunkCodec::Zstd);
        let (c, n, crc) = (chunk.codec, chunk.raw_bytes, chunk.crc32);
        let mut flipped = chunk.data.clone();
        flipped[3] ^= 1;
        assert!(st.load(&flipped, c, n, crc).is_err());
        let cut = &chunk.data[..chunk.data.len() - 1];
        assert!(st.load(cut, c, n, crc32(cut)).is_err());
        assert!(st.load(&chunk.data, c, n + 1, crc).is_err());
        assert!(ChunkCodec::from_id(2).is_err());
        let raw = st.load(&chunk.data, c, n, crc).expect("loads");
        assert!(image_parts(raw, 99, false, false).is_err());
        // Sizes no chunk can have are refused before a buffer is reserved for them.
        assert!(st.load(&chunk.data, c, usize::MAX, crc).is_err());
        assert!(st
            .load_image(&chunk.data, c, usize::MAX, crc, 100, false, false)
            .is_err());
        assert!(image_size(usize::MAX, true, true).is_err());
        assert_eq!(image_size(100, false, false).ok(), Some(n));
    }
}
