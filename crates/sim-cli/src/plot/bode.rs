//! Bode chart of broken-loop responses (`tiltsim margins`), SVG and PNG.
//!
//! Two panels over a logarithmic frequency axis: the gain `20 log₁₀|L|` with the 0 dB
//! line, and the unwrapped phase `∠L` with the −180° line; one colour per break point,
//! markers at the measured frequencies, and a cross where each margin is read (gain
//! crossover on the phase panel, phase crossover on the gain panel). The legend names
//! each break point with its margins.
use super::typeset::{self, Typeset};
use super::{encode_png, plot_error, Rendered, PALETTE};
use crate::error::Result;
use crate::loop_margins::LoopResponse;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const W: u32 = 1200;
const H: u32 = 900;

fn font(size: f64) -> TextStyle<'static> {
    (typeset::SVG_FAMILY, size).into_font().color(&BLACK)
}

/// Renders the chart of `responses` under `title`.
pub fn render_bode(responses: &[LoopResponse], title: &str) -> Result<Rendered> {
    if responses.is_empty() || responses.iter().any(|r| r.omega_radps.is_empty()) {
        return Err(plot_error(title, "no response to draw"));
    }
    let font_ref =
        typeset::font().ok_or_else(|| plot_error(title, "the embedded font could not be read"))?;
    let mut svg = String::new();
    {
        let backend = SVGBackend::with_string(&mut svg, (W, H));
        let root = Typeset::new(backend, font_ref, false).into_drawing_area();
        draw(responses, title, &root).map_err(|e| plot_error(title, e))?;
        root.present().map_err(|e| plot_error(title, e))?;
    }
    let mut pixels = vec![255u8; W as usize * H as usize * 3];
    {
        let backend = BitMapBackend::with_buffer(&mut pixels, (W, H));
        let root = Typeset::new(backend, font_ref, true).into_drawing_area();
        draw(responses, title, &root).map_err(|e| plot_error(title, e))?;
        root.present().map_err(|e| plot_error(title, e))?;
    }
    let png = encode_png(&pixels, W, H).map_err(|e| plot_error(title, e))?;
    Ok(Rendered { svg, png })
}

fn finite_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() && hi > lo {
        (lo - pad, hi + pad)
    } else {
        (-1.0, 1.0)
    }
}

fn draw<DB: DrawingBackend>(
    responses: &[LoopResponse],
    title: &str,
    root: &DrawingArea<DB, Shift>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(50);
    head.draw(&Text::new(
        title.to_string(),
        (W as i32 / 2, 26),
        font(24.0).pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    let (top, bottom) = body.split_vertically((H - 50) / 2);
    let w_lo = responses
        .iter()
        .flat_map(|r| r.omega_radps.iter().copied())
        .fold(f64::INFINITY, f64::min);
    let w_hi = responses
        .iter()
        .flat_map(|r| r.omega_radps.iter().copied())
        .fold(0.0, f64::max);
    let (w0, w1) = (w_lo / 1.2, w_hi * 1.2);
    let gains: Vec<Vec<f64>> = responses.iter().map(LoopResponse::gain_db).collect();
    let phases: Vec<Vec<f64>> = responses.iter().map(LoopResponse::phase_deg).collect();
    let (g0, g1) = finite_range(gains.iter().flatten().copied().chain([0.0]), 5.0);
    let (p0, p1) = finite_range(phases.iter().flatten().copied().chain([-180.0]), 15.0);

    let mut gain = ChartBuilder::on(&top)
        .margin(14)
        .margin_right(30)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((w0..w1).log_scale(), g0..g1)?;
    gain.configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(font(16.0))
        .axis_desc_style(font(18.0))
        .y_desc("|L| [dB]")
        .x_label_formatter(&|v| format!("{v}"))
        .draw()?;
    gain.draw_series(LineSeries::new(
        [(w0, 0.0), (w1, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    let mut phase = ChartBuilder::on(&bottom)
        .margin(14)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((w0..w1).log_scale(), p0..p1)?;
    phase
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(font(16.0))
        .axis_desc_style(font(18.0))
        .x_desc("frequency [rad/s]")
        .y_desc("∠L [deg]")
        .x_label_formatter(&|v| format!("{v}"))
        .draw()?;
    phase.draw_series(LineSeries::new(
        [(w0, -180.0), (w1, -180.0)],
        BLACK.stroke_width(1),
    ))?;

    for (k, r) in responses.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let m = r.margins();
        let label = format!(
            "{}: PM {:.1}°, GM {}",
            r.point.name(),
            m.phase_margin_deg,
            if m.gain_margin_db.is_finite() {
                format!("{:.1} dB", m.gain_margin_db)
            } else {
                "∞".into()
            }
        );
        let pts_g: Vec<(f64, f64)> = r
            .omega_radps
            .iter()
            .copied()
            .zip(gains[k].clone())
            .collect();
        let pts_p: Vec<(f64, f64)> = r
            .omega_radps
            .iter()
            .copied()
            .zip(phases[k].clone())
            .collect();
        gain.draw_series(LineSeries::new(pts_g.clone(), c.stroke_width(2)))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(3)));
        gain.draw_series(pts_g.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        phase.draw_series(LineSeries::new(pts_p.clone(), c.stroke_width(2)))?;
        phase.draw_series(pts_p.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        if m.gain_crossover_radps.is_finite() {
            let pc = -180.0 + m.phase_margin_deg;
            // On the unwrapped branch nearest the curve.
            let near = r
                .omega_radps
                .iter()
                .zip(&phases[k])
                .min_by(|a, b| {
                    (a.0 - m.gain_crossover_radps)
                        .abs()
                        .total_cmp(&(b.0 - m.gain_crossover_radps).abs())
                })
                .map_or(pc, |(_, p)| *p);
            let turns = ((near - pc) / 360.0).round();
            phase.draw_series(std::iter::once(Cross::new(
                (m.gain_crossover_radps, pc + 360.0 * turns),
                8,
                c.stroke_width(3),
            )))?;
        }
        if m.phase_crossover_radps.is_finite() {
            gain.draw_series(std::iter::once(Cross::new(
                (m.phase_crossover_radps, -m.gain_margin_db),
                8,
                c.stroke_width(3),
            )))?;
        }
    }
    gain.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(160, 160, 160))
        .label_font(font(16.0))
        .draw()?;
    Ok(())
}
