//! Figures 1–5 as SVG (plotters' SVG backend; text is written as SVG
//! `<text>` elements, so no system fonts are needed).
//!
//! - `fig1_map.svg`: true landmarks, waypoints and the true path of the
//!   figure run.
//! - `fig2_paths.svg`: one panel per algorithm: estimated vs true path and
//!   landmarks (figure run: `[figures] particles`, `run`).
//! - `fig3_robot_pe.svg`: robot PE in X and in Y over time (eq. 22 per axis)
//!   of the figure run — a single run, not a mean over runs.
//! - `fig4_landmark_pe.svg`: landmark PE in X and in Y per landmark (final
//!   map of the figure run).
//! - `fig5_rmse_vs_particles.svg`: mean robot RMSE over the sweep runs vs
//!   particle count, with 95 % CI bars.
//! - `fig6_rmse_per_run.svg`: every run's robot RMSE per table cell.
//! - `fig7_ancestry.svg`: path degeneracy, the mean number of distinct
//!   ancestors of the particles `l` scans back, per particle-filter cell.

use crate::config::Experiment;
use crate::record::{MapData, RunRecord, Series, write_text};
use crate::stats::Summary;
use metapf::{Error, Result};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Colours of the algorithms, in config order (cycled).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];
const TRUTH: RGBColor = RGBColor(0, 150, 0);
const ESTIMATE: RGBColor = RGBColor(0, 70, 200);
const WAYPOINT: RGBColor = RGBColor(200, 0, 0);

/// Font sizes (plotters' SVG backend writes them scaled by 1/1.24).
const CAPTION: u32 = 24;
const AXIS: u32 = 19;
const TICKS: u32 = 16;
const LEGEND: u32 = 16;

/// An estimated path and map (per landmark, `None` if never observed).
type Estimate<'a> = (&'a [[f64; 2]], &'a [Option<[f64; 2]>]);

/// One algorithm's line in a two-panel figure: name, colour index, the
/// points of the upper (X) and lower (Y) panel.
type PanelLine = (String, usize, [Vec<(f64, f64)>; 2]);

/// One algorithm's line in Fig. 5: name, colour index, and the summary of
/// the robot RMSE at each particle count.
pub type SweepLine<'a> = (&'a str, usize, Vec<(usize, Summary)>);

/// A drawing area of an SVG figure.
/// A drawing area of an SVG figure.
pub type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

/// A panel with real axes.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A drawing error as a file error naming the figure `what`.
pub fn err<E: std::fmt::Display>(what: &str, e: E) -> Error {
    Error::file(what.to_string(), format!("cannot draw the figure: {e}"))
}

/// An SVG figure of `size` pixels on white, its content drawn by `draw`;
/// errors name `what`.
pub fn svg(
    what: &str,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<()>,
) -> Result<String> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(what, e))?;
        draw(&root)?;
        root.present().map_err(|e| err(what, e))?;
    }
    Ok(s)
}

/// A panel on `area` in the figures' style: `caption` above, axes
/// `x` × `y` with a light mesh and the descriptions `desc = (x, y)`;
/// `y_labels` is the width of the y tick-label area (px).
fn panel<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    (x, y): (Range<f64>, Range<f64>),
    y_labels: u32,
    desc: (&str, &str),
) -> Result<Chart<'a, 'b>> {
    let e = |e| err(caption, e);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", CAPTION))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(y_labels)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", TICKS))
        .axis_desc_style(("sans-serif", AXIS))
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc(desc.0)
        .y_desc(desc.1)
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// Draws the legend of `chart`'s labelled series in its upper right corner;
/// errors name `what`.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, what: &str) -> Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", LEGEND))
        .draw()
        .map_err(|e| err(what, e))
}

/// The legend key of a line: a 20 px stroke in `style`.
fn line_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style)
}

/// Writes every figure the experiment asks for into `dir`.
pub fn write_all(
    dir: &Path,
    exp: &Experiment,
    map: &MapData,
    records: &[RunRecord],
    series: &[Series],
) -> Result<()> {
    if let Some(fig) = &exp.figures {
        let mut runs: Vec<(&str, &Series)> = Vec::new();
        for &a in &fig.algorithms {
            let name = exp.algorithms[a].name.as_str();
            let s = series
                .iter()
                .find(|s| s.algorithm == name && s.particles == fig.particles && s.run == fig.run)
                .ok_or_else(|| {
                    Error::file(
                        dir.join("series.jsonl").display().to_string(),
                        format!(
                            "no series for `{name}`, {} particles, run {}",
                            fig.particles, fig.run
                        ),
                    )
                })?;
            runs.push((name, s));
        }
        let colours: Vec<usize> = fig.algorithms.clone();
        write_text(&dir.join("fig1_map.svg"), &fig1_map(map, &runs[0].1.truth)?)?;
        write_text(
            &dir.join("fig2_paths.svg"),
            &fig2_paths(map, &runs, fig.particles)?,
        )?;
        write_text(
            &dir.join("fig3_robot_pe.svg"),
            &fig3_robot_pe(&runs, &colours, fig.particles)?,
        )?;
        // recorded data has no true map to measure landmarks against
        if exp.recorded.is_none() {
            write_text(
                &dir.join("fig4_landmark_pe.svg"),
                &fig4_landmark_pe(&runs, &colours, fig.particles)?,
            )?;
        }
    }
    if let Some(sw) = &exp.sweep {
        let mut lines = Vec::new();
        for &a in &sw.algorithms {
            let name = &exp.algorithms[a].name;
            let mut pts = Vec::new();
            for &p in &sw.particles {
                let v: Vec<f64> = records
                    .iter()
                    .filter(|r| &r.algorithm == name && r.particles == p && r.run < sw.runs)
                    .map(|r| r.robot_rmse)
                    .collect();
                if let Some(s) = Summary::of(&v) {
                    pts.push((p, s));
                }
            }
            lines.push((name.as_str(), a, pts));
        }
        write_text(
            &dir.join("fig5_rmse_vs_particles.svg"),
            &fig5_rmse_vs_particles(&lines, sw.runs)?,
        )?;
    }
    let cells = crate::tables::cells(exp, records);
    let columns: Vec<Column> = cells
        .iter()
        .filter(|(_, c)| !c.is_empty())
        .map(|(&(a, p), c)| {
            let spec = &exp.algorithms[a];
            let n = spec.particles_label(p);
            let floor = if exp.recorded.is_none() && crate::floors::is_floor(spec, p) {
                " [floor]"
            } else {
                ""
            };
            Column {
                label: if n.is_empty() {
                    format!("{}{floor}", spec.name)
                } else {
                    format!("{} N={n}{floor}", spec.name)
                },
                colour: a,
                values: c.iter().map(|r| r.robot_rmse).collect(),
                paper: crate::tables::Metric::RobotRmse.paper(exp, a, p),
            }
        })
        .collect();
    write_text(
        &dir.join("fig6_rmse_per_run.svg"),
        &fig6_rmse_per_run(&columns)?,
    )?;
    let profiles: Vec<(String, Vec<f64>)> = cells
        .iter()
        .filter_map(|(&(a, p), c)| {
            let lags = c.first()?.distinct_ancestors.len();
            if lags == 0 || c.iter().any(|r| r.distinct_ancestors.len() != lags) {
                return None;
            }
            let mean = (0..lags)
                .map(|l| c.iter().map(|r| r.distinct_ancestors[l]).sum::<f64>() / c.len() as f64)
                .collect();
            let spec = &exp.algorithms[a];
            Some((format!("{} N={}", spec.name, spec.particles_label(p)), mean))
        })
        .collect();
    if profiles.is_empty() {
        return Ok(());
    }
    write_text(&dir.join("fig7_ancestry.svg"), &fig7_ancestry(&profiles)?)
}

/// Fig. 7: path degeneracy. For each particle-filter cell, the mean over
/// runs (and over observation epochs) of the number of distinct ancestors
/// the particles have `l` scans back: where a line reaches
/// 1, the whole set descends from one particle, and every landmark seen
/// before then is estimated from one path.
pub fn fig7_ancestry(profiles: &[(String, Vec<f64>)]) -> Result<String> {
    svg("fig7", (900, 560), |root| {
        let e = |e| err("fig7", e);
        let lags = profiles.iter().map(|p| p.1.len()).max().unwrap_or(1) as f64;
        let top = profiles
            .iter()
            .flat_map(|p| p.1.iter().copied())
            .fold(1.0f64, f64::max);
        let mut chart = panel(
            root,
            "Fig. 7: distinct ancestors of the particles by scans back (mean over runs and scans)",
            (1.0..lags, 0.0..top * 1.05),
            60,
            ("scans back", "distinct ancestors"),
        )?;
        for (i, (label, ys)) in profiles.iter().enumerate() {
            let col = colour(i);
            let pts = ys.iter().enumerate().map(|(l, &y)| ((l + 1) as f64, y));
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(e)?
                .label(label.as_str())
                .legend(line_key(col.stroke_width(2)));
        }
        legend(&mut chart, "fig7")
    })
}

/// One column of Fig. 6: the per-run robot RMSE of a table cell.
#[derive(Debug, Clone)]
pub struct Column {
    /// Algorithm, particle count, and whether it is a floor.
    pub label: String,
    /// Palette index (the algorithm's index).
    pub colour: usize,
    /// Robot RMSE of each run (m).
    pub values: Vec<f64>,
    /// The paper's mean, if published.
    pub paper: Option<f64>,
}

/// Fig. 6: every run's robot RMSE as a point, the mean with its 95 % CI as a
/// box, and the paper's mean as a red diamond, one column per table cell
/// (algorithms and floors).
pub fn fig6_rmse_per_run(columns: &[Column]) -> Result<String> {
    let width = (160 * columns.len() as u32).clamp(700, 2400);
    svg("fig6", (width, 620), |root| {
        let e = |e| err("fig6", e);
        let ymax = columns
            .iter()
            .flat_map(|c| c.values.iter().copied().chain(c.paper))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let n = columns.len().max(1) as f64;
        let caption = "Fig. 6: robot RMSE of every run (points), mean and 95 % CI (box), paper's mean (red diamond)";
        let labels: Vec<String> = columns.iter().map(|c| c.label.clone()).collect();
        let fmt = move |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        };
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", CAPTION - 4))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..n - 0.5, 0.0..(ymax * 1.1).max(1e-3))
            .map_err(e)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", TICKS - 4))
            .axis_desc_style(("sans-serif", AXIS))
            .light_line_style(RGBColor(238, 238, 238))
            .x_labels(columns.len() * 2 + 1)
            .x_label_formatter(&fmt)
            .y_desc("robot RMSE [m]")
            .draw()
            .map_err(e)?;
        for (i, c) in columns.iter().enumerate() {
            let x = i as f64;
            let col = colour(c.colour);
            let k = c.values.len().max(1) as f64;
            // runs spread across the column so equal values stay visible
            chart
                .draw_series(c.values.iter().enumerate().map(|(j, &v)| {
                    Circle::new((x - 0.25 + 0.5 * j as f64 / k, v), 3, col.mix(0.6).filled())
                }))
                .map_err(e)?;
            if let Some(s) = Summary::of(&c.values) {
                let (lo, hi) = s.ci_bounds().unwrap_or((s.mean, s.mean));
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - 0.3, lo), (x + 0.3, hi)],
                        col.stroke_width(2),
                    )))
                    .map_err(e)?;
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x - 0.3, s.mean), (x + 0.3, s.mean)],
                        col.stroke_width(3),
                    )))
                    .map_err(e)?;
            }
            if let Some(q) = c.paper {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((x, q))
                            + Polygon::new(
                                vec![(0, -8), (8, 0), (0, 8), (-8, 0)],
                                RGBColor(220, 0, 0).filled(),
                            ),
                    ))
                    .map_err(e)?;
            }
        }
        Ok(())
    })
}

/// A range covering `vals` with 5 % padding (at least ±0.5 around a point).
fn range(vals: impl Iterator<Item = f64>) -> Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(0.5);
    (lo - pad)..(hi + pad)
}

/// Expands `x` or `y` so that one metre is as long on both axes in a plot
/// area of `w × h` pixels.
fn equal_aspect(x: Range<f64>, y: Range<f64>, w: f64, h: f64) -> (Range<f64>, Range<f64>) {
    let (dx, dy) = (x.end - x.start, y.end - y.start);
    if dx / dy > w / h {
        let ny = dx * h / w;
        let c = 0.5 * (y.start + y.end);
        (x, (c - ny / 2.0)..(c + ny / 2.0))
    } else {
        let nx = dy * w / h;
        let c = 0.5 * (x.start + x.end);
        ((c - nx / 2.0)..(c + nx / 2.0), y)
    }
}

fn xy(p: &[f64; 2]) -> (f64, f64) {
    (p[0], p[1])
}

/// Draws a map panel: true landmarks, optional waypoints, true path and
/// optional estimate.
fn map_panel(
    area: &Area<'_>,
    caption: &str,
    map: &MapData,
    truth: &[[f64; 2]],
    estimate: Option<Estimate<'_>>,
) -> Result<()> {
    let e = |e| err(caption, e);
    let mut all: Vec<[f64; 2]> = map
        .landmarks
        .iter()
        .chain(&map.waypoints)
        .chain(truth)
        .copied()
        .collect();
    if let Some((path, lms)) = estimate {
        all.extend(path.iter().copied());
        all.extend(lms.iter().flatten().copied());
    }
    let (w, h) = area.dim_in_pixel();
    // a band above the map for the legend (about 150 px), and any room the
    // equal aspect adds goes to the top as well
    let y = range(all.iter().map(|p| p[1]));
    let band = 150.0 / (h as f64 - 85.0).max(150.0);
    let y = y.start..y.end + band * (y.end - y.start) / (1.0 - band);
    let (xr, yr0) = equal_aspect(
        range(all.iter().map(|p| p[0])),
        y.clone(),
        (w as f64 - 75.0).max(50.0),
        (h as f64 - 85.0).max(50.0),
    );
    let yr = y.start..y.start + (yr0.end - yr0.start);
    let mut chart = panel(area, caption, (xr, yr), 55, ("x [m]", "y [m]"))?;
    chart
        .draw_series(LineSeries::new(truth.iter().map(xy), TRUTH.stroke_width(2)))
        .map_err(e)?
        .label("true path")
        .legend(line_key(TRUTH.stroke_width(2)));
    chart
        .draw_series(
            map.landmarks
                .iter()
                .map(|p| Cross::new(xy(p), 4, TRUTH.stroke_width(2))),
        )
        .map_err(e)?
        .label("true landmark")
        .legend(|(x, y)| Cross::new((x + 10, y), 4, TRUTH.stroke_width(2)));
    match estimate {
        None => {
            chart
                .draw_series(
                    map.waypoints
                        .iter()
                        .map(|p| Circle::new(xy(p), 4, WAYPOINT.stroke_width(1))),
                )
                .map_err(e)?
                .label("waypoint")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, WAYPOINT.stroke_width(1)));
        }
        Some((path, lms)) => {
            chart
                .draw_series(LineSeries::new(
                    path.iter().map(xy),
                    ESTIMATE.stroke_width(1),
                ))
                .map_err(e)?
                .label("estimated path")
                .legend(line_key(ESTIMATE.stroke_width(1)));
            chart
                .draw_series(
                    lms.iter()
                        .flatten()
                        .map(|p| Circle::new(xy(p), 3, WAYPOINT.stroke_width(1))),
                )
                .map_err(e)?
                .label("estimated landmark")
                .legend(|(x, y)| Circle::new((x + 10, y), 3, WAYPOINT.stroke_width(1)));
        }
    }
    if let Some(p) = truth.first() {
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                xy(p),
                6,
                TRUTH.filled(),
            )))
            .map_err(e)?
            .label("start")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, TRUTH.filled()));
    }
    legend(&mut chart, caption)
}

/// Fig. 1: the map (landmarks, waypoints) and the true path.
pub fn fig1_map(map: &MapData, truth: &[[f64; 2]]) -> Result<String> {
    svg("fig1", (800, 700), |root| {
        let caption = format!(
            "Fig. 1: map ({} landmarks, {} waypoints) and true path",
            map.landmarks.len(),
            map.waypoints.len()
        );
        map_panel(root, &caption, map, truth, None)
    })
}

/// Fig. 2: estimated vs true path and landmarks, one panel per algorithm.
pub fn fig2_paths(map: &MapData, runs: &[(&str, &Series)], particles: usize) -> Result<String> {
    let n = runs.len().max(1);
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    svg("fig2", (560 * cols as u32, 520 * rows as u32), |root| {
        for (area, (name, ser)) in root.split_evenly((rows, cols)).iter().zip(runs) {
            let caption = format!("{name} ({particles} particles, run {})", ser.run);
            map_panel(
                area,
                &caption,
                map,
                &ser.truth,
                Some((&ser.estimate, &ser.landmarks)),
            )?;
        }
        Ok(())
    })
}

/// Two stacked panels with one line (and optionally markers) per algorithm.
fn two_panels(
    title: &str,
    x_desc: &str,
    panels: [(&str, &str); 2],
    lines: &[PanelLine],
    markers: bool,
) -> Result<String> {
    // time axes start at 0 and end at the last sample; index axes get padding
    let pad_x = markers;
    svg(title, (900, 800), |root| {
        let (top, bottom) = root.split_vertically(400);
        for (axis, (area, (caption, y_desc))) in [top, bottom].iter().zip(panels).enumerate() {
            let e = |e| err(caption, e);
            let xs = || lines.iter().flat_map(|l| l.2[axis].iter().map(|p| p.0));
            let xr = if pad_x {
                range(xs())
            } else {
                let hi = xs().fold(0.0f64, f64::max);
                0.0..if hi > 0.0 { hi } else { 1.0 }
            };
            let ymax = lines
                .iter()
                .flat_map(|l| l.2[axis].iter().map(|p| p.1))
                .fold(0.0f64, f64::max);
            let yr = 0.0..(ymax * 1.08).max(1e-3);
            let mut chart = panel(area, caption, (xr, yr), 60, (x_desc, y_desc))?;
            for (name, c, pts) in lines {
                let col = colour(*c);
                chart
                    .draw_series(LineSeries::new(
                        pts[axis].iter().copied(),
                        col.stroke_width(1),
                    ))
                    .map_err(e)?
                    .label(name.as_str())
                    .legend(line_key(col.stroke_width(2)));
                if markers {
                    chart
                        .draw_series(pts[axis].iter().map(|&p| Circle::new(p, 3, col.filled())))
                        .map_err(e)?;
                }
            }
            legend(&mut chart, caption)?;
        }
        Ok(())
    })
}

/// What a two-panel error figure (Fig. 3, Fig. 4) shows.
struct ErrorFigure<'a> {
    /// Names the figure in errors.
    title: &'a str,
    /// The x-axis description.
    x_desc: &'a str,
    /// The error shown, for the captions ("robot position error").
    what: &'a str,
    /// Markers on the lines (and padding on the x axis).
    markers: bool,
}

/// An error figure: X in the upper, Y in the lower panel, one line per run
/// of `runs` in its colour of `colours`; `points(series, k)` gives the
/// points of axis `k` (0: X, 1: Y).
fn error_figure(
    fig: ErrorFigure<'_>,
    runs: &[(&str, &Series)],
    colours: &[usize],
    particles: usize,
    points: impl Fn(&Series, usize) -> Vec<(f64, f64)>,
) -> Result<String> {
    let lines: Vec<_> = runs
        .iter()
        .zip(colours)
        .map(|((name, s), &c)| (name.to_string(), c, [points(s, 0), points(s, 1)]))
        .collect();
    let run = runs.first().map(|r| r.1.run).unwrap_or(0);
    let what = fig.what;
    two_panels(
        fig.title,
        fig.x_desc,
        [
            (
                &format!("(a) {what} in X ({particles} particles, run {run})"),
                "|e_x| [m]",
            ),
            (
                &format!("(b) {what} in Y ({particles} particles, run {run})"),
                "|e_y| [m]",
            ),
        ],
        &lines,
        fig.markers,
    )
}

/// Fig. 3: robot PE in X and in Y over time, one line per algorithm.
pub fn fig3_robot_pe(
    runs: &[(&str, &Series)],
    colours: &[usize],
    particles: usize,
) -> Result<String> {
    let fig = ErrorFigure {
        title: "fig3",
        x_desc: "time [s]",
        what: "robot position error",
        markers: false,
    };
    error_figure(fig, runs, colours, particles, |s, k| {
        s.t.iter().zip(&s.pe).map(|(&t, e)| (t, e[k])).collect()
    })
}

/// Fig. 4: landmark PE in X and in Y per landmark (observed landmarks only).
pub fn fig4_landmark_pe(
    runs: &[(&str, &Series)],
    colours: &[usize],
    particles: usize,
) -> Result<String> {
    let fig = ErrorFigure {
        title: "fig4",
        x_desc: "landmark number",
        what: "landmark position error",
        markers: true,
    };
    error_figure(fig, runs, colours, particles, |s, k| {
        s.landmark_pe
            .iter()
            .enumerate()
            .filter_map(|(i, e)| e.map(|e| ((i + 1) as f64, e[k])))
            .collect()
    })
}

/// Fig. 5: mean robot RMSE vs particle count with 95 % CI bars.
pub fn fig5_rmse_vs_particles(lines: &[SweepLine<'_>], runs: usize) -> Result<String> {
    svg("fig5", (900, 560), |root| {
        let e = |e| err("fig5", e);
        let pmax = lines
            .iter()
            .flat_map(|l| l.2.iter().map(|p| p.0))
            .max()
            .unwrap_or(1) as f64;
        let ymax = lines
            .iter()
            .flat_map(|l| l.2.iter().map(|(_, s)| s.mean + s.ci95.unwrap_or(0.0)))
            .fold(0.0f64, f64::max);
        let caption =
            format!("Fig. 5: robot RMSE vs number of particles (mean of {runs} runs, 95 % CI)");
        let mut chart = panel(
            root,
            &caption,
            (0.0..pmax * 1.05, 0.0..(ymax * 1.1).max(1e-3)),
            60,
            ("number of particles", "robot RMSE [m]"),
        )?;
        let n = lines.len() as f64;
        for (i, (name, c, pts)) in lines.iter().enumerate() {
            let col = colour(*c);
            // CI bars of the algorithms side by side, not on top of each other
            let dx = (i as f64 - (n - 1.0) / 2.0) * pmax / 150.0;
            let xy: Vec<(f64, f64)> = pts.iter().map(|(p, s)| (*p as f64 + dx, s.mean)).collect();
            chart
                .draw_series(LineSeries::new(xy.iter().copied(), col.stroke_width(2)))
                .map_err(e)?
                .label(*name)
                .legend(line_key(col.stroke_width(2)));
            chart
                .draw_series(xy.iter().map(|&p| Circle::new(p, 4, col.filled())))
                .map_err(e)?;
            let bars = pts.iter().filter_map(|(p, s)| {
                s.ci_bounds().map(|(lo, hi)| {
                    let x = *p as f64 + dx;
                    PathElement::new(vec![(x, lo), (x, hi)], col.stroke_width(1))
                })
            });
            chart.draw_series(bars).map_err(e)?;
        }
        legend(&mut chart, "fig5")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(name: &str) -> Series {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.05).collect();
        let truth: Vec<[f64; 2]> = t.iter().map(|&t| [t * 10.0, (t * 2.0).sin()]).collect();
        let estimate: Vec<[f64; 2]> = truth.iter().map(|p| [p[0] + 0.1, p[1] - 0.2]).collect();
        Series {
            algorithm: name.into(),
            particles: 10,
            run: 0,
            pe: vec![[0.1, 0.2]; t.len()],
            t,
            truth,
            estimate,
            landmarks: vec![Some([1.0, 2.0]), None, Some([5.0, -1.0])],
            landmark_pe: vec![Some([0.3, 0.1]), None, Some([0.2, 0.4])],
        }
    }

    fn map() -> MapData {
        MapData {
            source: "test".into(),
            landmarks: vec![[1.0, 2.5], [3.0, 3.0], [5.2, -1.1]],
            waypoints: vec![[0.0, 0.0], [20.0, 1.0]],
            data_sha256: None,
        }
    }

    #[test]
    fn every_figure_is_an_svg_with_its_labels() {
        let (a, b) = (series("A"), series("B"));
        let runs = [("A", &a), ("B", &b)];
        let figs = [
            fig1_map(&map(), &a.truth).unwrap(),
            fig2_paths(&map(), &runs, 10).unwrap(),
            fig3_robot_pe(&runs, &[0, 1], 10).unwrap(),
            fig4_landmark_pe(&runs, &[0, 1], 10).unwrap(),
        ];
        for f in &figs {
            assert!(
                f.trim_start().starts_with("<svg"),
                "{}",
                &f[..80.min(f.len())]
            );
            assert!(f.trim_end().ends_with("</svg>"));
            assert!(f.contains("<text"), "axis labels are SVG text");
        }
        assert!(figs[0].contains("waypoint") && figs[0].contains("y [m]"));
        assert!(
            figs[2].contains("time [s]")
                && figs[2].contains("\nA\n</text>")
                && figs[2].contains("\nB\n</text>")
        );
        assert!(figs[3].contains("landmark number"));
        let s = Summary::of(&[1.0, 1.2, 0.9]).unwrap();
        let f5 = fig5_rmse_vs_particles(&[("A", 0, vec![(5, s), (10, s)])], 3).unwrap();
        assert!(f5.starts_with("<svg") && f5.contains("number of particles"));
        let col = |label: &str, paper| Column {
            label: label.into(),
            colour: 0,
            values: vec![1.0, 1.2, 0.9],
            paper,
        };
        let f6 =
            fig6_rmse_per_run(&[col("A N=10", Some(0.6)), col("Smoother [floor]", None)]).unwrap();
        assert!(f6.starts_with("<svg") && f6.contains("robot RMSE [m]"));
        assert!(f6.contains("Smoother [floor]") && f6.contains("A N=10"));
        assert!(f6.contains("polygon"), "the paper's mean is drawn");
    }

    #[test]
    fn equal_aspect_keeps_metres_square() {
        let (x, y) = equal_aspect(0.0..10.0, 0.0..1.0, 400.0, 200.0);
        assert_eq!(x, 0.0..10.0);
        assert!(((x.end - x.start) / (y.end - y.start) - 2.0).abs() < 1e-12);
        let (x, y) = equal_aspect(0.0..1.0, 0.0..10.0, 400.0, 200.0);
        assert_eq!(y, 0.0..10.0);
        assert!(((x.end - x.start) / (y.end - y.start) - 2.0).abs() < 1e-12);
    }
}
