//! The parallel pass over an MCAP file with a summary section: the chunks
//! listed by its Chunk Index records are read, decompressed and decoded on
//! every core, each into its own state, which the caller then joins in file
//! order.
//!
//! It is the fast path of [`Bag::scan`](crate::bag::Bag::scan), and it
//! never reports an error itself: anything unusual (no summary, no
//! Statistics record, a chunk that does not decompress, a message outside
//! the indexed chunks, a channel that the summary does not declare, a
//! wanted topic of another type, a decoding error of the caller) makes it
//! return `None`, and the caller reads the bag again with the serial pass,
//! whose errors name the message exactly. A well-formed bag therefore gives
//! the same streams either way; only the speed differs.
//!
//! Layout read (MCAP specification, "Footer", "Summary Section", "Chunk
//! Index", "Statistics"): the Footer record before the closing magic gives
//! `summary_start`; the summary holds Schema, Channel, Chunk Index and
//! Statistics records. Each Chunk Index gives the chunk record's offset and
//! length; the Statistics record the message count per channel, which the
//! pass checks against what it decoded (so that no message outside the
//! chunks is missed).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::bag::{record_at, Scan, Want};

/// Little-endian reads over a record body, `None` past its end.
struct Le<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Le<'a> {
    fn new(b: &'a [u8]) -> Self {
        Le { b, pos: 0 }
    }
    fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.b.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.bytes(2)?.try_into().ok()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.bytes(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.bytes(8)?.try_into().ok()?))
    }
    fn str(&mut self) -> Option<&'a str> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.bytes(n)?).ok()
    }
    /// A map or array prefixed by its length in bytes.
    fn sized(&mut self) -> Option<Le<'a>> {
        let n = self.u32()? as usize;
        Some(Le::new(self.bytes(n)?))
    }
    fn done(&self) -> bool {
        self.pos == self.b.len()
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Comp {
    None,
    Zstd,
    Lz4,
}

/// A chunk to read: where its record is and how large its records are.
struct ChunkRef {
    offset: u64,
    length: usize,
    comp: Comp,
    size: usize,
    /// Messages per channel id, from the lengths of the chunk's Message
    /// Index records (a hint for reserving, bounded by the chunk's size).
    per_chan: Vec<(u16, usize)>,
}

/// A channel: its topic (index into the scan's topics), wanted index, type.
#[derive(Clone)]
struct Chan {
    name: String,
    topic: usize,
    want: Option<usize>,
    ty: String,
}

/// What the summary section of one file says.
struct Plan {
    chunks: Vec<ChunkRef>,
    chans: Vec<Option<Chan>>,
    /// Messages per channel id (Statistics).
    counts: Vec<u64>,
    total: u64,
    /// Number of wanted topics.
    wants: usize,
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn read_at(f: &mut File, at: u64, buf: &mut Vec<u8>, n: usize) -> Option<()> {
    buf.clear();
    buf.reserve(n);
    f.seek(SeekFrom::Start(at)).ok()?;
    // Read into the spare capacity (no zeroing of the buffer first).
    f.take(n as u64).read_to_end(buf).ok()?;
    (buf.len() == n).then_some(())
}

/// Reads the summary of `file` (of `len` bytes) and plans the chunks;
/// registers its channels in `scan`. `None` if there is no usable summary
/// or a wanted topic has another type or encoding.
fn plan(f: &mut File, len: u64, wants: &[Want], scan: &mut Scan) -> Option<Plan> {
    // Footer record (opcode 0x02, length 20) then the magic: 37 bytes.
    if len < 8 + 37 {
        return None;
    }
    let mut buf = Vec::new();
    read_at(f, 0, &mut buf, 8)?;
    if buf != MAGIC {
        return None;
    }
    let footer_at = len - 37;
    read_at(f, footer_at, &mut buf, 37)?;
    if buf[0] != 0x02 || buf[1..9] != 20u64.to_le_bytes() || &buf[29..] != MAGIC {
        return None;
    }
    let mut c = Le::new(&buf[9..29]);
    let summary_start = c.u64()?;
    let offsets_start = c.u64()?;
    let summary_end = if offsets_start == 0 {
        footer_at
    } else {
        offsets_start
    };
    if summary_start < 8 || summary_start > summary_end || summary_end > footer_at {
        return None;
    }
    let n = usize::try_from(summary_end - summary_start).ok()?;
    read_at(f, summary_start, &mut buf, n)?;

    let mut schemas: Vec<(u16, String)> = Vec::new();
    let mut chans: Vec<Option<Chan>> = Vec::new();
    let mut chunks = Vec::new();
    let mut stats: Option<(u64, u32, Vec<u64>)> = None;
    let mut pos = 0;
    while pos < buf.len() {
        let (op, body, next) = record_at(&buf, pos)?;
        pos = next;
        let mut c = Le::new(body);
        match op {
            0x03 => {
                let id = c.u16()?;
                let name = c.str()?;
                schemas.push((id, name.to_string()));
            }
            0x04 => {
                let id = c.u16()? as usize;
                let schema = c.u16()?;
                let topic = c.str()?;
                let encoding = c.str()?;
                let ty = schemas
                    .iter()
                    .find(|(i, _)| *i == schema)
                    .map(|(_, n)| n.clone())
                    .unwrap_or_default();
                if chans.get(id).is_some_and(|c| c.is_some()) {
                    return None; // declared twice
                }
                // A wanted topic of another type or encoding: the serial
                // pass reports it.
                let (ti, want) =
                    crate::bag::register(Path::new(""), topic, &ty, encoding, wants, scan).ok()?;
                if id >= chans.len() {
                    chans.resize(id + 1, None);
                }
                chans[id] = Some(Chan {
                    name: topic.to_string(),
                    topic: ti,
                    want,
                    ty,
                });
            }
            0x08 => {
                let _start = c.u64()?;
                let _end = c.u64()?;
                let offset = c.u64()?;
                let length = usize::try_from(c.u64()?).ok()?;
                let mut idx = c.sized()?;
                let mut offsets: Vec<(u64, u16)> = Vec::new();
                while !idx.done() {
                    let ch = idx.u16()?;
                    offsets.push((idx.u64()?, ch));
                }
                let index_end = offset.checked_add(length as u64)?.checked_add(c.u64()?)?;
                let comp = match c.str()? {
                    "" => Comp::None,
                    "zstd" => Comp::Zstd,
                    "lz4" => Comp::Lz4,
                    _ => return None,
                };
                let compressed = c.u64()?;
                let size = usize::try_from(c.u64()?).ok()?;
                // The chunk lies in the data section; it may expand at
                // most 1024-fold (plus 1 MiB), none if uncompressed (as the
                // serial pass bounds it).
                let end = offset.checked_add(length as u64)?;
                if offset < 8 || end > summary_start || compressed > length as u64 {
                    return None;
                }
                let limit = if comp == Comp::None {
                    compressed
                } else {
                    compressed.saturating_mul(1024).saturating_add(1 << 20)
                };
                if size as u64 > limit {
                    return None;
                }
                // A Message Index record: opcode, length, channel id, array
                // length, then 16 bytes a message; a message record in the
                // chunk takes at least 31 bytes.
                offsets.sort_unstable();
                let ends = offsets.iter().skip(1).map(|o| o.0).chain([index_end]);
                let per_chan = offsets
                    .iter()
                    .zip(ends)
                    .map(|(&(at, ch), end)| {
                        let n = (end.saturating_sub(at).saturating_sub(15) / 16) as usize;
                        (ch, n.min(size / 31))
                    })
                    .collect();
                chunks.push(ChunkRef {
                    offset,
                    length,
                    comp,
                    size,
                    per_chan,
                });
            }
            0x0B => {
                let total = c.u64()?;
                let _schemas = c.u16()?;
                let _channels = c.u32()?;
                let _attachments = c.u32()?;
                let _metadata = c.u32()?;
                let chunk_count = c.u32()?;
                let _start = c.u64()?;
                let _end = c.u64()?;
                let mut m = c.sized()?;
                let mut counts = Vec::new();
                while !m.done() {
                    let id = m.u16()? as usize;
                    let n = m.u64()?;
                    if id >= counts.len() {
                        counts.resize(id + 1, 0);
                    }
                    counts[id] = n;
                }
                stats = Some((total, chunk_count, counts));
            }
            _ => {}
        }
    }
    let (total, chunk_count, counts) = stats?;
    if chunks.is_empty() || chunk_count as usize != chunks.len() {
        return None;
    }
    chunks.sort_by_key(|c| c.offset);
    if chunks
        .windows(2)
        .any(|w| w[0].offset + w[0].length as u64 > w[1].offset)
    {
        return None;
    }
    // The Message Index lengths must add up to the Statistics counts (the
    // columns are allocated by them; a corrupt index must not allocate).
    let mut indexed = vec![0u64; counts.len()];
    for (id, n) in chunks.iter().flat_map(|c| &c.per_chan) {
        *indexed.get_mut(*id as usize)? += *n as u64;
    }
    if indexed != counts {
        return None;
    }
    Some(Plan {
        chunks,
        chans,
        counts,
        total,
        wants: wants.len(),
    })
}

/// What one chunk gave: messages per channel, the smallest log time.
struct Part {
    counts: Vec<u64>,
    min_log: Option<i64>,
}

/// Reusable buffers of a worker.
struct Bufs {
    file: Option<(usize, File)>,
    raw: Vec<u8>,
    out: Vec<u8>,
    zstd: zstd::bulk::Decompressor<'static>,
}

/// Reads, decompresses and decodes chunk `c` of file `fi` into `state`.
fn chunk<S>(
    path: &Path,
    fi: usize,
    c: &ChunkRef,
    plan: &Plan,
    b: &mut Bufs,
    state: &mut S,
    decode: &(impl Fn(&mut S, usize, i64, &[u8], &str) -> Result<(), String> + Sync),
) -> Option<Part> {
    if b.file.as_ref().is_none_or(|(i, _)| *i != fi) {
        b.file = Some((fi, File::open(path).ok()?));
    }
    let file = &mut b.file.as_mut()?.1;
    read_at(file, c.offset, &mut b.raw, c.length)?;
    let (op, body, end) = record_at(&b.raw, 0)?;
    if op != 0x06 || end != c.length {
        return None;
    }
    let mut h = Le::new(body);
    let _start = h.u64()?;
    let _end = h.u64()?;
    let size = usize::try_from(h.u64()?).ok()?;
    let _crc = h.u32()?;
    let comp = h.str()?;
    let n = usize::try_from(h.u64()?).ok()?;
    let data = h.bytes(n)?;
    let comp_ok = matches!(
        (comp, c.comp),
        ("", Comp::None) | ("zstd", Comp::Zstd) | ("lz4", Comp::Lz4)
    );
    if !comp_ok || size != c.size {
        return None;
    }
    let records: &[u8] = match c.comp {
        Comp::None => data,
        Comp::Zstd => {
            b.out.clear();
            b.out.reserve(size);
            b.zstd.decompress_to_buffer(data, &mut b.out).ok()?;
            &b.out
        }
        Comp::Lz4 => {
            b.out.clear();
            b.out.reserve(size);
            lz4::Decoder::new(data)
                .ok()?
                .take(size as u64 + 1)
                .read_to_end(&mut b.out)
                .ok()?;
            &b.out
        }
    };
    if records.len() != size {
        return None;
    }
    let mut part = Part {
        counts: vec![0; plan.chans.len()],
        min_log: None,
    };
    let mut pos = 0;
    while pos < records.len() {
        let (op, body, next) = record_at(records, pos)?;
        pos = next;
        match op {
            0x05 => {
                if body.len() < 22 {
                    return None;
                }
                let id = u16::from_le_bytes([body[0], body[1]]) as usize;
                let ch = plan.chans.get(id)?.as_ref()?;
                let log = u64::from_le_bytes(body[6..14].try_into().ok()?) as i64;
                part.min_log = Some(part.min_log.map_or(log, |m: i64| m.min(log)));
                part.counts[id] += 1;
                if let Some(w) = ch.want {
                    decode(state, w, log, &body[22..], &ch.ty).ok()?;
                }
            }
            0x04 => {
                // A channel repeated in the chunk must be the summary's.
                let mut r = Le::new(body);
                let id = r.u16()? as usize;
                let _schema = r.u16()?;
                let topic = r.str()?;
                if plan.chans.get(id)?.as_ref()?.name != topic {
                    return None;
                }
            }
            _ => {}
        }
    }
    Some(part)
}

/// The summaries of a bag's files: its chunks, channels and message counts.
pub(crate) struct Plans {
    files: Vec<(PathBuf, Plan)>,
    scan: Scan,
}

impl Plans {
    /// Per chunk of every file, in file order: the messages of each wanted
    /// topic (from the Message Index records' lengths; [`run`] checks them).
    pub(crate) fn hints(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        for (_, plan) in &self.files {
            for c in &plan.chunks {
                let mut hint = vec![0; plan.wants];
                for &(id, n) in &c.per_chan {
                    if let Some(Some(Chan { want: Some(w), .. })) = plan.chans.get(id as usize) {
                        hint[*w] += n;
                    }
                }
                out.push(hint);
            }
        }
        out
    }
}

/// Reads the summary section of every file (see the module doc). `None`:
/// read serially.
pub(crate) fn plan_files(files: &[PathBuf], wants: &[Want]) -> Option<Plans> {
    let mut scan = Scan {
        wanted_types: vec![None; wants.len()],
        ..Scan::default()
    };
    let mut out = Vec::new();
    for path in files {
        let mut f = File::open(path).ok()?;
        let len = f.metadata().ok()?.len();
        out.push((path.clone(), plan(&mut f, len, wants, &mut scan)?));
    }
    Some(Plans { files: out, scan })
}

/// Decodes every chunk of `plans`, chunk `i` (in [`Plans::hints`] order)
/// into `states[i]`, on every core. Returns the states and the scan, or
/// `None` (read serially) if anything is unusual (see the module doc).
pub(crate) fn run<S: Send>(
    plans: Plans,
    states: Vec<S>,
    decode: impl Fn(&mut S, usize, i64, &[u8], &str) -> Result<(), String> + Sync,
) -> Option<(Vec<S>, Scan)> {
    let Plans { files, mut scan } = plans;
    let jobs: Vec<(usize, &ChunkRef)> = files
        .iter()
        .enumerate()
        .flat_map(|(fi, (_, p))| p.chunks.iter().map(move |c| (fi, c)))
        .collect();
    if jobs.len() != states.len() {
        return None;
    }
    let slots: Vec<std::sync::Mutex<(S, Option<Part>)>> = states
        .into_iter()
        .map(|s| std::sync::Mutex::new((s, None)))
        .collect();
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4)
        .min(jobs.len());
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let work = || {
        let Ok(zstd) = zstd::bulk::Decompressor::new() else {
            failed.store(true, Ordering::Relaxed);
            return;
        };
        let mut b = Bufs {
            file: None,
            raw: Vec::new(),
            out: Vec::new(),
            zstd,
        };
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= jobs.len() || failed.load(Ordering::Relaxed) {
                return;
            }
            let (fi, c) = jobs[i];
            let Ok(mut slot) = slots[i].lock() else {
                failed.store(true, Ordering::Relaxed);
                return;
            };
            let (state, part) = &mut *slot;
            *part = chunk(&files[fi].0, fi, c, &files[fi].1, &mut b, state, &decode);
            if part.is_none() {
                failed.store(true, Ordering::Relaxed);
                return;
            }
        }
    };
    std::thread::scope(|s| {
        for _ in 1..workers {
            s.spawn(work);
        }
        work();
    });
    if failed.load(Ordering::Relaxed) {
        return None;
    }
    let mut states = Vec::with_capacity(slots.len());
    let mut parts = Vec::with_capacity(slots.len());
    for m in slots {
        let (s, p) = m.into_inner().ok()?;
        states.push(s);
        parts.push(p?);
    }
    // Every message of each file was in a chunk: the counts are the
    // Statistics record's.
    let mut k = 0;
    for (_, plan) in &files {
        let mut counts = vec![0u64; plan.chans.len().max(plan.counts.len())];
        for p in &parts[k..k + plan.chunks.len()] {
            for (c, n) in counts.iter_mut().zip(&p.counts) {
                *c += n;
            }
            if let Some(m) = p.min_log {
                scan.min_log_ns = Some(scan.min_log_ns.map_or(m, |x: i64| x.min(m)));
            }
        }
        k += plan.chunks.len();
        let total: u64 = counts.iter().sum();
        if total != plan.total
            || counts
                .iter()
                .enumerate()
                .any(|(i, n)| *n != plan.counts.get(i).copied().unwrap_or(0))
        {
            return None;
        }
        for (id, n) in counts.iter().enumerate() {
            if let Some(Some(c)) = plan.chans.get(id) {
                scan.topics[c.topic].count += *n as usize;
            }
        }
    }
    if scan.wanted_types.iter().any(|t| t.is_none())
        || scan
            .topics
            .iter()
            .any(|t| t.count == 0 && scan_wants_topic(&files, &t.topic))
    {
        return None; // a missing topic: the serial pass names it
    }
    Some((states, scan))
}

fn scan_wants_topic(files: &[(PathBuf, Plan)], topic: &str) -> bool {
    files.iter().any(|(_, p)| {
        p.chans
            .iter()
            .flatten()
            .any(|c| c.want.is_some() && c.name == topic)
    })
}
