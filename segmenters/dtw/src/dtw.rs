//! Dynamic time warping (DTW), usable on its own: distance only, distance
//! with the optimal warping path, Sakoe-Chiba band, squared or absolute local
//! cost, root or raw sum, univariate or multivariate (n × d) series.
//!
//! # Recurrence (symmetric1 step pattern, Sakoe and Chiba 1978)
//! For series `x` (n samples) and `y` (m samples), with local cost
//! `c(i, j)` and `D(-1, -1) = 0`, `D(-1, j) = D(i, -1) = +∞`:
//! ```text
//! D(i, j) = c(i, j) + min( D(i-1, j-1), D(i-1, j), D(i, j-1) )
//! ```
//! The result is `D(n-1, m-1)`, or `sqrt(D(n-1, m-1))` when
//! [`Options::root`] is set. Local cost ([`Cost`]):
//! `Squared`: `c = ‖x_i − y_j‖²`; `Absolute`: `c = ‖x_i − y_j‖₂` (in 1-D
//! `|x_i − y_j|`).
//!
//! # Band (Sakoe-Chiba), convention
//! With radius `r`, cell `(i, j)` is computed iff
//! `−r − max(0, n−m) ≤ j − i ≤ r + max(0, m−n)`: for equal lengths exactly
//! `|i − j| ≤ r`; for unequal lengths the band is widened by the length
//! difference towards the end cell so that a path always exists (the
//! convention of tslearn's `sakoe_chiba_radius = r` and of dtaidistance's
//! `window = r + 1`, whose window means `|i − j| < window`).
//!
//! # Peers
//! `Options::default()` (squared cost, root, no band) returns what
//! `dtaidistance.dtw.distance_fast(x, y, use_pruning=False)` returns;
//! `Options { band: Some(r), .. }` what it returns with `window = r + 1`.
//! Paths break ties diagonal > up `(i−1, j)` > left `(i, j−1)`, as
//! dtaidistance's `warping_path_fast` does. See docs/segmentation-dtw.md.
//!
//! # Implementation
//! The cost matrix is evaluated by anti-diagonals (wavefront): the cells of
//! one anti-diagonal `i + j = k` depend only on the two previous
//! anti-diagonals, so the inner loop has no loop-carried dependency and is
//! vectorised by the compiler. Distance only keeps three anti-diagonal
//! buffers of `min(n, m) + 2` cells (O(min(n, m)) memory); with the path,
//! one byte (the chosen predecessor) is stored per cell *inside the band*
//! only, so banded DTW costs O((n + m)·r) time and memory, not O(n·m).
//!
//! The kernels are compiled for several instruction sets and the best one
//! the CPU has is chosen at run time ([`crate::simd`]: AVX-512, AVX2 + FMA,
//! or the baseline SSE2), so one binary serves every x86-64 machine. Every
//! level computes each cell with the same operations in the same order, so
//! distances and paths are bit-identical across levels
//! ([`distance_nd_at`], [`warping_path_nd_at`] force one, for tests and
//! benchmarks). The distance and the path of one channel without band
//! run on AVX2 by strided strips (`src/strip.rs`: four strips of a band in
//! the four lanes, four anti-diagonals per sweep, no shuffle in the inner
//! loop; the path stores 2 bits per cell; the distance chains each lane's
//! strips back to back, `src/chain.rs`, so the lanes' lag is paid once),
//! with the same operations per cell and the same tie-break, so the
//! results are the same bits.

use crate::simd::{dispatch, Level};

/// Local cost between two samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Cost {
    /// `c = ‖x_i − y_j‖²` (squared Euclidean; dtaidistance's default
    /// `inner_dist = "squared euclidean"`, tslearn, aeon).
    #[default]
    Squared,
    /// `c = ‖x_i − y_j‖₂`, in 1-D `|x_i − y_j|` (dtw-python's default
    /// `dist_method = "euclidean"`, dtaidistance `inner_dist = "euclidean"`).
    Absolute,
}

/// How DTW is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Local cost.
    pub cost: Cost,
    /// Sakoe-Chiba radius `r` (module docs: `|i − j| ≤ r` for equal
    /// lengths, widened by `|n − m|` otherwise); `None`: no band.
    pub band: Option<usize>,
    /// Return `sqrt(D)` instead of the raw accumulated cost `D`.
    pub root: bool,
}

impl Default for Options {
    /// Squared cost, root, no band: dtaidistance's `distance_fast`.
    fn default() -> Self {
        Options {
            cost: Cost::Squared,
            band: None,
            root: true,
        }
    }
}

impl Options {
    /// Raw accumulated sum of `cost` (no root), no band: dtw-python with
    /// `step_pattern = "symmetric1"`, aeon (squared), dtwalign (absolute).
    pub fn raw(cost: Cost) -> Self {
        Options {
            cost,
            band: None,
            root: false,
        }
    }

    /// The same options with Sakoe-Chiba radius `r`.
    pub fn with_band(mut self, r: usize) -> Self {
        self.band = Some(r);
        self
    }
}

/// Invalid DTW input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DtwError {
    /// A series with no sample.
    #[error("series `{0}` is empty")]
    Empty(&'static str),
    /// Data length not a multiple of the number of dimensions, or zero
    /// dimensions.
    #[error("series `{which}` has {len} values, not a positive multiple of {dims} dimensions")]
    Shape {
        /// Which series.
        which: &'static str,
        /// Number of values.
        len: usize,
        /// Dimensions asked for.
        dims: usize,
    },
    /// The two series have different numbers of dimensions.
    #[error("series have {0} and {1} dimensions; they must be equal")]
    Dims(usize, usize),
    /// A NaN or infinite value.
    #[error("series `{which}` has a non-finite value at sample {index}")]
    NonFinite {
        /// Which series.
        which: &'static str,
        /// Sample index.
        index: usize,
    },
    /// The `dtw` segmenter was given no trial. (This and the next two
    /// variants are the segmenter's own failures: their text is the whole
    /// message of core's stage error, `segmenter: dtw: …`.)
    #[error("dtw: no trials to segment")]
    NoTrials,
    /// Template discovery found nothing to use as the template.
    #[error("dtw: no repetition found in trial `{trial}` to use as the template: {why} (tried: autocorrelation period of each channel's velocity, then the most repeated stretch at that period; set `template = [t_start, t_end]` or use `manual`)")]
    NoTemplate {
        /// The template trial.
        trial: String,
        /// What discovery tried and found.
        why: String,
    },
    /// Every match of the template in a trial was rejected.
    #[error("dtw: every match of the template in trial `{trial}` was rejected: {}{tried}", list_rejected(.rejected))]
    AllRejected {
        /// The trial.
        trial: String,
        /// The rejected matches with their reasons.
        rejected: Vec<taskframe_core::segmentation::Rejected>,
        /// How the template was found (empty for a given template), as
        /// `; the template … was discovered at …`.
        tried: String,
    },
}

/// `[start, end] s reason` of each rejection, joined by `; `.
fn list_rejected(r: &[taskframe_core::segmentation::Rejected]) -> String {
    r.iter()
        .map(|r| format!("[{:.2}, {:.2}] s {}", r.start, r.end, r.reason))
        .collect::<Vec<_>>()
        .join("; ")
}

/// A stage error of stage `segmenter` with the [`DtwError`] as its source
/// (text `segmenter: <the DtwError>`).
impl From<DtwError> for taskframe_core::Error {
    fn from(e: DtwError) -> Self {
        taskframe_core::Error::caused("segmenter", e)
    }
}

/// A multivariate series: `n` samples of `d` values, row-major
/// (`data[i * d + c]` is channel `c` of sample `i`).
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    data: &'a [f64],
    dims: usize,
}

impl<'a> Series<'a> {
    /// A series of `data.len() / dims` samples; checks the shape and that
    /// every value is finite.
    pub fn new(data: &'a [f64], dims: usize) -> Result<Self, DtwError> {
        Self::named(data, dims, "x")
    }

    /// As [`Series::new`], naming the series in errors.
    pub fn named(data: &'a [f64], dims: usize, which: &'static str) -> Result<Self, DtwError> {
        if dims == 0 || data.len() / dims * dims != data.len() {
            return Err(DtwError::Shape {
                which,
                len: data.len(),
                dims,
            });
        }
        if data.is_empty() {
            return Err(DtwError::Empty(which));
        }
        if let Some(k) = data.iter().position(|v| !v.is_finite()) {
            return Err(DtwError::NonFinite {
                which,
                index: k / dims,
            });
        }
        Ok(Series { data, dims })
    }

    /// A series without the checks, for data this crate produced itself
    /// (finite, non-empty, `dims` > 0 dividing the length).
    pub(crate) fn trusted(data: &'a [f64], dims: usize) -> Self {
        debug_assert!(dims > 0 && !data.is_empty() && data.len() / dims * dims == data.len());
        Series { data, dims }
    }

    /// Number of samples n.
    pub fn len(&self) -> usize {
        self.data.len() / self.dims
    }

    /// True when there is no sample (never, for a checked series).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Number of channels d.
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Sample `i` (its `d` values).
    pub fn sample(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.dims..(i + 1) * self.dims]
    }

    /// The row-major values.
    pub fn data(&self) -> &'a [f64] {
        self.data
    }

    /// Channel-major copy, optionally with time reversed.
    fn channels(&self, reversed: bool) -> Vec<Vec<f64>> {
        let n = self.len();
        (0..self.dims)
            .map(|c| {
                (0..n)
                    .map(|i| {
                        let k = if reversed { n - 1 - i } else { i };
                        self.data[k * self.dims + c]
                    })
                    .collect()
            })
            .collect()
    }
}

/// Distance and optimal warping path.
#[derive(Debug, Clone, PartialEq)]
pub struct Alignment {
    /// `D(n−1, m−1)` or its root ([`Options::root`]).
    pub distance: f64,
    /// Matched index pairs `(i, j)` from `(0, 0)` to `(n−1, m−1)`; each step
    /// increases `i`, `j` or both by one.
    pub path: Vec<(usize, usize)>,
}

/// The band as `(below, above)`: cell `(i, j)` is inside iff
/// `−below ≤ j − i ≤ above` (module docs). `None` (no band) gives
/// `(n − 1, m − 1)`, every cell.
pub fn band_limits(n: usize, m: usize, band: Option<usize>) -> (usize, usize) {
    match band {
        None => (n.saturating_sub(1), m.saturating_sub(1)),
        Some(r) => (
            (r + n.saturating_sub(m)).min(n.saturating_sub(1)),
            (r + m.saturating_sub(n)).min(m.saturating_sub(1)),
        ),
    }
}

/// First row `lo` and number of cells of anti-diagonal `k` inside the grid
/// and the band.
#[inline(always)]
fn diag_range(k: usize, n: usize, m: usize, below: usize, above: usize) -> (usize, usize) {
    let k = k as isize;
    let (n, m, below, above) = (n as isize, m as isize, below as isize, above as isize);
    // j − i ≤ above with j = k − i  →  i ≥ ceil((k − above) / 2)
    let lo = 0.max(k - (m - 1)).max((k - above + 1).div_euclid(2));
    // i − j ≤ below  →  i ≤ floor((k + below) / 2)
    let hi = (n - 1).min(k).min((k + below).div_euclid(2));
    (lo as usize, (hi - lo + 1).max(0) as usize)
}

#[inline(always)]
fn min2(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// DTW distance of two univariate series (module docs for the recurrence,
/// band and peers). O(min(n, m)) memory; O(n·m) time, O((n + m)·r) with a
/// band.
pub fn distance(x: &[f64], y: &[f64], opts: &Options) -> Result<f64, DtwError> {
    let x = Series::named(x, 1, "x")?;
    let y = Series::named(y, 1, "y")?;
    distance_nd(x, y, opts)
}

/// DTW distance of two multivariate series with the same number of
/// channels (local cost summed over channels: `‖x_i − y_j‖²`, or its root
/// for [`Cost::Absolute`]).
pub fn distance_nd(x: Series<'_>, y: Series<'_>, opts: &Options) -> Result<f64, DtwError> {
    distance_nd_at(Level::best(), x, y, opts)
}

/// [`distance_nd`] with the kernel compiled for `level` (a level the CPU
/// lacks falls back to the best one below it). The result is bit-identical
/// on every level; for tests and benchmarks of the code paths.
pub fn distance_nd_at(
    level: Level,
    x: Series<'_>,
    y: Series<'_>,
    opts: &Options,
) -> Result<f64, DtwError> {
    if x.dims != y.dims {
        return Err(DtwError::Dims(x.dims, y.dims));
    }
    if let Some(d) = crate::strip::distance(level, x, y, opts) {
        return Ok(d);
    }
    Ok(dispatch(level, DistanceOp { x, y, opts }))
}

/// DTW distance and optimal path of two univariate series. Memory: one
/// byte per cell in the band.
pub fn warping_path(x: &[f64], y: &[f64], opts: &Options) -> Result<Alignment, DtwError> {
    let x = Series::named(x, 1, "x")?;
    let y = Series::named(y, 1, "y")?;
    warping_path_nd(x, y, opts)
}

/// DTW distance and optimal path of two multivariate series.
pub fn warping_path_nd(
    x: Series<'_>,
    y: Series<'_>,
    opts: &Options,
) -> Result<Alignment, DtwError> {
    warping_path_nd_at(Level::best(), x, y, opts)
}

/// [`warping_path_nd`] with the kernel compiled for `level` (a level the
/// CPU lacks falls back to the best one below it). Distance and path are
/// bit-identical on every level; for tests and benchmarks of the code paths.
pub fn warping_path_nd_at(
    level: Level,
    x: Series<'_>,
    y: Series<'_>,
    opts: &Options,
) -> Result<Alignment, DtwError> {
    if x.dims != y.dims {
        return Err(DtwError::Dims(x.dims, y.dims));
    }
    if let Some(a) = crate::strip::path(level, x, y, opts) {
        return Ok(a);
    }
    Ok(dispatch(level, PathOp { x, y, opts }))
}

/// [`distance_series`] as an operation for [`dispatch`].
struct DistanceOp<'a> {
    x: Series<'a>,
    y: Series<'a>,
    opts: &'a Options,
}

impl pulp::WithSimd for DistanceOp<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> f64 {
        distance_series(self.x, self.y, self.opts)
    }
}

/// [`path_series`] as an operation for [`dispatch`].
struct PathOp<'a> {
    x: Series<'a>,
    y: Series<'a>,
    opts: &'a Options,
}

impl pulp::WithSimd for PathOp<'_> {
    type Output = Alignment;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Alignment {
        path_series(self.x, self.y, self.opts)
    }
}

pub(crate) fn finish(d: f64, opts: &Options) -> f64 {
    if opts.root {
        d.sqrt()
    } else {
        d
    }
}

/// Computes local costs of anti-diagonal cells `i = lo..lo+len` into `out`:
/// `out[t] = c(x_{lo+t}, y_{k−lo−t})`. `xc`: channel-major x; `yr`:
/// channel-major reversed y, starting at the right offset.
#[inline(always)]
fn diag_costs(
    xc: &[Vec<f64>],
    yr: &[Vec<f64>],
    lo: usize,
    yoff: usize,
    cost: Cost,
    out: &mut [f64],
) {
    let len = out.len();
    out.iter_mut().for_each(|o| *o = 0.0);
    for (xd, yd) in xc.iter().zip(yr) {
        let xs = &xd[lo..lo + len];
        let ys = &yd[yoff..yoff + len];
        for ((o, &a), &b) in out.iter_mut().zip(xs).zip(ys) {
            let d = a - b;
            *o += d * d;
        }
    }
    if cost == Cost::Absolute {
        out.iter_mut().for_each(|o| *o = o.sqrt());
    }
}

/// The distance kernel; inlined into each instruction-set variant of
/// [`DistanceOp`] (everything it calls in the loop is `inline(always)`).
#[inline(always)]
fn distance_series(x: Series<'_>, y: Series<'_>, opts: &Options) -> f64 {
    // DTW is symmetric under transposition (the band convention too), so
    // let rows be the shorter series: buffers of min(n, m) + 2.
    let (x, y) = if x.len() <= y.len() { (x, y) } else { (y, x) };
    let (n, m) = (x.len(), y.len());
    let (below, above) = band_limits(n, m, opts.band);
    let xc = x.channels(false);
    let yr = y.channels(true);
    let inf = f64::INFINITY;
    // buf[i + 1] is row i; buf[0] is row −1. Element i of the buffers and
    // x[i − 1] sit on a 64-byte boundary when i is a multiple of 8, so that
    // after a short head of each diagonal the store and two of the loads
    // of the vector loop are aligned (no cache-line splits).
    let mut prev2 = Aligned::new(n + 2, inf, 0);
    let mut prev1 = Aligned::new(n + 2, inf, 0);
    let mut cur = Aligned::new(n + 2, inf, 0);
    let x1 = if x.dims == 1 {
        Aligned::from_slice(&xc[0], 1)
    } else {
        Aligned::new(0, 0.0, 0)
    };
    let mut tmp = vec![0.0; if x.dims > 1 { n } else { 0 }];
    prev2.get_mut()[0] = 0.0; // D(−1, −1)
    for k in 0..n + m - 1 {
        let (lo, len) = diag_range(k, n, m, below, above);
        let (prev2s, prev1s, curs) = (prev2.get(), prev1.get(), cur.get_mut());
        if len > 0 {
            let yoff = m - 1 + lo - k; // y[k − i] = yr[m − 1 − k + i]
            let out = &mut curs[lo + 1..lo + 1 + len];
            let a = &prev2s[lo..lo + len];
            let b = &prev1s[lo..lo + len];
            let c = &prev1s[lo + 1..lo + 1 + len];
            if x.dims == 1 {
                let xs = &x1.get()[lo..lo + len];
                let ys = &yr[0][yoff..yoff + len];
                // Head up to the first aligned cell, then the vector loop;
                // the same operations per cell in both.
                let h = ((8 - (lo + 1) % 8) % 8).min(len);
                let (o0, o1) = out.split_at_mut(h);
                let (xs0, xs1) = xs.split_at(h);
                let (ys0, ys1) = ys.split_at(h);
                let (a0, a1) = a.split_at(h);
                let (b0, b1) = b.split_at(h);
                let (c0, c1) = c.split_at(h);
                match opts.cost {
                    Cost::Squared => {
                        cells_squared(o0, xs0, ys0, a0, b0, c0);
                        cells_squared(o1, xs1, ys1, a1, b1, c1);
                    }
                    Cost::Absolute => {
                        cells_absolute(o0, xs0, ys0, a0, b0, c0);
                        cells_absolute(o1, xs1, ys1, a1, b1, c1);
                    }
                }
            } else {
                let t = &mut tmp[..len];
                diag_costs(&xc, &yr, lo, yoff, opts.cost, t);
                for ((((o, &ci), &a), &b), &c) in out.iter_mut().zip(t.iter()).zip(a).zip(b).zip(c)
                {
                    *o = ci + min2(min2(a, b), c);
                }
            }
        }
        // Guards: rows lo − 1 and lo + len of this diagonal are outside.
        curs[lo] = inf;
        if lo + len + 1 < curs.len() {
            curs[lo + len + 1] = inf;
        }
        std::mem::swap(&mut prev2, &mut prev1);
        std::mem::swap(&mut prev1, &mut cur);
    }
    finish(prev1.get()[n], opts)
}

/// One anti-diagonal stretch, squared cost: `o = (x − y)² + min(min(a, b), c)`.
#[inline(always)]
fn cells_squared(o: &mut [f64], xs: &[f64], ys: &[f64], a: &[f64], b: &[f64], c: &[f64]) {
    for (((((o, &xi), &yi), &a), &b), &c) in o.iter_mut().zip(xs).zip(ys).zip(a).zip(b).zip(c) {
        let d = xi - yi;
        *o = d * d + min2(min2(a, b), c);
    }
}

/// One anti-diagonal stretch, absolute cost: `o = |x − y| + min(min(a, b), c)`.
#[inline(always)]
fn cells_absolute(o: &mut [f64], xs: &[f64], ys: &[f64], a: &[f64], b: &[f64], c: &[f64]) {
    for (((((o, &xi), &yi), &a), &b), &c) in o.iter_mut().zip(xs).zip(ys).zip(a).zip(b).zip(c) {
        *o = (xi - yi).abs() + min2(min2(a, b), c);
    }
}

/// `len` values in a vector with up to 7 spare ones in front, placed so
/// that element `i` is 64-byte aligned exactly when `(i + shift) % 8 == 0`.
struct Aligned {
    v: Vec<f64>,
    off: usize,
    len: usize,
}

impl Aligned {
    fn new(len: usize, fill: f64, shift: usize) -> Aligned {
        let v = vec![fill; len + 8];
        // The allocation is 8-byte aligned; p: first index on a 64-byte
        // boundary.
        let p = ((64 - v.as_ptr() as usize % 64) % 64) / 8;
        Aligned {
            off: (p + shift) % 8,
            v,
            len,
        }
    }

    fn from_slice(s: &[f64], shift: usize) -> Aligned {
        let mut a = Aligned::new(s.len(), 0.0, shift);
        a.get_mut().copy_from_slice(s);
        a
    }

    #[inline(always)]
    fn get(&self) -> &[f64] {
        &self.v[self.off..self.off + self.len]
    }

    #[inline(always)]
    fn get_mut(&mut self) -> &mut [f64] {
        &mut self.v[self.off..self.off + self.len]
    }
}

/// Predecessor code bits stored per cell (0: diagonal).
const UP: u8 = 1;
const LEFT: u8 = 2;

/// The path kernel; inlined into each instruction-set variant of
/// [`PathOp`].
#[inline(always)]
fn path_series(x: Series<'_>, y: Series<'_>, opts: &Options) -> Alignment {
    let (n, m) = (x.len(), y.len());
    let (below, above) = band_limits(n, m, opts.band);
    let xc = x.channels(false);
    let yr = y.channels(true);
    let inf = f64::INFINITY;
    let diags = n + m - 1;
    // Per diagonal: first row and offset into `dirs`.
    let mut los = Vec::with_capacity(diags);
    let mut offs = Vec::with_capacity(diags + 1);
    let mut total = 0usize;
    for k in 0..diags {
        let (lo, len) = diag_range(k, n, m, below, above);
        los.push(lo);
        offs.push(total);
        total += len;
    }
    offs.push(total);
    let mut dirs = vec![0u8; total];
    let mut prev2 = vec![inf; n + 2];
    let mut prev1 = vec![inf; n + 2];
    let mut cur = vec![inf; n + 2];
    let mut tmp = vec![0.0; n];
    prev2[0] = 0.0;
    for k in 0..diags {
        let lo = los[k];
        let len = offs[k + 1] - offs[k];
        if len > 0 {
            let yoff = m - 1 + lo - k;
            let t = &mut tmp[..len];
            if x.dims == 1 {
                let xs = &xc[0][lo..lo + len];
                let ys = &yr[0][yoff..yoff + len];
                match opts.cost {
                    Cost::Squared => {
                        for ((o, &a), &b) in t.iter_mut().zip(xs).zip(ys) {
                            let d = a - b;
                            *o = d * d;
                        }
                    }
                    Cost::Absolute => {
                        for ((o, &a), &b) in t.iter_mut().zip(xs).zip(ys) {
                            *o = (a - b).abs();
                        }
                    }
                }
            } else {
                diag_costs(&xc, &yr, lo, yoff, opts.cost, t);
            }
            let out = &mut cur[lo + 1..lo + 1 + len];
            let dk = &mut dirs[offs[k]..offs[k + 1]];
            let a = &prev2[lo..lo + len];
            let b = &prev1[lo..lo + len];
            let c = &prev1[lo + 1..lo + 1 + len];
            for (((((o, dir), &ci), &a), &b), &c) in out
                .iter_mut()
                .zip(dk.iter_mut())
                .zip(t.iter())
                .zip(a)
                .zip(b)
                .zip(c)
            {
                // Tie-break diagonal > up > left; code bit 1: left,
                // bit 0: up (when not left).
                let up = b < a;
                let best_ab = min2(b, a);
                let left = c < best_ab;
                *o = ci + min2(c, best_ab);
                *dir = (u8::from(left) << 1) | u8::from(up);
            }
        }
        cur[lo] = inf;
        if lo + len + 1 < cur.len() {
            cur[lo + len + 1] = inf;
        }
        std::mem::swap(&mut prev2, &mut prev1);
        std::mem::swap(&mut prev1, &mut cur);
    }
    let distance = finish(prev1[n], opts);
    // Backtrack from (n−1, m−1).
    let mut path = Vec::with_capacity(n + m);
    let (mut i, mut j) = (n - 1, m - 1);
    path.push((i, j));
    while i > 0 || j > 0 {
        let k = i + j;
        let code = dirs[offs[k] + i - los[k]];
        if code & LEFT != 0 {
            j -= 1;
        } else if code & UP != 0 {
            i -= 1;
        } else {
            i -= 1;
            j -= 1;
        }
        path.push((i, j));
    }
    path.reverse();
    Alignment { distance, path }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Full-matrix reference of the module recurrence.
    fn brute(x: &[f64], y: &[f64], d: usize, opts: &Options) -> (f64, Vec<(usize, usize)>) {
        let (n, m) = (x.len() / d, y.len() / d);
        let (below, above) = band_limits(n, m, opts.band);
        let inf = f64::INFINITY;
        let mut dm = vec![vec![inf; m + 1]; n + 1];
        dm[0][0] = 0.0;
        for i in 0..n {
            for j in 0..m {
                let dj = j as isize - i as isize;
                if dj < -(below as isize) || dj > above as isize {
                    continue;
                }
                let mut c: f64 = (0..d).map(|q| (x[i * d + q] - y[j * d + q]).powi(2)).sum();
                if opts.cost == Cost::Absolute {
                    c = c.sqrt();
                }
                dm[i + 1][j + 1] = c + dm[i][j].min(dm[i][j + 1]).min(dm[i + 1][j]);
            }
        }
        let mut path = vec![(n - 1, m - 1)];
        let (mut i, mut j) = (n, m);
        while i > 1 || j > 1 {
            let (a, b, c) = (dm[i - 1][j - 1], dm[i - 1][j], dm[i][j - 1]);
            if a <= b && a <= c {
                i -= 1;
                j -= 1;
            } else if b <= c {
                i -= 1;
            } else {
                j -= 1;
            }
            path.push((i - 1, j - 1));
        }
        path.reverse();
        (finish(dm[n][m], opts), path)
    }

    /// Small deterministic generator (xorshift) for the tests.
    fn series(seed: &mut u64, len: usize) -> Vec<f64> {
        (0..len)
            .map(|_| crate::test_series::unit(seed) - 0.5)
            .collect()
    }

    #[test]
    fn wavefront_equals_full_matrix() {
        let mut seed = 0x9E3779B97F4A7C15u64;
        for case in 0..300 {
            let d = 1 + case % 3;
            let n = 1 + (case * 7) % 23;
            let m = 1 + (case * 11) % 29;
            let x = series(&mut seed, n * d);
            let y = series(&mut seed, m * d);
            let band = match case % 4 {
                0 => None,
                1 => Some(0),
                2 => Some(1),
                _ => Some(case % 6),
            };
            let cost = if case % 5 == 0 {
                Cost::Absolute
            } else {
                Cost::Squared
            };
            let opts = Options {
                cost,
                band,
                root: case % 2 == 0,
            };
            let (bd, bp) = brute(&x, &y, d, &opts);
            let xs = Series::new(&x, d).unwrap();
            let ys = Series::new(&y, d).unwrap();
            let dd = distance_nd(xs, ys, &opts).unwrap();
            assert!(
                (dd - bd).abs() <= 1e-12 * bd.max(1.0),
                "case {case}: {dd} vs {bd}"
            );
            let a = warping_path_nd(xs, ys, &opts).unwrap();
            assert!(
                (a.distance - bd).abs() <= 1e-12 * bd.max(1.0),
                "case {case}"
            );
            assert_eq!(a.path, bp, "case {case} n={n} m={m} band={band:?}");
        }
    }

    #[test]
    fn known_small_case() {
        // x = [0, 1, 2], y = [0, 2], |x − y|: D(1,0) = D(1,1) = 1, so at
        // (2,1) diagonal (1,0) and up (1,1) tie; the diagonal wins.
        let a = warping_path(&[0.0, 1.0, 2.0], &[0.0, 2.0], &Options::raw(Cost::Absolute)).unwrap();
        assert_eq!(a.distance, 1.0);
        assert_eq!(a.path, vec![(0, 0), (1, 0), (2, 1)]);
        let d = distance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0], &Options::default()).unwrap();
        assert_eq!(d, 0.0);
        // Band 0 on equal lengths: Euclidean distance.
        let d = distance(
            &[0.0, 0.0, 0.0],
            &[1.0, 2.0, 2.0],
            &Options::default().with_band(0),
        )
        .unwrap();
        assert!((d - 3.0).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_an_error() {
        let o = Options::default();
        assert_eq!(distance(&[], &[1.0], &o), Err(DtwError::Empty("x")));
        assert!(matches!(
            distance(&[1.0, f64::NAN], &[1.0], &o),
            Err(DtwError::NonFinite {
                which: "x",
                index: 1
            })
        ));
        assert!(matches!(
            Series::new(&[1.0, 2.0, 3.0], 2),
            Err(DtwError::Shape { .. })
        ));
        let a = Series::new(&[1.0, 2.0], 2).unwrap();
        let b = Series::new(&[1.0, 2.0], 1).unwrap();
        assert_eq!(distance_nd(a, b, &o), Err(DtwError::Dims(2, 1)));
    }
}
