//! Figures of time histories: panels stacked vertically on one shared time axis, written
//! as SVG and PNG.
//!
//! A [`FigureSpec`] lists [`Panel`]s; each panel draws one or more [`Series`] (a
//! trajectory column, optionally scaled, e.g. rad → deg), optional pass/fail [`Bound`]s
//! (dashed red horizontal lines) and an optional shaded [`Band`]. Each panel's legend sits
//! in a strip right of its plot area, so it never covers data; every plot area has the same
//! width and time range, so the panels line up on the time axis.
//!
//! - [`plot_run`] draws one trajectory with a spec ([`FigureSpec::flight_overview`] is the
//!   default for aircraft runs, whose column names are documented there).
//! - [`plot_overlay`] draws our trajectory over reference tools' trajectories, one panel
//!   per column; [`plot_checkcase`] does that for a NESC check-case and its reference files.
//!
//! Both files are rendered in memory first and then written with
//! [`output::write_atomic`](crate::output::write_atomic): a bad spec or a missing column
//! writes nothing. NaN (and infinite) samples are skipped and leave gaps in the lines.
//!
//! Text is measured and (in the PNG) drawn with DejaVu Sans, embedded in the library
//! (`assets/fonts/`, Bitstream Vera license), so rendering needs no system font library.
//! SVG files keep their text as text, in `DejaVu Sans, sans-serif`.
use crate::checkcase::CheckCase;
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::trajectory::Trajectory;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use typeset::Typeset;

pub mod bode;
pub mod envelope;
mod typeset;

/// The name of the time column every plotted trajectory must have \[s\].
pub const TIME_COLUMN: &str = "time";

/// Altitude above mean sea level \[m\] (aircraft runs).
pub const ALTITUDE_COLUMN: &str = "altitude_m";
/// True airspeed [m/s] (aircraft runs).
pub const AIRSPEED_COLUMN: &str = "airspeed_mps";
/// Roll angle \[deg\] (aircraft runs).
pub const ROLL_COLUMN: &str = "roll_deg";
/// Pitch angle \[deg\] (aircraft runs).
pub const PITCH_COLUMN: &str = "pitch_deg";
/// Yaw (heading) angle \[deg\] (aircraft runs).
pub const YAW_COLUMN: &str = "yaw_deg";

// The per-rotor and per-surface column names (aircraft runs) are the run signals'.
pub use crate::run_signals::{rotor_speed_column, surface_column, tilt_column};

/// The check-case columns [`plot_checkcase`] draws: altitude, vertical velocity and the
/// Euler angles (the NESC names, US customary units).
pub const CHECKCASE_COLUMNS: &[&str] = &[
    "altitudeMsl_ft",
    "feVelocity_ft_s_Z",
    "eulerAngle_deg_Roll",
    "eulerAngle_deg_Pitch",
    "eulerAngle_deg_Yaw",
];

/// One line of a panel: a trajectory column times `scale`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Trajectory column name.
    pub column: String,
    /// Legend label.
    pub label: String,
    /// Factor applied to the column's values before drawing (1 for none), e.g.
    /// `180/π` to draw a radian column in degrees.
    pub scale: f64,
}

impl Series {
    /// The column drawn unscaled.
    pub fn new(column: impl Into<String>, label: impl Into<String>) -> Self {
        Self {
            column: column.into(),
            label: label.into(),
            scale: 1.0,
        }
    }

    /// The same series with its values multiplied by `scale`.
    pub fn scaled(mut self, scale: f64) -> Self {
        self.scale = scale;
        self
    }
}

/// A horizontal pass/fail bound, drawn as a dashed red line across the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The bound, in the panel's (scaled) units.
    pub value: f64,
    /// Legend label.
    pub label: String,
}

/// A shaded horizontal band between two values (an acceptance envelope, say).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower edge, in the panel's (scaled) units.
    pub lower: f64,
    /// Upper edge.
    pub upper: f64,
    /// Legend label.
    pub label: String,
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title, drawn above the panel.
    pub title: String,
    /// Y-axis quantity, e.g. `"altitude"`.
    pub y_label: String,
    /// Y-axis unit, e.g. `"m"`; the axis reads `altitude [m]` (just the label when empty).
    pub unit: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Pass/fail bounds.
    pub bounds: Vec<Bound>,
    /// Shaded band.
    pub band: Option<Band>,
}

impl Panel {
    /// A panel with no series yet.
    pub fn new(
        title: impl Into<String>,
        y_label: impl Into<String>,
        unit: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            unit: unit.into(),
            series: Vec::new(),
            bounds: Vec::new(),
            band: None,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a dashed red bound line at `value`.
    pub fn with_bound(mut self, value: f64, label: impl Into<String>) -> Self {
        self.bounds.push(Bound {
            value,
            label: label.into(),
        });
        self
    }

    /// Sets the shaded band.
    pub fn with_band(mut self, lower: f64, upper: f64, label: impl Into<String>) -> Self {
        self.band = Some(Band {
            lower,
            upper,
            label: label.into(),
        });
        self
    }

    fn axis_label(&self) -> String {
        if self.unit.is_empty() {
            self.y_label.clone()
        } else {
            format!("{} [{}]", self.y_label, self.unit)
        }
    }
}

/// A figure: panels stacked top to bottom on one time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSpec {
    /// The panels, top first.
    pub panels: Vec<Panel>,
    /// Image width \[px\] (SVG user units and PNG pixels alike).
    pub width: u32,
    /// Height of each panel \[px\]; a panel whose legend needs more is made taller.
    pub panel_height: u32,
}

impl FigureSpec {
    /// Default image width \[px\].
    pub const DEFAULT_WIDTH: u32 = 1280;
    /// Default panel height \[px\].
    pub const DEFAULT_PANEL_HEIGHT: u32 = 250;

    /// A figure of these panels at the default size.
    pub fn new(panels: Vec<Panel>) -> Self {
        Self {
            panels,
            width: Self::DEFAULT_WIDTH,
            panel_height: Self::DEFAULT_PANEL_HEIGHT,
        }
    }

    /// The default figure of an aircraft run with `rotor_count` rotors and
    /// `surface_count` control surfaces. It reads these columns (besides `time` \[s\]):
    ///
    /// | panel | columns | unit |
    /// | --- | --- | --- |
    /// | Altitude | `altitude_m` | m above mean sea level |
    /// | Airspeed | `airspeed_mps` | m/s, true airspeed |
    /// | Attitude | `roll_deg`, `pitch_deg`, `yaw_deg` | deg |
    /// | Tilt angles | `tilt_deg_1` … `tilt_deg_<rotor_count>` | deg, one per rotor |
    /// | Rotor speeds | `rotor_speed_revps_1` … | rev/s |
    /// | Control surfaces | `surface_deg_1` … `surface_deg_<surface_count>` | deg |
    ///
    /// The tilt and rotor panels are left out when `rotor_count` is 0, the surface panel
    /// when `surface_count` is 0. Bounds and bands can be added to the panels afterwards.
    pub fn flight_overview(rotor_count: usize, surface_count: usize) -> Self {
        let mut panels = vec![
            Panel::new("Altitude", "altitude", "m")
                .with_series(Series::new(ALTITUDE_COLUMN, "altitude")),
            Panel::new("Airspeed", "airspeed", "m/s")
                .with_series(Series::new(AIRSPEED_COLUMN, "true airspeed")),
            Panel::new("Attitude", "angle", "deg")
                .with_series(Series::new(ROLL_COLUMN, "roll"))
                .with_series(Series::new(PITCH_COLUMN, "pitch"))
                .with_series(Series::new(YAW_COLUMN, "yaw")),
        ];
        if rotor_count > 0 {
            let mut tilt = Panel::new("Tilt angles", "tilt", "deg");
            let mut speed = Panel::new("Rotor speeds", "speed", "rev/s");
            for i in 1..=rotor_count {
                tilt = tilt.with_series(Series::new(tilt_column(i), format!("rotor {i}")));
                speed = speed.with_series(Series::new(rotor_speed_column(i), format!("rotor {i}")));
            }
            panels.push(tilt);
            panels.push(speed);
        }
        if surface_count > 0 {
            let mut surfaces = Panel::new("Control surfaces", "deflection", "deg");
            for i in 1..=surface_count {
                surfaces =
                    surfaces.with_series(Series::new(surface_column(i), format!("surface {i}")));
            }
            panels.push(surfaces);
        }
        Self::new(panels)
    }

    /// The panel with this title.
    pub fn panel_mut(&mut self, title: &str) -> Option<&mut Panel> {
        self.panels.iter_mut().find(|p| p.title == title)
    }

    /// Every column the figure reads, `time` first, without repeats.
    pub fn columns(&self) -> Vec<&str> {
        let mut v = vec![TIME_COLUMN];
        for s in self.panels.iter().flat_map(|p| &p.series) {
            if !v.contains(&s.column.as_str()) {
                v.push(&s.column);
            }
        }
        v
    }
}

/// A figure rendered in memory.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The SVG document.
    pub svg: String,
    /// The PNG file's bytes.
    pub png: Vec<u8>,
}

impl Rendered {
    /// Writes both files atomically.
    pub fn write(&self, svg_path: &Path, png_path: &Path) -> Result<()> {
        write_atomic(svg_path, self.svg.as_bytes())?;
        write_atomic(png_path, &self.png)
    }
}

/// Draws `traj` with `spec` under `title` and writes `svg_path` and `png_path`.
///
/// Errors (before anything is written) when the trajectory has no rows, when it lacks
/// `time` or a column the spec names (the message names the column and the panel), or when
/// the spec is malformed (no panels, a non-finite scale, bound or band edge, a band whose
/// lower edge is above its upper one).
pub fn plot_run(
    traj: &Trajectory,
    spec: &FigureSpec,
    title: &str,
    svg_path: &Path,
    png_path: &Path,
) -> Result<()> {
    render_run(traj, spec, title)?.write(svg_path, png_path)
}

/// [`plot_run`] without writing: both files' contents.
pub fn render_run(traj: &Trajectory, spec: &FigureSpec, title: &str) -> Result<Rendered> {
    resolve_run(traj, spec, title)?.render()
}

/// Draws our trajectory over the reference tools' trajectories, one panel per column (the
/// column name is the axis label), and writes `svg_path` and `png_path`.
///
/// `references` are `(tool name, trajectory)` pairs; a reference that lacks a column is
/// left out of that panel, one that has no rows or no `time` column is an error, and so is
/// a column that `ours` lacks. References are drawn as wide pale lines under ours (thin,
/// black), so agreement shows as a black line inside the coloured ones.
pub fn plot_overlay(
    ours: &Trajectory,
    references: &[(String, Trajectory)],
    columns: &[&str],
    title: &str,
    svg_path: &Path,
    png_path: &Path,
) -> Result<()> {
    render_overlay(ours, references, columns, title)?.write(svg_path, png_path)
}

/// [`plot_overlay`] without writing: both files' contents.
pub fn render_overlay(
    ours: &Trajectory,
    references: &[(String, Trajectory)],
    columns: &[&str],
    title: &str,
) -> Result<Rendered> {
    resolve_overlay(ours, references, columns, title)?.render()
}

/// [`plot_overlay`] for a check-case: reads the case's reference files (each named after
/// its file stem less the case name, e.g. `sim_01`) and draws [`CHECKCASE_COLUMNS`] of
/// `ours` (the case's run) over them, titled with the case's name and description.
pub fn plot_checkcase(
    case: &CheckCase,
    ours: &Trajectory,
    svg_path: &Path,
    png_path: &Path,
) -> Result<()> {
    let references = case
        .reference
        .iter()
        .map(|p| {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let name = stem
                .strip_prefix(&format!("{}_", case.name))
                .unwrap_or(&stem)
                .to_string();
            Ok((name, Trajectory::read_csv(p)?))
        })
        .collect::<Result<Vec<_>>>()?;
    let title = format!("{}: {}", case.name, case.description);
    plot_overlay(
        ours,
        &references,
        CHECKCASE_COLUMNS,
        &title,
        svg_path,
        png_path,
    )
}

// ---------------------------------------------------------------------------------------
// Resolving specs into drawable figures.

/// Line colours (the red of bounds is not among them).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
];
const BOUND_COLOR: RGBColor = RGBColor(214, 39, 40);
const BAND_COLOR: RGBColor = RGBColor(44, 160, 44);
const BAND_ALPHA: f64 = 0.15;
const OURS_COLOR: RGBColor = RGBColor(0, 0, 0);

const FIGURE_TITLE_HEIGHT: u32 = 44;
const PANEL_TITLE_HEIGHT: u32 = 28;
const X_LABEL_AREA: u32 = 30;
const Y_LABEL_AREA: u32 = 86;
const LEGEND_ROW: u32 = 22;
const LEGEND_SAMPLE: i32 = 30;
const X_LABELS: usize = 12;
const Y_LABELS: usize = 6;
const TITLE_SIZE: f64 = 26.0;
const PANEL_TITLE_SIZE: f64 = 19.5;
const LABEL_SIZE: f64 = 16.0;
const TICK_SIZE: f64 = 15.0;

/// How a curve is stroked.
#[derive(Debug, Clone, Copy)]
struct Stroke {
    color: RGBColor,
    alpha: f64,
    width: u32,
}

/// A curve: its finite stretches (split at NaN samples).
#[derive(Debug, Clone)]
struct Curve {
    label: String,
    segments: Vec<Vec<(f64, f64)>>,
    stroke: Stroke,
    /// Markers drawn on the curve (in the stroke's colour) at these points.
    marker: Option<(Marker, Vec<(f64, f64)>)>,
}

/// Marker shapes, for telling the reference tools apart.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Marker {
    Circle,
    Triangle,
    Square,
    Cross,
}

const MARKERS: [Marker; 4] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Cross,
];
/// Markers per reference curve across the time axis.
const OVERLAY_MARKERS: usize = 32;
const MARKER_SIZE: i32 = 4;

/// About `count` points of `segments`, one per `1/count` of the time range, each the first
/// sample at or after `phase` (0–1) of its slot.
fn marker_points(
    segments: &[Vec<(f64, f64)>],
    (t0, t1): (f64, f64),
    count: usize,
    phase: f64,
) -> Vec<(f64, f64)> {
    let dt = (t1 - t0) / count as f64;
    let mut out = Vec::with_capacity(count);
    let mut slot = 0usize;
    for &(t, y) in segments.iter().flatten() {
        let mut target = t0 + (slot as f64 + phase) * dt;
        if t < target {
            continue;
        }
        // Skip slots that have no sample (a gap in the data).
        while t >= target + dt {
            slot += 1;
            target += dt;
        }
        if slot >= count {
            break;
        }
        out.push((t, y));
        slot += 1;
    }
    out
}

#[derive(Debug, Clone)]
struct ResolvedPanel {
    title: String,
    axis_label: String,
    curves: Vec<Curve>,
    bounds: Vec<Bound>,
    band: Option<Band>,
}

impl ResolvedPanel {
    fn legend_rows(&self) -> usize {
        self.curves.len() + self.bounds.len() + usize::from(self.band.is_some())
    }

    /// The y range: every finite value, bound and band edge, with a margin.
    fn y_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut take = |v: f64| {
            lo = lo.min(v);
            hi = hi.max(v);
        };
        for c in &self.curves {
            for &(_, y) in c.segments.iter().flatten() {
                take(y);
            }
        }
        for b in &self.bounds {
            take(b.value);
        }
        if let Some(b) = &self.band {
            take(b.lower);
            take(b.upper);
        }
        padded(lo, hi)
    }
}

/// `lo..hi` widened by 6 % each side; a flat or empty range gets a sensible height.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let mid = 0.5 * (lo + hi);
    if span <= 1e-9 * mid.abs().max(1.0) {
        let half = (0.05 * mid.abs()).max(1.0);
        return (mid - half, mid + half);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

#[derive(Debug, Clone)]
struct Figure {
    title: String,
    width: u32,
    panel_height: u32,
    t_range: (f64, f64),
    panels: Vec<ResolvedPanel>,
}

fn plot_error(title: &str, reason: impl std::fmt::Display) -> Error {
    Error::Run(format!("plot {title:?}: {reason}"))
}

fn time_of<'a>(traj: &'a Trajectory, title: &str, what: &str) -> Result<&'a [f64]> {
    if traj.is_empty() {
        return Err(plot_error(title, format!("{what} has no rows")));
    }
    traj.column(TIME_COLUMN).ok_or_else(|| {
        plot_error(
            title,
            format!(
                "{what} has no column {TIME_COLUMN:?} (it has: {})",
                traj.names().join(", ")
            ),
        )
    })
}

/// The finite stretches of `(t, scale·y)`.
fn segments(t: &[f64], y: &[f64], scale: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (&t, &y) in t.iter().zip(y) {
        let v = y * scale;
        if t.is_finite() && v.is_finite() {
            cur.push((t, v));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The finite time range of several time columns (a unit range around a single instant).
fn time_range<'a>(times: impl IntoIterator<Item = &'a [f64]>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &t in times.into_iter().flatten().filter(|t| t.is_finite()) {
        lo = lo.min(t);
        hi = hi.max(t);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        (0.0, 1.0)
    } else if hi - lo <= 0.0 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    }
}

fn check_finite(title: &str, what: impl FnOnce() -> String, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(plot_error(title, format!("{}: {v} is not finite", what())))
    }
}

fn resolve_run(traj: &Trajectory, spec: &FigureSpec, title: &str) -> Result<Figure> {
    if spec.panels.is_empty() {
        return Err(plot_error(title, "the figure has no panels"));
    }
    check_size(title, spec.width, spec.panel_height)?;
    let time = time_of(traj, title, "the trajectory")?;
    let mut panels = Vec::with_capacity(spec.panels.len());
    for p in &spec.panels {
        let mut curves = Vec::with_capacity(p.series.len());
        for (k, s) in p.series.iter().enumerate() {
            let y = traj.column(&s.column).ok_or_else(|| {
                plot_error(
                    title,
                    format!(
                        "panel {:?}: column {:?} is not in the trajectory (it has: {})",
                        p.title,
                        s.column,
                        traj.names().join(", ")
                    ),
                )
            })?;
            check_finite(
                title,
                || format!("panel {:?}: series {:?}: scale", p.title, s.column),
                s.scale,
            )?;
            curves.push(Curve {
                label: s.label.clone(),
                segments: segments(time, y, s.scale),
                stroke: Stroke {
                    color: PALETTE[k % PALETTE.len()],
                    alpha: 1.0,
                    width: 2,
                },
                marker: None,
            });
        }
        for b in &p.bounds {
            check_finite(
                title,
                || format!("panel {:?}: bound {:?}", p.title, b.label),
                b.value,
            )?;
        }
        if let Some(b) = &p.band {
            let what = || format!("panel {:?}: band {:?}", p.title, b.label);
            check_finite(title, what, b.lower)?;
            check_finite(title, what, b.upper)?;
            if b.lower > b.upper {
                return Err(plot_error(
                    title,
                    format!(
                        "{}: lower edge {} is above upper edge {}",
                        what(),
                        b.lower,
                        b.upper
                    ),
                ));
            }
        }
        panels.push(ResolvedPanel {
            title: p.title.clone(),
            axis_label: p.axis_label(),
            curves,
            bounds: p.bounds.clone(),
            band: p.band.clone(),
        });
    }
    Ok(Figure {
        title: title.to_string(),
        width: spec.width,
        panel_height: spec.panel_height,
        t_range: time_range([time]),
        panels,
    })
}

fn check_size(title: &str, width: u32, panel_height: u32) -> Result<()> {
    if !(400..=8000).contains(&width) || !(100..=4000).contains(&panel_height) {
        return Err(plot_error(
            title,
            format!(
                "figure size {width} × {panel_height} px per panel is outside 400–8000 × 100–4000"
            ),
        ));
    }
    Ok(())
}

fn resolve_overlay(
    ours: &Trajectory,
    references: &[(String, Trajectory)],
    columns: &[&str],
    title: &str,
) -> Result<Figure> {
    if columns.is_empty() {
        return Err(plot_error(title, "no columns to draw"));
    }
    let our_time = time_of(ours, title, "our trajectory")?;
    let ref_times = references
        .iter()
        .map(|(name, r)| time_of(r, title, &format!("reference {name:?}")))
        .collect::<Result<Vec<_>>>()?;
    let t_range = time_range(std::iter::once(our_time).chain(ref_times.iter().copied()));
    let mut panels = Vec::with_capacity(columns.len());
    for &col in columns {
        let y = ours.column(col).ok_or_else(|| {
            plot_error(
                title,
                format!(
                    "column {col:?} is not in our trajectory (it has: {})",
                    ours.names().join(", ")
                ),
            )
        })?;
        let mut curves = Vec::with_capacity(references.len() + 1);
        curves.push(Curve {
            label: "tiltsim".into(),
            segments: segments(our_time, y, 1.0),
            stroke: Stroke {
                color: OURS_COLOR,
                alpha: 1.0,
                width: 2,
            },
            marker: None,
        });
        let n = references.len();
        for (k, ((name, r), t)) in references.iter().zip(&ref_times).enumerate() {
            if let Some(ry) = r.column(col) {
                let segments = segments(t, ry, 1.0);
                // Each tool's markers sit at its own phase of the marker spacing, so tools
                // that agree exactly still show every marker.
                let phase = (k as f64 + 1.0) / (n as f64 + 1.0);
                let points = marker_points(&segments, t_range, OVERLAY_MARKERS, phase);
                curves.push(Curve {
                    label: name.clone(),
                    segments,
                    stroke: Stroke {
                        color: PALETTE[k % PALETTE.len()],
                        alpha: 1.0,
                        width: 1,
                    },
                    marker: Some((MARKERS[k % MARKERS.len()], points)),
                });
            }
        }
        panels.push(ResolvedPanel {
            title: col.to_string(),
            axis_label: col.to_string(),
            curves,
            bounds: Vec::new(),
            band: None,
        });
    }
    Ok(Figure {
        title: title.to_string(),
        width: FigureSpec::DEFAULT_WIDTH,
        panel_height: FigureSpec::DEFAULT_PANEL_HEIGHT,
        t_range,
        panels,
    })
}

// ---------------------------------------------------------------------------------------
// Drawing.

fn font(size: f64) -> TextStyle<'static> {
    (typeset::SVG_FAMILY, size).into_font().color(&BLACK)
}

impl Figure {
    /// Each panel's height: the spec's, or taller where the legend needs it.
    fn panel_heights(&self) -> Vec<u32> {
        self.panels
            .iter()
            .map(|p| {
                let legend = PANEL_TITLE_HEIGHT + 16 + LEGEND_ROW * p.legend_rows() as u32;
                self.panel_height.max(legend)
            })
            .collect()
    }

    fn size(&self) -> (u32, u32) {
        let h = FIGURE_TITLE_HEIGHT + self.panel_heights().iter().sum::<u32>() + 8;
        (self.width, h)
    }

    fn render(&self) -> Result<Rendered> {
        let font = typeset::font()
            .ok_or_else(|| plot_error(&self.title, "the embedded font could not be read"))?;
        let (w, h) = self.size();
        let mut svg = String::new();
        {
            let backend = SVGBackend::with_string(&mut svg, (w, h));
            let root = Typeset::new(backend, font, false).into_drawing_area();
            self.draw(&root).map_err(|e| plot_error(&self.title, e))?;
            root.present().map_err(|e| plot_error(&self.title, e))?;
        }
        let mut pixels = vec![255u8; w as usize * h as usize * 3];
        {
            let backend = BitMapBackend::with_buffer(&mut pixels, (w, h));
            let root = Typeset::new(backend, font, true).into_drawing_area();
            self.draw(&root).map_err(|e| plot_error(&self.title, e))?;
            root.present().map_err(|e| plot_error(&self.title, e))?;
        }
        let png = encode_png(&pixels, w, h).map_err(|e| plot_error(&self.title, e))?;
        Ok(Rendered { svg, png })
    }

    /// The legend strip's width: room for the longest label.
    fn legend_width<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> u32 {
        let style = font(LABEL_SIZE);
        let widest = self
            .panels
            .iter()
            .flat_map(|p| {
                p.curves
                    .iter()
                    .map(|c| c.label.as_str())
                    .chain(p.bounds.iter().map(|b| b.label.as_str()))
                    .chain(p.band.iter().map(|b| b.label.as_str()))
            })
            .map(|l| root.estimate_text_size(l, &style).map_or(0, |(w, _)| w))
            .max()
            .unwrap_or(0);
        (widest + LEGEND_SAMPLE as u32 + 40).clamp(140, self.width / 3)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        root.fill(&WHITE)?;
        let legend_w = self.legend_width(root);
        let (head, body) = root.split_vertically(FIGURE_TITLE_HEIGHT);
        let (hw, hh) = head.dim_in_pixel();
        head.draw(&Text::new(
            self.title.clone(),
            (hw as i32 / 2, hh as i32 / 2 + 2),
            font(TITLE_SIZE).pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        let mut breaks = Vec::new();
        let mut y = 0;
        for h in self.panel_heights() {
            y += h;
            breaks.push(y);
        }
        breaks.pop();
        let areas = body.split_by_breakpoints::<u32, u32, _, _>([], breaks);
        let last = self.panels.len() - 1;
        for (i, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            self.draw_panel(panel, area, legend_w, i == last)?;
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        p: &ResolvedPanel,
        area: &DrawingArea<DB, Shift>,
        legend_w: u32,
        bottom: bool,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let (w, _) = area.dim_in_pixel();
        let (head, rest) = area.split_vertically(PANEL_TITLE_HEIGHT);
        head.draw(&Text::new(
            p.title.clone(),
            (Y_LABEL_AREA as i32 + 8, PANEL_TITLE_HEIGHT as i32 / 2 + 2),
            font(PANEL_TITLE_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        let (plot, legend) = rest.split_horizontally(w - legend_w);
        let (t0, t1) = self.t_range;
        let (y0, y1) = p.y_range();
        let mut chart = ChartBuilder::on(&plot)
            .margin_top(4)
            .margin_right(16)
            .margin_left(6)
            .margin_bottom(if bottom { 4 } else { 10 })
            .x_label_area_size(if bottom {
                X_LABEL_AREA + 22
            } else {
                X_LABEL_AREA
            })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(t0..t1, y0..y1)?;
        let x_step = (t1 - t0) / X_LABELS as f64;
        let y_step = (y1 - y0) / Y_LABELS as f64;
        let x_fmt = move |v: &f64| tick_label(*v, x_step);
        let y_fmt = move |v: &f64| tick_label(*v, y_step);
        let mut mesh = chart.configure_mesh();
        mesh.x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(200, 200, 200))
            .axis_style(RGBColor(80, 80, 80))
            .label_style(font(TICK_SIZE))
            .axis_desc_style(font(LABEL_SIZE))
            .y_desc(p.axis_label.clone())
            .x_labels(X_LABELS)
            .y_labels(Y_LABELS);
        if bottom {
            mesh.x_desc("time [s]");
        }
        mesh.draw()?;
        if let Some(b) = &p.band {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(t0, b.lower), (t1, b.upper)],
                BAND_COLOR.mix(BAND_ALPHA).filled(),
            )))?;
        }
        for c in &p.curves {
            let style = c
                .stroke
                .color
                .mix(c.stroke.alpha)
                .stroke_width(c.stroke.width);
            for seg in &c.segments {
                if seg.len() == 1 {
                    chart.draw_series(std::iter::once(Circle::new(
                        seg[0],
                        c.stroke.width.max(2),
                        style.filled(),
                    )))?;
                } else {
                    chart.draw_series(LineSeries::new(seg.iter().copied(), style))?;
                }
            }
            if let Some((shape, points)) = &c.marker {
                for &p in points {
                    chart
                        .plotting_area()
                        .draw(&marker(*shape, p, c.stroke.color))?;
                }
            }
        }
        for b in &p.bounds {
            chart.draw_series(DashedLineSeries::new(
                [(t0, b.value), (t1, b.value)],
                10,
                6,
                BOUND_COLOR.stroke_width(2),
            ))?;
        }
        draw_legend(p, &legend)
    }
}

fn draw_legend<DB: DrawingBackend>(
    p: &ResolvedPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x0 = 4;
    let x1 = x0 + LEGEND_SAMPLE;
    let text_x = x1 + 8;
    let mut y = 4 + LEGEND_ROW as i32 / 2;
    let label = |area: &DrawingArea<DB, Shift>, text: &str, y: i32| {
        area.draw(&Text::new(
            text.to_string(),
            (text_x, y),
            font(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
    };
    for c in &p.curves {
        let style = c
            .stroke
            .color
            .mix(c.stroke.alpha)
            .stroke_width(c.stroke.width);
        area.draw(&PathElement::new(vec![(x0, y), (x1, y)], style))?;
        if let Some((shape, _)) = &c.marker {
            area.draw(&marker(*shape, ((x0 + x1) / 2, y), c.stroke.color))?;
        }
        if c.segments.is_empty() {
            label(area, &format!("{} (no data)", c.label), y)?;
        } else {
            label(area, &c.label, y)?;
        }
        y += LEGEND_ROW as i32;
    }
    for b in &p.bounds {
        area.draw(&DashedPathElement::new(
            vec![(x0, y), (x1, y)],
            8,
            4,
            BOUND_COLOR.stroke_width(2),
        ))?;
        label(area, &b.label, y)?;
        y += LEGEND_ROW as i32;
    }
    if let Some(b) = &p.band {
        area.draw(&Rectangle::new(
            [(x0, y - 7), (x1, y + 7)],
            BAND_COLOR.mix(BAND_ALPHA * 2.0).filled(),
        ))?;
        label(area, &b.label, y)?;
    }
    Ok(())
}

/// A tick label for `v` on an axis whose labels are about `step` apart: as few decimals
/// as tell the labels apart (trailing zeros dropped), exponent form for very small steps
/// or very large values, and no negative zero.
fn tick_label(v: f64, step: f64) -> String {
    let step = step.abs();
    if v == 0.0 || v.abs() < step * 1e-6 {
        return "0".into();
    }
    if step < 1e-4 || v.abs() >= 1e7 {
        let s = format!("{v:.4e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exp}", trim_zeros(mantissa));
    }
    let decimals = (1 - step.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{v:.decimals$}")).to_string()
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A marker of `shape` centred on `at`.
fn marker<'a, C, DB>(shape: Marker, at: C, color: RGBColor) -> DynElement<'a, DB, C>
where
    C: Clone + 'a,
    DB: DrawingBackend + 'a,
{
    let r = MARKER_SIZE;
    let fill = color.filled();
    let edge = color.stroke_width(2);
    match shape {
        Marker::Circle => (EmptyElement::at(at) + Circle::new((0, 0), r, fill)).into_dyn(),
        Marker::Triangle => (EmptyElement::at(at)
            + Polygon::new(vec![(0, -r - 1), (r + 1, r), (-r - 1, r)], fill))
        .into_dyn(),
        Marker::Square => {
            (EmptyElement::at(at) + Rectangle::new([(-r, -r), (r, r)], fill)).into_dyn()
        }
        Marker::Cross => (EmptyElement::at(at)
            + PathElement::new(vec![(-r, -r), (r, r)], edge)
            + PathElement::new(vec![(-r, r), (r, -r)], edge))
        .into_dyn(),
    }
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A scratch directory for one test; kept (and printed) when `TILTSIM_KEEP_PLOTS` is
    /// set, so the figures can be looked at.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir =
                std::env::temp_dir().join(format!("tiltsim-plot-{}-{name}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }
        fn path(&self, file: &str) -> PathBuf {
            self.0.join(file)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            if std::env::var_os("TILTSIM_KEEP_PLOTS").is_some() {
                eprintln!("plots kept in {}", self.0.display());
            } else {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    /// A synthetic aircraft run: a climb, a transition (tilt 90° → 0°), a banked turn.
    fn synthetic_run(rotors: usize, surfaces: usize) -> Trajectory {
        let mut names = vec![
            "time".to_string(),
            ALTITUDE_COLUMN.into(),
            AIRSPEED_COLUMN.into(),
            ROLL_COLUMN.into(),
            PITCH_COLUMN.into(),
            YAW_COLUMN.into(),
        ];
        names.extend((1..=rotors).map(tilt_column));
        names.extend((1..=rotors).map(rotor_speed_column));
        names.extend((1..=surfaces).map(surface_column));
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut t = Trajectory::new(&refs);
        for k in 0..=600 {
            let time = k as f64 * 0.1;
            let s = (time / 60.0).clamp(0.0, 1.0);
            let mut row = vec![
                time,
                100.0 + 40.0 * (1.0 - (-time / 15.0).exp()),
                35.0 * s * s * (3.0 - 2.0 * s),
                25.0 * (time / 9.0).sin() * s,
                5.0 - 4.0 * s + 1.5 * (time / 3.0).sin(),
                (time * 3.0) % 360.0 - 180.0,
            ];
            let tilt = 90.0 * (1.0 - s * s * (3.0 - 2.0 * s));
            row.extend((0..rotors).map(|i| tilt + i as f64 * 0.5));
            row.extend(
                (0..rotors).map(|i| 60.0 - 20.0 * s + 2.0 * i as f64 + (time + i as f64).sin()),
            );
            row.extend((0..surfaces).map(|i| 8.0 * (time / 4.0 + i as f64).sin() * s));
            t.push_row(&row);
        }
        t
    }

    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    /// Decodes the PNG: its size and RGB pixels.
    fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    fn overview_with_bounds() -> FigureSpec {
        let mut spec = FigureSpec::flight_overview(4, 2);
        let alt = spec.panel_mut("Altitude").unwrap();
        alt.bounds.push(Bound {
            value: 150.0,
            label: "ceiling 150 m".into(),
        });
        alt.band = Some(Band {
            lower: 130.0,
            upper: 145.0,
            label: "target band".into(),
        });
        let att = spec.panel_mut("Attitude").unwrap();
        att.bounds.push(Bound {
            value: 30.0,
            label: "bank limit +30°".into(),
        });
        att.bounds.push(Bound {
            value: -30.0,
            label: "bank limit −30°".into(),
        });
        spec
    }

    #[test]
    fn overview_writes_svg_with_titles_and_valid_png() {
        let dir = Scratch::new("overview");
        let traj = synthetic_run(4, 2);
        let spec = overview_with_bounds();
        let (svg, png) = (dir.path("run.svg"), dir.path("run.png"));
        plot_run(&traj, &spec, "Synthetic transition", &svg, &png).unwrap();

        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg"), "{}", &text[..40.min(text.len())]);
        for title in [
            "Synthetic transition",
            "Altitude",
            "Airspeed",
            "Attitude",
            "Tilt angles",
            "Rotor speeds",
            "Control surfaces",
            "altitude [m]",
            "ceiling 150 m",
            "time [s]",
        ] {
            assert!(text.contains(title), "SVG lacks {title:?}");
        }

        let bytes = std::fs::read(&png).unwrap();
        let (w, h) = png_size(&bytes);
        assert_eq!(w, FigureSpec::DEFAULT_WIDTH);
        let fig = resolve_run(&traj, &spec, "Synthetic transition").unwrap();
        assert_eq!((w, h), fig.size());
        let (dw, dh, pixels) = decode(&bytes);
        assert_eq!((dw, dh), (w, h));
        // Text renders: the figure title's strip holds dark, anti-aliased pixels.
        let strip = &pixels[..(FIGURE_TITLE_HEIGHT * w * 3) as usize];
        let dark = strip
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 80))
            .count();
        let grey = strip
            .chunks(3)
            .filter(|p| p[0] == p[1] && p[1] == p[2] && (80..200).contains(&p[0]))
            .count();
        assert!(dark > 200, "title strip has only {dark} dark pixels");
        assert!(grey > 50, "title strip has only {grey} anti-aliased pixels");
        // Bounds are drawn in red.
        let red = pixels
            .chunks(3)
            .filter(|p| (p[0], p[1], p[2]) == (214, 39, 40))
            .count();
        assert!(red > 500, "only {red} bound-red pixels");
        // No temporary files are left.
        let left: Vec<_> = std::fs::read_dir(&dir.0).unwrap().collect();
        assert_eq!(left.len(), 2);
    }

    #[test]
    fn missing_column_is_named_and_nothing_is_written() {
        let dir = Scratch::new("missing");
        let traj = synthetic_run(2, 0);
        // Four rotors asked for, two flown: rotor 3's tilt column is missing.
        let spec = FigureSpec::flight_overview(4, 0);
        let (svg, png) = (dir.path("run.svg"), dir.path("run.png"));
        let e = plot_run(&traj, &spec, "t", &svg, &png).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("\"tilt_deg_3\""), "{msg}");
        assert!(msg.contains("Tilt angles"), "{msg}");
        assert!(matches!(e, Error::Run(_)));
        assert!(!svg.exists() && !png.exists());
        assert_eq!(std::fs::read_dir(&dir.0).unwrap().count(), 0);
    }

    #[test]
    fn nan_samples_leave_gaps() {
        let dir = Scratch::new("nan");
        let mut t = Trajectory::new(&["time", "a", "b"]);
        for k in 0..200 {
            let x = k as f64 * 0.05;
            let a = if (60..90).contains(&k) {
                f64::NAN
            } else {
                x.sin()
            };
            let b = if k % 7 == 0 { f64::INFINITY } else { x.cos() };
            t.push_row(&[x, a, b]);
        }
        t.push_row(&[f64::NAN, 1.0, 1.0]);
        let spec = FigureSpec::new(vec![
            Panel::new("With gaps", "value", "")
                .with_series(Series::new("a", "a (gap 3–4.5 s)"))
                .with_series(Series::new("b", "b (every 7th inf)").scaled(2.0)),
            Panel::new("All NaN", "value", "-").with_series(Series::new("a", "a")),
        ]);
        // A panel whose every sample is NaN draws empty and says so.
        let mut all_nan = Trajectory::new(&["time", "a", "b"]);
        for k in 0..10 {
            all_nan.push_row(&[k as f64, f64::NAN, f64::NAN]);
        }
        plot_run(&t, &spec, "gaps", &dir.path("g.svg"), &dir.path("g.png")).unwrap();
        plot_run(
            &all_nan,
            &spec,
            "nan",
            &dir.path("n.svg"),
            &dir.path("n.png"),
        )
        .unwrap();
        let svg = std::fs::read_to_string(dir.path("n.svg")).unwrap();
        assert!(svg.contains("(no data)"));
        let s = segments(
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            &[1.0, f64::NAN, 2.0, 3.0, f64::NAN],
            1.0,
        );
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn empty_trajectory_and_bad_specs_are_clear_errors() {
        let dir = Scratch::new("errors");
        let (svg, png) = (dir.path("x.svg"), dir.path("x.png"));
        let spec = FigureSpec::flight_overview(1, 1);
        let empty = Trajectory::new(&spec.columns());
        let msg = plot_run(&empty, &spec, "e", &svg, &png)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("no rows"), "{msg}");

        let mut no_time = Trajectory::new(&["t", "a"]);
        no_time.push_row(&[0.0, 1.0]);
        let one = FigureSpec::new(vec![
            Panel::new("A", "a", "").with_series(Series::new("a", "a"))
        ]);
        let msg = plot_run(&no_time, &one, "e", &svg, &png)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("\"time\""), "{msg}");

        let mut ok = Trajectory::new(&["time", "a"]);
        ok.push_row(&[0.0, 1.0]);
        let msg = plot_run(&ok, &FigureSpec::new(vec![]), "e", &svg, &png)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("no panels"), "{msg}");
        let bad_band = FigureSpec::new(vec![one.panels[0].clone().with_band(2.0, 1.0, "b")]);
        let msg = plot_run(&ok, &bad_band, "e", &svg, &png)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("lower edge"), "{msg}");
        let bad_bound = FigureSpec::new(vec![one.panels[0].clone().with_bound(f64::NAN, "x")]);
        assert!(plot_run(&ok, &bad_bound, "e", &svg, &png).is_err());
        assert!(!svg.exists() && !png.exists());

        // A single row is drawable (a dot).
        plot_run(&ok, &one, "one row", &svg, &png).unwrap();
        assert!(png.exists());
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(10.0, 5.0), "10");
        assert_eq!(tick_label(150.0, 10.0), "150");
        assert_eq!(tick_label(0.25, 0.2), "0.25");
        assert_eq!(tick_label(-0.05, 0.02), "-0.05");
        assert_eq!(tick_label(-1e-17, 0.02), "0");
        assert_eq!(tick_label(2.5e-5, 1e-5), "2.5e-5");
        assert_eq!(tick_label(20925646.0, 1e5), "2.0926e7");
    }

    #[test]
    fn markers_are_spread_and_staggered() {
        let seg: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64 * 0.1, 0.0)).collect();
        let a = marker_points(std::slice::from_ref(&seg), (0.0, 10.0), 10, 0.25);
        let b = marker_points(&[seg], (0.0, 10.0), 10, 0.75);
        assert_eq!(a.len(), 10);
        assert_eq!(b.len(), 10);
        assert!((a[0].0 - 0.3).abs() < 1e-9 && (b[0].0 - 0.8).abs() < 1e-9);
        // A gap skips its slots.
        let gapped = vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(8.0, 0.0), (9.0, 0.0)]];
        let g = marker_points(&gapped, (0.0, 10.0), 10, 0.5);
        assert_eq!(g.iter().map(|p| p.0).collect::<Vec<_>>(), [1.0, 8.0, 9.0]);
    }

    #[test]
    fn overview_columns_are_documented_names() {
        let spec = FigureSpec::flight_overview(2, 1);
        assert_eq!(
            spec.columns(),
            [
                "time",
                "altitude_m",
                "airspeed_mps",
                "roll_deg",
                "pitch_deg",
                "yaw_deg",
                "tilt_deg_1",
                "tilt_deg_2",
                "rotor_speed_revps_1",
                "rotor_speed_revps_2",
                "surface_deg_1",
            ]
        );
        assert_eq!(FigureSpec::flight_overview(0, 0).panels.len(), 3);
    }

    #[test]
    fn overlay_draws_references_and_needs_our_columns() {
        let dir = Scratch::new("overlay");
        let make = |offset: f64, dt: f64, n: usize| {
            let mut t = Trajectory::new(&["time", "altitudeMsl_ft", "eulerAngle_deg_Pitch"]);
            for k in 0..n {
                let x = k as f64 * dt;
                t.push_row(&[x, 30000.0 - 16.0 * x * x + offset, 2.0 * x.sin() + offset]);
            }
            t
        };
        let ours = make(0.0, 0.1, 301);
        let mut partial = Trajectory::new(&["time", "altitudeMsl_ft"]);
        partial.push_row(&[0.0, 30000.0]);
        partial.push_row(&[30.0, 15600.0]);
        let refs = vec![
            ("sim_01".to_string(), make(20.0, 0.5, 61)),
            ("sim_02".to_string(), make(-20.0, 1.0, 31)),
            ("sim_03".to_string(), partial),
        ];
        let cols = ["altitudeMsl_ft", "eulerAngle_deg_Pitch"];
        let (svg, png) = (dir.path("o.svg"), dir.path("o.png"));
        plot_overlay(&ours, &refs, &cols, "overlay", &svg, &png).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        for s in ["sim_01", "sim_02", "sim_03", "tiltsim", "altitudeMsl_ft"] {
            assert!(text.contains(s), "SVG lacks {s:?}");
        }
        png_size(&std::fs::read(&png).unwrap());

        let (svg2, png2) = (dir.path("p.svg"), dir.path("p.png"));
        let msg = plot_overlay(&ours, &refs, &["mach"], "overlay", &svg2, &png2)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("\"mach\""), "{msg}");
        let empty = vec![("sim_09".to_string(), Trajectory::new(&["time"]))];
        let msg = plot_overlay(&ours, &empty, &cols, "overlay", &svg2, &png2)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("sim_09") && msg.contains("no rows"), "{msg}");
        assert!(!svg2.exists() && !png2.exists());
    }

    #[test]
    fn checkcase_overlay_of_a_shipped_case() {
        let dir = Scratch::new("checkcase");
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/checkcases/atmos_01.toml");
        let case = CheckCase::load(&path).unwrap();
        let ours = case.run().unwrap();
        let (svg, png) = (dir.path("atmos_01.svg"), dir.path("atmos_01.png"));
        plot_checkcase(&case, &ours, &svg, &png).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("atmos_01") && text.contains("sim_02"));
        assert!(text.contains("eulerAngle_deg_Yaw"));
        png_size(&std::fs::read(&png).unwrap());
    }
}
