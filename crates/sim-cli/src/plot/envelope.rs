//! The level-flight envelope chart (airspeed × tilt), SVG and PNG.
//!
//! Each grid point is a cell: trimmed cells are filled with a colour from orange
//! (carried by the propellers, `η_airframe = 0`) to blue (carried by the wing,
//! `η_airframe = 1`), cells that do not trim are light grey. Over them: the trimmable
//! tilt range `δ_min(v)` and `δ_max(v)` (black lines with markers), the phase boundaries
//! of METHODS §1.5 (dashed vertical lines at `η_airframe,max = 0.1` and `1.44`, phase
//! names along the top) and the stall speed (dotted). A colour bar and the legend sit
//! right of the plot area, outside the data.
use super::typeset::{self, Typeset};
use super::{encode_png, plot_error, Rendered};
use crate::envelope::Envelope;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const W: u32 = 1400;
const H: u32 = 860;
const LEGEND_W: u32 = 330;
const DEG: f64 = std::f64::consts::PI / 180.0;

const ORANGE: RGBColor = RGBColor(244, 143, 45);
const BLUE: RGBColor = RGBColor(40, 110, 190);
const GREY: RGBColor = RGBColor(228, 228, 228);
const PHASE: RGBColor = RGBColor(200, 30, 30);

fn font(size: f64) -> TextStyle<'static> {
    (typeset::SVG_FAMILY, size).into_font().color(&BLACK)
}

/// The colour of a trimmed cell with airframe load factor `eta`.
fn cell_color(eta: f64) -> RGBColor {
    let t = eta.clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    RGBColor(
        mix(ORANGE.0, BLUE.0),
        mix(ORANGE.1, BLUE.1),
        mix(ORANGE.2, BLUE.2),
    )
}

/// Renders the chart of `env`.
pub fn render_envelope(env: &Envelope) -> Result<Rendered> {
    let title = format!("Level-flight envelope: {}", env.aircraft);
    let font_ref =
        typeset::font().ok_or_else(|| plot_error(&title, "the embedded font could not be read"))?;
    let mut svg = String::new();
    {
        let backend = SVGBackend::with_string(&mut svg, (W, H));
        let root = Typeset::new(backend, font_ref, false).into_drawing_area();
        draw(env, &title, &root).map_err(|e| plot_error(&title, e))?;
        root.present().map_err(|e| plot_error(&title, e))?;
    }
    let mut pixels = vec![255u8; W as usize * H as usize * 3];
    {
        let backend = BitMapBackend::with_buffer(&mut pixels, (W, H));
        let root = Typeset::new(backend, font_ref, true).into_drawing_area();
        draw(env, &title, &root).map_err(|e| plot_error(&title, e))?;
        root.present().map_err(|e| plot_error(&title, e))?;
    }
    let png = encode_png(&pixels, W, H).map_err(|e| plot_error(&title, e))?;
    Ok(Rendered { svg, png })
}

/// Half the spacing around each grid value (cell edges).
fn half_steps(v: &[f64]) -> Vec<(f64, f64)> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let lo = if i > 0 {
                0.5 * (v[i] - v[i - 1])
            } else if n > 1 {
                0.5 * (v[1] - v[0])
            } else {
                0.5
            };
            let hi = if i + 1 < n {
                0.5 * (v[i + 1] - v[i])
            } else {
                lo
            };
            (v[i] - lo, v[i] + hi)
        })
        .collect()
}

fn draw<DB: DrawingBackend>(
    env: &Envelope,
    title: &str,
    root: &DrawingArea<DB, Shift>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(54);
    head.draw(&Text::new(
        title.to_string(),
        (W as i32 / 2, 28),
        font(26.0).pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    let (plot, legend) = body.split_horizontally(W - LEGEND_W);
    let speeds = &env.spec.speeds_mps;
    let tilts: Vec<f64> = env.spec.tilts_rad.iter().map(|t| t / DEG).collect();
    let vx = half_steps(speeds);
    let ty = half_steps(&tilts);
    let (x0, x1) = (vx[0].0, vx[vx.len() - 1].1);
    let (y0, y1) = (ty[0].0, ty[ty.len() - 1].1);
    let mut chart = ChartBuilder::on(&plot)
        .margin_top(34)
        .margin_right(20)
        .margin_left(10)
        .margin_bottom(10)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .axis_style(RGBColor(80, 80, 80))
        .label_style(font(17.0))
        .axis_desc_style(font(19.0))
        .x_desc("true airspeed [m/s]")
        .y_desc("tilt of the tilting rotors [deg] (0 cruise, 90 hover)")
        .x_labels(16)
        .y_labels(10)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    let nv = speeds.len();
    for (ti, &(ylo, yhi)) in ty.iter().enumerate() {
        for (k, &(xlo, xhi)) in vx.iter().enumerate() {
            let p = &env.points[ti * nv + k];
            let color = if p.trimmed() {
                cell_color(p.airframe_load_factor)
            } else {
                GREY
            };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(xlo, ylo), (xhi, yhi)],
                color.filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(xlo, ylo), (xhi, yhi)],
                WHITE.stroke_width(1),
            )))?;
        }
    }
    // δ_min(v), δ_max(v).
    let line = |f: &dyn Fn(&crate::envelope::SpeedSummary) -> Option<f64>| -> Vec<(f64, f64)> {
        env.speeds
            .iter()
            .filter_map(|s| f(s).map(|t| (s.speed_mps, t / DEG)))
            .collect()
    };
    let dmin = line(&|s| s.tilt_min_rad);
    let dmax = line(&|s| s.tilt_max_rad);
    chart.draw_series(LineSeries::new(dmin.iter().copied(), BLACK.stroke_width(3)))?;
    chart.draw_series(dmin.iter().map(|&p| Circle::new(p, 5, BLACK.filled())))?;
    chart.draw_series(DashedLineSeries::new(
        dmax.iter().copied(),
        12,
        6,
        BLACK.stroke_width(3),
    ))?;
    chart.draw_series(
        dmax.iter()
            .map(|&p| TriangleMarker::new(p, 7, BLACK.filled())),
    )?;
    // Phase boundaries and the stall speed.
    for v in [env.hover_limit_mps, env.cruise_from_mps] {
        if v > x0 && v < x1 {
            chart.draw_series(DashedLineSeries::new(
                [(v, y0), (v, y1)],
                10,
                6,
                PHASE.stroke_width(3),
            ))?;
        }
    }
    let vs = env.stall_speed_mps;
    if vs > x0 && vs < x1 {
        chart.draw_series(DashedLineSeries::new(
            [(vs, y0), (vs, y1)],
            3,
            5,
            PHASE.stroke_width(2),
        ))?;
    }
    // Phase names above the plot area.
    let area = chart.plotting_area();
    let px = |v: f64| area.map_coordinate(&(v.clamp(x0, x1), y1)).0;
    let (top_x0, top_y) = area.map_coordinate(&(x0, y1));
    let top_x1 = area.map_coordinate(&(x1, y1)).0;
    let b0 = px(env.hover_limit_mps).max(top_x0);
    let b1 = px(env.cruise_from_mps).min(top_x1);
    let labels = [
        ("hover", top_x0, b0),
        ("transition", b0, b1),
        ("cruise", b1, top_x1),
    ];
    for (name, a, b) in labels {
        if b - a > 40 {
            root.draw(&Text::new(
                name.to_string(),
                ((a + b) / 2, top_y - 17),
                font(19.0)
                    .color(&PHASE)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
        }
    }
    draw_legend(env, &legend)
}

fn draw_legend<DB: DrawingBackend>(
    env: &Envelope,
    area: &DrawingArea<DB, Shift>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let x0 = 10;
    let x1 = 50;
    let tx = x1 + 10;
    let mut y = 50;
    let text = |s: String, y: i32| {
        Text::new(
            s,
            (tx, y),
            font(17.0).pos(Pos::new(HPos::Left, VPos::Center)),
        )
    };
    area.draw(&Text::new(
        "trimmed: airframe share of lift".to_string(),
        (x0, y),
        font(17.0).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    y += 26;
    let bar_w = 260;
    for i in 0..bar_w {
        let c = cell_color(f64::from(i) / f64::from(bar_w - 1));
        area.draw(&Rectangle::new(
            [(x0 + i, y - 10), (x0 + i + 1, y + 10)],
            c.filled(),
        ))?;
    }
    y += 24;
    for (label, frac) in [("η = 0", 0.0), ("0.5", 0.5), ("1", 1.0)] {
        let x = x0 + (frac * f64::from(bar_w - 1)) as i32;
        let anchor = if frac == 0.0 {
            HPos::Left
        } else if frac == 1.0 {
            HPos::Right
        } else {
            HPos::Center
        };
        area.draw(&Text::new(
            label.to_string(),
            (x, y),
            font(16.0).pos(Pos::new(anchor, VPos::Center)),
        ))?;
    }
    y += 40;
    area.draw(&Rectangle::new([(x0, y - 10), (x1, y + 10)], GREY.filled()))?;
    area.draw(&text("does not trim".into(), y))?;
    y += 34;
    area.draw(&PathElement::new(
        vec![(x0, y), (x1, y)],
        BLACK.stroke_width(3),
    ))?;
    area.draw(&Circle::new(((x0 + x1) / 2, y), 5, BLACK.filled()))?;
    area.draw(&text("δ_min(v): lowest tilt".into(), y))?;
    y += 30;
    area.draw(&DashedPathElement::new(
        vec![(x0, y), (x1, y)],
        12,
        6,
        BLACK.stroke_width(3),
    ))?;
    area.draw(&TriangleMarker::new(((x0 + x1) / 2, y), 7, BLACK.filled()))?;
    area.draw(&text("δ_max(v): highest tilt".into(), y))?;
    y += 30;
    area.draw(&DashedPathElement::new(
        vec![(x0, y), (x1, y)],
        10,
        6,
        PHASE.stroke_width(3),
    ))?;
    area.draw(&text("phase boundary".into(), y))?;
    y += 22;
    area.draw(&Text::new(
        format!("η_airframe,max = 0.1 at {:.1} m/s,", env.hover_limit_mps),
        (tx, y),
        font(15.0).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    y += 20;
    area.draw(&Text::new(
        format!("1.44 at {:.1} m/s", env.cruise_from_mps),
        (tx, y),
        font(15.0).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    y += 30;
    area.draw(&DashedPathElement::new(
        vec![(x0, y), (x1, y)],
        3,
        5,
        PHASE.stroke_width(2),
    ))?;
    area.draw(&text(
        format!("stall speed {:.1} m/s", env.stall_speed_mps),
        y,
    ))?;
    y += 44;
    let n_ok = env.points.iter().filter(|p| p.trimmed()).count();
    for line in [
        format!("{} of {} points trim", n_ok, env.points.len()),
        format!("altitude {:.0} m", env.spec.altitude_m),
        format!("pitch within ±{:.0}°", env.spec.max_pitch_rad / DEG),
        "unknowns: pitch, pitch surfaces,".to_string(),
        "rotor speed groups".to_string(),
    ] {
        area.draw(&Text::new(
            line,
            (x0, y),
            font(16.0).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += 22;
    }
    Ok(())
}
