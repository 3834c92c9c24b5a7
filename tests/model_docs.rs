//! The hand example in docs/readme-models.md loads and means what the text says.

use std::path::PathBuf;

use grasp_opt::kinematics::joint_values;
use grasp_opt::model::Hand;

#[test]
fn docs_hand_example_loads() {
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/readme-models.md"),
    )
    .unwrap();
    let start = doc.find("<!-- example-hand -->\n```toml\n").expect("example marker")
        + "<!-- example-hand -->\n```toml\n".len();
    let end = start + doc[start..].find("```\n<!-- /example-hand -->").expect("end marker");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("pinch.toml");
    std::fs::write(&p, &doc[start..end]).unwrap();
    let h = Hand::load(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(h.dofs[0].default, 0.0);
    assert!(h.warnings.is_empty(), "{:?}", h.warnings);
    assert!(h.dofs[0].breakaway);
    // Tip joint: q = 0.5 · curl + 5°, limits 0…50° → curl ≤ 90°; knuckle limits 0…90°.
    assert!((h.dofs[0].max - 90f64.to_radians()).abs() < 1e-12);
    let q = joint_values(&h, &[0.4]);
    assert!((q[0][1] - (0.2 + 5f64.to_radians())).abs() < 1e-12);
    assert_eq!(h.chains[0].links[1].pieces.len(), 2);
    assert_eq!(h.chains[0].links[1].material, "rubber");
    assert_eq!(h.chains[0].links[0].material, "metal");
}
