//! Contact-set JSON: defaults, normalisation, round trip.

use grasp_opt::contact_set::ContactSet;
use grasp_opt::quality::{default_tangent, primitive_wrenches};
use nalgebra::Vector3;
use std::path::Path;

#[test]
fn defaults_and_normalisation() {
    let text = r#"{"contacts": [{"position": [0, 2, 0], "normal": [0, -3, 0], "mu": 0.4},
                               {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0}]}"#;
    let s = ContactSet::from_json_str(text, Path::new("t.json")).unwrap();
    assert_eq!(s.cone_edges, 8);
    assert_eq!(s.torque_origin, nalgebra::Point3::origin());
    assert!((s.torque_radius - 2.0).abs() < 1e-15);
    assert!((s.contacts[0].normal - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
    assert!(s.contacts[0].tangent.is_none());
    // μ = 0: a single wrench; μ > 0: 8.
    assert_eq!(primitive_wrenches(&s).len(), 9);
}

#[test]
fn round_trip() {
    let text = r#"{"cone_edges": 6, "torque_origin": [0.1, 0, 0], "torque_radius": 0.5,
        "contacts": [{"position": [0, 0.2, 0], "normal": [0, -1, 0], "mu": 0.4, "tangent": [1, 1, 0]},
                     {"position": [0.3, 0, 0.1], "normal": [-1, 0, 0.1], "mu": 0.7}]}"#;
    let a = ContactSet::from_json_str(text, Path::new("a.json")).unwrap();
    // The given tangent is projected onto the contact plane.
    let t = a.contacts[0].tangent.unwrap();
    assert!((t - Vector3::x()).norm() < 1e-12);
    let j = a.to_json();
    for k in ["cone_edges", "torque_origin", "torque_radius", "contacts"] {
        assert!(j.get(k).is_some());
    }
    assert!(j["contacts"][1].get("tangent").is_some());
    let b = ContactSet::from_json_str(&j.to_string(), Path::new("b.json")).unwrap();
    let (wa, wb) = (primitive_wrenches(&a), primitive_wrenches(&b));
    assert_eq!(wa.len(), wb.len());
    for (x, y) in wa.iter().zip(&wb) {
        assert!((x - y).norm() < 1e-14);
    }
}

#[test]
fn default_tangent_recipe() {
    let n = Vector3::new(0.0, 0.0, 1.0);
    assert!((default_tangent(&n) - n.cross(&Vector3::x()).normalize()).norm() < 1e-15);
    let t = default_tangent(&Vector3::x());
    assert!((t - Vector3::x().cross(&Vector3::z())).norm() < 1e-15);
    let t = default_tangent(&-Vector3::x());
    assert!(t.dot(&Vector3::x()).abs() < 1e-15 && (t.norm() - 1.0).abs() < 1e-15);
}

#[test]
fn errors_name_the_field() {
    // (file text, what the error must name)
    let cases = [
        (
            r#"{"contacts": [{"position": [0,0], "normal": [1,0,0], "mu": 1}]}"#,
            "contacts[0].position",
        ),
        (
            r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": "x"}]}"#,
            "contacts[0].mu",
        ),
        (r#"{"contacts": [{"position": [0,0,0], "normal": [1,0,0], "mu": 1}]}"#, "torque_radius"),
        (
            r#"{"contacts": [{"position": [1,0,0], "normal": [1,0,0], "mu": 1, "tangent": [2,0,0]}]}"#,
            "contacts[0].tangent",
        ),
        ("[1, 2]", "f.json"),
        (r#"{"contacts": [{"position": [1e999,0,0], "normal": [1,0,0], "mu": 1}]}"#, "f.json"),
    ];
    for (text, named) in cases {
        let e = ContactSet::from_json_str(text, Path::new("f.json")).unwrap_err();
        assert!(e.to_string().contains(named), "{text}: {e}");
    }
}
