//! A CSV reader for the recording format without per-cell allocation.
//!
//! A file is opened with [`Csv::open`]: the header is read and split once;
//! the body is read [`BLOCK_BYTES`] at a time into one reused buffer and the
//! complete lines of each block are parsed straight onto the ends of the
//! output columns (no buffer as large as the file, no copy of the columns).
//! [`Csv::new`] parses a body already in memory the same way. Each wanted
//! cell is parsed from its bytes by an exact fast path (digits eight at a
//! time, Clinger's exact multiplication or division by a power of ten) or,
//! for anything unusual, by `str::parse::<f64>` (the standard library's
//! Eisel–Lemire parser): the same bits either way. Bodies above
//! [`PARALLEL_MIN_BYTES`] are cut at line boundaries into one range per
//! thread and parsed in parallel with `std::thread::scope`; the result and
//! the error reported do not depend on the number of threads or the block
//! size (tested).
//!
//! Accepted: CRLF or LF line endings, a trailing newline or not, blank
//! trailing lines, a UTF-8 byte-order mark, spaces or tabs around a cell,
//! column names in double quotes (`"fx"`).
//! Rejected (each an [`Error::Data`] naming the file, the 1-based line and
//! the column): a cell that is not a finite number (`NaN`, `inf`, empty,
//! text, or a value that overflows to infinity), a row with fewer or more
//! cells than the header, a blank line inside the data, a duplicate column
//! name.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use taskframe_core::error::{Error, Location, Result};

/// Bodies at least this long are parsed in parallel chunks.
pub const PARALLEL_MIN_BYTES: usize = 1 << 20;

/// Bytes read from the file per block when a file is parsed as it is read
/// ([`Csv::open`]): small enough to stay in the processor's cache between
/// the copy out of the page cache and the parse, and reused for the whole
/// file, so that no buffer as large as the file is allocated and zeroed.
pub const BLOCK_BYTES: usize = 256 << 10;

/// A CSV file split into its header and its (not yet parsed) body.
#[derive(Debug, Clone)]
pub struct Csv<'a> {
    file: &'a Path,
    header: Vec<String>,
    body: Body<'a>,
}

/// Where the body is.
#[derive(Debug, Clone)]
enum Body<'a> {
    /// In memory ([`Csv::new`]).
    Bytes(&'a [u8]),
    /// Bytes `start..end` of the file, read block by block when parsed
    /// ([`Csv::open`]); `end` excludes trailing blank lines.
    File { start: u64, end: u64 },
}

/// A parsed chunk: its row count, or where it failed.
type ChunkResult = std::result::Result<usize, ChunkError>;

/// What went wrong in a chunk, with the chunk-local row index.
#[derive(Debug)]
struct ChunkError {
    row: usize,
    kind: ChunkErrorKind,
}

#[derive(Debug)]
enum ChunkErrorKind {
    /// Row has `found` cells, fewer than the header.
    TooFew { found: usize },
    /// Row has more cells than the header.
    TooMany { found: usize },
    /// Cell of header column `col` is not a finite number.
    BadNumber { col: usize, text: String },
}

impl<'a> Csv<'a> {
    /// Splits `bytes` (the content of `file`) into header and body.
    ///
    /// Errors: an empty file, an empty header, a duplicate column name.
    pub fn new(bytes: &'a [u8], file: &'a Path) -> Result<Csv<'a>> {
        let (header, body_at) = split_header(bytes, file)?;
        let body = &bytes[body_at..];
        // Blank trailing lines (and the final newline, LF or CRLF) are fine.
        let end = body
            .iter()
            .rposition(|b| !is_blank(*b))
            .map_or(0, |i| i + 1);
        Ok(Csv {
            file,
            header,
            body: Body::Bytes(&body[..end]),
        })
    }

    /// Opens `file` and reads its header; the body is read block by block
    /// ([`BLOCK_BYTES`]) when parsed, straight into the columns. The same
    /// checks and results as [`Csv::new`] on the file's content. A missing
    /// file is a data error that says what the file is for (`what`, may be
    /// empty).
    pub fn open(file: &'a Path, what: &str) -> Result<Csv<'a>> {
        let mut f = open_file(file, what)?;
        let io = |e| Error::io(file, e);
        let len = f.metadata().map_err(io)?.len();
        // The header: the first line (read until a newline or the end).
        let mut head = Vec::new();
        let body_at = loop {
            let got = read_block(&mut f, &mut head, 64 << 10).map_err(io)?;
            let text = head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&head);
            if got == 0 || memchr::memchr(b'\n', text).is_some() {
                let (header, at) = split_header(&head, file)?;
                break (header, at as u64);
            }
        };
        let (header, start) = body_at;
        let start = start.min(len);
        // The end of the body: before trailing blank lines.
        let mut end = start;
        let mut window_end = len;
        let mut tail = Vec::new();
        while window_end > start {
            let w0 = window_end.saturating_sub(64 << 10).max(start);
            f.seek(SeekFrom::Start(w0)).map_err(io)?;
            tail.clear();
            read_block(&mut f, &mut tail, (window_end - w0) as usize).map_err(io)?;
            if let Some(i) = tail.iter().rposition(|b| !is_blank(*b)) {
                end = w0 + i as u64 + 1;
                break;
            }
            window_end = w0;
        }
        Ok(Csv {
            file,
            header,
            body: Body::File { start, end },
        })
    }

    /// The column names, in file order (trimmed).
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// The file, for messages.
    pub fn file(&self) -> &Path {
        self.file
    }

    /// Index of column `name`, if present.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|n| n == name)
    }

    /// Index of column `name`, or a "missing column" error at line 1 that
    /// says `why` the column is needed.
    pub fn require(&self, name: &str, why: &str) -> Result<usize> {
        self.index(name).ok_or_else(|| {
            Error::data(
                Location::file(self.file).line(1).key(name),
                format!(
                    "missing column `{name}` ({why}); the header has: {}",
                    self.header.join(", ")
                ),
            )
        })
    }

    /// Location of data row `row` (0-based): line `row + 2` of the file.
    pub fn row_location(&self, row: usize) -> Location {
        Location::file(self.file).line(row + 2)
    }

    /// Parses the columns with header indices `cols` (in that order) from
    /// every data row, in parallel chunks when the body is large.
    ///
    /// `threads` = 0 uses the available parallelism. Returns one vector per
    /// entry of `cols`, all of the same length (the number of data rows).
    pub fn parse(&self, cols: &[usize], threads: usize) -> Result<Vec<Vec<f64>>> {
        self.parse_chunked(cols, threads, PARALLEL_MIN_BYTES)
    }

    /// [`Csv::parse`] with bodies cut into chunks of at least
    /// `min_chunk_bytes` (one per thread at most); the result is the same
    /// for every chunking (tested).
    pub fn parse_chunked(
        &self,
        cols: &[usize],
        threads: usize,
        min_chunk_bytes: usize,
    ) -> Result<Vec<Vec<f64>>> {
        self.parse_blocks(cols, threads, min_chunk_bytes, BLOCK_BYTES)
    }

    /// [`Csv::parse_chunked`] reading a body on disk ([`Csv::open`])
    /// `block_bytes` at a time (a line longer than that grows the buffer);
    /// the result is the same for every block size (tested). A body in
    /// memory ignores `block_bytes`.
    pub fn parse_blocks(
        &self,
        cols: &[usize],
        threads: usize,
        min_chunk_bytes: usize,
        block_bytes: usize,
    ) -> Result<Vec<Vec<f64>>> {
        let ncols = self.header.len();
        // slot[j] = output index of header column j.
        let mut slot = vec![usize::MAX; ncols];
        for (o, &c) in cols.iter().enumerate() {
            assert!(c < ncols, "column index {c} out of range");
            slot[c] = o;
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let body = match self.body {
            Body::Bytes(b) => b,
            Body::File { start, end } => {
                return self.parse_file(
                    (start, end),
                    &slot,
                    cols.len(),
                    (threads, min_chunk_bytes, block_bytes.max(1)),
                )
            }
        };
        if body.is_empty() {
            return Ok(vec![Vec::new(); cols.len()]);
        }
        let chunks = split_chunks(body, threads, min_chunk_bytes);
        // Exact row count per chunk (one row per line), so that every chunk
        // writes straight into its part of the final columns: no growth, no
        // concatenation.
        let rows: Vec<usize> = chunks
            .iter()
            .map(|c| memchr::memchr_iter(b'\n', c).count() + usize::from(c.last() != Some(&b'\n')))
            .collect();
        let total: usize = rows.iter().sum();
        let mut out: Vec<Vec<f64>> = (0..cols.len()).map(|_| vec![0.0; total]).collect();
        // parts[c][o]: chunk c's rows of output column o.
        let mut parts: Vec<Vec<&mut [f64]>> = (0..chunks.len()).map(|_| Vec::new()).collect();
        for col in out.iter_mut() {
            let mut rest: &mut [f64] = col;
            for (c, &n) in rows.iter().enumerate() {
                let (head, tail) = rest.split_at_mut(n);
                parts[c].push(head);
                rest = tail;
            }
        }
        let results: Vec<ChunkResult> = if chunks.len() == 1 {
            vec![parse_chunk(chunks[0], ncols, &slot, &mut parts[0])]
        } else {
            std::thread::scope(|s| {
                let handles: Vec<_> = chunks
                    .iter()
                    .zip(parts.iter_mut())
                    .map(|(c, part)| {
                        let slot = &slot;
                        s.spawn(move || parse_chunk(c, ncols, slot, part))
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("CSV chunk parser panicked"))
                    .collect()
            })
        };
        drop(parts);
        let mut rows_before = 0usize;
        for (r, n) in results.into_iter().zip(&rows) {
            match r {
                Ok(got) => {
                    debug_assert_eq!(got, *n);
                    rows_before += n;
                }
                Err(e) => return Err(self.chunk_error(rows_before + e.row, e.kind)),
            }
        }
        Ok(out)
    }

    /// [`Csv::parse_chunked`] of a body on disk: cut at line boundaries
    /// into ranges of at least `min_chunk_bytes` (one per thread at most),
    /// each read block by block and parsed on its own thread into its own
    /// columns, which are then joined (one range: nothing to join).
    fn parse_file(
        &self,
        (start, end): (u64, u64),
        slot: &[usize],
        nout: usize,
        (threads, min_chunk_bytes, block): (usize, usize, usize),
    ) -> Result<Vec<Vec<f64>>> {
        let io = |e| Error::io(self.file, e);
        if end <= start {
            return Ok(vec![Vec::new(); nout]);
        }
        let len = end - start;
        let n = (threads.max(1) as u64)
            .min(len / min_chunk_bytes.max(1) as u64)
            .max(1);
        let mut bounds = vec![start];
        if n > 1 {
            let mut f = open_file(self.file, "").map_err(|_| {
                Error::io(
                    self.file,
                    std::io::Error::other("the file went away while read"),
                )
            })?;
            for i in 1..n {
                let target = (start + len * i / n).max(bounds[bounds.len() - 1]);
                match next_line_start(&mut f, target, end).map_err(io)? {
                    Some(b) => bounds.push(b),
                    None => break,
                }
            }
        }
        bounds.push(end);
        let ncols = self.header.len();
        let ranges: Vec<(u64, u64)> = bounds.windows(2).map(|w| (w[0], w[1])).collect();
        let results: Vec<std::io::Result<RangeResult>> = if ranges.len() == 1 {
            vec![parse_range(self.file, ranges[0], ncols, slot, nout, block)]
        } else {
            std::thread::scope(|s| {
                let handles: Vec<_> = ranges
                    .iter()
                    .map(|&r| s.spawn(move || parse_range(self.file, r, ncols, slot, nout, block)))
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("CSV range parser panicked"))
                    .collect()
            })
        };
        let mut parts = Vec::with_capacity(results.len());
        let mut rows_before = 0usize;
        for r in results {
            match r.map_err(io)? {
                Ok(part) => {
                    rows_before += part.first().map_or(0, Vec::len);
                    parts.push(part);
                }
                Err(e) => return Err(self.chunk_error(rows_before + e.row, e.kind)),
            }
        }
        let mut parts = parts.into_iter();
        let mut out = parts.next().expect("at least one range");
        for part in parts {
            for (o, p) in out.iter_mut().zip(part) {
                o.extend_from_slice(&p);
            }
        }
        for o in &mut out {
            o.shrink_to_fit();
        }
        Ok(out)
    }

    fn chunk_error(&self, row: usize, kind: ChunkErrorKind) -> Error {
        let n = self.header.len();
        let loc = self.row_location(row);
        match kind {
            ChunkErrorKind::TooFew { found } if found <= 1 && n > 1 => Error::data(
                loc,
                format!(
                    "{} row; expected {n} comma-separated cells as in the header ({})",
                    if found == 0 { "empty" } else { "one-cell" },
                    self.header.join(", ")
                ),
            ),
            ChunkErrorKind::TooFew { found } => Error::data(
                loc,
                format!(
                    "row has {found} cells, fewer than the header's {n} ({}); every row needs one cell per column",
                    self.header.join(", ")
                ),
            ),
            ChunkErrorKind::TooMany { found } => Error::data(
                loc,
                format!(
                    "row has {found} cells, more than the header's {n} ({}); every row needs one cell per column",
                    self.header.join(", ")
                ),
            ),
            ChunkErrorKind::BadNumber { col, text } => {
                let name = &self.header[col];
                let what = if text.is_empty() {
                    "empty cell".to_string()
                } else {
                    match text.parse::<f64>() {
                        Ok(v) if !v.is_finite() => {
                            format!("`{text}` is not a finite number")
                        }
                        _ => format!("`{text}` is not a number"),
                    }
                };
                Error::data(
                    loc.key(name.clone()),
                    format!(
                        "{what} in column `{name}`; expected a finite number in decimal or exponent form (e.g. 1.25, -3e-4)"
                    ),
                )
            }
        }
    }
}

/// Line without its trailing `\r`.
fn strip_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Space, tab, CR or LF: what may trail the last row.
fn is_blank(b: u8) -> bool {
    matches!(b, b'\n' | b'\r' | b' ' | b'\t')
}

/// The header of a file's content (after a UTF-8 byte-order mark, up to the
/// first newline) and where the body starts in `bytes`.
fn split_header(bytes: &[u8], file: &Path) -> Result<(Vec<String>, usize)> {
    let bom = if bytes.starts_with(b"\xEF\xBB\xBF") {
        3
    } else {
        0
    };
    let text = &bytes[bom..];
    let (head, body_at) = match memchr::memchr(b'\n', text) {
        Some(i) => (&text[..i], bom + i + 1),
        None => (text, bytes.len()),
    };
    let head = strip_cr(head);
    let loc = || Location::file(file).line(1);
    let head = std::str::from_utf8(head)
        .map_err(|_| Error::data(loc(), "the header is not valid UTF-8 text"))?;
    if head.trim().is_empty() {
        return Err(Error::data(
            loc(),
            "expected a header of comma-separated column names on line 1 (e.g. `t,x,y,z`), found an empty line",
        ));
    }
    let header: Vec<String> = head
        .split(',')
        .map(|s| {
            let s = s.trim();
            // "name" as some loggers write it
            s.strip_prefix('"')
                .and_then(|s| s.strip_suffix('"'))
                .unwrap_or(s)
                .to_string()
        })
        .collect();
    for (i, n) in header.iter().enumerate() {
        if n.is_empty() {
            continue;
        }
        if let Some(j) = header[..i].iter().position(|m| m == n) {
            return Err(Error::data(
                loc().key(n.clone()),
                format!(
                    "column `{n}` appears twice in the header (columns {} and {}); column names must be unique",
                    j + 1,
                    i + 1
                ),
            ));
        }
    }
    Ok((header, body_at))
}

/// Opens `path` for reading; a missing file is a data error that says what
/// the file is for (`what`, may be empty).
fn open_file(path: &Path, what: &str) -> Result<File> {
    match File::open(path) {
        Ok(f) => Ok(f),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Error::data(
            Location::file(path),
            if what.is_empty() {
                "missing file".to_string()
            } else {
                format!("missing file: {what}")
            },
        )),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Appends up to `max` bytes of `f` to `buf` (fewer only at the end of the
/// file); returns how many.
fn read_block(f: &mut File, buf: &mut Vec<u8>, max: usize) -> std::io::Result<usize> {
    let n = (&mut *f).take(max as u64).read_to_end(buf)?;
    Ok(n)
}

/// The offset just after the first `\n` at or after `at`, if that is
/// before `end`.
fn next_line_start(f: &mut File, at: u64, end: u64) -> std::io::Result<Option<u64>> {
    f.seek(SeekFrom::Start(at))?;
    let mut buf = Vec::new();
    let mut pos = at;
    while pos < end {
        buf.clear();
        let got = read_block(f, &mut buf, 4096.min((end - pos) as usize))?;
        if got == 0 {
            break;
        }
        if let Some(k) = memchr::memchr(b'\n', &buf) {
            let b = pos + k as u64 + 1;
            return Ok((b < end).then_some(b));
        }
        pos += got as u64;
    }
    Ok(None)
}

/// A parsed range: its columns, or where it failed (row within the range).
type RangeResult = std::result::Result<Vec<Vec<f64>>, ChunkError>;

/// Parses the rows in bytes `start..end` of `path` (a range that starts at
/// a line and ends after a `\n` or at the body's end), reading
/// `block` bytes ([`BLOCK_BYTES`]) at a time into one reused buffer and parsing the
/// complete lines of each block ([`parse_chunk`]) straight onto the ends of
/// the output columns. After the first block the columns reserve room for
/// the rows the whole range holds at that block's bytes per row (and a
/// tenth more), so that they are allocated once in the usual case; a range
/// with longer rows further on grows them as usual.
fn parse_range(
    path: &Path,
    (start, end): (u64, u64),
    ncols: usize,
    slot: &[usize],
    nout: usize,
    block: usize,
) -> std::io::Result<RangeResult> {
    let mut f = File::open(path)?;
    f.seek(SeekFrom::Start(start))?;
    let mut f = f.take(end - start);
    let total = (end - start) as f64;
    let mut out: Vec<Vec<f64>> = vec![Vec::new(); nout];
    let mut buf = vec![0u8; block];
    let mut have = 0usize;
    let mut rows = 0usize;
    loop {
        if have == buf.len() {
            // A line longer than the buffer: make room for the rest.
            buf.resize(buf.len() * 2, 0);
        }
        let got = f.read(&mut buf[have..])?;
        have += got;
        let eof = got == 0;
        let cut = if eof {
            have
        } else {
            match memchr::memrchr(b'\n', &buf[..have]) {
                Some(i) => i + 1,
                None => continue,
            }
        };
        if cut > 0 {
            let block = &buf[..cut];
            let n = memchr::memchr_iter(b'\n', block).count()
                + usize::from(block.last() != Some(&b'\n'));
            if rows == 0 {
                let rows_est = (total / cut as f64 * n as f64 * 1.1) as usize + 64;
                out.iter_mut().for_each(|c| c.reserve(rows_est));
            }
            let mut parts: Vec<&mut [f64]> = out
                .iter_mut()
                .map(|c| {
                    let at = c.len();
                    c.resize(at + n, 0.0);
                    &mut c[at..]
                })
                .collect();
            if let Err(e) = parse_chunk(block, ncols, slot, &mut parts) {
                return Ok(Err(ChunkError {
                    row: rows + e.row,
                    kind: e.kind,
                }));
            }
            rows += n;
            buf.copy_within(cut..have, 0);
            have -= cut;
        }
        if eof {
            return Ok(Ok(out));
        }
    }
}

/// Cuts `body` into up to `threads` pieces, each ending after a `\n` (the
/// last at the end of `body`); one piece when `body` is short.
fn split_chunks(body: &[u8], threads: usize, min_bytes: usize) -> Vec<&[u8]> {
    let n = threads.max(1).min(body.len() / min_bytes.max(1)).max(1);
    let mut out = Vec::with_capacity(n);
    let mut start = 0;
    for i in 1..n {
        let target = (body.len() * i / n).max(start);
        match memchr::memchr(b'\n', &body[target..]) {
            Some(k) if target + k + 1 < body.len() => {
                out.push(&body[start..target + k + 1]);
                start = target + k + 1;
            }
            _ => break,
        }
    }
    out.push(&body[start..]);
    out
}

/// Parses one finite number from a cell (spaces and tabs around it allowed).
#[inline]
pub fn parse_cell(cell: &[u8]) -> Option<f64> {
    let cell = cell.trim_ascii();
    let s = std::str::from_utf8(cell).ok()?;
    let v: f64 = s.parse().ok()?;
    v.is_finite().then_some(v)
}

/// Powers of ten exactly representable as f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Exact fast path for the usual cell `[-+]digits[.digits][(e|E)[-+]digits]`
/// starting at `b[pos]`: returns the value and the index just past the
/// number. Only taken when the decimal mantissa `m` has at most 19 digits,
/// `m ≤ 2^53` and the decimal exponent `e` has `|e| ≤ 22`; then `m` and
/// `10^|e|` are exact doubles and one IEEE multiplication or division
/// gives the correctly rounded result (Clinger 1990, "How to read floating
/// point numbers accurately", the fast path), the same bits as
/// `str::parse`. Anything else returns `None` and goes to `str::parse`.
#[inline]
fn fast_number(b: &[u8], mut pos: usize) -> Option<(f64, usize)> {
    let n = b.len();
    // Sign without a branch (random signs would mispredict every cell).
    let first = *b.get(pos)?;
    let neg = first == b'-';
    pos += usize::from(neg | (first == b'+'));
    let mut m: u64 = 0;
    let int_start = pos;
    pos = digit_run(b, pos, &mut m);
    let mut digits = pos - int_start;
    let mut e: i32 = 0;
    if pos < n && b[pos] == b'.' {
        pos += 1;
        let frac_start = pos;
        pos = digit_run(b, pos, &mut m);
        let frac = pos - frac_start;
        digits += frac;
        e = -(frac as i32);
    }
    if digits == 0 || digits > 19 || m > (1u64 << 53) {
        return None;
    }
    if pos < n && (b[pos] | 0x20) == b'e' {
        pos += 1;
        let mut eneg = false;
        if pos < n && (b[pos] == b'-' || b[pos] == b'+') {
            eneg = b[pos] == b'-';
            pos += 1;
        }
        let exp_start = pos;
        let mut x: i32 = 0;
        while pos < n && b[pos].is_ascii_digit() && pos - exp_start < 4 {
            x = x * 10 + i32::from(b[pos] - b'0');
            pos += 1;
        }
        if pos == exp_start || (pos < n && b[pos].is_ascii_digit()) {
            return None;
        }
        e += if eneg { -x } else { x };
    }
    let v = m as f64;
    let v = match e {
        0 => v,
        1..=22 => v * POW10[e as usize],
        -22..=-1 => v / POW10[(-e) as usize],
        _ => return None,
    };
    Some((f64::from_bits(v.to_bits() | (u64::from(neg) << 63)), pos))
}

/// Positions (0..=8) of the first byte of the little-endian word `v`
/// that is not an ASCII digit (8: all eight are digits), and `v` with the
/// digits mapped to 0..=9 (`v ^ 0x30…`). A byte is a digit iff
/// `x = byte ^ 0x30 ≤ 9`, i.e. neither `x` nor `x + 0x76` has its high
/// bit set; carries of `x + 0x76` only reach bytes after the first
/// non-digit (the SWAR test of Lemire's fast_float).
#[inline(always)]
fn first_non_digit(v: u64) -> (usize, u64) {
    let x = v ^ 0x3030_3030_3030_3030;
    let non_digit = (x.wrapping_add(0x7676_7676_7676_7676) | x) & 0x8080_8080_8080_8080;
    ((non_digit.trailing_zeros() / 8) as usize, x)
}

/// The value of the eight decimal digits (0..=9 each) in the bytes of
/// `d`, the first (most significant) in the lowest byte: three SWAR
/// multiply-and-shift steps (Lemire's `parse_eight_digits_unrolled`).
#[inline(always)]
fn eight_digits(d: u64) -> u64 {
    let d = (d.wrapping_mul(10) + (d >> 8)) & 0x00FF_00FF_00FF_00FF;
    let d = (d.wrapping_mul(1 + (100 << 16)) >> 16) & 0x0000_FFFF_0000_FFFF;
    d.wrapping_mul(1 + (10_000 << 32)) >> 32
}

/// The usual short cell `[-+]i[.f]` followed by `,` or `\n`, with at most
/// eight digits in all (`i` up to 7, `f` up to 7 digits, at least one
/// digit), read from two 8-byte words: returns the value and the index of
/// the separator, or `None` (anything else, or fewer than 17 bytes left
/// after the sign: the caller then takes [`fast_number`]). The digits `if`
/// form one integer `m < 10^8` (one SWAR combination of the int and the
/// fraction digits placed side by side in one word) and the value is
/// `m / 10^len(f)`: `m` and `10^k` (k ≤ 7) are exact doubles, so the one
/// IEEE division is the correctly rounded result (Clinger's fast path,
/// as in [`fast_number`]): the same bits as `str::parse`.
#[inline(always)]
fn short_number(b: &[u8], pos: usize) -> Option<(f64, usize)> {
    let first = *b.get(pos)?;
    let neg = first == b'-';
    let p = pos + usize::from(neg | (first == b'+'));
    let w1 = u64::from_le_bytes(b.get(p..p + 8)?.try_into().expect("eight bytes"));
    let (k1, x1) = first_non_digit(w1);
    if k1 == 8 {
        return None;
    }
    let after_int = (w1 >> (8 * k1)) as u8;
    let (k2, x2, sep_at, sep) = if after_int == b'.' {
        let q = p + k1 + 1;
        let w2 = u64::from_le_bytes(b.get(q..q + 8)?.try_into().expect("eight bytes"));
        let (k2, x2) = first_non_digit(w2);
        if k2 == 8 {
            return None;
        }
        (k2, x2, q + k2, (w2 >> (8 * k2)) as u8)
    } else {
        (0, 0, p + k1, after_int)
    };
    let digits = k1 + k2;
    if digits == 0 || digits > 8 || !(sep == b',' || sep == b'\n') {
        return None;
    }
    // The int digits (the low k1 bytes of x1) then the fraction digits
    // (the low k2 bytes of x2) as the last `digits` bytes of one word.
    let int = (x1 & ((1u64 << (8 * k1)) - 1)) << (8 * (8 - digits));
    let frac = (x2 << (8 * (7 - k2))) << 8;
    let m = eight_digits(int | frac);
    let v = m as f64 / POW10[k2];
    Some((f64::from_bits(v.to_bits() | (u64::from(neg) << 63)), sep_at))
}

/// `10^k` for k = 0..=8.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// Reads the run of ASCII digits at `b[pos..]` into `m` (`m = 10 m + d`
/// per digit, wrapping: callers reject more than 19 digits) and returns
/// the index after the run. Eight bytes at a time where eight are left:
/// the digits of a little-endian word are found and combined with the
/// SWAR steps of Lemire's fast_float (`parse_eight_digits_unrolled`).
#[inline]
fn digit_run(b: &[u8], mut pos: usize, m: &mut u64) -> usize {
    const LOW: u64 = 0x3030_3030_3030_3030;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    while let Some(word) = b.get(pos..pos + 8) {
        let v = u64::from_le_bytes(word.try_into().expect("eight bytes"));
        let x = v ^ LOW; // digits become 0..=9
                         // High bit of a byte set where the byte is not a digit (≥ 10);
                         // carries only reach later bytes, past the first non-digit.
        let non_digit = (x.wrapping_add(0x7676_7676_7676_7676) | x) & HIGH;
        let k = (non_digit.trailing_zeros() / 8) as usize;
        if k == 0 {
            return pos;
        }
        // Keep the first k digits, as the last k bytes of an 8-digit number.
        let mut d = if k == 8 { x } else { x << (8 * (8 - k)) };
        d = (d.wrapping_mul(10) + (d >> 8)) & 0x00FF_00FF_00FF_00FF;
        d = (d.wrapping_mul(1 + (100 << 16)) >> 16) & 0x0000_FFFF_0000_FFFF;
        d = d.wrapping_mul(1 + (10_000 << 32)) >> 32;
        *m = m.wrapping_mul(POW10_U64[k]).wrapping_add(d);
        pos += k;
        if k < 8 {
            return pos;
        }
    }
    while pos < b.len() && b[pos].is_ascii_digit() {
        *m = m.wrapping_mul(10).wrapping_add(u64::from(b[pos] - b'0'));
        pos += 1;
    }
    pos
}

/// Index of the next `,` or `\n` at or after `pos` (or `b.len()`).
#[inline]
fn cell_end(b: &[u8], pos: usize) -> usize {
    memchr::memchr2(b',', b'\n', &b[pos..]).map_or(b.len(), |k| pos + k)
}

/// Parses every row of `chunk` in one pass over its bytes into
/// `cols[o][row]`; `slot[j]` is the output index of header column `j`
/// (`usize::MAX`: not wanted). Each output slice has one entry per line of
/// the chunk.
fn parse_chunk(chunk: &[u8], ncols: usize, slot: &[usize], cols: &mut [&mut [f64]]) -> ChunkResult {
    let b = chunk;
    let len = b.len();
    let mut row = 0usize;
    let mut pos = 0usize;
    let err = |row, kind| Err(ChunkError { row, kind });
    while pos < len {
        if ncols > 1 && (b[pos] == b'\n' || b[pos] == b'\r') {
            return err(row, ChunkErrorKind::TooFew { found: 0 });
        }
        for (j, &o) in slot.iter().enumerate() {
            if o != usize::MAX {
                let fast = short_number(b, pos).or_else(|| {
                    fast_number(b, pos).filter(|&(_, end)| {
                        end == len
                            || match b[end] {
                                b',' | b'\n' => true,
                                b'\r' => end + 1 == len || b[end + 1] == b'\n',
                                _ => false,
                            }
                    })
                });
                match fast {
                    Some((v, end)) => {
                        cols[o][row] = v;
                        pos = end;
                    }
                    None => {
                        let end = cell_end(b, pos);
                        let mut cell = &b[pos..end];
                        if end == len || b[end] == b'\n' {
                            cell = strip_cr(cell);
                        }
                        match parse_cell(cell) {
                            Some(v) => cols[o][row] = v,
                            None => {
                                return err(
                                    row,
                                    ChunkErrorKind::BadNumber {
                                        col: j,
                                        text: String::from_utf8_lossy(cell.trim_ascii())
                                            .into_owned(),
                                    },
                                )
                            }
                        }
                        pos = end;
                    }
                }
            } else {
                pos = cell_end(b, pos);
            }
            if j + 1 < ncols {
                if pos < len && b[pos] == b',' {
                    pos += 1;
                } else {
                    return err(row, ChunkErrorKind::TooFew { found: j + 1 });
                }
            }
        }
        // End of the row: `\r`? then `\n` or the end of the chunk.
        if pos < len && b[pos] == b'\r' && (pos + 1 == len || b[pos + 1] == b'\n') {
            pos += 1;
        }
        if pos < len {
            if b[pos] == b',' {
                let line_end = memchr::memchr(b'\n', &b[pos..]).map_or(len, |k| pos + k);
                let extra = memchr::memchr_iter(b',', &b[pos..line_end]).count();
                return err(
                    row,
                    ChunkErrorKind::TooMany {
                        found: ncols + extra,
                    },
                );
            }
            debug_assert_eq!(b[pos], b'\n');
            pos += 1;
        }
        row += 1;
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_all(text: &str, threads: usize) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
        let p = Path::new("m.csv");
        let csv = Csv::new(text.as_bytes(), p)?;
        let cols: Vec<usize> = (0..csv.header().len()).collect();
        let v = csv.parse(&cols, threads)?;
        Ok((csv.header().to_vec(), v))
    }

    #[test]
    fn basic_crlf_and_trailing_blank_lines() {
        let (h, v) = parse_all("t, \"x\"\r\n0,1.5\r\n1 ,-2e-3\r\n\r\n\n", 1).unwrap();
        assert_eq!(h, ["t", "x"]);
        assert_eq!(v, vec![vec![0.0, 1.0], vec![1.5, -2e-3]]);
        let (_, v) = parse_all("t,x\n0,1\n1,2", 1).unwrap();
        assert_eq!(v[1], [1.0, 2.0]);
    }

    #[test]
    fn chunks_split_at_lines_and_agree() {
        let mut s = String::from("t,a,b\n");
        for k in 0..5000 {
            s.push_str(&format!("{k},{},{}\n", k as f64 * 0.1, -(k as f64)));
        }
        let body_start = s.find('\n').unwrap() + 1;
        let body = &s.as_bytes()[body_start..];
        for n in 1..6 {
            let chunks = split_chunks(body, n, 1000);
            assert_eq!(chunks.iter().map(|c| c.len()).sum::<usize>(), body.len());
            for c in &chunks[..chunks.len() - 1] {
                assert_eq!(*c.last().unwrap(), b'\n');
            }
        }
        let csv = Csv::new(s.as_bytes(), Path::new("a.csv")).unwrap();
        let one = csv.parse(&[0, 1, 2], 1).unwrap();
        let rows: usize = one[0].len();
        assert_eq!(rows, 5000);
        // Small chunks through the parallel path give the same columns.
        for threads in 2..6 {
            assert_eq!(csv.parse_chunked(&[0, 1, 2], threads, 1000).unwrap(), one);
        }
        // An error in a later chunk has its line in the whole file.
        let bad = s.replace("\n4000,", "\n4000,x");
        let csv = Csv::new(bad.as_bytes(), Path::new("a.csv")).unwrap();
        let e = csv
            .parse_chunked(&[0, 1, 2], 4, 1000)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("a.csv:4002 "), "{e}");
    }

    #[test]
    fn bad_cells_name_line_and_column() {
        for (cell, what) in [
            ("NaN", "not a finite number"),
            ("inf", "not a finite number"),
            ("-Infinity", "not a finite number"),
            ("1e999", "not a finite number"),
            ("", "empty cell"),
            ("abc", "`abc` is not a number"),
            ("1,5", "more than the header"),
        ] {
            let text = format!("t,x\n0,1\n1,{cell}\n");
            let e = parse_all(&text, 1).unwrap_err().to_string();
            assert!(e.starts_with("m.csv:3"), "{cell}: {e}");
            assert!(e.contains(what), "{cell}: {e}");
        }
    }

    /// A file with `rows` data rows of `t,a,b` (row `k`: `k`, `k/8`,
    /// `-k/1000`, the latter with more digits from row 2000 on, so that
    /// later blocks hold more rows' bytes than the first predicts), the
    /// cell of `a` in row `bad` (if any) replaced by `bad_text`.
    fn block_test_file(rows: usize, bad: Option<(usize, &str)>) -> Vec<u8> {
        let mut s = String::from("t,a,b\n");
        for k in 0..rows {
            let a = match bad {
                Some((r, text)) if r == k => text.to_string(),
                _ => format!("{}", k as f64 / 8.0),
            };
            let b = if k < 2000 {
                format!("{:.3}", -(k as f64) / 1000.0)
            } else {
                format!("{:.9}", -(k as f64) / 1000.0 - 1e-9)
            };
            s.push_str(&format!("{k},{a},{b}\n"));
        }
        s.into_bytes()
    }

    #[test]
    fn blocks_equal_the_body_in_memory() {
        // The file read block by block (each block's rows parsed onto the
        // ends of the columns) against the body in memory (exact slices):
        // the same bits for every block size and thread count, with rows
        // growing past the first block's estimate; a bad cell in a later
        // block is named with its line and column whatever the block size.
        let dir = std::env::temp_dir().join(format!("tf-csv-blocks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("b.csv");
        let text = block_test_file(5000, None);
        std::fs::write(&path, &text).unwrap();
        let mem = Csv::new(&text, &path)
            .unwrap()
            .parse(&[0, 1, 2], 1)
            .unwrap();
        assert_eq!(mem[0].len(), 5000);
        assert_eq!(mem[1][4999], 4999.0 / 8.0);
        assert_eq!(mem[2][1999], -1.999);
        let bits = |v: &[Vec<f64>]| -> Vec<Vec<u64>> {
            v.iter()
                .map(|c| c.iter().map(|x| x.to_bits()).collect())
                .collect()
        };
        for block in [1, 7, 64, 300, 4096, 1 << 20] {
            for threads in [1, 2, 3] {
                let file = Csv::open(&path, "").unwrap();
                let got = file.parse_blocks(&[2, 0, 1], threads, 1000, block).unwrap();
                let want = [mem[2].clone(), mem[0].clone(), mem[1].clone()];
                assert_eq!(bits(&got), bits(&want), "block {block}, threads {threads}");
                // One column only (the others skipped).
                let got = file.parse_blocks(&[1], threads, 1000, block).unwrap();
                assert_eq!(
                    bits(&got),
                    bits(&mem[1..2]),
                    "block {block}, threads {threads}"
                );
            }
        }
        for (bad, text, what) in [
            (4321, "x1", "`x1` is not a number in column `a`"),
            (2500, "", "empty cell in column `a`"),
            (
                4999,
                "1e999",
                "`1e999` is not a finite number in column `a`",
            ),
        ] {
            std::fs::write(&path, block_test_file(5000, Some((bad, text)))).unwrap();
            for block in [5, 300, 4096] {
                for threads in [1, 2] {
                    let e = Csv::open(&path, "")
                        .unwrap()
                        .parse_blocks(&[0, 1, 2], threads, 1000, block)
                        .unwrap_err()
                        .to_string();
                    let at = format!("b.csv:{}", bad + 2);
                    assert!(e.contains(&at), "{block} {threads}: {e}");
                    assert!(e.contains(what), "{block} {threads}: {e}");
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn too_few_cells_and_blank_inner_line() {
        let e = parse_all("t,x,y\n0,1,2\n1,2\n", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:"), "{e}");
        assert!(e.contains("2 cells, fewer than the header's 3"), "{e}");
        let e = parse_all("t,x\n0,1\n\n1,2\n", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:"), "{e}");
        assert!(e.contains("empty row"), "{e}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]
        /// The fast path gives exactly `str::parse`'s bits, or defers.
        #[test]
        fn fast_path_equals_std(
            sign in "[-+]?",
            int in "[0-9]{0,12}",
            frac in proptest::option::of("[0-9]{0,12}"),
            exp in proptest::option::of("[eE][-+]?[0-9]{1,3}"),
            end in proptest::sample::select(vec!["", ",", "\n", "\r\n"]),
        ) {
            let num = format!(
                "{sign}{int}{}{}",
                frac.map(|f| format!(".{f}")).unwrap_or_default(),
                exp.unwrap_or_default()
            );
            // Bytes after the number, so that the 8-byte path runs too.
            let text = format!("{num}{end}x1234567");
            let std = num.parse::<f64>().ok();
            if let Some((v, e)) = fast_number(text.as_bytes(), 0) {
                proptest::prop_assert_eq!(e, num.len());
                proptest::prop_assert_eq!(Some(v.to_bits()), std.map(f64::to_bits), "{}", num);
            }
            // Through a whole file either way:
            let file = format!("t,a\n0,{num}\n1,12345678.25\n");
            let csv = Csv::new(file.as_bytes(), Path::new("f.csv")).unwrap();
            let got = csv.parse(&[1], 1);
            match std.filter(|v| v.is_finite()) {
                Some(v) => proptest::prop_assert_eq!(got.unwrap()[0][0].to_bits(), v.to_bits()),
                None => proptest::prop_assert!(got.is_err()),
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(4000))]
        /// The short-cell path gives exactly `str::parse`'s bits and the
        /// separator's index, or defers; it takes every `[-+]i[.f]` cell
        /// of one to eight digits (at most seven on either side) followed
        /// by `,` or `\n` with 16 more bytes after the sign.
        #[test]
        fn short_path_equals_std(
            sign in "[-+]?",
            int in "[0-9]{0,9}",
            frac in proptest::option::of("[0-9]{0,9}"),
            end in proptest::sample::select(vec![",", "\n", "\r\n", "e1", "E-2", " ", "x", ";"]),
            tail in "[-,.0-9\n]{0,17}",
        ) {
            let num = format!("{sign}{int}{}", frac.as_ref().map(|f| format!(".{f}")).unwrap_or_default());
            let text = format!("{num}{end}{tail}");
            let b = text.as_bytes();
            let digits = int.len() + frac.as_ref().map_or(0, String::len);
            let taken = (1..=8).contains(&digits)
                && int.len() <= 7
                && frac.as_ref().is_none_or(|f| f.len() <= 7)
                && (end == "," || end == "\n")
                && b.len() >= sign.len() + 8
                && (frac.is_none() || b.len() >= sign.len() + int.len() + 1 + 8);
            match short_number(b, 0) {
                Some((v, at)) => {
                    proptest::prop_assert_eq!(at, num.len(), "{:?}", text);
                    let std = num.parse::<f64>();
                    proptest::prop_assert_eq!(Some(v.to_bits()), std.ok().map(f64::to_bits), "{:?}", text);
                }
                None => proptest::prop_assert!(!taken, "deferred {:?}", text),
            }
        }
    }

    /// Every length of the int and fraction parts the short path takes,
    /// with each digit 0–9 in each place, both signs and both separators,
    /// against `str::parse` bit for bit; and what it must leave to the
    /// general path.
    #[test]
    fn short_path_every_shape() {
        let mut taken = 0;
        for k1 in 0..=7usize {
            for k2 in [
                None,
                Some(0),
                Some(1),
                Some(2),
                Some(3),
                Some(4),
                Some(5),
                Some(6),
                Some(7),
            ] {
                for d in 0..10u8 {
                    for sign in ["", "-", "+"] {
                        for sep in [",", "\n"] {
                            let digit = |i: usize| char::from(b'0' + (d + i as u8 * 7) % 10);
                            let int: String = (0..k1).map(digit).collect();
                            let frac: Option<String> =
                                k2.map(|k| (0..k).map(|i| digit(i + 3)).collect());
                            let num = format!(
                                "{sign}{int}{}",
                                frac.as_ref().map(|f| format!(".{f}")).unwrap_or_default()
                            );
                            let text = format!("{num}{sep}1234567890123456,");
                            let digits = k1 + k2.unwrap_or(0);
                            match short_number(text.as_bytes(), 0) {
                                Some((v, at)) => {
                                    assert_eq!(at, num.len(), "{text:?}");
                                    assert_eq!(
                                        v.to_bits(),
                                        num.parse::<f64>().unwrap().to_bits(),
                                        "{text:?}"
                                    );
                                    taken += 1;
                                }
                                None => assert!(digits == 0 || digits > 8, "deferred {text:?}"),
                            }
                        }
                    }
                }
            }
        }
        // 49 shapes of one to eight digits, 10 digit patterns, 3 signs, 2 ends.
        assert_eq!(taken, 2940);
        for s in [
            "1.5e3,0000000000000000",
            "1.5\r\n00000000000000",
            "1.5 ,000000000000000",
            "12345678.5,00000000000",
            "1.23456789,0000000000",
            "00000000,000000000000",
            ".,000000000000000000",
            "-,000000000000000000",
            "--1,0000000000000000",
            " 1.5,000000000000000",
            "1.5.3,00000000000000",
            "1.5",
            "1.5,0",
        ] {
            assert!(short_number(s.as_bytes(), 0).is_none(), "{s:?}");
        }
        // -0 keeps its sign, as str::parse does.
        let (v, _) = short_number(b"-0.000,12345678901234", 0).unwrap();
        assert_eq!(v.to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn fast_path_examples() {
        for (s, v) in [
            ("0", 0.0f64),
            ("-0", -0.0),
            ("1.5", 1.5),
            ("-2.25e2", -225.0),
            ("3E-3", 3e-3),
            ("+7.", 7.0),
            (".5", 0.5),
            ("9007199254740992", 9007199254740992.0),
        ] {
            let (x, e) = fast_number(s.as_bytes(), 0).unwrap();
            assert_eq!(x.to_bits(), v.to_bits(), "{s}");
            assert_eq!(e, s.len());
        }
        for s in [
            "",
            ".",
            "-",
            "1e",
            "e5",
            "12345678901234567890",
            "1e23",
            "9007199254740993",
        ] {
            assert!(fast_number(s.as_bytes(), 0).is_none(), "{s}");
        }
    }

    /// Cells as recorders write them and as they go wrong: fixed
    /// decimals, shortest round-trip and exponent forms of any double,
    /// random digit strings (up to 22 digits on each side of the point,
    /// exponents up to 4 digits), and hand-picked edge cases.
    fn cell_strategy() -> impl proptest::strategy::Strategy<Value = String> {
        use proptest::prelude::*;
        prop_oneof![
            8 => (-1e6f64..1e6).prop_map(|v| format!("{v:.6}")),
            4 => (-1e3f64..1e3).prop_map(|v| format!("{v}")),
            2 => any::<f64>().prop_map(|v| format!("{v:e}")),
            2 => any::<f64>().prop_map(|v| format!("{v}")),
            3 => "[-+]?[0-9]{0,22}(\\.[0-9]{0,22})?([eE][-+]?[0-9]{1,4})?",
            1 => proptest::sample::select(vec![
                "", " 1.5", "2.5 ", "\t3", "nan", "NaN", "inf", "-inf", "infinity", "1e999",
                "abc", "1.2.3", "--1", "0x10", "1e", ".", "-", "\r", "1\r", "\"1\"",
                "9007199254740993", "9007199254740992.5", "12345678901234567890", "1e-400",
                "0.1e23", "1_0", "4.9e-324", "2.2250738585072014e-308", "1.7976931348623157e308",
                "1e22", "1e-22", "123456789012345678e-5", "-0.0", "+.5e+1",
            ])
            .prop_map(str::to_string),
        ]
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]
        /// Any decimal text in a table reads as `str::parse` reads it (the
        /// same bits) after trimming ASCII blanks, or is an error naming
        /// its line when that is not a finite number; in any column, next
        /// to any neighbour, with LF or CRLF line ends.
        #[test]
        fn cells_read_as_std_parse(
            cell in cell_strategy(),
            left in cell_strategy(),
            crlf in proptest::bool::ANY,
        ) {
            let nl = if crlf { "\r\n" } else { "\n" };
            let file = format!("t,a,b{nl}0,{cell},1.25{nl}1,-2.5,{cell}{nl}2,{left},{cell}");
            let csv = Csv::new(file.as_bytes(), Path::new("f.csv")).unwrap();
            let got = csv.parse(&[1, 2], 1);
            let read = |s: &str| s.trim_ascii().parse::<f64>().ok().filter(|v| v.is_finite());
            match (read(&cell), read(&left)) {
                (Some(v), Some(l)) => {
                    let got = got.unwrap();
                    proptest::prop_assert_eq!(got[0][0].to_bits(), v.to_bits());
                    proptest::prop_assert_eq!(got[1][1].to_bits(), v.to_bits());
                    proptest::prop_assert_eq!(got[1][2].to_bits(), v.to_bits());
                    proptest::prop_assert_eq!(got[0][2].to_bits(), l.to_bits());
                }
                (None, _) => {
                    let e = got.unwrap_err().to_string();
                    proptest::prop_assert!(e.starts_with("f.csv:2"), "{}", e);
                }
                (Some(_), None) => {
                    let e = got.unwrap_err().to_string();
                    proptest::prop_assert!(e.starts_with("f.csv:4"), "{}", e);
                }
            }
        }
    }

    #[test]
    fn header_errors() {
        let e = parse_all("", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:1:"), "{e}");
        let e = parse_all("t,x,x\n", 1).unwrap_err().to_string();
        assert!(e.contains("appears twice"), "{e}");
    }
}
