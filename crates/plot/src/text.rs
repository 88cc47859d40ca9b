//! Text: the one font style, width measurement, fitting labels into a
//! width, number formats for ticks and values, and the image title.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{TITLE_FONT, TITLE_H, pe};

pub(super) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from(FontDesc::new(
        FontFamily::SansSerif,
        size,
        FontStyle::Normal,
    ))
    .color(&BLACK)
}

pub(super) fn text_width(text: &str, size: f64) -> u32 {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
        .box_size(text)
        .map(|(w, _)| w)
        // Only reachable if the font vanished; a rough width keeps layout sane.
        .unwrap_or((text.chars().count() as f64 * size * 0.6) as u32)
}

/// Shortens `text` with an ellipsis so it fits `max_w` pixels rather than
/// running off the image.
pub(super) fn fit_text(text: &str, size: f64, max_w: u32) -> String {
    if text_width(text, size) <= max_w {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let candidate: String = chars.iter().collect::<String>() + "…";
        if text_width(&candidate, size) <= max_w {
            return candidate;
        }
    }
    String::new()
}

/// Short, trailing-zero-free number for tick labels (avoids `0.15000000000000002`).
pub(super) fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// Tick label on an axis spanning `range`: plotters' tick values carry
/// rounding noise, which would print a zero tick as `5.55e-17`.
pub(super) fn fmt_tick(v: f64, range: (f64, f64)) -> String {
    let span = (range.1 - range.0).abs();
    if v.abs() <= span * 1e-9 {
        "0".into()
    } else {
        fmt_num(v)
    }
}

/// Three significant digits, for values printed above bars.
pub(super) fn fmt_sig3(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Draws the image title centred in a strip and returns the area below it.
pub(super) fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    let (w, _) = area.dim_in_pixel();
    let (top, rest) = area.split_vertically(TITLE_H);
    let text = fit_text(title, TITLE_FONT, w.saturating_sub(20));
    if !text.is_empty() {
        top.draw(&Text::new(
            text,
            ((w / 2) as i32, (TITLE_H / 2) as i32),
            font(TITLE_FONT).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(pe)?;
    }
    Ok(rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formatting() {
        assert_eq!(fmt_num(0.15000000000000002), "0.15");
        assert_eq!(fmt_num(2.0), "2");
        assert_eq!(fmt_num(-0.0), "0");
        assert_eq!(fmt_tick(5.55e-17, (-0.3, 0.3)), "0");
        assert_eq!(fmt_tick(0.1, (-0.3, 0.3)), "0.1");
        assert_eq!(fmt_sig3(0.8734), "0.873");
        assert_eq!(fmt_sig3(87.34), "87.3");
        assert_eq!(fmt_sig3(0.87), "0.87");
        assert_eq!(fmt_sig3(120.0), "120");
    }
}
