//! A CSV reader for the recording format without per-cell allocation.
//!
//! The whole file is one byte buffer. The header is split once; the body is
//! walked line by line (`memchr` for `\n`) and cell by cell (`,`), and each
//! wanted cell is parsed from its byte slice with `str::parse::<f64>` (the
//! standard library's Eisel–Lemire parser). Columns are preallocated from a
//! line-count estimate. Bodies above [`PARALLEL_MIN_BYTES`] are cut at line
//! boundaries into one chunk per thread and parsed in parallel with
//! `std::thread::scope`; the chunks' columns are then concatenated, so the
//! result does not depend on the number of threads.
//!
//! Accepted: CRLF or LF line endings, a trailing newline or not, blank
//! trailing lines, a UTF-8 byte-order mark, spaces or tabs around a cell.
//! Rejected (each an [`Error::Data`] naming the file, the 1-based line and
//! the column): a cell that is not a finite number (`NaN`, `inf`, empty,
//! text, or a value that overflows to infinity), a row with fewer or more
//! cells than the header, a blank line inside the data, a duplicate column
//! name.

use std::path::Path;

use taskframe_core::error::{Error, Location, Result};

/// Bodies at least this long are parsed in parallel chunks.
pub const PARALLEL_MIN_BYTES: usize = 1 << 20;

/// A CSV file split into its header and its (not yet parsed) body.
#[derive(Debug, Clone)]
pub struct Csv<'a> {
    file: &'a Path,
    header: Vec<String>,
    body: &'a [u8],
}

/// A parsed chunk: its columns and row count, or where it failed.
type ChunkResult = std::result::Result<(Vec<Vec<f64>>, usize), ChunkError>;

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
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let (head, body) = match memchr::memchr(b'\n', bytes) {
            Some(i) => (&bytes[..i], &bytes[i + 1..]),
            None => (bytes, &bytes[bytes.len()..]),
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
        let header: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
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
        // Blank trailing lines (and the final newline, LF or CRLF) are fine.
        let end = body
            .iter()
            .rposition(|b| !matches!(b, b'\n' | b'\r' | b' ' | b'\t'))
            .map_or(0, |i| i + 1);
        Ok(Csv {
            file,
            header,
            body: &body[..end],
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
        let ncols = self.header.len();
        // slot[j] = output index of header column j.
        let mut slot = vec![usize::MAX; ncols];
        for (o, &c) in cols.iter().enumerate() {
            assert!(c < ncols, "column index {c} out of range");
            slot[c] = o;
        }
        if self.body.is_empty() {
            return Ok(vec![Vec::new(); cols.len()]);
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let chunks = split_chunks(self.body, threads, min_chunk_bytes);
        let results: Vec<ChunkResult> = if chunks.len() == 1 {
            vec![parse_chunk(chunks[0], ncols, &slot, cols.len())]
        } else {
            std::thread::scope(|s| {
                let handles: Vec<_> = chunks
                    .iter()
                    .map(|c| {
                        let slot = &slot;
                        s.spawn(move || parse_chunk(c, ncols, slot, cols.len()))
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| h.join().expect("CSV chunk parser panicked"))
                    .collect()
            })
        };
        let mut rows_before = 0usize;
        let mut out: Option<Vec<Vec<f64>>> = None;
        let total: usize = results
            .iter()
            .map(|r| r.as_ref().map_or(0, |(_, n)| *n))
            .sum();
        for r in results {
            match r {
                Ok((columns, rows)) => {
                    rows_before += rows;
                    match &mut out {
                        None => {
                            let mut first = columns;
                            for c in &mut first {
                                c.reserve_exact(total - c.len());
                            }
                            out = Some(first);
                        }
                        Some(o) => {
                            for (dst, src) in o.iter_mut().zip(columns) {
                                dst.extend_from_slice(&src);
                            }
                        }
                    }
                }
                Err(e) => return Err(self.chunk_error(rows_before + e.row, e.kind)),
            }
        }
        Ok(out.unwrap_or_else(|| vec![Vec::new(); cols.len()]))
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

/// Estimated number of lines of `chunk` from the mean length of its first
/// lines, with 5 % margin.
fn estimate_rows(chunk: &[u8]) -> usize {
    let sample = &chunk[..chunk.len().min(8192)];
    let lines = memchr::memchr_iter(b'\n', sample).count().max(1);
    let est = chunk.len() as f64 * lines as f64 / sample.len().max(1) as f64;
    (est * 1.05) as usize + 16
}

/// Parses one finite number from a cell (spaces and tabs around it allowed).
#[inline]
pub fn parse_cell(cell: &[u8]) -> Option<f64> {
    let cell = cell.trim_ascii();
    let s = std::str::from_utf8(cell).ok()?;
    let v: f64 = s.parse().ok()?;
    v.is_finite().then_some(v)
}

/// Parses every row of `chunk`; `slot[j]` is the output index of header
/// column `j` (`usize::MAX`: not wanted).
fn parse_chunk(chunk: &[u8], ncols: usize, slot: &[usize], nout: usize) -> ChunkResult {
    let est = estimate_rows(chunk);
    let mut cols: Vec<Vec<f64>> = (0..nout).map(|_| Vec::with_capacity(est)).collect();
    let mut row = 0usize;
    let mut rest = chunk;
    loop {
        let (line, next) = match memchr::memchr(b'\n', rest) {
            Some(i) => (&rest[..i], Some(&rest[i + 1..])),
            None => (rest, None),
        };
        let line = strip_cr(line);
        if ncols > 1 && line.trim_ascii().is_empty() {
            return Err(ChunkError {
                row,
                kind: ChunkErrorKind::TooFew { found: 0 },
            });
        }
        let mut cells = line.split(|&b| b == b',');
        for (j, &o) in slot.iter().enumerate() {
            let Some(cell) = cells.next() else {
                return Err(ChunkError {
                    row,
                    kind: ChunkErrorKind::TooFew { found: j },
                });
            };
            if o != usize::MAX {
                match parse_cell(cell) {
                    Some(v) => cols[o].push(v),
                    None => {
                        return Err(ChunkError {
                            row,
                            kind: ChunkErrorKind::BadNumber {
                                col: j,
                                text: String::from_utf8_lossy(cell.trim_ascii()).into_owned(),
                            },
                        })
                    }
                }
            }
        }
        if cells.next().is_some() {
            return Err(ChunkError {
                row,
                kind: ChunkErrorKind::TooMany {
                    found: ncols + 1 + cells.count(),
                },
            });
        }
        row += 1;
        match next {
            // A chunk other than the last ends right after its `\n`.
            Some(n) if !n.is_empty() => rest = n,
            _ => break,
        }
    }
    Ok((cols, row))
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
        let (h, v) = parse_all("t, x\r\n0,1.5\r\n1 ,-2e-3\r\n\r\n\n", 1).unwrap();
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
        // Force small chunks through the chunk machinery directly.
        let chunks = split_chunks(body, 4, 1000);
        assert_eq!(chunks.len(), 4);
        let mut joined = vec![Vec::new(); 3];
        for c in chunks {
            let (cols, _) = parse_chunk(c, 3, &[0, 1, 2], 3).unwrap();
            for (d, s) in joined.iter_mut().zip(cols) {
                d.extend(s);
            }
        }
        assert_eq!(joined, one);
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

    #[test]
    fn too_few_cells_and_blank_inner_line() {
        let e = parse_all("t,x,y\n0,1,2\n1,2\n", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:"), "{e}");
        assert!(e.contains("2 cells, fewer than the header's 3"), "{e}");
        let e = parse_all("t,x\n0,1\n\n1,2\n", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:3:"), "{e}");
        assert!(e.contains("empty row"), "{e}");
    }

    #[test]
    fn header_errors() {
        let e = parse_all("", 1).unwrap_err().to_string();
        assert!(e.starts_with("m.csv:1:"), "{e}");
        let e = parse_all("t,x,x\n", 1).unwrap_err().to_string();
        assert!(e.contains("appears twice"), "{e}");
    }
}
