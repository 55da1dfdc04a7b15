//! `specula render --shading flat,gouraud,phong` (or several `--spp`, `--max-depth`
//! values): one image of the variants side by side, each labelled, for the classroom.

use glam::Vec3;

use specula::Image;

/// Pixels between two panels.
const GAP: u32 = 4;
/// Colour of the gaps and of the label's box.
const GAP_COLOR: Vec3 = Vec3::splat(0.5);
const LABEL_BOX: Vec3 = Vec3::splat(0.0);
const LABEL_TEXT: Vec3 = Vec3::splat(1.0);

/// The panels side by side, left to right, each with its label in its top-left corner.
pub(super) fn montage(panels: &[(String, Image)]) -> Image {
    let (panel_w, height) = (panels[0].1.width, panels[0].1.height);
    let count = panels.len() as u32;
    let width = count * panel_w + (count - 1) * GAP;
    let mut out = Image {
        width,
        height,
        pixels: vec![GAP_COLOR; (width * height) as usize],
    };
    for (i, (label, panel)) in panels.iter().enumerate() {
        let x0 = i as u32 * (panel_w + GAP);
        for y in 0..height {
            for x in 0..panel_w {
                out.pixels[(y * width + x0 + x) as usize] = panel.pixel(x, y);
            }
        }
        draw_label(&mut out, x0, panel_w, label);
    }
    out
}

/// `text` in an 8 × 8 bitmap font, doubled when the panel is wide enough, on a box.
fn draw_label(image: &mut Image, x0: u32, panel_w: u32, text: &str) {
    let scale = if panel_w >= 320 { 2 } else { 1 };
    let glyph = 8 * scale;
    let margin = 2 * scale;
    let chars: Vec<char> = text.chars().collect();
    let box_w = (chars.len() as u32 * glyph + 2 * margin).min(panel_w);
    let box_h = (glyph + 2 * margin).min(image.height);
    let width = image.width;
    let mut put = |x: u32, y: u32, color: Vec3| {
        if x < box_w && y < box_h {
            image.pixels[(y * width + x0 + x) as usize] = color;
        }
    };
    for y in 0..box_h {
        for x in 0..box_w {
            put(x, y, LABEL_BOX);
        }
    }
    for (i, &c) in chars.iter().enumerate() {
        let rows = font8x8::legacy::BASIC_LEGACY
            .get(c as usize)
            .copied()
            .unwrap_or([0; 8]);
        for (row, bits) in rows.iter().enumerate() {
            for column in 0..8 {
                if bits >> column & 1 == 1 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(
                                margin + i as u32 * glyph + column * scale + dx,
                                margin + row as u32 * scale + dy,
                                LABEL_TEXT,
                            );
                        }
                    }
                }
            }
        }
    }
}
