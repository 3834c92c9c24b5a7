//! Friction pyramids and primitive wrenches (the conventions of docs/readme-quality.md).

use crate::contact_set::ContactSet;
use nalgebra::{Vector3, Vector6};

/// The default first tangent of a contact with unit normal `n`: normalize(n × x̂), or
/// normalize(n × ẑ) when n is within 1e-6 of ±x̂ (|n × x̂| < 1e-6).
pub fn default_tangent(normal: &Vector3<f64>) -> Vector3<f64> {
    let c = normal.cross(&Vector3::x());
    if c.norm() < 1e-6 {
        normal.cross(&Vector3::z()).normalize()
    } else {
        c.normalize()
    }
}

/// The unit first tangent of a contact with unit normal `n` from a given `tangent`: projected
/// onto the contact plane and normalised, or `tangent` itself, bit for bit, when it is a unit
/// vector in that plane to rounding already, so a contact set written out and read back gives
/// the same wrenches (renormalised, their last bits changed, and so did the triangulation of
/// the hull's coplanar facets: 4529 facets for 4672 on grasp 2). `None` when it is (nearly)
/// zero or parallel to `n`: under 1e-6 of its length is left in the plane.
pub fn plane_tangent(tangent: &Vector3<f64>, n: &Vector3<f64>) -> Option<Vector3<f64>> {
    let length = tangent.norm();
    let along = n.dot(tangent);
    if (length - 1.0).abs() <= 4.0 * f64::EPSILON && along.abs() <= 4.0 * f64::EPSILON {
        return Some(*tangent);
    }
    let t = tangent - n * along;
    (length > 0.0 && t.norm() > 1e-6 * length).then(|| t.normalize())
}

/// The primitive wrenches of a contact set: for each contact with μ > 0, m = `cone_edges`
/// pyramid edges f_j = n + μ (cos(2πj/m) t1 + sin(2πj/m) t2), t2 = n × t1 (unit normal force,
/// pyramid inscribed in the Coulomb cone); with μ = 0 the single wrench f = n. Each wrench is
/// w = (f, (p − c) × f / ρ). Contacts are taken in order, edges j = 0..m within a contact.
pub fn primitive_wrenches(set: &ContactSet) -> Vec<Vector6<f64>> {
    let m = set.cone_edges.max(1);
    let rho = set.torque_radius;
    let mut out = Vec::with_capacity(set.contacts.len() * m);
    for c in &set.contacts {
        let n = c.normal;
        let r = c.position - set.torque_origin;
        let push = |f: Vector3<f64>, out: &mut Vec<Vector6<f64>>| {
            let t = r.cross(&f) / rho;
            out.push(Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z));
        };
        if c.mu == 0.0 {
            push(n, &mut out);
            continue;
        }
        // A given tangent in the contact plane (defensive: loading already puts it there).
        let t1 =
            c.tangent.and_then(|t| plane_tangent(&t, &n)).unwrap_or_else(|| default_tangent(&n));
        let t2 = n.cross(&t1);
        for j in 0..m {
            let a = std::f64::consts::TAU * j as f64 / m as f64;
            let f = n + c.mu * (a.cos() * t1 + a.sin() * t2);
            push(f, &mut out);
        }
    }
    out
}
