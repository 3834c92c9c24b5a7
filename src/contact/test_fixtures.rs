//! Small synthetic hands and objects for the contact tests.

use crate::model::{Chain, Closing, ConvexPiece, Dof, Hand, Joint, JointKind, Link, Object};
use nalgebra::{Isometry3, Point3};
use parry3d_f64::shape::{ConvexPolyhedron, TriMesh, TriMeshFlags};

/// A convex box with the given corners.
pub fn cuboid(min: [f64; 3], max: [f64; 3]) -> ConvexPolyhedron {
    let mut points = Vec::new();
    for &x in &[min[0], max[0]] {
        for &y in &[min[1], max[1]] {
            for &z in &[min[2], max[2]] {
                points.push(Point3::new(x, y, z));
            }
        }
    }
    ConvexPolyhedron::from_convex_hull(&points).expect("a box is a valid hull")
}

/// A closed, outward-oriented box mesh as an object of plastic.
pub fn box_object(min: [f64; 3], max: [f64; 3]) -> Object {
    // Written out rather than taken from `cuboid`'s hull, which parry makes flat for a box
    // thinner than about 5e-4 of its size. Vertex 4x + 2y + z is corner (x, y, z) ∈ {0, 1}³.
    let mut vertices = Vec::new();
    for &x in &[min[0], max[0]] {
        for &y in &[min[1], max[1]] {
            for &z in &[min[2], max[2]] {
                vertices.push(Point3::new(x, y, z));
            }
        }
    }
    let indices = vec![
        [0, 1, 3],
        [0, 3, 2],
        [4, 7, 5],
        [4, 6, 7],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ];
    let mesh =
        TriMesh::with_flags(vertices, indices, TriMeshFlags::ORIENTED).expect("valid box mesh");
    let center = Point3::from((nalgebra::Vector3::from(min) + nalgebra::Vector3::from(max)) / 2.0);
    let radius = (nalgebra::Vector3::from(max) - nalgebra::Vector3::from(min)).norm() / 2.0;
    let volume = (0..3).map(|i| max[i] - min[i]).product();
    Object {
        name: "box".into(),
        path: "box.toml".into(),
        mesh_path: "box.obj".into(),
        hull: crate::model::object::hull_of(&mesh, volume),
        mesh,
        material: "plastic".into(),
        volume,
        mass: 0.1,
        center_of_mass: center,
        max_radius: radius,
        closed: true,
        warnings: Vec::new(),
    }
}

/// A revolute joint about z with no offset driven by `dof` at `ratio`.
pub fn revolute(name: &str, a: f64, dof: usize, ratio: f64, limits: (f64, f64)) -> Joint {
    Joint {
        name: name.into(),
        kind: JointKind::Revolute,
        theta: 0.0,
        d: 0.0,
        a,
        alpha: 0.0,
        dof,
        ratio,
        offset: 0.0,
        min: limits.0,
        max: limits.1,
    }
}

/// A bar link of `length` along −x of its frame (from its joint back to the previous one when
/// the joint's DH `a` equals `length`), 10 mm square.
pub fn bar(name: &str, joint: usize, length: f64) -> Link {
    Link {
        name: name.into(),
        joint: Some(joint),
        pieces: vec![ConvexPiece {
            local: Isometry3::identity(),
            shape: cuboid([-length, -0.005, -0.005], [0.0, 0.005, 0.005]),
        }],
        material: "rubber".into(),
    }
}

/// A hand with a small palm (a 10 mm cube below the origin) and the given chains and DOFs.
pub fn hand(dofs: Vec<Dof>, chains: Vec<Chain>) -> Hand {
    Hand {
        name: "test".into(),
        path: "test.toml".into(),
        dofs,
        palm: Link {
            name: "palm".into(),
            joint: None,
            pieces: vec![ConvexPiece {
                local: Isometry3::identity(),
                shape: cuboid([-0.005, -0.005, -0.015], [0.005, 0.005, -0.005]),
            }],
            material: "metal".into(),
        },
        chains,
        warnings: Vec::new(),
        mesh_files: Vec::new(),
    }
}

/// A DOF with the given range.
pub fn dof(name: &str, min: f64, max: f64, breakaway: bool) -> Dof {
    Dof { name: name.into(), min, max, default: min, breakaway }
}

/// A one-joint finger at the palm origin: a 100 mm bar along +x rotating about z.
pub fn one_link_hand() -> Hand {
    let chain = Chain {
        name: "finger".into(),
        base: Isometry3::identity(),
        joints: vec![revolute("j", 0.1, 0, 1.0, (0.0, 2.0))],
        links: vec![bar("bar", 0, 0.1)],
        closing: Some(Closing { dof: 0, direction: 1.0 }),
    };
    hand(vec![dof("q", 0.0, 2.0, false)], vec![chain])
}

/// A two-link finger (70 mm + 55 mm) whose distal joint follows at a third of the rate,
/// with breakaway when `breakaway`.
pub fn two_link_hand(breakaway: bool) -> Hand {
    let chain = Chain {
        name: "finger".into(),
        base: Isometry3::identity(),
        joints: vec![
            revolute("proximal", 0.07, 0, 1.0, (0.0, 2.5)),
            revolute("distal", 0.055, 0, 1.0 / 3.0, (0.0, 2.5)),
        ],
        links: vec![bar("proximal", 0, 0.07), bar("distal", 1, 0.055)],
        closing: Some(Closing { dof: 0, direction: 1.0 }),
    };
    hand(vec![dof("q", 0.0, 2.5, breakaway)], vec![chain])
}
