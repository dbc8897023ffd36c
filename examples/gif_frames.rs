//! Writes chosen frames of an animated GIF (e.g. `spotdog eval --animate`) as PNG files,
//! to look at a replay where no GIF viewer is at hand (a development tool).
//! `cargo run --release --example gif_frames -- walk.gif OUT_PREFIX 0 60 120`
use std::fs::File;
use std::io::BufWriter;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let [_, gif_path, prefix, frames @ ..] = args.as_slice() else {
        return Err("usage: gif_frames FILE.gif OUT_PREFIX FRAME...".into());
    };
    let wanted: Vec<usize> = frames
        .iter()
        .map(|f| f.parse().map_err(|_| format!("`{f}` is not a frame number")))
        .collect::<Result<_, _>>()?;
    let file = File::open(gif_path).map_err(|e| format!("cannot open {gif_path}: {e}"))?;
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(file).map_err(|e| format!("{gif_path}: {e}"))?;
    let (w, h) = (decoder.width() as u32, decoder.height() as u32);
    let mut canvas = vec![0u8; (w * h * 4) as usize];
    let mut index = 0;
    while let Some(frame) = decoder.read_next_frame().map_err(|e| format!("{gif_path}: {e}"))? {
        // Paint the frame onto the canvas (frames may cover only part of it).
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let src = (y * frame.width as usize + x) * 4;
                let dst = ((y + frame.top as usize) * w as usize + x + frame.left as usize) * 4;
                if frame.buffer[src + 3] > 0 && dst + 4 <= canvas.len() {
                    canvas[dst..dst + 4].copy_from_slice(&frame.buffer[src..src + 4]);
                }
            }
        }
        if wanted.contains(&index) {
            let out = format!("{prefix}{index}.png");
            let f = File::create(&out).map_err(|e| format!("cannot create {out}: {e}"))?;
            let mut enc = png::Encoder::new(BufWriter::new(f), w, h);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut writer = enc.write_header().map_err(|e| format!("{out}: {e}"))?;
            writer.write_image_data(&canvas).map_err(|e| format!("{out}: {e}"))?;
            println!("wrote {out}");
        }
        index += 1;
    }
    println!("{gif_path}: {index} frames of {w}×{h}");
    Ok(())
}
