//! The rendering layer: figures of computed results as in-memory files.
//!
//! A command computes (the library), renders (this module: functions from results — a
//! [`Surface`](ffsr::singularity::Surface), a [`Plan`](ffsr::planner::Plan), … — to
//! [`Figure`]s and [`Rendered`] files, with no file access and no computation of their own
//! beyond the drawing), then writes ([`Rendered::write`], `crate::output`). What a figure
//! draws is passed in: the joint-space figure of a plan takes the singular surface, so a
//! caller that draws several plans (the demo) computes the surface once; the demo puts the
//! rendered SVG text into its report instead of re-reading the files it wrote.
//!
//! [`crate::plot`] is the drawing backend (a [`Figure`] → SVG / pixels).

pub mod desired_path;
pub mod feasible;
pub mod kappa_curve;
pub mod no_qsm;
pub mod plan;
pub mod spatial;
pub mod surface;
pub mod tradeoff;

use crate::plot::Figure;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// One figure rendered in memory: the file stem, the SVG text and the PNG file's bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// File stem: the figure is written as `stem.png` and `stem.svg`.
    pub stem: String,
    /// The SVG document.
    pub svg: String,
    /// The PNG file (8-bit RGB, the figure's size in pixels).
    pub png: Vec<u8>,
}

impl Rendered {
    /// Writes `dir/stem.png` and `dir/stem.svg` (each atomically, [`crate::output`]); returns
    /// the two paths in that order.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 2]> {
        crate::output::ensure_dir(dir)?;
        let png = dir.join(format!("{}.png", self.stem));
        let svg = dir.join(format!("{}.svg", self.stem));
        crate::output::write_atomic(&svg, self.svg.as_bytes())?;
        crate::output::write_atomic(&png, &self.png)?;
        Ok([png, svg])
    }
}

/// Renders a figure as SVG text and PNG bytes.
pub fn render(stem: &str, fig: &Figure) -> Result<Rendered> {
    let svg = crate::plot::svg_string(fig)?;
    let png = crate::plot::png_bytes(fig).with_context(|| format!("cannot render {stem}.png"))?;
    Ok(Rendered { stem: stem.to_string(), svg, png })
}

/// Renders `(stem, figure)` pairs in order.
pub fn render_all<S: AsRef<str>>(figures: &[(S, Figure)]) -> Result<Vec<Rendered>> {
    figures.iter().map(|(stem, fig)| render(stem.as_ref(), fig)).collect()
}

/// Writes every figure into `dir` ([`Rendered::write`]); returns the paths written, PNG then
/// SVG for each figure.
pub fn write_all(figures: &[Rendered], dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::with_capacity(2 * figures.len());
    for f in figures {
        files.extend(f.write(dir)?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Panel, Series};

    fn figure() -> Figure {
        Figure::single(Panel {
            title: "κ(t)".into(),
            x_label: "t (s)".into(),
            y_label: "κ".into(),
            series: vec![
                Series::line("κ", (0..50).map(|i| (i as f64, (i as f64 / 5.0).sin())).collect(), 0),
                Series::points("pts", vec![(1.0, 0.5), (f64::NAN, 1.0)], 1),
            ],
            ..Panel::default()
        })
    }

    #[test]
    fn the_written_files_are_the_rendered_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let r = render("t", &figure()).unwrap();
        assert!(r.svg.starts_with("<svg") && r.svg.contains("t (s)"));
        // A PNG of the figure's size: signature, then IHDR with width and height.
        assert_eq!(&r.png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&r.png[12..16], b"IHDR");
        assert_eq!(u32::from_be_bytes(r.png[16..20].try_into().unwrap()), 900);
        assert_eq!(u32::from_be_bytes(r.png[20..24].try_into().unwrap()), 600);
        let files = write_all(std::slice::from_ref(&r), dir.path()).unwrap();
        assert_eq!(files, [dir.path().join("t.png"), dir.path().join("t.svg")]);
        assert_eq!(std::fs::read(&files[0]).unwrap(), r.png);
        assert_eq!(std::fs::read_to_string(&files[1]).unwrap(), r.svg);
        // Nothing temporary left behind.
        let names: Vec<_> =
            std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 2, "{names:?}");
        // Deterministic: the same figure renders to the same bytes.
        assert_eq!(render("t", &figure()).unwrap(), render("t", &figure()).unwrap());
    }

    #[test]
    fn the_png_decodes_to_the_drawn_pixels() {
        // Decoded independently (the `png` crate): the top-left pixel is the white background
        // and some pixel carries the line's colour (palette 0).
        let r = render("t", &figure()).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(&r.png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (900, 600));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&buf[..3], &[255, 255, 255]);
        let c = crate::plot::color(0);
        assert!(buf.chunks(3).any(|p| p == [c.0, c.1, c.2]), "no pixel of the line's colour");
    }
}
