//! Hull slices: known polytopes (cross-polytope, hypercube) and a real grasp's τ = 0 slice
//! inside the shadow of its force parts.

mod common;

use common::wrench_sets::{cross_polytope, hypercube};
use grasp_opt::contact::locate::{ContactSearch, LocatorState};
use grasp_opt::evaluate::{evaluate, Evaluation};
use grasp_opt::model::grasp::GraspFile;
use grasp_opt::quality::metrics::measure_wrenches;
use grasp_opt::quality::projection::{projections, projections_of, SliceKind};
use grasp_opt::quality::{primitive_wrenches, Hull, HullError, HullOptions, QualityOptions};
use nalgebra::{Vector3, Vector6};
use std::path::Path;

/// The start file `starts/NAME.toml`'s seed, located (warm search) and measured.
fn located(name: &str) -> Evaluation {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let grasp = GraspFile::load(&root.join(format!("starts/{name}.toml"))).expect("grasp");
    evaluate(
        &grasp,
        &grasp.config,
        ContactSearch::Warm,
        &QualityOptions::default(),
        &mut LocatorState::default(),
    )
}

#[test]
fn cross_polytope_slices_are_octahedra() {
    let p = projections(&cross_polytope());
    assert!(p.force_closure);
    assert!((p.epsilon - 1.0 / 6f64.sqrt()).abs() < 1e-9);
    for kind in [SliceKind::TorqueZero, SliceKind::ForceZero] {
        let s = p.slices.iter().find(|s| s.kind == kind).expect("slice");
        let poly = s.polytope.as_ref().expect("octahedron");
        assert_eq!(poly.vertices.len(), 6, "{kind:?}");
        assert_eq!(poly.faces.len(), 8, "{kind:?}");
        for v in &poly.vertices {
            assert!((v.abs().sum() - 1.0).abs() < 1e-9 && (v.amax() - 1.0).abs() < 1e-9, "{v}");
        }
        assert!((s.ball_radius - p.epsilon).abs() < 1e-12);
    }
    // The offset slices pass through w_min and keep a ball of radius |other part|.
    for s in &p.slices {
        let poly = s.polytope.as_ref().expect("polytope");
        assert!(poly.vertices.iter().all(|v| v.abs().sum() <= 1.0 + 1e-7));
        assert!(s.ball_radius <= p.epsilon + 1e-12);
    }
}

#[test]
fn hypercube_slices_are_cubes() {
    let p = projections(&hypercube());
    assert!((p.epsilon - 1.0).abs() < 1e-9);
    let s = &p.slices[0];
    assert_eq!(s.kind, SliceKind::TorqueZero);
    let poly = s.polytope.as_ref().expect("cube");
    assert_eq!(poly.vertices.len(), 8);
    assert_eq!(poly.faces.len(), 6);
    for v in &poly.vertices {
        assert!(v.iter().all(|c| (c.abs() - 1.0).abs() < 1e-9), "{v}");
    }
    let obj = poly.to_obj("cube");
    assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 8);
    assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 6);
}

/// A wrench set that spans fewer than 6 dimensions is sliced within its span: the cross-polytope
/// without its ±τz points spans 5 dimensions, every point has τz = 0, so the τ = 0 slice (and
/// the τ(w_min) one, w_min being the origin, which the flat hull holds) is the force octahedron,
/// while the f = 0 slices cut across the span and are flat. A set of rank 2 has no 3-D slice.
#[test]
fn flat_wrench_sets_are_sliced_within_their_span() {
    let w: Vec<Vector6<f64>> = cross_polytope().into_iter().filter(|w| w[5] == 0.0).collect();
    let p = projections(&w);
    assert!(!p.force_closure && p.epsilon == 0.0 && p.w_min == Vector6::zeros(), "{p:?}");
    assert_eq!(p.reason, None);
    for s in &p.slices {
        match s.kind {
            SliceKind::TorqueZero | SliceKind::TorqueAtWorst => {
                let poly =
                    s.polytope.as_ref().unwrap_or_else(|| panic!("{:?}: {:?}", s.kind, s.reason));
                assert_eq!((poly.vertices.len(), poly.faces.len()), (6, 8), "{:?}", s.kind);
                for v in &poly.vertices {
                    assert!(
                        (v.abs().sum() - 1.0).abs() < 1e-9 && (v.amax() - 1.0).abs() < 1e-9,
                        "{v}"
                    );
                }
            }
            SliceKind::ForceZero | SliceKind::ForceAtWorst => {
                let r = s.reason.as_deref().unwrap_or_default();
                assert!(s.polytope.is_none() && r.contains("flat") && r.contains("5 of 6"), "{r}");
            }
        }
    }
    // Shifted off the origin along τz, the τ = 0 slice misses the span.
    let shifted: Vec<Vector6<f64>> =
        w.iter().map(|w| w + Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.5)).collect();
    let s = &projections(&shifted).slices[0];
    assert!(
        s.polytope.is_none() && s.reason.as_deref().is_some_and(|r| r.contains("empty")),
        "{s:?}"
    );
    // Rank 2: no slice is a polytope, and the projections say why.
    let plane: Vec<Vector6<f64>> =
        cross_polytope().into_iter().filter(|w| w[0] != 0.0 || w[1] != 0.0).collect();
    let p = projections(&plane);
    assert!(p.reason.as_deref().is_some_and(|r| r.contains("only 2 of 6")), "{:?}", p.reason);
    assert!(p.slices.iter().all(|s| s.polytope.is_none() && s.reason.is_some()));
    assert!(projections(&[]).reason.is_some());
}

/// Two fingertips pinching the sphere (`starts/gripper-sphere.toml`) give no torque about the
/// line through them: a wrench space of 5 dimensions, whose τ = 0 slice is a solid of the
/// forces the pinch resists without torque (scipy's halfspace intersection of the same space:
/// volume 1.886). It lies in the shadow of the force parts and holds the origin.
#[test]
fn a_pinch_has_a_solid_torque_free_slice() {
    let e = located("gripper-sphere");
    assert!(!e.quality.force_closure);
    let w = primitive_wrenches(&e.contact_set);
    let p = projections(&w);
    let tau0 = p.slices[0].polytope.as_ref().unwrap_or_else(|| panic!("{:?}", p.slices[0].reason));
    let volume = Hull::<3>::new(&tau0.vertices).expect("solid").volume();
    assert!((volume - 1.886).abs() < 1e-3, "{volume}");
    assert!(tau0.contains(&Vector3::zeros(), 1e-9));
    let forces: Vec<Vector3<f64>> = w.iter().map(|w| Vector3::new(w[0], w[1], w[2])).collect();
    let shadow = Hull::<3>::new(&forces).expect("force hull");
    assert!(tau0.vertices.iter().all(|v| shadow.contains(v, 1e-7)));
    let r = p.slices[1].reason.as_deref().unwrap_or_default();
    assert!(p.slices[1].polytope.is_none() && r.starts_with("the slice is flat:"), "{r}");
}

#[test]
fn grasp_tau0_slice_lies_inside_the_force_shadow() {
    let e = located("paper-barrett-1");
    assert!(e.quality.force_closure);
    let w = primitive_wrenches(&e.contact_set);
    let p = projections(&w);
    assert!((p.epsilon - e.quality.epsilon).abs() < 1e-6, "{} vs {}", p.epsilon, e.quality.epsilon);
    let forces: Vec<Vector3<f64>> = w.iter().map(|w| Vector3::new(w[0], w[1], w[2])).collect();
    let shadow = Hull::<3>::new(&forces).expect("force hull");
    for s in &p.slices {
        assert!(s.polytope.is_some(), "{:?}: {:?}", s.kind, s.reason);
    }
    let tau0 = p.slices[0].polytope.as_ref().expect("τ = 0 slice");
    assert!(tau0.vertices.len() >= 4);
    for v in &tau0.vertices {
        let worst =
            shadow.facets().iter().map(|f| f.normal.dot(v) - f.offset).fold(f64::MIN, f64::max);
        assert!(
            // A slice vertex comes from a facet of the dual hull, x0 + m/o, and a dual facet with
            // a small offset o amplifies rounding: 1e-7 of a wrench scale of 1.4 (a real error
            // of the slice would be of the order of the wrenches' spacing, 1e-2).
            shadow.contains(v, 1e-7),
            "{v} outside the shadow by {worst:e} ({} vertices)",
            tau0.vertices.len()
        );
    }
    // The ε ball fits inside every slice that goes through the origin: inside each face's plane,
    // except a sliver's, of an area of rounding (its corners within 1e-9 of a line, from
    // slice vertices that nearly coincide), whose plane is rounding too.
    for s in &p.slices[..2] {
        let poly = s.polytope.as_ref().expect("slice");
        let size = poly.radius();
        for f in &poly.faces {
            let pts: Vec<_> = f.iter().map(|&i| poly.vertices[i]).collect();
            let area = (1..pts.len() - 1)
                .map(|k| (pts[k] - pts[0]).cross(&(pts[k + 1] - pts[0])))
                .sum::<Vector3<f64>>()
                .norm()
                / 2.0;
            if area <= 1e-9 * size * size {
                continue;
            }
            let (_, b) = poly.face_plane(f).expect("face");
            assert!(
                b >= s.ball_radius - 1e-7,
                "{:?} b {b} r {} face {:?}",
                s.kind,
                s.ball_radius,
                pts
            );
        }
    }
}

/// `render` builds a grasp's 6-D hull once: the quality measures it and the slices take the same
/// result. Past the facet budget, the slices say so, with the budget, instead of building the hull
/// a second time; within it, the shared hull gives the slices a fresh build gives.
#[test]
fn slices_share_the_quality_hull_and_name_the_facet_budget() {
    let w = common::wrench_sets::grasp(5, 8, 16, false);
    let full = Hull::new(&w).expect("within the default budget");
    let small = HullOptions { max_facets: full.facets().len() / 2, ..HullOptions::default() };
    let (q, hull) = measure_wrenches(&w, &QualityOptions::default(), &small);
    assert_eq!(hull.as_ref().err(), Some(&HullError::TooManyFacets { limit: small.max_facets }));
    let says_budget = |r: &str, limit: usize| {
        r.contains("facet budget") && r.contains(&limit.to_string()) && !r.contains("hull failed")
    };
    let reason = q.reason.as_deref().unwrap_or_default();
    assert!(says_budget(reason, small.max_facets), "{reason}");
    let p = projections_of(&w, &hull);
    assert!(p.reason.as_deref().is_some_and(|r| says_budget(r, small.max_facets)), "{p:?}");
    for s in &p.slices {
        let r = s.reason.as_deref().unwrap_or_default();
        assert!(s.polytope.is_none() && says_budget(r, small.max_facets), "{:?}: {r}", s.kind);
    }
    // The slices take the hull result they are given: this set's hull builds, but they are told
    // it did not, and they do not build it again.
    let told = projections_of(&cross_polytope(), &Err(HullError::TooManyFacets { limit: 7 }));
    assert!(told.slices.iter().all(|s| s.reason.as_deref().is_some_and(|r| says_budget(r, 7))));
    // Within the budget the shared hull gives the quality's ε and the same slices as a new build.
    let (q, hull) = measure_wrenches(&w, &QualityOptions::default(), &HullOptions::default());
    let shared = projections_of(&w, &hull);
    let fresh = projections(&w);
    assert!(q.force_closure && (shared.epsilon - q.epsilon).abs() < 1e-12, "{q:?}");
    assert_eq!(shared.epsilon, fresh.epsilon);
    for (a, b) in shared.slices.iter().zip(&fresh.slices) {
        assert_eq!(a.polytope, b.polytope, "{:?}", a.kind);
    }
}

/// Every slice of the paper's grasps with a palm plane contact (grasps 1 and 3, the DLR's grasp
/// 4), whose hulls hold many nearly coplanar facets, is a closed surface of flat convex faces:
/// each directed edge of a face occurs once and its reverse once, every vertex is used, each face
/// has at least three corners, and the volume the faces enclose is the volume of the vertices' convex hull, to 1e-6
/// (a face's corners may lie up to 1e-5 of the size off one plane, where a straight corner was
/// dropped: the DLR's τ = 0 slice differs by 6e-7;
/// the faces built from the dual hull's vertex stars left holes of up to 12 % of the slice's
/// size here, found by a cross-check against scipy's halfspace intersection).
#[test]
fn slices_of_grasps_with_plane_contacts_are_closed_surfaces() {
    for start in ["paper-barrett-1", "paper-barrett-3", "paper-dlr-4"] {
        let e = located(start);
        let p = projections(&primitive_wrenches(&e.contact_set));
        for s in &p.slices {
            let poly = s.polytope.as_ref().unwrap_or_else(|| panic!("{start} {:?}", s.kind));
            let mut edges = std::collections::HashMap::new();
            for f in &poly.faces {
                assert!(f.len() >= 3, "{start} {:?}: face {f:?}", s.kind);
                for k in 0..f.len() {
                    *edges.entry((f[k], f[(k + 1) % f.len()])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &n) in &edges {
                assert_eq!(
                    (n, edges.get(&(b, a))),
                    (1, Some(&1)),
                    "{start} {:?}: edge {a}-{b}",
                    s.kind
                );
            }
            // Each face is flat and convex: its corners within 1e-5 of the slice's size of its
            // plane (a corner within that of the segment between two neighbours is dropped, so
            // a face may span the rest; grasp 3's τ = 0 has one 1.5e-6 off), and no triangle of
            // a fan from its first corner turned inward beyond rounding (a viewer that splits
            // faces so draws them right side out).
            let size = poly.radius();
            for f in &poly.faces {
                let Some((n, b)) = poly.face_plane(f) else { continue };
                let off =
                    f.iter().map(|&i| (n.dot(&poly.vertices[i]) - b).abs()).fold(0.0, f64::max);
                assert!(off <= 1e-5 * size, "{start} {:?}: a face {off:e} off its plane", s.kind);
                for k in 1..f.len() - 1 {
                    let [a, b, c] = [f[0], f[k], f[k + 1]].map(|i| poly.vertices[i]);
                    let turned = (b - a).cross(&(c - a)).dot(&n);
                    assert!(
                        turned >= -1e-8 * size * size,
                        "{start} {:?}: fan triangle {turned:e}",
                        s.kind
                    );
                }
            }
            let used: std::collections::HashSet<usize> =
                poly.faces.iter().flatten().copied().collect();
            assert_eq!(used.len(), poly.vertices.len(), "{start} {:?}", s.kind);
            // Enclosed volume by the divergence theorem (fans from each face's first corner).
            let enclosed: f64 = poly
                .faces
                .iter()
                .flat_map(|f| (1..f.len() - 1).map(move |k| (f[0], f[k], f[k + 1])))
                .map(|(a, b, c)| {
                    let (a, b, c) = (poly.vertices[a], poly.vertices[b], poly.vertices[c]);
                    a.dot(&b.cross(&c)) / 6.0
                })
                .sum();
            let hull = Hull::<3>::new(&poly.vertices).expect("solid").volume();
            assert!(
                (enclosed - hull).abs() <= 1e-6 * hull,
                "{start} {:?}: {enclosed} vs {hull}",
                s.kind
            );
        }
    }
}

/// The DLR hand on the box (`starts/dlr-box.toml`, a wrench space of 5 dimensions) has no solid
/// slice: the f = 0 slice misses the span (by 0.55 in a linear program on the raw wrenches, a
/// scipy cross-check), the others cut across it and are flat; each says which. So does the f = 0
/// slice of the DLR hand on the can, whose wrenches span only a plane.
#[test]
fn slices_across_a_flat_wrench_space_say_whether_they_are_flat_or_empty() {
    let e = located("dlr-box");
    let p = projections(&primitive_wrenches(&e.contact_set));
    for s in &p.slices {
        let r = s.reason.as_deref().unwrap_or_default();
        let expected = if s.kind == SliceKind::ForceZero {
            "the slice is empty"
        } else {
            "the slice is flat:"
        };
        assert!(
            s.polytope.is_none() && r.starts_with(expected) && r.contains("5 of 6"),
            "{:?}: {r}",
            s.kind
        );
    }
    // On the can its wrenches span a plane, which the f = 0 slice misses (by 1.0, the same
    // cross-check); the equations alone tell.
    let p = projections(&primitive_wrenches(&located("dlr-can").contact_set));
    let r = p.slices[1].reason.as_deref().unwrap_or_default();
    assert!(r.starts_with("the slice is empty") && r.contains("2 of 6"), "{r}");
}

/// A slice across a flat space whose halfspaces alone already leave it empty says so: a 5-D box
/// with fx from 0.1 to 1 (τz = 0) has no wrench with f = 0, whose slice cuts across the span (a
/// review's case; the zero-normal constraint 0 ≤ -0.1 was dropped and it said "flat").
#[test]
fn a_slice_across_a_flat_space_that_its_halfspaces_empty_is_empty() {
    let mut w = Vec::new();
    for i in 0..32u32 {
        let s = |k: u32| if i & (1 << k) != 0 { 1.0 } else { -1.0 };
        let fx = if i & 1 != 0 { 1.0 } else { 0.1 };
        w.push(Vector6::new(fx, s(1), s(2), s(3), s(4), 0.0));
    }
    let p = projections(&w);
    let f0 = &p.slices[1];
    let r = f0.reason.as_deref().unwrap_or_default();
    assert!(f0.polytope.is_none() && r.starts_with("the slice is empty"), "{r}");
    // τ = 0 holds the force box (fx 0.1 to 1, fy and fz ±1).
    let tau0 = p.slices[0].polytope.as_ref().unwrap_or_else(|| panic!("{:?}", p.slices[0].reason));
    let v = Hull::<3>::new(&tau0.vertices).expect("box").volume();
    assert!((v - 0.9 * 4.0).abs() < 1e-9, "{v}");
}

/// Sets of rank 2, 1 and 0 are sliced within their span too, so each slice says flat or empty,
/// not "flat or empty". The diamond ±fx, ±fy holds the origin: every slice is flat. Shifted by
/// fx = 2 (fx from 1 to 3), its f = 0 slice is empty, though the span's equations (fz = 0,
/// τ = 0) hold there: its own edges exclude fx = 0. The same for the segment of ±fx, and, shifted
/// by 2, for one wrench (fx = 2) repeated.
#[test]
fn slices_of_sets_of_rank_two_or_less_are_flat_or_empty_not_both() {
    let axis = |i: usize, v: f64| Vector6::from_fn(|k, _| if k == i { v } else { 0.0 });
    let shift = axis(0, 2.0);
    let diamond = vec![axis(0, 1.0), axis(0, -1.0), axis(1, 1.0), axis(1, -1.0)];
    let segment = vec![axis(0, 1.0), axis(0, -1.0), axis(0, 0.5)];
    let point = vec![Vector6::zeros(); 3];
    for (name, set, rank) in [("diamond", diamond, 2), ("segment", segment, 1), ("point", point, 0)]
    {
        let dims = format!("{rank} of 6");
        // (The point at the origin has no size to measure "flat" by; only its shifted copy.)
        let unshifted = if rank == 0 { Vec::new() } else { projections(&set).slices };
        for s in &unshifted {
            let r = s.reason.as_deref().unwrap_or_default();
            assert!(
                s.polytope.is_none() && r.starts_with("the slice is flat:"),
                "{name} {:?} {r}",
                s.kind
            );
            assert!(r.contains(&dims), "{name} {r}");
        }
        let moved: Vec<Vector6<f64>> = set.iter().map(|w| w + shift).collect();
        for s in &projections(&moved).slices {
            let r = s.reason.as_deref().unwrap_or_default();
            let expected = match s.kind {
                SliceKind::ForceZero => "the slice is empty",
                _ => "the slice is flat:",
            };
            assert!(s.polytope.is_none() && r.starts_with(expected), "{name} {:?}: {r}", s.kind);
            assert!(r.contains(&dims), "{name} {r}");
        }
    }
}

/// A flat slice's verdict does not depend on the wrenches' scale (the linear program once read a
/// non-empty slice as empty at 1e-3), nor fail on a set whose thinnest direction the quality
/// counts and the hull within the span does not (a review's cases).
#[test]
fn flat_slice_verdicts_hold_at_every_scale_and_thickness() {
    use grasp_opt::quality::projection::{slice, WrenchSpace};
    let w = |f: [f64; 3], t: [f64; 3]| Vector6::new(f[0], f[1], f[2], t[0], t[1], t[2]);
    for scale in [1e-4, 1e-3, 1.0, 1e6] {
        // (±e1 | ±e1), (±e2 | ±e3): rank 2. At force (s/4, s/4, 0) the weights .375, .125, .375,
        // .125 give a torque; at (s, s, 0) no weights do.
        let set: Vec<Vector6<f64>> = [
            w([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            w([-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            w([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
            w([0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
        ]
        .iter()
        .map(|v| v * scale)
        .collect();
        let space = WrenchSpace::of_flat(&set).expect("a flat space");
        for (fixed, expected) in [(0.25, "the slice is flat:"), (1.0, "the slice is empty")] {
            let at = Vector3::new(fixed, fixed, 0.0) * scale;
            let s = slice(&space, SliceKind::ForceAtWorst, at, 0.0, 2f64.sqrt() * scale);
            let r = s.reason.as_deref().unwrap_or_default();
            assert!(r.starts_with(expected), "scale {scale}, force {at:?}: {r}");
        }
    }
    // ±b1 and h·b2, h = 7e-11: rank 2 to the quality, rank 1 to a hull in the span's own
    // coordinates; every slice gets a verdict.
    let b1 = Vector6::repeat(1.0) / 6f64.sqrt();
    let b2 = Vector6::new(1.0, -1.0, 1.0, -1.0, 1.0, -1.0) / 6f64.sqrt();
    let thin = vec![-b1, b1, b2 * 7e-11];
    for s in &projections(&thin).slices {
        let r = s.reason.as_deref().unwrap_or_default();
        let decided = r.starts_with("the slice is flat:") || r.starts_with("the slice is empty");
        assert!(decided, "{:?}: {r}", s.kind);
    }
}
