//! The contact sheet of the default cell: the default pullover held at the
//! hem corner (`node:10`), the hem middle (`node:11`), a shoulder
//! (`node:1`) and a cuff (`node:15`), left images side by side, labelled.
//!
//! `cargo run --release -p drape-world --example contact_sheet -- [OUT.png]`
//! (default `docs/img/scenes.png`).

use drape_garment::{GarmentSpec, HoldSpec, Style};
use drape_world::scene::{SceneParams, make_scene};

/// 3×5 glyphs (rows top to bottom, 3 bits each, MSB left) of the label text.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '5' => [7, 4, 7, 1, 7],
        ':' => [0, 2, 0, 2, 0],
        'c' => [0, 7, 4, 4, 7],
        'd' => [1, 1, 7, 5, 7],
        'e' => [7, 5, 7, 4, 7],
        'f' => [3, 4, 6, 4, 4],
        'h' => [4, 4, 7, 5, 5],
        'i' => [2, 0, 2, 2, 2],
        'l' => [2, 2, 2, 2, 3],
        'm' => [0, 7, 7, 5, 5],
        'n' => [0, 6, 5, 5, 5],
        'o' => [0, 7, 5, 5, 7],
        'r' => [0, 6, 5, 4, 4],
        's' => [0, 7, 6, 3, 7],
        'u' => [0, 5, 5, 5, 7],
        _ => [0; 5],
    }
}

/// Draws `text` at `(x, y)` in dark grey, each glyph pixel a `scale`² block.
fn draw_label(img: &mut image::RgbImage, text: &str, x: u32, y: u32, scale: u32) {
    for (k, c) in text.chars().enumerate() {
        let rows = glyph(c);
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..3u32 {
                if bits & (4 >> col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = x + (4 * k as u32 + col) * scale + dx;
                        let py = y + r as u32 * scale + dy;
                        if px < img.width() && py < img.height() {
                            img.put_pixel(px, py, image::Rgb([30, 30, 30]));
                        }
                    }
                }
            }
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/img/scenes.png".into());
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let params = SceneParams::default();
    let holds = [
        ("node:10", "hem corner"),
        ("node:11", "hem middle"),
        ("node:1", "shoulder"),
        ("node:15", "cuff"),
    ];
    let mut tiles = Vec::new();
    for (hold, name) in holds {
        let scene = make_scene(&spec, hold.parse::<HoldSpec>()?, &params, 1)?;
        let view = &scene.views[0];
        let tile =
            image::RgbImage::from_raw(view.width as u32, view.height as u32, view.rgb.clone())
                .ok_or("a view holds width × height × 3 bytes")?;
        let settle = &scene.hold.settle;
        println!(
            "{hold}: speed {:.4} m/s, residual {:.2} weights, max edge strain {:.3}",
            settle.max_speed_m_s,
            settle.max_residual,
            scene.world.sim.cloth.max_edge_strain(&scene.world.sim.x)
        );
        tiles.push((tile, format!("{hold} {name}")));
    }
    let (w, h) = (tiles[0].0.width(), tiles[0].0.height());
    let mut sheet = image::RgbImage::from_pixel(w * tiles.len() as u32, h, image::Rgb([255; 3]));
    for (k, (tile, label)) in tiles.iter().enumerate() {
        image::imageops::replace(&mut sheet, tile, i64::from(w) * k as i64, 0);
        draw_label(&mut sheet, label, w * k as u32 + 8, h - 24, 3);
    }
    sheet.save(&out)?;
    println!("wrote {out}");
    Ok(())
}
