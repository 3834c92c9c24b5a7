//! The quality surface (the paper's fig. 5): ε over a grid of pose coordinates, read from the
//! CSV that `grasp-opt grid --csv` writes, drawn as a colour map (two coordinates) or a curve
//! (one), with the best grid point marked and infeasible points shown grey.

use super::scene::{render_panels, Label, Part, Scene, Segment, View};
use super::{draw_error, paint, Drawing, Format, Painter, FONT_FAMILY};
use crate::evaluate::{best_grasp, Ranked};
use crate::model::grasp::{MAX_GRID_RANGE, MIN_GRID_STEP, POSE_COORDINATES};
use crate::optimise::objective::{
    is_rotation, offset_text, seed_distance, shown_decimals, shown_unit, shown_value,
};
use crate::text::{csv_fields, quality_value, trimmed};
use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A grid read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTable {
    /// The varied coordinates' names (`x`, `y`, …, `rz`).
    pub coordinates: Vec<String>,
    /// One row per grid point.
    pub rows: Vec<GridRow>,
}

/// One grid point of a [`GridTable`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridRow {
    /// Offsets of the varied coordinates (m / rad).
    pub offset: Vec<f64>,
    /// Whether the pose was feasible.
    pub feasible: bool,
    /// Force closure.
    pub force_closure: bool,
    /// ε.
    pub epsilon: f64,
    /// v.
    pub volume: f64,
}

const TAIL: [&str; 5] = ["feasible", "force_closure", "epsilon", "volume", "contacts"];

/// The optional last column: why a point is not force closure.
const REASON: &str = "reason";

/// The largest ε or v a grid CSV may hold (both are at least 0), so that the plot's ranges stay
/// finite.
const MAX_QUALITY: f64 = 1e12;

impl GridTable {
    /// Parses the CSV text of `grasp-opt grid --csv`; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<GridTable> {
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (_, header) =
            lines.next().ok_or_else(|| Error::syntax(path, "empty file: expected a grid CSV"))?;
        let mut cols =
            csv_fields(header).map_err(|e| Error::syntax(path, format!("line 1: {e}")))?;
        // The reason a point is not force closure, last (grid writes it), is not drawn.
        let has_reason = cols.last().is_some_and(|c| c == REASON);
        if has_reason {
            cols.pop();
        }
        if cols.len() < TAIL.len() + 1 || cols[cols.len() - TAIL.len()..] != TAIL {
            return Err(Error::syntax(
                path,
                format!(
                    "line 1: expected a header `COORDS…,{},{REASON}` as `grasp-opt grid --csv` \
                     writes (`{REASON}` may be left out)",
                    TAIL.join(",")
                ),
            ));
        }
        let nc = cols.len() - TAIL.len();
        if nc > 2 {
            return Err(Error::syntax(
                path,
                format!("line 1: the grid varies {nc} coordinates; the surface needs 1 or 2"),
            ));
        }
        if nc == 2 && cols[0] == cols[1] {
            return Err(Error::syntax(path, format!("line 1: `{}` is given twice", cols[0])));
        }
        if let Some(c) = cols[..nc].iter().find(|c| !POSE_COORDINATES.contains(&c.as_str())) {
            return Err(Error::syntax(
                path,
                format!(
                    "line 1: `{c}` is not a pose coordinate; expected some of {} before `{}`",
                    POSE_COORDINATES.join(", "),
                    TAIL[0]
                ),
            ));
        }
        let coordinates: Vec<String> = cols[..nc].iter().map(|s| s.to_string()).collect();
        let mut rows = Vec::new();
        // Each point's offsets and the line that gave it.
        let mut first_line: Vec<(Vec<f64>, usize)> = Vec::new();
        for (i, line) in lines {
            let at = |what: &str| Error::syntax(path, format!("line {}: {what}", i + 1));
            let fields = csv_fields(line).map_err(|e| at(&e))?;
            let expected = cols.len() + usize::from(has_reason);
            if fields.len() != expected {
                return Err(at(&format!("expected {expected} fields, found {}", fields.len())));
            }
            let f: Vec<&str> = fields.iter().map(String::as_str).collect();
            let num = |column: &str, s: &str| -> Result<f64> {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| at(&format!("{column}: `{s}` is not a number")))
            };
            // Any case: pandas writes `True` and `False`.
            let flag = |column: &str, s: &str| -> Result<bool> {
                if s == "1" || s.eq_ignore_ascii_case("true") {
                    Ok(true)
                } else if s == "0" || s.eq_ignore_ascii_case("false") {
                    Ok(false)
                } else {
                    Err(at(&format!("{column}: `{s}` is not true or false")))
                }
            };
            let (max_length, max_angle) = MAX_GRID_RANGE;
            let mut offset = Vec::with_capacity(nc);
            for (name, s) in coordinates.iter().zip(&f[..nc]) {
                let v = num(name, s)?;
                let (limit, unit) =
                    if is_rotation(name) { (max_angle, "rad") } else { (max_length, "m") };
                if v.abs() > limit * (1.0 + 1e-9) {
                    return Err(at(&format!(
                        "{name} = {s} is beyond the grid's reach of ±{limit:.4} {unit}"
                    )));
                }
                offset.push(v);
            }
            let quality = |column: &str, s: &str| -> Result<f64> {
                let v = num(column, s)?;
                if !(0.0..=MAX_QUALITY).contains(&v) {
                    return Err(at(&format!(
                        "{column}: expected 0 to {MAX_QUALITY:e}, found `{s}`"
                    )));
                }
                Ok(v)
            };
            let contacts = f[nc + 4];
            if contacts.parse::<usize>().is_err() {
                return Err(at(&format!("contacts: `{contacts}` is not a contact count")));
            }
            let row = GridRow {
                offset,
                feasible: flag("feasible", f[nc])?,
                force_closure: flag("force_closure", f[nc + 1])?,
                epsilon: quality("epsilon", f[nc + 2])?,
                volume: quality("volume", f[nc + 3])?,
            };
            // What no grid writes: force closure at a skipped point, ε without force closure.
            if row.force_closure && !row.feasible {
                return Err(at("force_closure is true at a point that is not feasible"));
            }
            if !row.force_closure && row.epsilon > 0.0 {
                return Err(at(&format!(
                    "epsilon is {} without force closure (0 there)",
                    f[nc + 2]
                )));
            }
            if let Some(j) = first_line.iter().position(|(o, _)| *o == row.offset) {
                return Err(at(&format!("the point of line {} is given again", first_line[j].1)));
            }
            first_line.push((row.offset.clone(), i + 1));
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Error::syntax(path, "no grid points after the header"));
        }
        // Offsets closer than `grid`'s smallest step cannot be drawn apart (the axis's ticks and
        // the caption's decimals would not tell them apart).
        for (k, name) in coordinates.iter().enumerate() {
            let mut values: Vec<f64> = rows.iter().map(|r| r.offset[k]).collect();
            values.sort_by(f64::total_cmp);
            values.dedup();
            // `grid`'s own points at its smallest step are 1e-9 apart only to rounding.
            let close = |w: &&[f64]| w[1] - w[0] < MIN_GRID_STEP * (1.0 - 1e-6);
            if let Some(w) = values.windows(2).find(close) {
                return Err(Error::syntax(
                    path,
                    format!(
                        "offsets along {name} {} and {} (m or rad) are closer than \
                         {MIN_GRID_STEP:e}, the smallest step `grasp-opt grid` takes: they cannot \
                         be drawn apart (if they are one point of two joined grids, give it once)",
                        crate::error::shown(w[0]),
                        crate::error::shown(w[1])
                    ),
                ));
            }
        }
        Ok(GridTable { coordinates, rows })
    }

    /// Reads and parses a grid CSV file.
    pub fn load(path: &Path) -> Result<GridTable> {
        GridTable::parse(&crate::error::read_text(path)?, path)
    }

    /// What the surfaces' captions say: the best point (its ε, v and offset), or that no point
    /// is force closure, or that none is feasible.
    pub fn caption(&self) -> String {
        let Some(b) = self.best() else {
            return if self.rows.iter().any(|r| r.feasible) {
                "no grid point is force closure".into()
            } else {
                "no feasible grid point".into()
            };
        };
        let r = &self.rows[b];
        let at = offset_text(&self.coordinates, &r.offset, &self.steps());
        format!("best ε = {} (v = {}) at {at}", quality_value(r.epsilon), quality_value(r.volume))
    }

    /// Each coordinate's grid spacing (m / rad): the smallest gap between its distinct values
    /// (0 where it has one value), so the caption shows offsets as `grasp-opt grid` does.
    fn steps(&self) -> Vec<f64> {
        (0..self.coordinates.len())
            .map(|k| {
                let axis = GridAxis::new(self, k);
                let gap = axis.values.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
                if gap.is_finite() {
                    // GridAxis holds mm or degrees; back to SI for shown_decimals.
                    gap / shown_value(&self.coordinates[k], 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The best row, by the grid's own rule ([`best_grasp`]).
    pub fn best(&self) -> Option<usize> {
        best_grasp(self.rows.iter().map(|r| Ranked {
            force_closure: r.feasible && r.force_closure,
            epsilon: r.epsilon,
            volume: r.volume,
            distance: seed_distance(&self.coordinates, &r.offset),
        }))
    }
}

/// The distinct values of one varied coordinate of a [`GridTable`], in display units (mm, deg),
/// sorted. Each point's cell reaches halfway to its neighbours, so an uneven grid (a CSV joined
/// from two runs) is drawn as it is; a lone value gets a cell 1 unit wide.
struct GridAxis {
    values: Vec<f64>,
}

impl GridAxis {
    /// Values closer than this (display units) are one grid line.
    const SAME: f64 = 1e-9;

    fn new(table: &GridTable, k: usize) -> GridAxis {
        let name = &table.coordinates[k];
        let mut values: Vec<f64> =
            table.rows.iter().map(|r| shown_value(name, r.offset[k])).collect();
        values.sort_by(f64::total_cmp);
        values.dedup_by(|a, b| (*a - *b).abs() < Self::SAME);
        GridAxis { values }
    }

    /// The index of the grid line at `x`.
    fn index(&self, x: f64) -> Option<usize> {
        self.values.iter().position(|v| (v - x).abs() < Self::SAME)
    }

    /// The cell of the point at `x`: from halfway to the previous value to halfway to the next
    /// (the end cells as wide on their outer side as on their inner one).
    fn cell(&self, x: f64) -> (f64, f64) {
        let v = &self.values;
        let i = self.index(x).unwrap_or(0);
        let half_gap = |a: usize| (v[a + 1] - v[a]) / 2.0;
        let (below, above) = match v.len() {
            1 => (0.5, 0.5),
            _ if i == 0 => (half_gap(0), half_gap(0)),
            n if i == n - 1 => (half_gap(n - 2), half_gap(n - 2)),
            _ => (half_gap(i - 1), half_gap(i)),
        };
        (v[i] - below, v[i] + above)
    }

    /// The span of all cells, for the chart's axis.
    fn extent(&self) -> std::ops::Range<f64> {
        self.cell(self.values[0]).0..self.cell(self.values[self.values.len() - 1]).1
    }
}

/// A chart's tick label at `v` on an axis over `range`: the value to a ten-thousandth of the
/// span, trailing zeros dropped ("-80", "0.0015"). plotters' own labels dropped the sign of
/// the tick below zero on a narrow axis (-0.0002 mm read "0.0002").
fn tick_label(v: f64, range: &std::ops::Range<f64>) -> String {
    let span = (range.end - range.start).abs();
    let decimals = if span > 0.0 { (4.0 - span.log10().floor()).clamp(0.0, 15.0) } else { 4.0 };
    trimmed(v, decimals as usize)
}

/// The width (px at 800x600) of a chart's y label area over `range`: room for its widest tick
/// label at 12 px beside the axis's rotated title. A fixed 56 px let the title cover the sign
/// of a narrow axis's labels ("-0.0002" read "0.0002").
fn y_label_area(range: &std::ops::Range<f64>) -> f64 {
    // DejaVu Sans Mono's advance is 0.602 em; 30 px holds the tick, the gap and the title.
    (widest_tick_label(range) as f64 * 12.0 * 0.602 + 30.0).max(56.0)
}

/// The widest tick label on an axis over `range`, in characters: that of the values plotters
/// may tick there (the multiples of 1, 2 or 5 × 10^k at most 20 to the span, or finer
/// ticks' labels could be wider than the estimate).
fn widest_tick_label(range: &std::ops::Range<f64>) -> usize {
    let span = (range.end - range.start).abs();
    if span.is_nan() || span == 0.0 || span.is_infinite() {
        return 1;
    }
    let unit = 10f64.powf((span / 20.0).log10().floor());
    let step = [1.0, 2.0, 5.0].map(|m| m * unit).into_iter().find(|s| span / s <= 20.0);
    let step = step.unwrap_or(10.0 * unit);
    let (lo, hi) = (range.start.min(range.end), range.start.max(range.end));
    let ticks = (lo / step).ceil() as i64..=(hi / step).floor() as i64;
    ticks.map(|k| tick_label(k as f64 * step, range).chars().count()).max().unwrap_or(1)
}

/// The 1-D curve's colour for a skipped (infeasible) point.
const CURVE_GREY: RGBColor = RGBColor(160, 160, 160);

/// A viridis-like colour map, t in [0, 1].
pub fn colour_map(t: f64) -> RGBColor {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let s = t - i as f64;
    let c = |k: usize| (STOPS[i][k] + s * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Draws the quality surface of `table` (one or two varied coordinates).
pub fn render_surface(
    table: &GridTable,
    title: &str,
    size: (u32, u32),
    format: Format,
) -> Result<Drawing> {
    match table.coordinates.len() {
        1 | 2 => {}
        n => {
            return Err(Error::Usage(format!(
                "the grid varies {n} coordinates; the surface needs 1 or 2"
            )))
        }
    }
    paint(size, format, &Surface { table, title }).map_err(Error::Usage)
}

/// The colour map or curve of [`render_surface`], with its colour bar and caption.
struct Surface<'a> {
    table: &'a GridTable,
    title: &'a str,
}

impl Painter for Surface<'_> {
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let (table, title) = (self.table, self.title);
        let size = root.dim_in_pixel();
        // Text, lines and marks in proportion to the canvas (1 at 800x600).
        let scale = super::pixel_scale(size);
        let px = |v: f64| v * scale;
        let pxu = |v: f64| (v * scale).round() as u32;
        let pxi = |v: f64| (v * scale).round() as i32;
        let names = &table.coordinates;
        let best = table.best();
        let e_max = table.rows.iter().map(|r| r.epsilon).fold(0.0, f64::max);
        let (upper, footer) = root.split_vertically(size.1.saturating_sub(pxu(24.0)));
        let (main, bar) = upper.split_horizontally(size.0.saturating_sub(pxu(90.0)));
        let caption = table.caption();
        let cap_style = TextStyle::from((FONT_FAMILY, px(13.0)).into_font()).color(&BLACK);
        if names.len() == 2 {
            let (x_axis, y_axis) = (GridAxis::new(table, 0), GridAxis::new(table, 1));
            let mut chart = ChartBuilder::on(&main)
                .caption(title, (FONT_FAMILY, px(18.0)))
                .margin(pxu(12.0))
                .x_label_area_size(pxu(40.0))
                .y_label_area_size(pxu(y_label_area(&y_axis.extent())))
                .build_cartesian_2d(x_axis.extent(), y_axis.extent())
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(format!("{} offset ({})", names[0], shown_unit(&names[0])))
                .y_desc(format!("{} offset ({})", names[1], shown_unit(&names[1])))
                .x_label_formatter(&|v| tick_label(*v, &x_axis.extent()))
                .y_label_formatter(&|v| tick_label(*v, &y_axis.extent()))
                .label_style((FONT_FAMILY, px(12.0)))
                .draw()
                .map_err(draw_error)?;
            chart
                .draw_series(table.rows.iter().map(|r| {
                    let x = shown_value(&names[0], r.offset[0]);
                    let y = shown_value(&names[1], r.offset[1]);
                    let colour = if !r.feasible {
                        RGBColor(200, 200, 200)
                    } else if e_max > 0.0 {
                        colour_map(r.epsilon / e_max)
                    } else {
                        colour_map(0.0)
                    };
                    let ((x0, x1), (y0, y1)) = (x_axis.cell(x), y_axis.cell(y));
                    Rectangle::new([(x0, y0), (x1, y1)], colour.filled())
                }))
                .map_err(draw_error)?;
            if let Some(b) = best {
                let r = &table.rows[b];
                let p = (shown_value(&names[0], r.offset[0]), shown_value(&names[1], r.offset[1]));
                chart
                    .draw_series([
                        Circle::new(p, pxu(9.0), RED.stroke_width(pxu(3.0))),
                        Circle::new(p, pxu(3.0), RED.filled()),
                    ])
                    .map_err(draw_error)?;
            }
        } else {
            let x_axis = GridAxis::new(table, 0);
            let epsilon_range = 0.0..(e_max * 1.1).max(1e-3);
            let mut chart = ChartBuilder::on(&main)
                .caption(title, (FONT_FAMILY, px(18.0)))
                .margin(pxu(12.0))
                .x_label_area_size(pxu(40.0))
                .y_label_area_size(pxu(y_label_area(&epsilon_range)))
                .build_cartesian_2d(x_axis.extent(), epsilon_range.clone())
                .map_err(draw_error)?;
            chart
                .configure_mesh()
                .x_desc(format!("{} offset ({})", names[0], shown_unit(&names[0])))
                .y_desc("ε")
                .x_label_formatter(&|v| tick_label(*v, &x_axis.extent()))
                .y_label_formatter(&|v| tick_label(*v, &epsilon_range))
                .label_style((FONT_FAMILY, px(12.0)))
                .draw()
                .map_err(draw_error)?;
            // The curve joins neighbouring feasible points only: an infeasible one (ε 0, grey)
            // breaks it, since it was not measured.
            let mut pts: Vec<(f64, f64, bool)> = table
                .rows
                .iter()
                .map(|r| (shown_value(&names[0], r.offset[0]), r.epsilon, r.feasible))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let runs = pts.split(|p| !p.2).filter(|run| run.len() > 1);
            chart
                .draw_series(runs.map(|run| {
                    PathElement::new(
                        run.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>(),
                        BLUE.stroke_width(pxu(2.0)),
                    )
                }))
                .map_err(draw_error)?;
            chart
                .draw_series(table.rows.iter().map(|r| {
                    let c = if r.feasible { BLUE } else { CURVE_GREY };
                    Circle::new(
                        (shown_value(&names[0], r.offset[0]), r.epsilon),
                        pxu(3.0),
                        c.filled(),
                    )
                }))
                .map_err(draw_error)?;
            if let Some(b) = best {
                let r = &table.rows[b];
                chart
                    .draw_series([Circle::new(
                        (shown_value(&names[0], r.offset[0]), r.epsilon),
                        pxu(9.0),
                        RED.stroke_width(pxu(3.0)),
                    )])
                    .map_err(draw_error)?;
            }
        }
        footer
            .draw(&Text::new(caption, (pxi(12.0), pxi(4.0)), cap_style.clone()))
            .map_err(draw_error)?;
        let (_, bh) = bar.dim_in_pixel();
        let top = pxi(50.0);
        let bottom = bh as i32 - pxi(60.0);
        let small = TextStyle::from((FONT_FAMILY, px(12.0)).into_font()).color(&BLACK);
        if names.len() == 1 {
            // The curve's legend: its points are blue, or grey where skipped (no colour bar:
            // the height is ε).
            for (k, (colour, text)) in
                [(BLUE, "feasible"), (CURVE_GREY, "infeasible")].iter().enumerate()
            {
                let y = top + pxi(20.0) * k as i32;
                bar.draw(&Circle::new((pxi(14.0), y), pxu(4.0), colour.filled()))
                    .map_err(draw_error)?;
                bar.draw(&Text::new(text.to_string(), (pxi(24.0), y - pxi(6.0)), small.clone()))
                    .map_err(draw_error)?;
            }
            return Ok(());
        }
        // The colour bar.
        let steps = 64;
        for k in 0..steps {
            let t0 = k as f64 / steps as f64;
            let ya = bottom - ((bottom - top) as f64 * t0) as i32;
            let yb = bottom - ((bottom - top) as f64 * (t0 + 1.0 / steps as f64)) as i32;
            bar.draw(&Rectangle::new(
                [(pxi(10.0), yb), (pxi(30.0), ya)],
                colour_map(t0 + 0.5 / steps as f64).filled(),
            ))
            .map_err(draw_error)?;
        }
        bar.draw(&Text::new(
            format!("ε {}", quality_value(e_max)),
            (pxi(4.0), top - pxi(18.0)),
            small.clone(),
        ))
        .map_err(draw_error)?;
        bar.draw(&Text::new("0".to_string(), (pxi(34.0), bottom - pxi(6.0)), small.clone()))
            .map_err(draw_error)?;
        bar.draw(&Rectangle::new(
            [(pxi(10.0), bottom + pxi(14.0)), (pxi(30.0), bottom + pxi(28.0))],
            RGBColor(200, 200, 200).filled(),
        ))
        .map_err(draw_error)?;
        bar.draw(&Text::new("infeasible".to_string(), (pxi(4.0), bottom + pxi(32.0)), small))
            .map_err(draw_error)
    }
}

/// The quality surface as a 3-D scene (two varied coordinates): ε as height over the grid
/// (coordinates in mm / deg, ε scaled so its maximum is half the grid's larger span), each cell
/// coloured by the mean ε of its corners (grey when a corner is infeasible), the best point
/// marked. `None` unless the grid varies exactly two coordinates with at least 2 × 2 points.
pub fn surface_scene(table: &GridTable) -> Option<Scene> {
    if table.coordinates.len() != 2 {
        return None;
    }
    let names = &table.coordinates;
    let (x_axis, y_axis) = (GridAxis::new(table, 0), GridAxis::new(table, 1));
    if x_axis.values.len() < 2 || y_axis.values.len() < 2 {
        return None;
    }
    // Drawn to scale when both are lengths (or both angles); otherwise (mm against degrees,
    // whose ratio means nothing) the y axis is stretched to the x axis's span, where a 0.0006°
    // by 0.002 mm grid had been a thin strip.
    let span_of = |v: &[f64]| v[v.len() - 1] - v[0];
    let y_stretch = if is_rotation(&names[0]) == is_rotation(&names[1]) {
        1.0
    } else {
        span_of(&x_axis.values) / span_of(&y_axis.values)
    };
    let xs = &x_axis.values;
    let ys: &Vec<f64> = &y_axis.values.iter().map(|y| y * y_stretch).collect();
    let mut cell: Vec<Option<(f64, bool)>> = vec![None; xs.len() * ys.len()];
    for r in &table.rows {
        let (x, y) = (shown_value(&names[0], r.offset[0]), shown_value(&names[1], r.offset[1]));
        if let (Some(i), Some(j)) = (x_axis.index(x), y_axis.index(y)) {
            cell[i * ys.len() + j] = Some((r.epsilon, r.feasible));
        }
    }
    let e_max = table.rows.iter().map(|r| r.epsilon).fold(0.0, f64::max);
    let span = (xs[xs.len() - 1] - xs[0]).max(ys[ys.len() - 1] - ys[0]);
    let zscale = if e_max > 0.0 { 0.5 * span / e_max } else { 1.0 };
    let mut scene = Scene::default();
    let at = |i: usize, j: usize, e: f64| Point3::new(xs[i], ys[j], e * zscale);
    for i in 0..xs.len() - 1 {
        for j in 0..ys.len() - 1 {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let vals: Option<Vec<(f64, bool)>> =
                corners.iter().map(|&(a, b)| cell[a * ys.len() + b]).collect();
            let Some(vals) = vals else { continue };
            let feasible = vals.iter().all(|v| v.1);
            let mean = vals.iter().map(|v| v.0).sum::<f64>() / 4.0;
            let c = if !feasible {
                RGBColor(200, 200, 200)
            } else {
                colour_map(if e_max > 0.0 { mean / e_max } else { 0.0 })
            };
            let rgba = [c.0 as f64 / 255.0, c.1 as f64 / 255.0, c.2 as f64 / 255.0, 1.0];
            let face: Vec<Point3<f64>> =
                corners.iter().zip(&vals).map(|(&(a, b), v)| at(a, b, v.0)).collect();
            scene.parts.push(Part {
                name: format!("cell {i} {j}"),
                color: rgba,
                outline: Some([0.2, 0.2, 0.2, 0.4]),
                faces: vec![face],
            });
        }
    }
    let (x0, y0) = (xs[0], ys[0]);
    // The ε axis stands at the corner on the view's left, (x0, y1), where it rises clear of
    // the surface (at (x0, y0), nearest the eye, it rose over the surface, dark on dark).
    let (origin, left) = (Point3::new(x0, y0, 0.0), Point3::new(x0, ys[ys.len() - 1], 0.0));
    let axes = [
        (
            origin,
            Point3::new(xs[xs.len() - 1], y0, 0.0),
            format!("{} ({})", names[0], shown_unit(&names[0])),
        ),
        (origin, left, format!("{} ({})", names[1], shown_unit(&names[1]))),
        (
            left,
            left + Vector3::new(0.0, 0.0, 0.6 * span),
            format!("ε (max {})", quality_value(e_max)),
        ),
    ];
    for (a, b, text) in axes {
        let colour = [0.1, 0.1, 0.1, 1.0];
        scene.segments.push(Segment {
            a,
            b,
            color: colour,
            width: 1,
            arrow: true,
            label: Some(text),
        });
    }
    // The corners' offsets, with the decimals of the grid's spacing (to 0 decimals, a
    // 0.001 mm grid's corners read "(-0, -0)").
    let decimals: Vec<usize> =
        names.iter().zip(table.steps()).map(|(n, s)| shown_decimals(n, s)).collect();
    for (x, y) in [(xs[0], ys[0]), (xs[xs.len() - 1], ys[ys.len() - 1])] {
        let p = Point3::new(x, y, 0.0);
        let (x, y) = (trimmed(x, decimals[0]), trimmed(y / y_stretch, decimals[1]));
        scene.labels.push(Label {
            at: p,
            text: format!("({x}, {y})"),
            color: [0.3, 0.3, 0.3, 1.0],
        });
    }
    if let Some(b) = table.best() {
        let r = &table.rows[b];
        let p = Point3::new(
            shown_value(&names[0], r.offset[0]),
            shown_value(&names[1], r.offset[1]) * y_stretch,
            r.epsilon * zscale,
        );
        scene.segments.push(Segment {
            a: p + Vector3::new(0.0, 0.0, 0.25 * span),
            b: p,
            color: [0.9, 0.0, 0.0, 1.0],
            width: 3,
            arrow: true,
            label: None,
        });
        scene.labels.push(Label {
            at: p + Vector3::new(0.0, 0.0, 0.25 * span),
            text: format!("best ε {}", quality_value(r.epsilon)),
            color: [0.9, 0.0, 0.0, 1.0],
        });
    }
    Some(scene)
}

/// Draws [`surface_scene`] in an oblique view (the paper's fig. 5), or `None` for a grid that
/// has no surface (not two coordinates, or under 2 × 2). A drawing that fails is an error.
pub fn render_surface_3d(
    table: &GridTable,
    title: &str,
    size: (u32, u32),
    format: Format,
) -> Result<Option<Drawing>> {
    let Some(scene) = surface_scene(table) else { return Ok(None) };
    let view =
        View { name: "surface", eye: Vector3::new(-0.9, -1.4, 1.1).normalize(), up: Vector3::z() };
    render_panels(size, format, 1, &[(&scene, view, title.to_string(), vec![table.caption()])])
        .map(Some)
        .map_err(Error::Usage)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table of the given coordinates and rows (each: the offsets, whether feasible, ε).
    fn table(coordinates: &[&str], rows: &[(&[f64], bool, f64)]) -> GridTable {
        GridTable {
            coordinates: coordinates.iter().map(|c| c.to_string()).collect(),
            rows: rows
                .iter()
                .map(|&(offset, feasible, epsilon)| GridRow {
                    offset: offset.to_vec(),
                    feasible,
                    force_closure: epsilon > 0.0,
                    epsilon,
                    volume: epsilon,
                })
                .collect(),
        }
    }

    /// An uneven axis (a CSV joined from a 10 mm and a 5 mm grid) tiles its span: each cell ends
    /// where the next begins, halfway between the points, and the end cells mirror their inner
    /// halves. A lone value gets a cell 1 unit wide.
    #[test]
    fn grid_cells_reach_halfway_to_their_neighbours() {
        let rows: Vec<(&[f64], bool, f64)> = vec![
            (&[0.02], true, 0.1),
            (&[0.0], true, 0.1),
            (&[0.01], true, 0.1),
            (&[0.015], true, 0.1),
        ];
        let axis = GridAxis::new(&table(&["y"], &rows), 0);
        assert_eq!(axis.values, [0.0, 10.0, 15.0, 20.0]);
        let cells: Vec<(f64, f64)> = axis.values.iter().map(|&v| axis.cell(v)).collect();
        let expected = [(-5.0, 5.0), (5.0, 12.5), (12.5, 17.5), (17.5, 22.5)];
        for (c, e) in cells.iter().zip(expected) {
            assert!((c.0 - e.0).abs() < 1e-12 && (c.1 - e.1).abs() < 1e-12, "{cells:?}");
        }
        assert_eq!(axis.extent(), cells[0].0..cells[3].1);
        let lone = GridAxis::new(&table(&["rz"], &[(&[0.1], true, 0.1)]), 0);
        let (lo, hi) = lone.cell(lone.values[0]);
        assert!((hi - lo - 1.0).abs() < 1e-12);
    }

    /// The caption shows the best offset with the decimals the grid's spacing needs, as
    /// `grasp-opt grid` reports it: a 0.0001 rad (0.0057°) grid's best point had read "+0.0 deg".
    /// A coordinate held at one value gets two decimals.
    #[test]
    fn the_caption_shows_the_grids_spacing() {
        let rows: Vec<(&[f64], bool, f64)> = vec![
            (&[-0.0001, 0.0], true, 0.15),
            (&[0.0, 0.0], true, 0.14),
            (&[0.0001, 0.0], true, 0.16),
        ];
        let caption = table(&["ry", "x"], &rows).caption();
        assert!(caption.ends_with("at ry = +0.0057 deg, x = +0.00 mm"), "{caption}");
        let rows: Vec<(&[f64], bool, f64)> =
            vec![(&[-0.015], true, 0.1), (&[0.0], true, 0.1), (&[0.015], true, 0.2)];
        let caption = table(&["z"], &rows).caption();
        assert!(caption.ends_with("at z = +15.00 mm"), "{caption}");
        // A tiny ε reads as a number (it read "best ε = 0.0000 (v = 0.0000)").
        let rows: Vec<(&[f64], bool, f64)> = vec![(&[0.0], true, 4e-5), (&[0.015], true, 0.0)];
        let caption = table(&["z"], &rows).caption();
        assert!(caption.starts_with("best ε = 4.000e-5 (v = 4.000e-5)"), "{caption}");
    }

    /// The 3-D surface keeps the grid's aspect when both coordinates have one unit (x, y in mm:
    /// 20 by 10 mm draws 2:1), and stretches y to x's span when they do not (ry in degrees by z
    /// in mm, whose ratio means nothing: it had drawn a 0.0006° by 0.002 mm grid as a strip);
    /// the corner labels give the grid's own values either way.
    #[test]
    fn the_3d_surface_keeps_one_units_aspect_and_squares_mixed_units() {
        let axes = |names: [&str; 2], dx: f64, dy: f64| {
            let mut rows: Vec<(Vec<f64>, bool, f64)> = Vec::new();
            for i in 0..3 {
                for j in 0..3 {
                    rows.push((vec![i as f64 * dx, j as f64 * dy], true, 0.1 + 0.01 * i as f64));
                }
            }
            let rows: Vec<(&[f64], bool, f64)> =
                rows.iter().map(|r| (&r.0[..], r.1, r.2)).collect();
            let scene = surface_scene(&table(&names, &rows)).expect("a 3 × 3 grid");
            let length = |k: usize| (scene.segments[k].b - scene.segments[k].a).norm();
            let mut corners = scene.labels.iter().filter(|l| l.text.starts_with('('));
            let corner = corners.next_back().map(|l| l.text.clone());
            (length(0) / length(1), corner)
        };
        let (ratio, _) = axes(["x", "y"], 0.01, 0.005);
        assert!((ratio - 2.0).abs() < 1e-12, "{ratio}");
        let (ratio, corner) = axes(["ry", "z"], 5e-6, 1e-6);
        assert!((ratio - 1.0).abs() < 1e-12, "{ratio}");
        assert_eq!(corner.as_deref(), Some("(0.00057, 0.002)"), "the grid's own values");
    }

    /// A narrow axis's tick labels keep their signs and clear the axis's rotated title: on a
    /// 0.002 mm axis the title had covered the "-" of "-0.0002". Read back from the SVG: each
    /// right-aligned y label's left end (its characters at DejaVu Sans Mono's 0.602 em) lies
    /// right of the title's line (its x plus its font size, the rotated text's height).
    #[test]
    fn narrow_axis_labels_clear_the_axis_title() {
        let mut rows: Vec<(Vec<f64>, bool, f64)> = Vec::new();
        for i in -5..=5 {
            for j in -5..=5 {
                rows.push((vec![i as f64 * 1.7e-8, j as f64 * 2e-7], true, 0.15));
            }
        }
        let rows: Vec<(&[f64], bool, f64)> = rows.iter().map(|r| (&r.0[..], r.1, r.2)).collect();
        let drawing = render_surface(&table(&["ry", "z"], &rows), "t", (800, 600), Format::Svg);
        let Ok(Drawing::Svg(svg)) = drawing else { panic!("an SVG") };
        let lines: Vec<&str> = svg.lines().collect();
        let attr = |tag: &str, name: &str| -> f64 {
            let start = tag.find(&format!(" {name}=\"")).expect(name) + name.len() + 3;
            tag[start..].split('"').next().and_then(|v| v.parse().ok()).expect(name)
        };
        let title = lines.iter().position(|l| l.contains("rotate(270")).expect("a y title");
        let title_right = attr(lines[title], "x") + attr(lines[title], "font-size");
        let labels: Vec<(f64, &str)> = lines
            .windows(2)
            .filter(|w| w[0].starts_with("<text") && w[0].contains("text-anchor=\"end\""))
            .map(|w| {
                (
                    attr(w[0], "x") - w[1].chars().count() as f64 * 0.602 * attr(w[0], "font-size"),
                    w[1],
                )
            })
            .collect();
        assert!(labels.iter().any(|l| l.1 == "-0.0002"), "{labels:?}");
        assert!(
            labels.iter().all(|l| l.0 > title_right),
            "title ends at {title_right}: {labels:?}"
        );
    }

    /// The 1-D curve joins feasible neighbours only: an infeasible point between them breaks it
    /// in two (it had joined them through ε 0), and a lone feasible point is a dot, not a line.
    #[test]
    fn an_infeasible_point_breaks_the_curve() {
        let polylines = |feasible: [bool; 6]| {
            let rows: Vec<(&[f64], bool, f64)> = [[0.0], [0.01], [0.02], [0.03], [0.04], [0.05]]
                .iter()
                .zip(feasible)
                .map(|(y, f)| (&y[..], f, if f { 0.2 } else { 0.0 }))
                .collect();
            let drawing = render_surface(&table(&["y"], &rows), "t", (400, 300), Format::Svg);
            let Ok(Drawing::Svg(svg)) = drawing else { panic!("an SVG") };
            // The curve's pieces: blue lines (the axes and ticks are black).
            svg.lines().filter(|l| l.contains("<polyline") && l.contains("#0000FF")).count()
        };
        assert_eq!(polylines([true; 6]), 1);
        assert_eq!(polylines([true, true, true, false, true, true]), 2);
        assert_eq!(polylines([true, false, true, true, true, true]), 1);
        assert_eq!(polylines([false; 6]), 0);
    }

    #[test]
    fn parses_grid_csv_and_rejects_bad_rows() {
        let p = Path::new("g.csv");
        let text = "x,y,feasible,force_closure,epsilon,volume,contacts\n\
                    0.0,0.0,true,true,0.2,0.5,4\n0.015,0.0,false,false,0,0,0\n";
        let t = GridTable::parse(text, p).expect("parses");
        assert_eq!(t.coordinates, ["x", "y"]);
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.best(), Some(0));
        assert!(GridTable::parse("", p).is_err());
        assert!(GridTable::parse("a,b\n1,2\n", p).is_err());
        // With grid's reason column, quoted where it holds a comma (as a spreadsheet writes it).
        let with_reason = "x,feasible,force_closure,epsilon,volume,contacts,reason\n\
                           0,true,false,0,0,1,\"not force closure: rank 5, not 6\"\n\
                           0.01,true,true,0.2,0.5,4,\n";
        let t = GridTable::parse(with_reason, p).expect("parses");
        assert_eq!((t.rows.len(), t.best()), (2, Some(1)));
        let open_quote =
            "x,feasible,force_closure,epsilon,volume,contacts,reason\n0,true,false,0,0,1,\"a\n";
        let e = GridTable::parse(open_quote, p).unwrap_err().to_string();
        assert!(e.contains("line 2: a quoted field is not closed"), "{e}");
        let short =
            "x,feasible,force_closure,epsilon,volume,contacts,reason\n0,true,true,0.2,0.5,4\n";
        let e = GridTable::parse(short, p).unwrap_err().to_string();
        assert!(e.contains("line 2: expected 7 fields, found 6"), "{e}");
        // pandas' `to_csv` writes its booleans as True and False.
        let pandas = "x,feasible,force_closure,epsilon,volume,contacts\n0,True,False,0,0,1\n";
        let t = GridTable::parse(pandas, p).expect("parses");
        assert!(t.rows[0].feasible && !t.rows[0].force_closure);
        let bad = "x,feasible,force_closure,epsilon,volume,contacts\n0,maybe,true,0.1,0.1,1\n";
        assert!(GridTable::parse(bad, p).is_err());
        let nan = "x,feasible,force_closure,epsilon,volume,contacts\nNaN,true,true,0.1,0.1,1\n";
        assert!(GridTable::parse(nan, p).is_err());
    }

    /// Offsets closer than `grid`'s smallest step are refused: at 1e-14 m apart the axis's
    /// ticks read −0.5 … 0.4 mm and the caption +0.00 mm (found by a fuzzing review).
    #[test]
    fn rejects_offsets_closer_than_the_smallest_grid_step() {
        let p = Path::new("g.csv");
        let head = "x,feasible,force_closure,epsilon,volume,contacts\n";
        let fine = format!("{head}-1e-14,true,true,0.3,1,2\n0,true,true,0.4,1.2,2\n");
        let e = GridTable::parse(&fine, p).unwrap_err().to_string();
        assert!(e.contains("offsets along x -1e-14 and 0 (m or rad) are closer than 1e-9"), "{e}");
        let step = format!("{head}-1e-9,true,true,0.3,1,2\n0,true,true,0.4,1.2,2\n");
        assert!(GridTable::parse(&step, p).is_ok());
        // `grid --step 1e-9` writes k × 1e-9, whose neighbours differ by 9.999999999999999e-10.
        let rounded = format!("{head}-5e-9,true,true,0.3,1,2\n-4e-9,true,true,0.4,1.2,2\n");
        assert!(GridTable::parse(&rounded, p).is_ok());
    }

    /// Values no grid writes, whose plot ranges overflowed (a panic in plotters, or a hang).
    #[test]
    fn rejects_values_beyond_a_grids_reach_and_bad_fields() {
        let p = Path::new("g.csv");
        let head = "x,rz,feasible,force_closure,epsilon,volume,contacts\n";
        for (row, words) in [
            ("1.7e308,0,true,true,0.5,1,2", "x = 1.7e308 is beyond"),
            ("0,7,true,true,0.5,1,2", "rz = 7 is beyond"),
            ("0,0,true,true,1e308,1,2", "epsilon: expected 0 to 1e12, found `1e308`"),
            ("0,0,true,true,0.5,-2e12,2", "volume: expected 0 to 1e12, found `-2e12`"),
            ("0,0,true,true,-0.1,1,2", "epsilon: expected 0 to 1e12, found `-0.1`"),
            ("0,0,true,true,NaN,1,2", "epsilon: `NaN` is not a number"),
            ("0,0,yes,true,0.5,1,2", "feasible: `yes` is not true or false"),
        ] {
            let e = GridTable::parse(&format!("{head}{row}\n"), p).unwrap_err().to_string();
            assert!(e.contains("line 2") && e.contains(words), "{row}: {e}");
        }
        let fine = format!("{head}10,-6.283,true,true,0.5,1e11,2\n");
        assert!(GridTable::parse(&fine, p).is_ok());
    }

    /// Rows that contradict each other or themselves, which no grid writes, name their line.
    #[test]
    fn rejects_contradictory_rows() {
        let p = Path::new("g.csv");
        let head = "x,feasible,force_closure,epsilon,volume,contacts\n";
        for (rows, words) in [
            ("0,false,true,0.9,1,2\n", "line 2: force_closure is true at a point that is not"),
            ("0,true,false,0.7,1,2\n", "line 2: epsilon is 0.7 without force closure"),
            (
                "0,true,true,0.2,1,2\n0.01,true,true,0.3,1,2\n0,true,true,0.5,1,2\n",
                "line 4: the point of line 2",
            ),
        ] {
            let e = GridTable::parse(&format!("{head}{rows}"), p).unwrap_err().to_string();
            assert!(e.contains(words), "{rows}: {e}");
        }
        assert!(GridTable::parse(&format!("{head}0,true,false,0,1,2\n"), p).is_ok());
    }
}
