//! Slice-based rigid-body kernels shared by the dynamic-size [`crate::RobotModel`] and
//! the fixed-size [`crate::Chain`]. Nothing here allocates.
//!
//! Conventions (Featherstone 2008, "Rigid Body Dynamics Algorithms", ch. 2–6, but with
//! plain 3-vectors instead of 6x6 matrices for speed): body `i` has its frame at the
//! URDF child link of joint `i`. A motion vector is `(w, v)` = angular velocity and
//! velocity of the body-frame origin, a force vector is `(n, f)` = moment about the
//! body-frame origin and force, both in body coordinates. A spatial inertia is kept as
//! mass `m`, first moment `h = m c` and rotational inertia `I_o` about the frame origin.

use nalgebra::{Matrix3, Vector3};

/// Kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (URDF `revolute`, limited).
    Revolute,
    /// Rotation about the axis without position limits (URDF `continuous`).
    Continuous,
    /// Translation along the axis (URDF `prismatic`).
    Prismatic,
}

impl JointKind {
    /// Whether the joint rotates.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// A rigid transform as rotation matrix and translation: `x_parent = r x_child + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Frame {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        }
    }
}

impl Frame {
    /// Composition `self * other`.
    #[inline]
    pub fn mul(&self, other: &Frame) -> Frame {
        Frame {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }
    pub fn from_iso(iso: &nalgebra::Isometry3<f64>) -> Frame {
        Frame {
            r: *iso.rotation.to_rotation_matrix().matrix(),
            p: iso.translation.vector,
        }
    }
    pub fn to_iso(self) -> nalgebra::Isometry3<f64> {
        let rot = nalgebra::Rotation3::from_matrix_unchecked(self.r);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::from(self.p),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        )
    }
}

/// One moving body of a serial chain (its joint and its merged inertia).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Body {
    /// Joint frame in the previous body's frame (or the base frame) at q = 0.
    pub origin: Frame,
    /// Whether `origin.r` is exactly the identity (skips a 3x3 product).
    pub origin_rot_identity: bool,
    /// Structure of the local rotation at any q ([`LocalRot::of`]).
    pub rot: LocalRot,
    pub kind: JointKind,
    /// Unit joint axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` (kg m) in the body frame.
    pub h: Vector3<f64>,
    /// Rotational inertia about the body-frame origin (kg m^2), body frame.
    pub inertia: Matrix3<f64>,
}

/// Structure of a body's local rotation `R(q) = origin.r * Rot(axis, q)`: a revolute
/// joint about a coordinate axis with an identity origin rotation has four entries that
/// are exactly zero at every q (those off the axis's row and column: Rodrigues' formula
/// gives `t a_i a_j -/+ s a_k` with the `a`'s zero). Products with `R` then skip the
/// terms with those zeros; every other term is summed in nalgebra's order (left to
/// right), so the results equal the full products wherever they are not exactly zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LocalRot {
    /// Any rotation: full 3x3 products.
    General,
    /// About the frame's x axis: zeros at (0,1), (0,2), (1,0), (2,0).
    X,
    /// About y: zeros at (0,1), (1,0), (1,2), (2,1).
    Y,
    /// About z: zeros at (0,2), (1,2), (2,0), (2,1).
    Z,
}

impl LocalRot {
    /// The structure of a joint's local rotation.
    pub(crate) fn of(kind: JointKind, axis: &Vector3<f64>, origin_rot_identity: bool) -> Self {
        if !kind.is_rotational() || !origin_rot_identity {
            return LocalRot::General;
        }
        match (axis.x == 0.0, axis.y == 0.0, axis.z == 0.0) {
            (false, true, true) => LocalRot::X,
            (true, false, true) => LocalRot::Y,
            (true, true, false) => LocalRot::Z,
            _ => LocalRot::General,
        }
    }

    /// `R v`.
    #[inline(always)]
    pub(crate) fn mul(self, r: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let e = |i: usize, j: usize| r[(i, j)];
        match self {
            LocalRot::General => r * v,
            LocalRot::X => Vector3::new(
                e(0, 0) * v.x,
                e(1, 1) * v.y + e(1, 2) * v.z,
                e(2, 1) * v.y + e(2, 2) * v.z,
            ),
            LocalRot::Y => Vector3::new(
                e(0, 0) * v.x + e(0, 2) * v.z,
                e(1, 1) * v.y,
                e(2, 0) * v.x + e(2, 2) * v.z,
            ),
            LocalRot::Z => Vector3::new(
                e(0, 0) * v.x + e(0, 1) * v.y,
                e(1, 0) * v.x + e(1, 1) * v.y,
                e(2, 2) * v.z,
            ),
        }
    }

    /// `R^T v`.
    #[inline(always)]
    pub(crate) fn tr_mul(self, r: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let e = |i: usize, j: usize| r[(i, j)];
        match self {
            LocalRot::General => r.transpose() * v,
            LocalRot::X => Vector3::new(
                e(0, 0) * v.x,
                e(1, 1) * v.y + e(2, 1) * v.z,
                e(1, 2) * v.y + e(2, 2) * v.z,
            ),
            LocalRot::Y => Vector3::new(
                e(0, 0) * v.x + e(2, 0) * v.z,
                e(1, 1) * v.y,
                e(0, 2) * v.x + e(2, 2) * v.z,
            ),
            LocalRot::Z => Vector3::new(
                e(0, 0) * v.x + e(1, 0) * v.y,
                e(0, 1) * v.x + e(1, 1) * v.y,
                e(2, 2) * v.z,
            ),
        }
    }

    /// `A R` (columns of the result are `A` times the columns of `R`).
    /// Row by row, one `match` per call (not per entry), every entry the
    /// same sum as before.
    #[inline(always)]
    pub(crate) fn right_mul(self, a: &Matrix3<f64>, r: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            LocalRot::General => a * r,
            LocalRot::X => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)],
                    y * r[(1, 1)] + z * r[(2, 1)],
                    y * r[(1, 2)] + z * r[(2, 2)],
                ]
            }),
            LocalRot::Y => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)] + z * r[(2, 0)],
                    y * r[(1, 1)],
                    x * r[(0, 2)] + z * r[(2, 2)],
                ]
            }),
            LocalRot::Z => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)] + y * r[(1, 0)],
                    x * r[(0, 1)] + y * r[(1, 1)],
                    z * r[(2, 2)],
                ]
            }),
        }
    }

    /// `R A` (columns of the result are `R` times the columns of `A`).
    #[inline(always)]
    pub(crate) fn left_mul(self, r: &Matrix3<f64>, a: &Matrix3<f64>) -> Matrix3<f64> {
        if self == LocalRot::General {
            return r * a;
        }
        let c = |j: usize| self.mul(r, &Vector3::new(a[(0, j)], a[(1, j)], a[(2, j)]));
        let (c0, c1, c2) = (c(0), c(1), c(2));
        Matrix3::from_columns(&[c0, c1, c2])
    }

    /// `A R^T`: entry (i, j) is row i of `A` times row j of `R`, one
    /// `match` per call.
    #[inline(always)]
    pub(crate) fn right_mul_tr(self, a: &Matrix3<f64>, r: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            LocalRot::General => a * r.transpose(),
            LocalRot::X => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)],
                    y * r[(1, 1)] + z * r[(1, 2)],
                    y * r[(2, 1)] + z * r[(2, 2)],
                ]
            }),
            LocalRot::Y => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)] + z * r[(0, 2)],
                    y * r[(1, 1)],
                    x * r[(2, 0)] + z * r[(2, 2)],
                ]
            }),
            LocalRot::Z => by_rows(a, |x, y, z| {
                [
                    x * r[(0, 0)] + y * r[(0, 1)],
                    x * r[(1, 0)] + y * r[(1, 1)],
                    z * r[(2, 2)],
                ]
            }),
        }
    }
}

/// The matrix whose row `i` is `f` of row `i` of `a`.
#[inline(always)]
fn by_rows(a: &Matrix3<f64>, f: impl Fn(f64, f64, f64) -> [f64; 3]) -> Matrix3<f64> {
    let g = |i: usize| f(a[(i, 0)], a[(i, 1)], a[(i, 2)]);
    let (r0, r1, r2) = (g(0), g(1), g(2));
    Matrix3::new(
        r0[0], r0[1], r0[2], r1[0], r1[1], r1[2], r2[0], r2[1], r2[2],
    )
}

/// Per-body scratch space of the kernels.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Scratch {
    /// Body frame in the previous body's frame at the current q.
    pub local: Frame,
    /// Body frame in the base frame.
    pub world: Frame,
    pub w: Vector3<f64>,
    pub v: Vector3<f64>,
    pub aw: Vector3<f64>,
    pub av: Vector3<f64>,
    pub n: Vector3<f64>,
    pub f: Vector3<f64>,
}

#[inline]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rodrigues' formula: rotation by angle `q` about unit axis `a`,
/// `R = cos q I + sin q [a]x + (1 - cos q) a a^T`.
#[inline]
pub(crate) fn axis_angle(a: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (a.x, a.y, a.z);
    Matrix3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// Local transforms `X_i(q_i) = origin_i * motion_i(q_i)` (parent -> body i).
#[inline]
pub(crate) fn update_local(bodies: &[Body], q: &[f64], s: &mut [Scratch]) {
    for i in 0..bodies.len() {
        let b = &bodies[i];
        s[i].local = match b.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let r = axis_angle(&b.axis, q[i]);
                Frame {
                    r: if b.origin_rot_identity {
                        r
                    } else {
                        b.origin.r * r
                    },
                    p: b.origin.p,
                }
            }
            JointKind::Prismatic => Frame {
                r: b.origin.r,
                p: b.origin.p + b.origin.r * (b.axis * q[i]),
            },
        };
    }
}

/// World transforms `T_0i = T_0,i-1 X_i`; needs [`update_local`] first.
#[inline]
pub(crate) fn update_world(bodies: &[Body], s: &mut [Scratch]) {
    let mut prev = Frame::default();
    for (si, b) in s.iter_mut().zip(bodies) {
        // prev * local, the rotation product without the local rotation's zeros;
        // carried in registers (not re-read from `si.world`, which stalls the
        // store forwarding).
        let world = Frame {
            r: b.rot.right_mul(&prev.r, &si.local.r),
            p: prev.r * si.local.p + prev.p,
        };
        si.world = world;
        prev = world;
    }
}

/// [`update_local`] then [`update_world`].
#[inline]
pub(crate) fn update_frames(bodies: &[Body], q: &[f64], s: &mut [Scratch]) {
    update_local(bodies, q, s);
    update_world(bodies, s);
}

/// Pose of a point frame rigidly attached to the last body (or to the base when the
/// chain has no moving joints).
#[inline]
pub(crate) fn end_frame(s: &[Scratch], offset: &Frame) -> Frame {
    match s.last() {
        Some(last) => last.world.mul(offset),
        None => *offset,
    }
}

/// Geometric Jacobian at point `p_tool` (base coordinates), written column-major into
/// `jac` (6 x n, rows 0..3 linear velocity of the point, rows 3..6 angular velocity,
/// both in base coordinates). Column i: revolute `[a_i x (p - o_i); a_i]`, prismatic
/// `[a_i; 0]` with `a_i` the world joint axis and `o_i` the joint origin
/// (Siciliano et al. 2009, "Robotics", eq. 3.30). Needs [`update_frames`] first.
#[inline]
pub(crate) fn jacobian(bodies: &[Body], s: &[Scratch], p_tool: &Vector3<f64>, jac: &mut [f64]) {
    for i in 0..bodies.len() {
        jacobian_column(bodies, s, i, p_tool, jac);
    }
}

/// Recursive Newton–Euler inverse dynamics (Featherstone 2008, Table 5.1; Luh, Walker &
/// Paul 1980): `tau = M(q) qdd + C(q, qd) qd + g(q)`, with gravity entering as a base
/// acceleration `a_0 = -gravity`. `qd = None` / `qdd = None` mean zeros. Needs the
/// `local` frames from [`update_frames`].
#[inline]
pub(crate) fn rnea(
    bodies: &[Body],
    s: &mut [Scratch],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    let n = bodies.len();
    let mut prev = RneaCarry::base(gravity);
    for i in 0..n {
        rnea_forward(bodies, s, i, qd, qdd, &mut prev);
    }
    for i in (0..n).rev() {
        rnea_backward(bodies, s, i, tau);
    }
}

/// Velocity and acceleration of the previous body carried along the forward pass.
#[derive(Clone, Copy)]
pub(crate) struct RneaCarry {
    w: Vector3<f64>,
    v: Vector3<f64>,
    aw: Vector3<f64>,
    av: Vector3<f64>,
}

impl RneaCarry {
    /// The base: at rest, accelerating at `-gravity`.
    #[inline]
    pub(crate) fn base(gravity: &Vector3<f64>) -> Self {
        RneaCarry {
            w: Vector3::zeros(),
            v: Vector3::zeros(),
            aw: Vector3::zeros(),
            av: -gravity,
        }
    }
}

/// Forward pass of [`rnea`] for body `i`: its velocity, acceleration and the force
/// `f = I a + v x* (I v)` (into `s[i]`).
#[inline(always)]
pub(crate) fn rnea_forward(
    bodies: &[Body],
    s: &mut [Scratch],
    i: usize,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    prev: &mut RneaCarry,
) {
    let b = &bodies[i];
    let x = s[i].local;
    let rot = b.rot;
    let dq = qd.map_or(0.0, |d| d[i]);
    let ddq = qdd.map_or(0.0, |d| d[i]);
    let RneaCarry { w, v, aw, av } = *prev;
    // Motion transform parent -> body: w' = R^T w, v' = R^T (v + w x p).
    let mut wi = rot.tr_mul(&x.r, &w);
    let mut vi = rot.tr_mul(&x.r, &(v + w.cross(&x.p)));
    let mut awi = rot.tr_mul(&x.r, &aw);
    let mut avi = rot.tr_mul(&x.r, &(av + aw.cross(&x.p)));
    // Joint motion subspace S = (a, 0) revolute, (0, a) prismatic.
    if b.kind.is_rotational() {
        let sq = b.axis * dq;
        wi += sq;
        // a += S qdd + v x (S qd) (without the zero S qdd when qdd = 0)
        awi += match qdd {
            Some(_) => b.axis * ddq + wi.cross(&sq),
            None => wi.cross(&sq),
        };
        avi += vi.cross(&sq);
    } else {
        let sq = b.axis * dq;
        vi += sq;
        avi += b.axis * ddq + wi.cross(&sq);
    }
    // f = I a + v x* (I v), with I v = (I_o w + h x v, m v - h x w).
    let iv_n = b.inertia * wi + b.h.cross(&vi);
    let iv_f = vi * b.mass - b.h.cross(&wi);
    let ia_n = b.inertia * awi + b.h.cross(&avi);
    let ia_f = avi * b.mass - b.h.cross(&awi);
    s[i].n = ia_n + wi.cross(&iv_n) + vi.cross(&iv_f);
    s[i].f = ia_f + wi.cross(&iv_f);
    s[i].w = wi;
    s[i].v = vi;
    s[i].aw = awi;
    s[i].av = avi;
    *prev = RneaCarry {
        w: wi,
        v: vi,
        aw: awi,
        av: avi,
    };
}

/// Backward pass of [`rnea`] for body `i` (after bodies `i+1..n`): its joint torque,
/// and its force added to the parent's.
#[inline(always)]
pub(crate) fn rnea_backward(bodies: &[Body], s: &mut [Scratch], i: usize, tau: &mut [f64]) {
    let b = &bodies[i];
    tau[i] = if b.kind.is_rotational() {
        b.axis.dot(&s[i].n)
    } else {
        b.axis.dot(&s[i].f)
    };
    if i > 0 {
        // Force transform body -> parent: f' = R f, n' = R n + p x f'.
        let x = &s[i].local;
        let fp = b.rot.mul(&x.r, &s[i].f);
        let np = b.rot.mul(&x.r, &s[i].n) + x.p.cross(&fp);
        s[i - 1].f += fp;
        s[i - 1].n += np;
    }
}

/// The constant part of the composite-inertia transfer of [`crba`]: for a
/// revolute body `i > 0` (its joint origin `p` does not move with q),
/// `m_i [p]x^2` with `m_i` the mass of bodies `i..n` summed as [`crba`]
/// sums it; zero (unused) for body 0 and for prismatic bodies.
pub(crate) fn crba_constants(bodies: &[Body], out: &mut [Matrix3<f64>]) {
    let n = bodies.len();
    let mut cm = 0.0;
    for i in (0..n).rev() {
        cm = if i + 1 < n {
            bodies[i].mass + cm
        } else {
            bodies[i].mass
        };
        out[i] = if i > 0 && bodies[i].kind.is_rotational() {
            let px = skew(&bodies[i].origin.p);
            px * px * cm
        } else {
            Matrix3::zeros()
        };
    }
}

/// `[a]x [p]x + [p]x [a]x`, entry by entry as nalgebra's 3x3 product sums
/// it (left to right) without the terms that are zero by the skew structure.
#[inline]
fn skew_sym_product(a: &Vector3<f64>, p: &Vector3<f64>) -> Matrix3<f64> {
    // [a]x [b]x: rows (0, -a2, a1), (a2, 0, -a0), (-a1, a0, 0) times columns
    // (0, b2, -b1), (-b2, 0, b0), (b1, -b0, 0).
    let ab = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let (a0, a1, a2) = (a.x, a.y, a.z);
        let (b0, b1, b2) = (b.x, b.y, b.z);
        Matrix3::new(
            (-a2) * b2 + a1 * (-b1),
            a1 * b0,
            (-a2) * (-b0),
            (-a0) * (-b1),
            a2 * (-b2) + (-a0) * b0,
            a2 * b1,
            a0 * b2,
            (-a1) * (-b2),
            (-a1) * b1 + a0 * (-b0),
        )
    };
    ab(a, p) + ab(p, a)
}

/// Composite-rigid-body algorithm (Featherstone 2008, Table 6.2; Walker & Orin 1982):
/// joint-space inertia `M(q)` written column-major into `m` (n x n, symmetric).
/// Needs the `local` frames from [`update_frames`]. `constants`: the output of
/// [`crba_constants`] for these bodies (computed here when `None`).
#[inline]
pub(crate) fn crba(
    bodies: &[Body],
    s: &mut [Scratch],
    m: &mut [f64],
    constants: Option<&[Matrix3<f64>]>,
) {
    let mut carry = CrbaCarry::default();
    for i in (0..bodies.len()).rev() {
        crba_step(bodies, s, i, m, constants, &mut carry);
    }
}

/// What [`crba_step`] of body `i` hands to body `i - 1` (a serial chain: its
/// only child): the composite inertia of bodies `i..n` in the parent's
/// coordinates, `(m, h, I)`, to be added to the parent's own. Carried in
/// registers from one step to the next instead of through the scratch space.
#[derive(Clone, Copy, Default)]
pub(crate) struct CrbaCarry {
    cm: f64,
    ch: Vector3<f64>,
    ci: Matrix3<f64>,
    /// False before the last body (nothing to add).
    set: bool,
}

/// [`crba`] for body `i` (after bodies `i+1..n`, whose composite inertia is in
/// `carry`): row and column `i` of `M` up to the diagonal, and the composite
/// inertia of `i` in its parent's coordinates into `carry`.
#[inline(always)]
pub(crate) fn crba_step(
    bodies: &[Body],
    s: &[Scratch],
    i: usize,
    m: &mut [f64],
    constants: Option<&[Matrix3<f64>]>,
    carry: &mut CrbaCarry,
) {
    let n = bodies.len();
    // The composite inertia of bodies i..n: body i's own plus its child's.
    let b = &bodies[i];
    let (cm, ch, ci) = if carry.set {
        (b.mass + carry.cm, b.h + carry.ch, b.inertia + carry.ci)
    } else {
        (b.mass, b.h, b.inertia)
    };
    // F = I^c_i S_i in body i coordinates.
    let a = bodies[i].axis;
    let (mut fn_, mut ff) = if bodies[i].kind.is_rotational() {
        (ci * a, -ch.cross(&a))
    } else {
        (ch.cross(&a), a * cm)
    };
    let dot = |k: usize, fn_: &Vector3<f64>, ff: &Vector3<f64>| {
        let b = &bodies[k];
        if b.kind.is_rotational() {
            b.axis.dot(fn_)
        } else {
            b.axis.dot(ff)
        }
    };
    m[i + n * i] = dot(i, &fn_, &ff);
    let mut j = i;
    while j > 0 {
        let x = &s[j].local;
        let rot = bodies[j].rot;
        let f2 = rot.mul(&x.r, &ff);
        fn_ = rot.mul(&x.r, &fn_) + x.p.cross(&f2);
        ff = f2;
        j -= 1;
        let mij = dot(j, &fn_, &ff);
        m[i + n * j] = mij;
        m[j + n * i] = mij;
    }
    if i > 0 {
        // Composite inertia to the parent: m' = m, h' = R h + m p,
        // I' = R I R^T - ([R h]x [p]x + [p]x [R h]x + m [p]x^2).
        let x = &s[i].local;
        let rot = bodies[i].rot;
        let rh = rot.mul(&x.r, &ch);
        let ppm = match constants {
            Some(c) if bodies[i].kind.is_rotational() => c[i],
            _ => {
                let px = skew(&x.p);
                px * px * cm
            }
        };
        let rir = rot.right_mul_tr(&rot.left_mul(&x.r, &ci), &x.r);
        let ip = rir - (skew_sym_product(&rh, &x.p) + ppm);
        let dh = rh + x.p * cm;
        *carry = CrbaCarry {
            cm,
            ch: dh,
            ci: ip,
            set: true,
        };
    }
}

/// Column `i` of the tool Jacobian (see [`jacobian`]).
#[inline(always)]
fn jacobian_column(
    bodies: &[Body],
    s: &[Scratch],
    i: usize,
    p_tool: &Vector3<f64>,
    jac: &mut [f64],
) {
    let a = s[i].world.r * bodies[i].axis;
    let col = &mut jac[6 * i..6 * i + 6];
    if bodies[i].kind.is_rotational() {
        let lin = a.cross(&(p_tool - s[i].world.p));
        col[0] = lin.x;
        col[1] = lin.y;
        col[2] = lin.z;
        col[3] = a.x;
        col[4] = a.y;
        col[5] = a.z;
    } else {
        col[0] = a.x;
        col[1] = a.y;
        col[2] = a.z;
        col[3] = 0.0;
        col[4] = 0.0;
        col[5] = 0.0;
    }
}

/// [`jacobian`], [`crba`] and [`rnea`] in one sweep over the bodies, their
/// independent recursions interleaved (the CRBA from the tip while the RNEA's forward
/// pass goes from the base; the Jacobian's columns during the RNEA's backward pass),
/// so that the processor overlaps them. Each output gets exactly the operations of the
/// separate kernels. Needs [`update_frames`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn jacobian_crba_rnea(
    bodies: &[Body],
    s: &mut [Scratch],
    p_tool: &Vector3<f64>,
    jac: &mut [f64],
    m: &mut [f64],
    constants: Option<&[Matrix3<f64>]>,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    gravity: &Vector3<f64>,
    tau: &mut [f64],
) {
    let n = bodies.len();
    let mut carry = CrbaCarry::default();
    let mut prev = RneaCarry::base(gravity);
    for k in 0..n {
        rnea_forward(bodies, s, k, qd, qdd, &mut prev);
        crba_step(bodies, s, n - 1 - k, m, constants, &mut carry);
    }
    for i in (0..n).rev() {
        rnea_backward(bodies, s, i, tau);
        jacobian_column(bodies, s, i, p_tool, jac);
    }
}

/// Tool-point bias acceleration `Jdot qd = [a_p; a_w]` in base coordinates: the
/// classical linear acceleration of the tool point and the angular acceleration when
/// `qdd = 0`. From the spatial acceleration `(a_w, a_v)` and velocity `(w, v)` of the
/// last body (Featherstone 2008, eq. 2.47: classical `a_o = a_v + w x v`), for the
/// point `p` (body coordinates): `a_p = a_v + a_w x p + w x (v + w x p)`. Needs
/// [`rnea`] run with `qdd = None`, zero gravity, and the world frames.
#[inline]
pub(crate) fn bias_acceleration(s: &[Scratch], offset: &Frame) -> (Vector3<f64>, Vector3<f64>) {
    let Some(last) = s.last() else {
        return (Vector3::zeros(), Vector3::zeros());
    };
    let p = offset.p;
    let vp = last.v + last.w.cross(&p);
    let ap = last.av + last.aw.cross(&p) + last.w.cross(&vp);
    (last.world.r * ap, last.world.r * last.aw)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The structured products with a coordinate-axis rotation give the full
    /// products' numbers bit for bit (generic operands: no exact zeros).
    #[test]
    fn structured_rotation_products_equal_the_full_ones() {
        let v = Vector3::new(0.37, -1.21, 0.83);
        let a = Matrix3::from_fn(|i, j| ((3 * i + j) as f64 * 0.61 + 0.2).sin());
        for (axis, kind) in [
            (Vector3::x(), LocalRot::X),
            (-Vector3::y(), LocalRot::Y),
            (Vector3::z(), LocalRot::Z),
        ] {
            assert_eq!(LocalRot::of(JointKind::Revolute, &axis, true), kind);
            assert_eq!(
                LocalRot::of(JointKind::Revolute, &axis, false),
                LocalRot::General
            );
            for q in [0.3, -2.1, 1.4] {
                let r = axis_angle(&axis, q);
                assert_eq!(kind.mul(&r, &v), r * v);
                assert_eq!(kind.tr_mul(&r, &v), r.transpose() * v);
                assert_eq!(kind.right_mul(&a, &r), a * r);
                assert_eq!(kind.left_mul(&r, &a), r * a);
                assert_eq!(kind.right_mul_tr(&a, &r), a * r.transpose());
            }
        }
        let tilted = Vector3::new(0.0, 0.6, 0.8);
        assert_eq!(
            LocalRot::of(JointKind::Revolute, &tilted, true),
            LocalRot::General
        );
        assert_eq!(
            LocalRot::of(JointKind::Prismatic, &Vector3::z(), true),
            LocalRot::General
        );
    }

    /// The skew products without their zero terms equal nalgebra's.
    #[test]
    fn skew_products_equal_the_full_ones() {
        let (a, p) = (Vector3::new(0.3, -0.7, 1.1), Vector3::new(-0.2, 0.05, 0.4));
        let (ax, px) = (skew(&a), skew(&p));
        assert_eq!(skew_sym_product(&a, &p), ax * px + px * ax);
    }
}
