//! Seeded wrench sets for tests and benchmarks.
//!
//! Wrenches follow docs/readme-quality.md exactly (computed here, independently of the library): edge j of
//! m: f = n + μ(cos(2πj/m) t1 + sin(2πj/m) t2), t1 = normalize(n × x̂) (normalize(n × ẑ) when n is
//! within 1e-6 of ±x̂), t2 = n × t1; w = (f, (p − c) × f / ρ).
//!
//! [`wrench_set`] builds one set of a given [`SetKind`] from a seed; [`random_kind_set`] draws
//! the kind too (the mix used by the oracle comparisons); [`grasp`] builds an n-contact
//! friction-pyramid grasp with a chosen edge count (benchmarks).

use nalgebra::{Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal, UnitSphere};

pub type V6 = Vector6<f64>;

/// One point contact: position, inward unit normal, friction coefficient.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    pub p: Vector3<f64>,
    pub n: Vector3<f64>,
    pub mu: f64,
}

/// The default first tangent (docs/readme-quality.md).
pub fn default_tangent(n: &Vector3<f64>) -> Vector3<f64> {
    let x = Vector3::x();
    if (n - x).norm() < 1e-6 || (n + x).norm() < 1e-6 {
        n.cross(&Vector3::z()).normalize()
    } else {
        n.cross(&x).normalize()
    }
}

/// Friction-pyramid wrenches of the contacts (m edges each), torque origin c, radius ρ.
pub fn pyramid_wrenches(contacts: &[Contact], m: usize, c: Vector3<f64>, rho: f64) -> Vec<V6> {
    let mut out = Vec::with_capacity(contacts.len() * m);
    for ct in contacts {
        let t1 = default_tangent(&ct.n);
        let t2 = ct.n.cross(&t1);
        for j in 0..m {
            let a = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
            let f = ct.n + ct.mu * (a.cos() * t1 + a.sin() * t2);
            let tau = (ct.p - c).cross(&f) / rho;
            out.push(V6::new(f.x, f.y, f.z, tau.x, tau.y, tau.z));
        }
    }
    out
}

/// Kinds of generated sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetKind {
    /// Gaussian points around the origin (usually force closure for n ≥ 12 or so).
    RandomPoints,
    /// Pairs ±g (plus 10 % noise): the origin is almost always inside.
    Symmetric,
    /// Gaussian points shifted away from the origin (often not force closure).
    ShiftedPoints,
    /// Contacts on the unit sphere, inward normals (ρ = 1, c = 0).
    SphereGrasp,
    /// Contacts on the faces of a random box, inward normals; contacts often share a face (a
    /// plane and a normal), as a palm lying on a face does.
    BoxGrasp,
    /// Points within 1e-6 of a hyperplane through or near the origin (thin sets).
    NearDegenerate,
    /// Random points with some of them duplicated (exactly or to 1e-13).
    Duplicated,
    /// A random subset of the hypercube {±1}⁶, randomly rotated: many coplanar points per facet.
    HypercubeSubset,
    /// Points on a 4- or 5-dimensional flat through the origin (rank-deficient).
    Flat,
}

pub const ALL_KINDS: [SetKind; 9] = [
    SetKind::RandomPoints,
    SetKind::Symmetric,
    SetKind::ShiftedPoints,
    SetKind::SphereGrasp,
    SetKind::BoxGrasp,
    SetKind::NearDegenerate,
    SetKind::Duplicated,
    SetKind::HypercubeSubset,
    SetKind::Flat,
];

fn gauss6(rng: &mut ChaCha8Rng) -> V6 {
    V6::from_fn(|_, _| StandardNormal.sample(rng))
}

fn unit3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let a: [f64; 3] = UnitSphere.sample(rng);
    Vector3::new(a[0], a[1], a[2])
}

fn symmetric(rng: &mut ChaCha8Rng, size: usize) -> Vec<V6> {
    let mut w = Vec::with_capacity(size);
    while w.len() < size {
        let g = gauss6(rng);
        w.push(g + gauss6(rng) * 0.1);
        if w.len() < size {
            w.push(-g + gauss6(rng) * 0.1);
        }
    }
    w
}

/// A random orthogonal 6×6 matrix (QR of a Gaussian matrix).
pub fn random_rotation(rng: &mut ChaCha8Rng) -> Matrix6<f64> {
    let g = Matrix6::from_fn(|_, _| StandardNormal.sample(rng));
    g.qr().q()
}

/// Random contacts on the unit sphere.
pub fn sphere_contacts(rng: &mut ChaCha8Rng, k: usize) -> Vec<Contact> {
    (0..k)
        .map(|_| {
            let p = unit3(rng);
            Contact { p, n: -p, mu: rng.random_range(0.2..1.0) }
        })
        .collect()
}

/// Random contacts on the faces of a box with random half extents; returns contacts and ρ.
pub fn box_contacts(rng: &mut ChaCha8Rng, k: usize) -> (Vec<Contact>, f64) {
    let half = Vector3::new(
        rng.random_range(0.3..1.0),
        rng.random_range(0.3..1.0),
        rng.random_range(0.3..1.0),
    );
    let mu = rng.random_range(0.2..1.0);
    // Few faces so contacts share planes and normals.
    let faces: Vec<(usize, f64)> = (0..rng.random_range(2..=6))
        .map(|_| (rng.random_range(0..3), if rng.random_bool(0.5) { 1.0 } else { -1.0 }))
        .collect();
    let contacts = (0..k)
        .map(|_| {
            let (axis, sign) = faces[rng.random_range(0..faces.len())];
            let mut p = Vector3::new(
                rng.random_range(-half.x..half.x),
                rng.random_range(-half.y..half.y),
                rng.random_range(-half.z..half.z),
            );
            p[axis] = sign * half[axis];
            let mut n = Vector3::zeros();
            n[axis] = -sign;
            Contact { p, n, mu }
        })
        .collect();
    (contacts, half.norm())
}

/// An n-contact, m-edge friction-pyramid grasp on a sphere (`on_box = false`) or a box.
pub fn grasp(seed: u64, contacts: usize, edges: usize, on_box: bool) -> Vec<V6> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    if on_box {
        let (c, rho) = box_contacts(&mut rng, contacts);
        pyramid_wrenches(&c, edges, Vector3::zeros(), rho)
    } else {
        let c = sphere_contacts(&mut rng, contacts);
        pyramid_wrenches(&c, edges, Vector3::zeros(), 1.0)
    }
}

/// A set of the given kind with about `size` points (grasps: `size` is the point budget; the
/// contact and edge counts are chosen to fit it). Sizes ≤ 16 suit the brute-force oracle.
pub fn wrench_set(kind: SetKind, size: usize, seed: u64) -> Vec<V6> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let size = size.max(1);
    match kind {
        SetKind::RandomPoints => (0..size).map(|_| gauss6(&mut rng)).collect(),
        SetKind::Symmetric => symmetric(&mut rng, size),
        SetKind::ShiftedPoints => {
            let shift = gauss6(&mut rng).normalize() * rng.random_range(0.0..2.0);
            (0..size).map(|_| gauss6(&mut rng) + shift).collect()
        }
        SetKind::SphereGrasp | SetKind::BoxGrasp => {
            // 1–2 contacts with many edges, or 3–4 contacts with few, to fit the budget.
            let k = rng.random_range(1..=4usize);
            let edges = (size / k).clamp(3, 8);
            if kind == SetKind::SphereGrasp {
                let c = sphere_contacts(&mut rng, k);
                pyramid_wrenches(&c, edges, Vector3::zeros(), 1.0)
            } else {
                let (c, rho) = box_contacts(&mut rng, k);
                pyramid_wrenches(&c, edges, Vector3::zeros(), rho)
            }
        }
        SetKind::NearDegenerate => {
            let normal = gauss6(&mut rng).normalize();
            let offset = rng.random_range(-1e-6..1e-6);
            (0..size)
                .map(|_| {
                    let g = gauss6(&mut rng);
                    let on = g - normal * normal.dot(&g) + normal * offset;
                    on + normal * rng.random_range(-1e-6..1e-6)
                })
                .collect()
        }
        SetKind::Duplicated => {
            let base = size.div_ceil(2).max(1);
            let mut w = if rng.random_bool(0.5) {
                symmetric(&mut rng, base)
            } else {
                (0..base).map(|_| gauss6(&mut rng)).collect()
            };
            while w.len() < size {
                let i = rng.random_range(0..base);
                let jitter = if rng.random_bool(0.5) { 0.0 } else { 1e-13 };
                let d = w[i] + gauss6(&mut rng) * jitter;
                w.push(d);
            }
            w
        }
        SetKind::HypercubeSubset => {
            let rot = random_rotation(&mut rng);
            let mut all: Vec<usize> = (0..64).collect();
            // Partial Fisher–Yates.
            let take = size.min(64);
            for i in 0..take {
                let j = rng.random_range(i..64);
                all.swap(i, j);
            }
            all[..take]
                .iter()
                .map(|&b| {
                    let v = V6::from_fn(|r, _| if b >> r & 1 == 1 { 1.0 } else { -1.0 });
                    rot * v
                })
                .collect()
        }
        SetKind::Flat => {
            let dim = rng.random_range(4..=5usize);
            let rot = random_rotation(&mut rng);
            (0..size)
                .map(|_| {
                    let mut g = gauss6(&mut rng);
                    for r in dim..6 {
                        g[r] = 0.0;
                    }
                    rot * g
                })
                .collect()
        }
    }
}

/// Draws a kind (uniformly) and a size in `min_size..=max_size`, then builds the set.
pub fn random_kind_set(seed: u64, min_size: usize, max_size: usize) -> (SetKind, Vec<V6>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let kind = ALL_KINDS[rng.random_range(0..ALL_KINDS.len())];
    let size = rng.random_range(min_size..=max_size);
    (kind, wrench_set(kind, size, seed))
}

/// The 6-D cross-polytope: the 12 wrenches ±e_i (ε = 1/√6, v = 2⁶/720).
pub fn cross_polytope() -> Vec<V6> {
    (0..12)
        .map(|k| {
            V6::from_fn(|i, _| {
                if i == k / 2 {
                    if k % 2 == 0 {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    0.0
                }
            })
        })
        .collect()
}

/// The 6-D hypercube: the 64 wrenches {±1}⁶ (ε = 1, v = 64).
pub fn hypercube() -> Vec<V6> {
    (0..64u32).map(|m| V6::from_fn(|i, _| if m >> i & 1 == 1 { 1.0 } else { -1.0 })).collect()
}
