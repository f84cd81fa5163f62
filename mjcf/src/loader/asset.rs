//! `<asset>`: height fields are compiled (PNG files decoded as MuJoCo does: grey = the red
//! channel at 8 bits, rows flipped so that row 0 is at y = −radius_y, values rescaled to
//! [0, 1]); textures, materials (class defaults expanded), meshes and skins are kept for the
//! writer.

use std::path::Path;

use super::{Builder, own_items, raw};
use crate::attrs::Reader;
use crate::defaults::Kind;
use crate::model::*;
use crate::xml::{Element, bump, join_path};

impl<'c, 'a> Builder<'c, 'a> {
    pub(super) fn assets(&mut self, elem: &Element, path: &str) {
        let mut counts = Vec::new();
        for child in &elem.children {
            let index = bump(&mut counts, &child.tag);
            let cpath = join_path(
                path,
                &child.tag,
                child.attr("name").map(|a| a.value.as_str()),
                index,
            );
            match child.tag.as_str() {
                "hfield" => self.hfield(child, &cpath),
                "material" | "mesh" => {
                    let kind = if child.tag == "material" {
                        Kind::Material
                    } else {
                        Kind::Mesh
                    };
                    let class = self.class_of(child, &cpath, crate::defaults::MAIN);
                    let items = self.merged(child, class, kind);
                    if let Some(t) = items.iter().find(|i| i.name == "texture") {
                        let (pos, t) = (t.pos, t.value.clone());
                        self.want(pos, &cpath, "texture", super::refs::RefKind::Texture, &t);
                    }
                    let mut r = raw(child);
                    r.attrs = items.into_iter().map(|i| (i.name, i.value)).collect();
                    self.model.passthrough.assets.push(r);
                }
                "texture" => {
                    // MuJoCo refuses a model whose texture file is missing; so do we.
                    if let Some(f) = child.attr("file").filter(|_| !self.reuse.skip_file_checks) {
                        let dir = &self.ctx.sources.files[0].dir;
                        let full = match &self.settings.texturedir {
                            Some(td) => dir.join(td).join(&f.value),
                            None => dir.join(&f.value),
                        };
                        if !full.is_file() {
                            self.ctx.error(
                                f.pos,
                                &cpath,
                                format!(
                                    "texture file '{}' not found (looked for '{}')",
                                    f.value,
                                    full.display()
                                ),
                            );
                        }
                    }
                    self.model.passthrough.assets.push(raw(child));
                }
                "skin" => self.model.passthrough.assets.push(raw(child)),
                "model" => self.ctx.error(
                    child.pos,
                    &cpath,
                    "<asset><model> (attaching other models) is not supported",
                ),
                other => self.ctx.error(
                    child.pos,
                    &cpath,
                    format!(
                        "unknown asset <{other}> (expected hfield, texture, material, mesh, skin)"
                    ),
                ),
            }
        }
    }

    fn hfield(&mut self, elem: &Element, path: &str) {
        let r = Reader::new(self.ctx, "hfield", path, elem.pos, own_items(elem));
        let file = r.str("file");
        let mut name = r.str("name").unwrap_or_default();
        if name.is_empty()
            && let Some(f) = &file
        {
            // MuJoCo names an unnamed height field after its file.
            name = Path::new(f)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        let size = r.vec::<4>("size");
        if size.is_none() && !r.has("size") {
            r.error(
                None,
                "<hfield> needs 'size' (radius_x radius_y elevation_z base_z)",
            );
        }
        let size = size.unwrap_or([1.0; 4]);
        if size.iter().any(|&s| s <= 0.0) {
            r.error(Some("size"), "all four hfield sizes must be positive");
        }
        let nrow = r.int("nrow").unwrap_or(0);
        let ncol = r.int("ncol").unwrap_or(0);
        let elevation = r.str("elevation");
        if let Some(ct) = r.str("content_type")
            && ct != "image/png"
        {
            r.error(
                Some("content_type"),
                format!("hfield content_type '{ct}' is not supported (only image/png)"),
            );
        }
        r.finish();
        let (rows, cols, mut data): (usize, usize, Vec<f32>) = match (&file, &elevation) {
            (Some(_), Some(_)) => {
                r_error(
                    self,
                    elem,
                    path,
                    "hfield given both as a file and as elevation data",
                );
                return;
            }
            (Some(f), None) => {
                if nrow != 0 || ncol != 0 {
                    r_error(
                        self,
                        elem,
                        path,
                        "hfield given both as a file and with nrow/ncol",
                    );
                    return;
                }
                if !f.to_ascii_lowercase().ends_with(".png") {
                    r_error(
                        self,
                        elem,
                        path,
                        format!("hfield file '{f}': only PNG height fields are supported"),
                    );
                    return;
                }
                if let Some(h) = self.reuse.hfields.iter().find(|h| {
                    h.name == name && h.file.as_deref() == Some(f.as_str()) && h.size == size
                }) {
                    (h.nrow, h.ncol, h.data.clone())
                } else {
                    let dir = &self.ctx.sources.files[0].dir;
                    let full = match &self.settings.meshdir {
                        Some(md) => dir.join(md).join(f),
                        None => dir.join(f),
                    };
                    match load_png_heights(&full) {
                        Ok((w, h, d)) => (h, w, d),
                        Err(e) => {
                            r_error(
                                self,
                                elem,
                                path,
                                format!("hfield file '{}': {e}", full.display()),
                            );
                            return;
                        }
                    }
                }
            }
            (None, elev) => {
                if nrow < 1 || ncol < 1 || nrow.saturating_mul(ncol) > 1 << 26 {
                    r_error(
                        self,
                        elem,
                        path,
                        "hfield needs a PNG 'file', or nrow, ncol (≥ 1, at most 2^26 samples) and elevation",
                    );
                    return;
                }
                let (rows, cols) = (nrow as usize, ncol as usize);
                let mut data = Vec::new();
                match elev {
                    Some(text) => {
                        for tok in text.split_whitespace() {
                            match tok.parse::<f32>() {
                                Ok(x) if x.is_finite() => data.push(x),
                                _ => {
                                    r_error(
                                        self,
                                        elem,
                                        path,
                                        format!("hfield elevation: '{tok}' is not a finite number"),
                                    );
                                    return;
                                }
                            }
                        }
                        if data.len() != rows * cols {
                            r_error(
                                self,
                                elem,
                                path,
                                format!(
                                    "hfield elevation has {} values, nrow × ncol = {}",
                                    data.len(),
                                    rows * cols
                                ),
                            );
                            return;
                        }
                    }
                    None => data = vec![0.0; rows * cols],
                }
                // The attribute lists the top row first (MuJoCo); row 0 of the data is at -y.
                let data = (0..rows)
                    .rev()
                    .flat_map(|r| data[r * cols..(r + 1) * cols].to_vec())
                    .collect();
                (rows, cols, data)
            }
        };
        // Rescale to [0, 1] (MuJoCo, in float).
        let (mut lo, mut hi) = (1e10f32, -1e10f32);
        for &x in &data {
            lo = lo.min(x);
            hi = hi.max(x);
        }
        for x in data.iter_mut() {
            *x -= lo;
            if hi - lo > 1e-14 {
                *x /= hi - lo;
            }
        }
        if !name.is_empty() {
            if self.hfield_ids.contains_key(&name) {
                r_error(self, elem, path, format!("repeated hfield name '{name}'"));
                return;
            }
            self.hfield_ids
                .insert(name.clone(), self.model.hfields.len());
        }
        self.hfield_pos.push(elem.pos);
        self.model.hfields.push(HField {
            name,
            size,
            nrow: rows,
            ncol: cols,
            data,
            file,
        });
    }
}

fn r_error(b: &Builder<'_, '_>, elem: &Element, path: &str, msg: impl Into<String>) {
    b.ctx.error(elem.pos, path, msg);
}

/// Decodes a PNG into (width, height, heights) with MuJoCo's conventions (8-bit grey taken from
/// the red channel, rows reversed).
pub(crate) fn load_png_heights(path: &Path) -> Result<(usize, usize, Vec<f32>), String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut decoder = png::Decoder::new_with_limits(
        std::io::BufReader::new(file),
        png::Limits { bytes: 256 << 20 },
    );
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("not a readable PNG: {e}"))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "PNG too large".to_string())?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("PNG decoding failed: {e}"))?;
    let channels = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("unexpected palette output".into()),
    };
    if info.bit_depth != png::BitDepth::Eight {
        return Err("unexpected bit depth after conversion".into());
    }
    let (w, h) = (info.width as usize, info.height as usize);
    if w == 0 || h == 0 {
        return Err("empty image".into());
    }
    let mut data = Vec::with_capacity(w * h);
    for r in 0..h {
        let row = h - 1 - r;
        let line = &buf[row * info.line_size..];
        for c in 0..w {
            data.push(f32::from(line[c * channels]));
        }
    }
    Ok((w, h, data))
}
