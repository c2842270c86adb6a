//! Colours and text styles. One place decides how the lab looks on a terminal:
//!
//! - `NO_COLOR` set (to anything non-empty, <https://no-color.org>): no colours at all; what
//!   matters is told apart with modifiers (bold, reversed, dim) and chart markers.
//! - `COLORTERM=truecolor|24bit`: RGB colours; `TERM=*256color*`: the 256-colour palette;
//!   `TERM=vt100`, `dumb` or unset: monochrome; anything else: the 16 basic colours.

use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;

/// How many colours the terminal shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorLevel {
    /// No colours: modifiers only.
    Mono,
    /// The 16 ANSI colours.
    Basic,
    /// The xterm 256-colour palette.
    Indexed,
    /// 24-bit RGB.
    TrueColor,
}

/// The styles of the lab.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    pub level: ColorLevel,
}

impl Default for Theme {
    fn default() -> Self {
        Theme {
            level: ColorLevel::Basic,
        }
    }
}

impl Theme {
    /// Reads `NO_COLOR`, `COLORTERM` and `TERM` from the environment.
    pub fn from_env() -> Theme {
        let var = |k: &str| std::env::var(k).ok();
        Theme::detect(
            var("NO_COLOR").as_deref(),
            var("COLORTERM").as_deref(),
            var("TERM").as_deref(),
        )
    }

    /// The decision of [`Theme::from_env`] as a pure function of the three variables.
    pub fn detect(no_color: Option<&str>, colorterm: Option<&str>, term: Option<&str>) -> Theme {
        let level = if no_color.is_some_and(|v| !v.is_empty()) {
            ColorLevel::Mono
        } else {
            let term = term.unwrap_or("").to_ascii_lowercase();
            let ct = colorterm.unwrap_or("").to_ascii_lowercase();
            if term.is_empty()
                || term == "dumb"
                || term.starts_with("vt1")
                || term.starts_with("vt2")
            {
                ColorLevel::Mono
            } else if ct == "truecolor" || ct == "24bit" {
                ColorLevel::TrueColor
            } else if term.contains("256color") || term.contains("direct") {
                ColorLevel::Indexed
            } else {
                ColorLevel::Basic
            }
        };
        Theme { level }
    }

    pub fn mono() -> Theme {
        Theme {
            level: ColorLevel::Mono,
        }
    }

    pub fn is_mono(&self) -> bool {
        self.level == ColorLevel::Mono
    }

    fn fg(&self, basic: Color, indexed: u8, rgb: (u8, u8, u8)) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new(),
            ColorLevel::Basic => Style::new().fg(basic),
            ColorLevel::Indexed => Style::new().fg(Color::Indexed(indexed)),
            ColorLevel::TrueColor => Style::new().fg(Color::Rgb(rgb.0, rgb.1, rgb.2)),
        }
    }

    /// Style of the n-th curve of a chart.
    pub fn series(&self, n: usize) -> Style {
        match n % 4 {
            0 => self.fg(Color::Cyan, 45, (80, 200, 255)),
            1 => self.fg(Color::Yellow, 220, (250, 210, 60)),
            2 => self.fg(Color::Magenta, 207, (240, 110, 220)),
            _ => self.fg(Color::Green, 114, (120, 220, 120)),
        }
    }

    /// Marker of the n-th curve: braille in colour; in monochrome the curves differ by marker.
    pub fn marker(&self, n: usize) -> Marker {
        if self.is_mono() {
            [Marker::Braille, Marker::Dot, Marker::Bar, Marker::HalfBlock][n % 4]
        } else {
            Marker::Braille
        }
    }

    /// A legend prefix that tells curves apart without colour.
    pub fn legend_tag(&self, n: usize) -> &'static str {
        if self.is_mono() {
            ["⣿ ", "• ", "▁ ", "▀ "][n % 4]
        } else {
            ""
        }
    }

    /// A colour for canvas drawings (side view, pole plane): `c`, or the terminal's own
    /// colour in monochrome.
    pub fn canvas(&self, c: ratatui::style::Color) -> ratatui::style::Color {
        match self.level {
            ColorLevel::Mono => ratatui::style::Color::Reset,
            _ => c,
        }
    }

    /// Pinned curves: one style, told apart by the tags at their ends.
    pub fn pinned(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new(),
            ColorLevel::Basic => Style::new().fg(Color::Gray),
            ColorLevel::Indexed => Style::new().fg(Color::Indexed(250)),
            ColorLevel::TrueColor => Style::new().fg(Color::Rgb(190, 190, 190)),
        }
    }

    /// The previous curve after a slider move: faint.
    pub fn ghost(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new().add_modifier(Modifier::DIM),
            ColorLevel::Basic => Style::new().fg(Color::DarkGray),
            ColorLevel::Indexed => Style::new().fg(Color::Indexed(240)),
            ColorLevel::TrueColor => Style::new().fg(Color::Rgb(85, 85, 85)),
        }
    }

    pub fn title(&self) -> Style {
        Style::new().add_modifier(Modifier::BOLD)
    }

    pub fn dim(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new(),
            _ => self.fg(Color::DarkGray, 244, (140, 140, 140)),
        }
    }

    /// The focused slider, the selected row.
    pub fn focus(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new().add_modifier(Modifier::REVERSED),
            _ => self
                .fg(Color::Black, 16, (0, 0, 0))
                .bg(self.accent_color())
                .add_modifier(Modifier::BOLD),
        }
    }

    fn accent_color(&self) -> Color {
        match self.level {
            ColorLevel::Mono | ColorLevel::Basic => Color::Cyan,
            ColorLevel::Indexed => Color::Indexed(45),
            ColorLevel::TrueColor => Color::Rgb(80, 200, 255),
        }
    }

    pub fn accent(&self) -> Style {
        self.fg(Color::Cyan, 45, (80, 200, 255))
            .add_modifier(Modifier::BOLD)
    }

    pub fn error(&self) -> Style {
        self.fg(Color::Red, 196, (255, 90, 90))
            .add_modifier(Modifier::BOLD)
    }

    pub fn warning(&self) -> Style {
        self.fg(Color::Yellow, 214, (255, 180, 60))
            .add_modifier(Modifier::BOLD)
    }

    pub fn good(&self) -> Style {
        self.fg(Color::Green, 114, (120, 220, 120))
            .add_modifier(Modifier::BOLD)
    }

    /// Key names in the status bar and the help overlay.
    pub fn key(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new().add_modifier(Modifier::BOLD | Modifier::REVERSED),
            _ => self.accent(),
        }
    }

    /// The filled part of a slider bar.
    pub fn bar(&self) -> Style {
        match self.level {
            ColorLevel::Mono => Style::new().add_modifier(Modifier::BOLD),
            _ => self.fg(Color::Cyan, 39, (60, 160, 230)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_colour_levels() {
        assert_eq!(
            Theme::detect(Some("1"), Some("truecolor"), Some("xterm-256color")).level,
            ColorLevel::Mono
        );
        assert_eq!(
            Theme::detect(Some(""), None, Some("xterm")).level,
            ColorLevel::Basic
        );
        assert_eq!(
            Theme::detect(None, Some("truecolor"), Some("xterm-256color")).level,
            ColorLevel::TrueColor
        );
        assert_eq!(
            Theme::detect(None, None, Some("screen-256color")).level,
            ColorLevel::Indexed
        );
        assert_eq!(
            Theme::detect(None, None, Some("vt100")).level,
            ColorLevel::Mono
        );
        assert_eq!(Theme::detect(None, None, None).level, ColorLevel::Mono);
    }

    #[test]
    fn mono_has_no_colours() {
        let t = Theme::mono();
        for s in [
            t.series(0),
            t.series(1),
            t.ghost(),
            t.error(),
            t.focus(),
            t.key(),
            t.bar(),
            t.dim(),
            t.accent(),
        ] {
            assert_eq!(s.fg, None);
            assert_eq!(s.bg, None);
        }
    }
}
