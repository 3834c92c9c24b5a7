//! Real Qhull (the `qhull` crate, feature `qhull`) as a second hull backend and test oracle.

use nalgebra::Vector6;

/// What Qhull reports for a 6-D wrench set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QhullHull {
    /// Smallest distance from the origin to a facet hyperplane, signed (positive inside).
    pub min_facet_distance: f64,
    /// Hull volume: sum of the triangulated facets' cones from the vertex centroid.
    pub volume: f64,
    /// Number of facets (triangulated, option `Qt`).
    pub facets: usize,
}

/// Builds the 6-D hull with Qhull (`Qt`: triangulated output, default precision handling).
pub fn hull6(wrenches: &[Vector6<f64>]) -> Result<QhullHull, String> {
    hull6_with(wrenches, false)
}

/// As [`hull6`], optionally joggled (`QJ`) instead of merged.
pub fn hull6_with(wrenches: &[Vector6<f64>], joggle: bool) -> Result<QhullHull, String> {
    let builder = qhull::Qh::builder().compute(true).capture_stderr(true);
    let builder = if joggle {
        builder.qhull_args(["QJ"]).map_err(|e| e.to_string())?
    } else {
        builder.triangulate(true)
    };
    let qh = builder
        .build_from_iter(wrenches.iter().map(|w| [w[0], w[1], w[2], w[3], w[4], w[5]]))
        .map_err(|e| e.to_string())?;
    let pts: Vec<Vector6<f64>> = wrenches.to_vec();
    let mut simplices: Vec<[usize; 6]> = Vec::new();
    let mut min_d = f64::INFINITY;
    for f in qh.facets() {
        let normal = f.normal().ok_or("facet without a normal")?;
        // Qhull: normal·x + offset <= 0 inside; the origin's distance is −offset.
        min_d = min_d.min(-f.offset());
        let _ = normal;
        let vs = f.vertices().ok_or("facet without vertices")?;
        let idx: Vec<usize> = vs
            .iter()
            .filter_map(|v| v.point_id(&qh).ok())
            .filter_map(|i| usize::try_from(i).ok())
            .filter(|&i| i < pts.len())
            .collect();
        if idx.len() != 6 {
            return Err(format!("non-simplicial facet with {} vertices", idx.len()));
        }
        simplices.push([idx[0], idx[1], idx[2], idx[3], idx[4], idx[5]]);
    }
    let mut verts: Vec<usize> = simplices.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    if verts.is_empty() {
        return Err("no vertices".into());
    }
    let c = verts.iter().fold(Vector6::zeros(), |a, &i| a + pts[i]) / verts.len() as f64;
    let mut vol = 0.0;
    for s in &simplices {
        let m = nalgebra::Matrix6::from_columns(&s.map(|i| pts[i] - c));
        vol += m.determinant().abs();
    }
    Ok(QhullHull { min_facet_distance: min_d, volume: vol / 720.0, facets: simplices.len() })
}
