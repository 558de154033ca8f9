//! CDR decoding (OMG DDS-XTypes plain CDR, "XCDR1", as ROS 2's rmw
//! implementations serialize) of the message types taskframe reads, and the
//! encoding of the two it writes (for `taskframe convert`).
//!
//! A payload starts with a 4-byte encapsulation header: `00 01` little
//! endian or `00 00` big endian, then two option bytes. Primitive values are
//! aligned to their size (f64: 8) counted from the end of that header;
//! strings are a `u32` length including the terminating NUL, then the bytes;
//! sequences a `u32` count, then the elements (DDS-XTypes 1.3, §7.4.1).
//!
//! Every read is bounds-checked: any byte string decodes to a value or to a
//! [`CdrError`] naming the field, never a panic (property-tested).

/// A payload that does not decode: the field and the byte offset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CdrError {
    /// Byte offset in the payload (including the 4-byte header).
    pub offset: usize,
    /// The field being read.
    pub field: &'static str,
    /// What went wrong.
    pub what: String,
}

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "CDR payload: {} at byte {} ({})",
            self.what, self.offset, self.field
        )
    }
}

/// Result of a decode.
pub type CdrResult<T> = Result<T, CdrError>;

/// A cursor over one CDR payload.
#[derive(Debug, Clone)]
pub struct Cdr<'a> {
    buf: &'a [u8],
    pos: usize,
    le: bool,
}

impl<'a> Cdr<'a> {
    /// Opens a payload: checks the encapsulation header (plain CDR, little or
    /// big endian).
    #[inline]
    pub fn new(buf: &'a [u8]) -> CdrResult<Self> {
        if buf.len() < 4 {
            return Err(CdrError {
                offset: 0,
                field: "encapsulation header",
                what: format!("{} bytes; a CDR payload has at least 4", buf.len()),
            });
        }
        let le = match (buf[0], buf[1]) {
            (0, 1) => true,
            (0, 0) => false,
            (a, b) => {
                return Err(CdrError {
                    offset: 0,
                    field: "encapsulation header",
                    what: format!(
                        "representation {a:#04x} {b:#04x}; expected plain CDR (00 01 little endian or 00 00 big endian)"
                    ),
                })
            }
        };
        Ok(Cdr { buf, pos: 4, le })
    }

    #[inline]
    fn take(&mut self, n: usize, field: &'static str) -> CdrResult<&'a [u8]> {
        self.take_aligned(n.min(8), n, field)
    }

    /// `n` bytes after padding to a multiple of `align` (1, 2, 4 or 8).
    #[inline]
    fn take_aligned(&mut self, align: usize, n: usize, field: &'static str) -> CdrResult<&'a [u8]> {
        let align = align.max(1);
        // Alignment counts from the end of the 4-byte header.
        let rel = self.pos - 4;
        let pad = (align - rel % align) % align;
        let start = self.pos + pad;
        match start.checked_add(n) {
            Some(end) if end <= self.buf.len() => {
                self.pos = end;
                Ok(&self.buf[start..end])
            }
            _ => Err(self.short(start, n, field)),
        }
    }

    fn short(&self, at: usize, n: usize, field: &'static str) -> CdrError {
        CdrError {
            offset: at.min(self.buf.len()),
            field,
            what: format!(
                "the payload ends ({} bytes) where {n} more were expected",
                self.buf.len()
            ),
        }
    }

    /// A `uint32`.
    #[inline]
    pub fn u32(&mut self, field: &'static str) -> CdrResult<u32> {
        let b: [u8; 4] = self.take(4, field)?.try_into().expect("4 bytes");
        Ok(if self.le {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    /// An `int32`.
    #[inline]
    pub fn i32(&mut self, field: &'static str) -> CdrResult<i32> {
        Ok(self.u32(field)? as i32)
    }

    /// A `float64`.
    #[inline]
    pub fn f64(&mut self, field: &'static str) -> CdrResult<f64> {
        let b: [u8; 8] = self.take(8, field)?.try_into().expect("8 bytes");
        Ok(if self.le {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A `float32`.
    #[inline]
    pub fn f32(&mut self, field: &'static str) -> CdrResult<f32> {
        let b: [u8; 4] = self.take(4, field)?.try_into().expect("4 bytes");
        Ok(if self.le {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        })
    }

    /// A sequence length, checked against the bytes left (each element takes
    /// at least `min_elem` bytes), so a corrupt count cannot ask for memory.
    #[inline]
    pub fn seq_len(&mut self, min_elem: usize, field: &'static str) -> CdrResult<usize> {
        let at = self.pos;
        let n = self.u32(field)? as usize;
        let left = self.buf.len() - self.pos;
        if n.saturating_mul(min_elem.max(1)) > left {
            return Err(CdrError {
                offset: at,
                field,
                what: format!("a sequence of {n} elements, but only {left} bytes follow"),
            });
        }
        Ok(n)
    }

    /// A string (without its NUL); non-UTF-8 is an error.
    pub fn string(&mut self, field: &'static str) -> CdrResult<&'a str> {
        let at = self.pos;
        let n = self.u32(field)? as usize;
        let start = self.pos;
        if n > self.buf.len() - start {
            return Err(self.short(start, n, field));
        }
        let bytes = &self.buf[start..start + n];
        self.pos = start + n;
        let text = match bytes.split_last() {
            None => bytes,
            Some((0, s)) => s,
            Some(_) => {
                return Err(CdrError {
                    offset: at,
                    field,
                    what: "a string without its terminating NUL".into(),
                })
            }
        };
        std::str::from_utf8(text).map_err(|_| CdrError {
            offset: start,
            field,
            what: "a string that is not UTF-8".into(),
        })
    }

    /// Skips a string whose text is not used: its length and terminating
    /// NUL are checked, its encoding is not.
    #[inline]
    pub fn skip_string(&mut self, field: &'static str) -> CdrResult<()> {
        let at = self.pos;
        let n = self.u32(field)? as usize;
        let start = self.pos;
        if n > self.buf.len() - start {
            return Err(self.short(start, n, field));
        }
        self.pos = start + n;
        if n > 0 && self.buf[start + n - 1] != 0 {
            return Err(CdrError {
                offset: at,
                field,
                what: "a string without its terminating NUL".into(),
            });
        }
        Ok(())
    }

    /// `builtin_interfaces/Time` as nanoseconds since the epoch.
    #[inline]
    pub fn time(&mut self, field: &'static str) -> CdrResult<i64> {
        let sec = self.i32(field)?;
        let at = self.pos;
        let nsec = self.u32(field)?;
        if nsec >= 1_000_000_000 {
            return Err(CdrError {
                offset: at,
                field,
                what: format!("nanosec = {nsec}; expected < 1000000000"),
            });
        }
        Ok(sec as i64 * 1_000_000_000 + nsec as i64)
    }

    /// `std_msgs/Header`: the stamp (ns) and the frame id.
    pub fn header(&mut self) -> CdrResult<(i64, &'a str)> {
        let t = self.time("header.stamp")?;
        let frame = self.string("header.frame_id")?;
        Ok((t, frame))
    }

    #[inline]
    fn f64s<const N: usize>(&mut self, field: &'static str) -> CdrResult<[f64; N]> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }
}

/// `geometry_msgs/msg/PoseStamped`: stamp (ns), frame, position
/// `[x, y, z]`, orientation `[qw, qx, qy, qz]` (reordered from ROS's x, y,
/// z, w).
pub fn pose_stamped(data: &[u8]) -> CdrResult<(i64, [f64; 3], [f64; 4])> {
    let mut c = Cdr::new(data)?;
    let t = c.time("header.stamp")?;
    c.skip_string("header.frame_id")?;
    let p = c.f64s::<3>("pose.position")?;
    let [x, y, z, w] = c.f64s::<4>("pose.orientation")?;
    Ok((t, p, [w, x, y, z]))
}

/// `geometry_msgs/msg/WrenchStamped`: stamp (ns), force, torque.
pub fn wrench_stamped(data: &[u8]) -> CdrResult<(i64, [f64; 3], [f64; 3])> {
    let mut c = Cdr::new(data)?;
    let t = c.time("header.stamp")?;
    c.skip_string("header.frame_id")?;
    let f = c.f64s::<3>("wrench.force")?;
    let tq = c.f64s::<3>("wrench.torque")?;
    Ok((t, f, tq))
}

/// The `data` entries of a `Float64MultiArray` or `Float32MultiArray`
/// from `layout.data_offset` on, borrowed from the payload: `len()`
/// values, read by [`get`](Self::get) (f32 widened exactly to f64).
#[derive(Debug, Clone, Copy)]
pub struct ArrayData<'a> {
    bytes: &'a [u8],
    f32: bool,
    le: bool,
}

impl ArrayData<'_> {
    /// Number of entries.
    #[inline]
    pub fn len(&self) -> usize {
        self.bytes.len() / if self.f32 { 4 } else { 8 }
    }
    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
    /// Entry `i` (`i < len()`).
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        if self.f32 {
            let b: [u8; 4] = self.bytes[4 * i..4 * i + 4].try_into().expect("4 bytes");
            (if self.le {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }) as f64
        } else {
            let b: [u8; 8] = self.bytes[8 * i..8 * i + 8].try_into().expect("8 bytes");
            if self.le {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            }
        }
    }
    /// The entries in order.
    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// `std_msgs/msg/Float64MultiArray` (`f32 = false`) or
/// `Float32MultiArray` (`f32 = true`): the entries of `data` from
/// `layout.data_offset` on, without copying them.
pub fn multi_array_data(data: &[u8], f32: bool) -> CdrResult<ArrayData<'_>> {
    let mut c = Cdr::new(data)?;
    let ndim = c.seq_len(12, "layout.dim")?;
    for _ in 0..ndim {
        c.skip_string("layout.dim.label")?;
        c.u32("layout.dim.size")?;
        c.u32("layout.dim.stride")?;
    }
    let offset = c.u32("layout.data_offset")? as usize;
    let elem = if f32 { 4 } else { 8 };
    let n = c.seq_len(elem, "data")?;
    if offset > n {
        return Err(CdrError {
            offset: c.pos,
            field: "layout.data_offset",
            what: format!("data_offset {offset} beyond the {n} entries of data"),
        });
    }
    let bytes = if n == 0 {
        &[][..]
    } else {
        // Aligned to the element once; seq_len bounded n by the bytes left
        // before the padding, so this may still fail.
        c.take_aligned(elem, n * elem, "data")?
    };
    Ok(ArrayData {
        bytes: &bytes[offset * elem..],
        f32,
        le: c.le,
    })
}

/// `std_msgs/msg/Float64MultiArray` (`f32 = false`) or
/// `Float32MultiArray` (`f32 = true`, widened exactly to f64): appends the
/// entries of `data` from `layout.data_offset` on to `out`; returns how
/// many.
pub fn multi_array(data: &[u8], f32: bool, out: &mut Vec<f64>) -> CdrResult<usize> {
    let a = multi_array_data(data, f32)?;
    out.extend(a.iter());
    Ok(a.len())
}

/// The little-endian fast path of the decoders above, for the parallel
/// reader: the same fields, the same checks, the same values, but `None`
/// for every payload that is not plain little-endian CDR or does not decode
/// (the caller then decodes it with [`pose_stamped`], [`wrench_stamped`] or
/// [`multi_array_data`], which name the field). No error value is built,
/// so a message is a few bounds checks and loads.
pub mod le {
    /// A little-endian cursor; alignment counts from the end of the 4-byte
    /// encapsulation header, as in [`Cdr`](super::Cdr).
    struct Cur<'a> {
        buf: &'a [u8],
        pos: usize,
    }

    impl<'a> Cur<'a> {
        /// After the header `00 01 _ _`; `None` for big endian or short.
        #[inline(always)]
        fn new(buf: &'a [u8]) -> Option<Self> {
            match buf.get(..4) {
                Some([0, 1, _, _]) => Some(Cur { buf, pos: 4 }),
                _ => None,
            }
        }
        /// Pads to `align` (a power of two) from the header's end.
        #[inline(always)]
        fn align(&mut self, align: usize) {
            self.pos = ((self.pos - 4 + align - 1) & !(align - 1)) + 4;
        }
        #[inline(always)]
        fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
            let end = self.pos.checked_add(n)?;
            let b = self.buf.get(self.pos..end)?;
            self.pos = end;
            Some(b)
        }
        #[inline(always)]
        fn u32(&mut self) -> Option<u32> {
            self.align(4);
            Some(u32::from_le_bytes(self.bytes(4)?.try_into().ok()?))
        }
        /// `builtin_interfaces/Time` in ns (nanosec < 10⁹).
        #[inline(always)]
        fn time(&mut self) -> Option<i64> {
            let sec = self.u32()? as i32;
            let nsec = self.u32()?;
            (nsec < 1_000_000_000).then_some(sec as i64 * 1_000_000_000 + nsec as i64)
        }
        /// A string whose text is not used: length in bounds, NUL-terminated.
        #[inline(always)]
        fn skip_string(&mut self) -> Option<()> {
            let n = self.u32()? as usize;
            let s = self.bytes(n)?;
            match s.last() {
                None | Some(0) => Some(()),
                Some(_) => None,
            }
        }
        /// `N` aligned float64 values.
        #[inline(always)]
        fn f64s<const N: usize>(&mut self) -> Option<[f64; N]> {
            self.align(8);
            let b = self.bytes(8 * N)?;
            let mut out = [0.0; N];
            for (v, c) in out.iter_mut().zip(b.chunks_exact(8)) {
                *v = f64::from_le_bytes(c.try_into().ok()?);
            }
            Some(out)
        }
    }

    /// [`pose_stamped`](super::pose_stamped) of a little-endian payload:
    /// stamp (ns), `[x, y, z, qx, qy, qz, qw]` in message order.
    #[inline]
    pub fn pose_stamped(data: &[u8]) -> Option<(i64, [f64; 7])> {
        let mut c = Cur::new(data)?;
        let t = c.time()?;
        c.skip_string()?;
        Some((t, c.f64s::<7>()?))
    }

    /// [`wrench_stamped`](super::wrench_stamped) of a little-endian
    /// payload: stamp (ns), `[fx, fy, fz, tx, ty, tz]`.
    #[inline]
    pub fn wrench_stamped(data: &[u8]) -> Option<(i64, [f64; 6])> {
        let mut c = Cur::new(data)?;
        let t = c.time()?;
        c.skip_string()?;
        Some((t, c.f64s::<6>()?))
    }

    /// [`multi_array_data`](super::multi_array_data) of a little-endian
    /// `Float64MultiArray`: the bytes of the entries from
    /// `layout.data_offset` on, 8 per entry.
    #[inline]
    pub fn f64_array(data: &[u8]) -> Option<&[u8]> {
        let mut c = Cur::new(data)?;
        let ndim = c.u32()? as usize;
        if ndim.saturating_mul(12) > data.len() - c.pos {
            return None;
        }
        for _ in 0..ndim {
            c.skip_string()?;
            c.u32()?;
            c.u32()?;
        }
        let offset = c.u32()? as usize;
        let n = c.u32()? as usize;
        if n.saturating_mul(8) > data.len() - c.pos || offset > n {
            return None;
        }
        if n == 0 {
            return Some(&[]);
        }
        c.align(8);
        let b = c.bytes(n * 8)?;
        b.get(offset * 8..)
    }
}

/// `sensor_msgs/msg/JointState`: stamp (ns), then `f(name, position)` per
/// joint (velocity and effort are not read). A `position` shorter than
/// `name` is an error.
pub fn joint_state(data: &[u8], mut f: impl FnMut(&str, f64)) -> CdrResult<i64> {
    let mut c = Cdr::new(data)?;
    let (t, _) = c.header()?;
    let n = c.seq_len(4, "name")?;
    // Names are read twice (a second cursor) so that no list is allocated.
    let names_at = c.clone();
    for _ in 0..n {
        c.string("name")?;
    }
    let at = c.pos;
    let np = c.seq_len(8, "position")?;
    if np < n {
        return Err(CdrError {
            offset: at,
            field: "position",
            what: format!("{np} positions for {n} joint names"),
        });
    }
    let mut names = names_at;
    for _ in 0..n {
        let name = names.string("name")?;
        f(name, c.f64("position")?);
    }
    Ok(t)
}

/// One `geometry_msgs/TransformStamped` of a `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tf<'a> {
    /// Stamp, ns.
    pub t: i64,
    /// Parent frame (`header.frame_id`).
    pub parent: &'a str,
    /// Child frame.
    pub child: &'a str,
    /// Translation of the child's origin in the parent frame.
    pub p: [f64; 3],
    /// Rotation child → parent, `[qw, qx, qy, qz]`.
    pub q: [f64; 4],
}

/// `tf2_msgs/msg/TFMessage`: `f` per transform.
pub fn tf_message<'a>(data: &'a [u8], mut f: impl FnMut(Tf<'a>)) -> CdrResult<()> {
    let mut c = Cdr::new(data)?;
    let n = c.seq_len(4, "transforms")?;
    for _ in 0..n {
        let (t, parent) = c.header()?;
        let child = c.string("child_frame_id")?;
        let p = c.f64s::<3>("transform.translation")?;
        let [x, y, z, w] = c.f64s::<4>("transform.rotation")?;
        f(Tf {
            t,
            parent,
            child,
            p,
            q: [w, x, y, z],
        });
    }
    Ok(())
}

/// Writes plain little-endian CDR (for `taskframe convert`).
#[derive(Debug, Clone, Default)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// A payload with the little-endian encapsulation header.
    pub fn new() -> Self {
        CdrWriter {
            buf: vec![0, 1, 0, 0],
        }
    }
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A string.
    pub fn string(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }
    /// A header with stamp `ns` (≥ 0) and `frame`.
    pub fn header(&mut self, ns: i64, frame: &str) -> &mut Self {
        self.u32((ns.div_euclid(1_000_000_000)) as u32);
        self.u32(ns.rem_euclid(1_000_000_000) as u32);
        self.string(frame)
    }
    /// The payload.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Encodes a `PoseStamped` (orientation `[qw, qx, qy, qz]`).
pub fn encode_pose(ns: i64, frame: &str, p: [f64; 3], q: [f64; 4]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(ns, frame);
    for v in p {
        w.f64(v);
    }
    for v in [q[1], q[2], q[3], q[0]] {
        w.f64(v);
    }
    w.finish()
}

/// Encodes a `WrenchStamped`.
pub fn encode_wrench(ns: i64, frame: &str, f: [f64; 3], tq: [f64; 3]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.header(ns, frame);
    for v in f.into_iter().chain(tq) {
        w.f64(v);
    }
    w.finish()
}

/// Encodes a `Float64MultiArray` with one dimension labelled `label`.
pub fn encode_f64_array(label: &str, values: &[f64]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.u32(1)
        .string(label)
        .u32(values.len() as u32)
        .u32(values.len() as u32);
    w.u32(0).u32(values.len() as u32);
    for v in values {
        w.f64(*v);
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip_and_alignment() {
        // frame "ab": header is 4 + 4 + 4 + 3 = 15 bytes after the
        // encapsulation, so position starts after 1 byte of padding (16).
        let b = encode_pose(1_500_000_000, "ab", [1.0, 2.0, 3.0], [0.5, 0.5, -0.5, 0.5]);
        assert_eq!(b.len(), 4 + 16 + 56);
        let (t, p, q) = pose_stamped(&b).unwrap();
        assert_eq!(t, 1_500_000_000);
        assert_eq!(p, [1.0, 2.0, 3.0]);
        assert_eq!(q, [0.5, 0.5, -0.5, 0.5]);
    }

    #[test]
    fn truncated_payload_names_the_field() {
        let b = encode_wrench(0, "", [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]);
        let e = wrench_stamped(&b[..30]).unwrap_err();
        assert_eq!(e.field, "wrench.force");
        let e = wrench_stamped(&b[..2]).unwrap_err();
        assert_eq!(e.field, "encapsulation header");
    }

    #[test]
    fn big_endian_header() {
        // Big-endian Time {sec: 1, nanosec: 2}, frame "", f64 1.0 ... (hand made).
        let mut b = vec![0u8, 0, 0, 0];
        b.extend_from_slice(&1u32.to_be_bytes());
        b.extend_from_slice(&2u32.to_be_bytes());
        b.extend_from_slice(&1u32.to_be_bytes());
        b.push(0);
        b.extend_from_slice(&[0, 0, 0]); // pad to 16
        for v in [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let (t, f, tq) = wrench_stamped(&b).unwrap();
        assert_eq!(t, 1_000_000_002);
        assert_eq!(f, [1.0, 2.0, 3.0]);
        assert_eq!(tq, [4.0, 5.0, 6.0]);
    }

    #[test]
    fn multi_array_data_offset_and_bad_count() {
        let b = encode_f64_array("ch", &[1.0, 2.0, 3.0]);
        let mut out = Vec::new();
        assert_eq!(multi_array(&b, false, &mut out).unwrap(), 3);
        assert_eq!(out, [1.0, 2.0, 3.0]);
        // A huge sequence count is refused before any allocation.
        let mut bad = b.clone();
        let at = bad.len() - 3 * 8 - 8; // count, then 4 bytes of padding
        bad[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = multi_array(&bad, false, &mut out).unwrap_err();
        assert_eq!(e.field, "data");
    }
}
