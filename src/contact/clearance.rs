//! Clearance queries: the separation between a link and the object, counted.

use crate::model::{Link, Object};
use nalgebra::Isometry3;
use parry3d_f64::query;
use parry3d_f64::shape::Shape;

/// Counts and performs clearance queries.
pub struct Clearance<'a> {
    object: &'a Object,
    /// Distance queries made so far.
    pub queries: usize,
}

impl<'a> Clearance<'a> {
    /// A counter at zero for `object`.
    pub fn new(object: &'a Object) -> Self {
        Clearance { object, queries: 0 }
    }

    /// The separation between `link` at world pose `pose` and the object (0 when they overlap).
    pub fn of_link(&mut self, link: &Link, pose: &Isometry3<f64>) -> f64 {
        let mut best = f64::INFINITY;
        for piece in &link.pieces {
            self.queries += 1;
            let piece_pose = pose * piece.local;
            let d = query::distance(
                &piece_pose,
                &piece.shape as &dyn Shape,
                &Isometry3::identity(),
                &self.object.mesh as &dyn Shape,
            )
            .unwrap_or(0.0);
            best = best.min(d);
        }
        best
    }

    /// Whether `link` at `pose` lies (partly) inside the closed object without touching its surface.
    pub fn link_inside(&self, link: &Link, pose: &Isometry3<f64>) -> bool {
        if !self.object.closed {
            return false;
        }
        link.pieces.iter().any(|piece| {
            let p = pose * piece.local * piece.shape.points()[0];
            parry3d_f64::query::PointQuery::contains_local_point(&self.object.mesh, &p)
        })
    }
}
