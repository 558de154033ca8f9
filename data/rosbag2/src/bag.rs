//! The container: a rosbag2 directory (`metadata.yaml` + MCAP files) or a
//! single `.mcap` file, read with the `mcap` crate (chunks compressed with
//! zstd or lz4, or none). Messages are handed to a callback in file order,
//! with their topic's index and their 0-based index within the topic.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use taskframe_core::error::{Error, Location, Result};

/// An opened bag: its files and starting time.
#[derive(Debug, Clone)]
pub struct Bag {
    /// The path as given (a directory or an `.mcap` file); errors name it.
    pub path: PathBuf,
    /// The MCAP files, in the order they were recorded.
    pub files: Vec<PathBuf>,
    /// `starting_time` of `metadata.yaml` (ns since the epoch), if any.
    pub metadata_start_ns: Option<i64>,
    /// Message counts per topic that `metadata.yaml` declares (a hint for
    /// reserving memory, never trusted for anything else).
    pub declared_counts: Vec<(String, u64)>,
}

#[derive(Deserialize)]
struct MetadataFile {
    rosbag2_bagfile_information: Metadata,
}

#[derive(Deserialize)]
struct Metadata {
    storage_identifier: String,
    #[serde(default)]
    relative_file_paths: Vec<String>,
    starting_time: Option<StartingTime>,
    #[serde(default)]
    compression_format: Option<String>,
    #[serde(default)]
    compression_mode: Option<String>,
    #[serde(default)]
    topics_with_message_count: Vec<TopicCount>,
}

#[derive(Deserialize)]
struct TopicCount {
    #[serde(default)]
    message_count: u64,
    topic_metadata: TopicName,
}

#[derive(Deserialize)]
struct TopicName {
    name: String,
}

#[derive(Deserialize)]
struct StartingTime {
    nanoseconds_since_epoch: i64,
}

/// A topic of the bag: name, message type (schema name) and how many
/// messages it has.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name.
    pub topic: String,
    /// Message type, e.g. `geometry_msgs/msg/PoseStamped`.
    pub ty: String,
    /// Message encoding (`cdr` for ROS 2).
    pub encoding: String,
    /// Messages read.
    pub count: usize,
}

/// A topic the reader wants, with the types it accepts.
#[derive(Debug, Clone)]
pub struct Want {
    /// Topic name.
    pub topic: String,
    /// What it is for (for messages: `pose`, `wrench`, …).
    pub role: &'static str,
    /// Accepted message types.
    pub types: &'static [&'static str],
}

/// What one pass over a bag found.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Every topic, in order of first appearance.
    pub topics: Vec<TopicInfo>,
    /// The smallest log time of any message (ns), if any.
    pub min_log_ns: Option<i64>,
    /// Per wanted topic: the type found.
    pub wanted_types: Vec<Option<String>>,
}

impl Bag {
    /// The message count `metadata.yaml` declares for `topic`, bounded by
    /// what the files could hold (16 bytes a message), for reserving.
    pub fn count_hint(&self, topic: &str) -> usize {
        let bytes: u64 = self
            .files
            .iter()
            .filter_map(|f| std::fs::metadata(f).ok())
            .map(|m| m.len())
            .sum();
        self.declared_counts
            .iter()
            .find(|(t, _)| t == topic)
            .map_or(0, |(_, n)| (*n).min(bytes / 16) as usize)
    }

    /// Opens `path`: a rosbag2 directory with `metadata.yaml` (MCAP
    /// storage), or one `.mcap` file.
    pub fn open(path: &Path) -> Result<Bag> {
        if path.is_dir() {
            let meta = path.join("metadata.yaml");
            let text = match std::fs::read_to_string(&meta) {
                Ok(t) => t,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Err(Error::data(
                        Location::file(&meta),
                        "missing file: a rosbag2 directory needs metadata.yaml (as `ros2 bag record` writes it)",
                    ))
                }
                Err(e) => return Err(Error::io(&meta, e)),
            };
            let m: MetadataFile = serde_yaml_ng::from_str(&text).map_err(|e| {
                let mut loc = Location::file(&meta);
                if let Some(l) = e.location() {
                    loc = loc.line(l.line());
                }
                Error::data(loc, format!("not a rosbag2 metadata file: {e}"))
            })?;
            let m = m.rosbag2_bagfile_information;
            if m.storage_identifier != "mcap" {
                return Err(Error::data(
                    Location::file(&meta).key("storage_identifier"),
                    format!(
                        "storage `{}`; only MCAP bags are read (the default since ROS 2 Iron): convert with `ros2 bag convert` to storage `mcap`",
                        m.storage_identifier
                    ),
                ));
            }
            let mode = m.compression_mode.unwrap_or_default();
            if !(mode.is_empty() || mode.eq_ignore_ascii_case("none")) {
                return Err(Error::data(
                    Location::file(&meta).key("compression_mode"),
                    format!(
                        "rosbag2 {} compression ({}) is not read; record with MCAP chunk compression (`--storage-preset-profile zstd_fast`) or decompress the bag first",
                        mode.to_lowercase(),
                        m.compression_format.unwrap_or_default()
                    ),
                ));
            }
            if m.relative_file_paths.is_empty() {
                return Err(Error::data(
                    Location::file(&meta).key("relative_file_paths"),
                    "lists no file; expected the bag's .mcap files",
                ));
            }
            Ok(Bag {
                path: path.to_path_buf(),
                files: m
                    .relative_file_paths
                    .iter()
                    .map(|f| {
                        // Some writers list paths with the bag directory's name in front.
                        let p = path.join(f);
                        if p.is_file() {
                            p
                        } else {
                            path.join(Path::new(f).file_name().unwrap_or_default())
                        }
                    })
                    .collect(),
                metadata_start_ns: m.starting_time.map(|s| s.nanoseconds_since_epoch),
                declared_counts: m
                    .topics_with_message_count
                    .into_iter()
                    .map(|t| (t.topic_metadata.name, t.message_count))
                    .collect(),
            })
        } else if path.is_file() {
            Ok(Bag {
                path: path.to_path_buf(),
                files: vec![path.to_path_buf()],
                metadata_start_ns: None,
                declared_counts: Vec::new(),
            })
        } else {
            Err(Error::data(
                Location::file(path),
                "missing file: expected a rosbag2 directory (metadata.yaml + .mcap files) or an .mcap file",
            ))
        }
    }

    /// Reads every message in file order. For a message of wanted topic
    /// `w` (index into `wants`), calls `f(w, index within the topic,
    /// log_time_ns, payload, message type)`; an `Err(text)` of `f` stops the pass with an
    /// error naming the bag, the topic and the message index. A wanted
    /// topic of another type is an error; a missing one is reported by
    /// [`missing_topic`] (the caller decides, after the pass).
    pub fn scan(
        &self,
        wants: &[Want],
        mut f: impl FnMut(usize, usize, i64, &[u8], &str) -> std::result::Result<(), String>,
    ) -> Result<Scan> {
        let mut scan = Scan {
            wanted_types: vec![None; wants.len()],
            ..Scan::default()
        };
        let mut counts = vec![0usize; wants.len()];
        for file in &self.files {
            let bytes = match std::fs::read(file) {
                Ok(b) => b,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    return Err(Error::data(
                        Location::file(file),
                        format!(
                            "missing file: listed by {}/metadata.yaml",
                            self.path.display()
                        ),
                    ))
                }
                Err(e) => return Err(Error::io(file, e)),
            };
            self.scan_file(file, &bytes, wants, &mut counts, &mut scan, &mut f)?;
        }
        Ok(scan)
    }

    #[allow(clippy::too_many_arguments)]
    fn scan_file(
        &self,
        file: &Path,
        bytes: &[u8],
        wants: &[Want],
        counts: &mut [usize],
        scan: &mut Scan,
        f: &mut impl FnMut(usize, usize, i64, &[u8], &str) -> std::result::Result<(), String>,
    ) -> Result<()> {
        let max_chunk =
            check_chunk_sizes(bytes).map_err(|msg| Error::data(Location::file(file), msg))?;
        let mut d = Dispatch {
            bag: &self.path,
            file,
            wants,
            counts,
            schemas: Vec::new(),
            chans: Vec::new(),
            last: None,
        };
        // Fast path: a well-formed file's chunks decompressed by worker
        // threads while this one decodes them in file order. Anything unusual
        // at the top level goes to the mcap crate's reader, whose errors are
        // the detailed ones.
        if let Some((segments, chunks)) = fast_segments(bytes) {
            let workers = std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .clamp(1, 4);
            return std::thread::scope(|sc| {
                let mut rxs = Vec::new();
                for w in 0..workers {
                    let (tx, rx) = std::sync::mpsc::sync_channel::<Option<Vec<u8>>>(4);
                    rxs.push(rx);
                    let chunks = &chunks;
                    sc.spawn(move || {
                        for c in chunks.iter().skip(w).step_by(workers) {
                            if tx.send(decompress(c.0, c.1, c.2)).is_err() {
                                return; // the reader stopped (an error)
                            }
                        }
                    });
                }
                let mut next_chunk = 0usize;
                for seg in &segments {
                    let owned;
                    let records: &[u8] = match seg {
                        Segment::Record(op, body) => {
                            d.record(*op, body, scan, f)?;
                            continue;
                        }
                        Segment::Stored(r) => r,
                        Segment::Compressed(at) => {
                            let got = rxs[next_chunk % workers].recv().ok().flatten();
                            next_chunk += 1;
                            owned = got.ok_or_else(|| {
                                d.corrupt(
                                    &format!("the chunk at byte {at} does not decompress to its declared size"),
                                    scan,
                                )
                            })?;
                            &owned
                        }
                    };
                    let mut pos = 0usize;
                    while pos < records.len() {
                        let Some((op, body, next)) = record_at(records, pos) else {
                            return Err(d.corrupt(&"a record overruns its chunk", scan));
                        };
                        d.record(op, body, scan, f)?;
                        pos = next;
                    }
                }
                Ok(())
            });
        }
        // The sans-io reader, with every record bounded (a corrupt length
        // inside a chunk must not become an allocation): no record is longer
        // than the file or the largest chunk's declared size.
        let mut reader = mcap::sans_io::LinearReader::new_with_options(
            mcap::sans_io::LinearReaderOptions::default()
                .with_record_length_limit(bytes.len().max(max_chunk).max(1 << 16)),
        );
        let mut rest = bytes;
        while let Some(event) = reader.next_event() {
            let (opcode, data) = match event {
                Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need)) => {
                    let n = need.min(rest.len());
                    if n == 0 {
                        return Err(d.corrupt(&"the file ends inside a record", scan));
                    }
                    reader.insert(n).copy_from_slice(&rest[..n]);
                    reader.notify_read(n);
                    rest = &rest[n..];
                    continue;
                }
                Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode }) => (opcode, data),
                Err(e) => return Err(d.corrupt(&e, scan)),
            };
            d.record(opcode, data, scan, f)?;
        }
        Ok(())
    }
}

/// The state of one pass over a file: schemas and channels seen, the last
/// message (for errors), per wanted topic counts.
struct Dispatch<'a> {
    bag: &'a Path,
    file: &'a Path,
    wants: &'a [Want],
    counts: &'a mut [usize],
    // Schema id -> name; channel id -> (topic info index, wanted index).
    schemas: Vec<(u16, String)>,
    chans: Vec<Option<(usize, Option<usize>)>>,
    last: Option<(usize, usize)>,
}

impl Dispatch<'_> {
    fn corrupt(&self, e: &dyn std::fmt::Display, scan: &Scan) -> Error {
        let after = match self.last {
            Some((ti, k)) => format!(
                "; the last message read was index {k} of topic `{}`",
                scan.topics[ti].topic
            ),
            None => "; no message could be read".to_string(),
        };
        let mut loc = Location::file(self.file);
        if let Some((ti, _)) = self.last {
            loc = loc.key(scan.topics[ti].topic.clone());
        }
        Error::data(loc, format!("truncated or corrupt MCAP data ({e}){after}"))
    }

    /// One record (opcode, body): schemas and channels are registered,
    /// messages of wanted topics handed to `f`.
    fn record(
        &mut self,
        opcode: u8,
        data: &[u8],
        scan: &mut Scan,
        f: &mut impl FnMut(usize, usize, i64, &[u8], &str) -> std::result::Result<(), String>,
    ) -> Result<()> {
        match opcode {
            0x03 => {
                // Schema: id u16, name, encoding, data.
                let Ok(mcap::records::Record::Schema { header, .. }) =
                    mcap::read::parse_record(opcode, data)
                else {
                    return Err(self.corrupt(&"a Schema record that does not parse", scan));
                };
                self.schemas.retain(|(id, _)| *id != header.id);
                self.schemas.push((header.id, header.name));
                return Ok(());
            }
            0x04 => {
                let Ok(mcap::records::Record::Channel(ch)) = mcap::read::parse_record(opcode, data)
                else {
                    return Err(self.corrupt(&"a Channel record that does not parse", scan));
                };
                let ty = self
                    .schemas
                    .iter()
                    .find(|(id, _)| *id == ch.schema_id)
                    .map(|(_, n)| n.clone())
                    .unwrap_or_default();
                let c = register(
                    self.bag,
                    &ch.topic,
                    &ty,
                    &ch.message_encoding,
                    self.wants,
                    scan,
                )?;
                let id = ch.id as usize;
                if id >= self.chans.len() {
                    self.chans.resize(id + 1, None);
                }
                self.chans[id] = Some(c);
                return Ok(());
            }
            0x05 => {}
            _ => return Ok(()),
        }
        // Message: channel id u16, sequence u32, log time u64, publish time u64, data.
        if data.len() < 22 {
            return Err(self.corrupt(&"a Message record shorter than its header", scan));
        }
        let channel_id = u16::from_le_bytes([data[0], data[1]]);
        let log_time = u64::from_le_bytes(data[6..14].try_into().expect("8 bytes"));
        let payload = &data[22..];
        let Some((ti, wi)) = self.chans.get(channel_id as usize).copied().flatten() else {
            return Err(Error::data(
                Location::file(self.file),
                format!("a message of channel {channel_id}, which no Channel record declares"),
            ));
        };
        let log = log_time as i64;
        scan.min_log_ns = Some(scan.min_log_ns.map_or(log, |x: i64| x.min(log)));
        let k = scan.topics[ti].count;
        scan.topics[ti].count += 1;
        self.last = Some((ti, k));
        if let Some(w) = wi {
            self.counts[w] += 1;
            f(w, k, log, payload, &scan.topics[ti].ty).map_err(|msg| {
                Error::data(
                    Location::file(self.bag).key(&self.wants[w].topic),
                    format!("message {k} (0-based, in file order): {msg}"),
                )
            })?;
        }
        Ok(())
    }
}

/// A piece of the data section, in file order.
enum Segment<'a> {
    /// A top-level record outside chunks (opcode, body).
    Record(u8, &'a [u8]),
    /// The records of a chunk stored uncompressed.
    Stored(&'a [u8]),
    /// The next compressed chunk (at this byte offset), decompressed by the
    /// workers in order.
    Compressed(usize),
}

/// A compressed chunk: compression, stored records, uncompressed size.
type Chunk<'a> = (&'a [u8], &'a [u8], usize);

/// `(opcode, body, next offset)` of the record at `pos`, if it fits.
pub(crate) fn record_at(b: &[u8], pos: usize) -> Option<(u8, &[u8], usize)> {
    let op = *b.get(pos)?;
    let len = u64::from_le_bytes(b.get(pos + 1..pos + 9)?.try_into().ok()?);
    let start = pos + 9;
    let end = start.checked_add(usize::try_from(len).ok()?)?;
    Some((op, b.get(start..end)?, end))
}

/// The data section of a well-formed MCAP file as segments, and its
/// compressed chunks (zstd or lz4) in order. `None` for anything unusual
/// (bad magic, a truncated record, no data end, an unknown compression, a
/// size mismatch): the caller then reads with the `mcap` crate, which
/// reports it.
#[allow(clippy::type_complexity)]
fn fast_segments(b: &[u8]) -> Option<(Vec<Segment<'_>>, Vec<Chunk<'_>>)> {
    const MAGIC: &[u8] = b"\x89MCAP0\r\n";
    if b.len() < 16 || &b[..8] != MAGIC || &b[b.len() - 8..] != MAGIC {
        return None;
    }
    let u64_at = |body: &[u8], i: usize| -> Option<usize> {
        usize::try_from(u64::from_le_bytes(body.get(i..i + 8)?.try_into().ok()?)).ok()
    };
    let mut chunks: Vec<Chunk<'_>> = Vec::new();
    let mut segs: Vec<Segment<'_>> = Vec::new();
    let mut pos = 8;
    loop {
        let (op, body, next) = record_at(b, pos)?;
        match op {
            0x0F => break, // data end
            0x03..=0x05 => segs.push(Segment::Record(op, body)),
            0x06 => {
                // start time, end time, uncompressed size, crc, compression, records
                let size = u64_at(body, 16)?;
                let clen = u32::from_le_bytes(body.get(28..32)?.try_into().ok()?) as usize;
                let comp = body.get(32..32 + clen)?;
                let at = 32 + clen;
                let rlen = u64_at(body, at)?;
                let records = body.get(at + 8..(at + 8).checked_add(rlen)?)?;
                match comp {
                    b"" if records.len() == size => segs.push(Segment::Stored(records)),
                    b"zstd" | b"lz4" => {
                        chunks.push((comp, records, size));
                        segs.push(Segment::Compressed(pos));
                    }
                    _ => return None,
                }
            }
            _ => {}
        }
        pos = next;
    }
    Some((segs, chunks))
}

/// One chunk's records, decompressed to exactly `size` bytes.
fn decompress(comp: &[u8], data: &[u8], size: usize) -> Option<Vec<u8>> {
    let out = match comp {
        b"zstd" => zstd::bulk::decompress(data, size).ok()?,
        b"lz4" => {
            use std::io::Read as _;
            let mut out = Vec::with_capacity(size);
            lz4::Decoder::new(data)
                .ok()?
                .take(size as u64 + 1)
                .read_to_end(&mut out)
                .ok()?;
            out
        }
        _ => return None,
    };
    (out.len() == size).then_some(out)
}

/// Checks the declared uncompressed size of every top-level chunk before
/// the `mcap` crate allocates it: a corrupt size (up to 2^64) must be an
/// error, not an allocation failure. A chunk may expand at most 1024-fold
/// (plus 1 MiB); an uncompressed chunk not at all.
fn check_chunk_sizes(b: &[u8]) -> std::result::Result<usize, String> {
    let mut max = 0usize;
    let u64_at =
        |i: usize| -> Option<u64> { Some(u64::from_le_bytes(b.get(i..i + 8)?.try_into().ok()?)) };
    let u32_at =
        |i: usize| -> Option<u32> { Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?)) };
    let mut pos = 8usize;
    while pos + 9 <= b.len() {
        let op = b[pos];
        let Some(len) = u64_at(pos + 1) else { break };
        let body = pos + 9;
        if op == 0x06 {
            // start time, end time, uncompressed size, crc, compression, records
            // A truncated chunk still declares its size: bound it by the
            // bytes that are there.
            let Some(size) = u64_at(body + 16) else { break };
            let clen = u32_at(body + 28).unwrap_or(1);
            let rest = (b.len() - body) as u64;
            let comp_len = body
                .checked_add(32 + clen as usize)
                .and_then(u64_at)
                .map_or(rest, |l| l.min(rest));
            let compressed = clen > 0;
            let limit = if compressed {
                comp_len.saturating_mul(1024).saturating_add(1 << 20)
            } else {
                comp_len
            };
            if size > limit {
                return Err(format!(
                    "truncated or corrupt MCAP chunk at byte {pos}: it declares {size} bytes uncompressed from {comp_len} stored"
                ));
            }
            max = max.max(size as usize);
        }
        match usize::try_from(len).ok().and_then(|l| body.checked_add(l)) {
            Some(next) => pos = next,
            None => break,
        }
    }
    Ok(max)
}

/// Registers a channel; checks a wanted topic's type and encoding.
pub(crate) fn register(
    bag: &Path,
    topic: &str,
    ty: &str,
    encoding: &str,
    wants: &[Want],
    scan: &mut Scan,
) -> Result<(usize, Option<usize>)> {
    let ti = match scan.topics.iter().position(|t| t.topic == topic) {
        Some(i) => i,
        None => {
            scan.topics.push(TopicInfo {
                topic: topic.to_string(),
                ty: ty.to_string(),
                encoding: encoding.to_string(),
                count: 0,
            });
            scan.topics.len() - 1
        }
    };
    let wi = wants.iter().position(|w| w.topic == topic);
    if let Some(w) = wi {
        let want = &wants[w];
        if !want.types.contains(&ty) {
            return Err(Error::data(
                Location::file(bag).key(&want.topic),
                format!(
                    "topic `{}` ({}) has type `{}`; expected {}",
                    want.topic,
                    want.role,
                    if ty.is_empty() { "(no schema)" } else { ty },
                    want.types.join(" or ")
                ),
            ));
        }
        if encoding != "cdr" {
            return Err(Error::data(
                Location::file(bag).key(&want.topic),
                format!(
                    "topic `{}` has message encoding `{}`; expected `cdr` (ROS 2)",
                    want.topic, encoding
                ),
            ));
        }
        scan.wanted_types[w] = Some(ty.to_string());
    }
    Ok((ti, wi))
}

/// The error for a wanted topic with no message: lists the topics present
/// with their types.
pub fn missing_topic(bag: &Path, want: &Want, scan: &Scan) -> Error {
    let list = if scan.topics.is_empty() {
        "the bag has no messages".to_string()
    } else {
        format!(
            "the bag has: {}",
            scan.topics
                .iter()
                .map(|t| format!("{} ({}, {} messages)", t.topic, t.ty, t.count))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    Error::data(
        Location::file(bag).key(&want.topic),
        format!(
            "no message on topic `{}` ({}, expected {}); {list}",
            want.topic,
            want.role,
            want.types.join(" or ")
        ),
    )
}
