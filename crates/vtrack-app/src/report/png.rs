//! PNG versions of the SVG plots, rasterised in pure Rust (resvg) with the DejaVu Sans font
//! bundled in the binary (assets/, Bitstream Vera licence): no system font is looked up, so a
//! plot looks the same on every machine.

use resvg::{tiny_skia, usvg};
use std::sync::{Arc, OnceLock};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn options() -> &'static usvg::Options<'static> {
    static OPTIONS: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPTIONS.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        usvg::Options {
            fontdb: Arc::new(db),
            font_family: "DejaVu Sans".into(),
            ..Default::default()
        }
    })
}

/// Renders an SVG document to PNG bytes at `scale` pixels per SVG unit.
pub fn render(svg: &str, scale: f32) -> Result<Vec<u8>, String> {
    let tree = usvg::Tree::from_str(svg, options()).map_err(|e| format!("plot SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1)).ok_or("plot too large")?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("PNG encoding: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_text_with_the_bundled_font() {
        let plain = render(r#"<svg xmlns="http://www.w3.org/2000/svg" width="60" height="20"><rect width="60" height="20" fill="white"/></svg>"#, 1.0).unwrap();
        let text = render(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="60" height="20"><rect width="60" height="20" fill="white"/><text x="2" y="15" font-family="DejaVu Sans" font-size="14">kN</text></svg>"#,
            1.0,
        )
        .unwrap();
        assert!(plain.starts_with(b"\x89PNG") && text.starts_with(b"\x89PNG"));
        // Glyphs were drawn: the image with text compresses worse than the blank one.
        assert!(
            text.len() > plain.len() + 50,
            "{} vs {}",
            text.len(),
            plain.len()
        );
    }
}
