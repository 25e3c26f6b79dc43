//! Software-rendered preview: the boundary surface coloured by part, shaded, with the guards
//! marked and a legend, encoded as PNG (the `png` crate).
//!
//! Pipeline: per-corner normals smoothed across edges flatter than [`CREASE_DEG`] (sharp CAD
//! edges stay sharp) → projection through the shared [`Camera`] → back-face culling → a
//! z-buffer rasterizer at `supersample`² the output resolution, run in parallel over bands of
//! rows, each band owned by one thread and visiting its triangles in index order (so the
//! picture is the same whatever the thread count) → deferred shading (ambient + two Lambert
//! lights, capped so a lit surface never exceeds its palette colour) with a dark outline at
//! silhouettes and depth jumps → guard markers (shaded white disks with a dark outline, drawn
//! after the surface, translucent where the surface hides them: guards are interior points) →
//! box-filter downsampling → legend and title in an 8×8 bitmap font (`font8x8`).
//!
//! Written by hand: the 3D software rasterizers on crates.io are small hobby crates, and what
//! is needed here around the raster step (triangle ids per sample for deferred shading and
//! outlines, band ownership for thread-count-independent bytes) would be the same code either
//! way; the rasterizer itself is ~100 lines of edge functions.
//!
//! Guarantees: same scene and options give the same bytes, whatever the thread count.
//! Cost: O(F + P·d) for F triangles, P = width·height·supersample² samples and depth
//! complexity d; measured 0.37 s for the 40k-triangle armadillo at 1024×768 with 2×2
//! supersampling on a shared 2-core machine under load (`cargo bench --bench report`).

use super::camera::Camera;
use super::colors::{self, Rgb};
use super::scene::{Scene, ViewHints};
use crate::error::{Error, Result};
use crate::math::{dot, normalize_or, tri_normal, Aabb, Point};
use crate::mesh::NONE;
use rayon::prelude::*;

/// Corners whose face normals differ by less than this are smoothed together.
pub const CREASE_DEG: f64 = 60.0;

/// What the preview shows.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviewOptions {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel along each axis (1 = no anti-aliasing; 1..=4).
    pub supersample: u32,
    /// Draw the legend (part colours) and the title.
    pub legend: bool,
    /// Draw the guard markers.
    pub guards: bool,
    /// Push parts away from the solid's centroid by this factor of their centroid offset
    /// (0 = assembled).
    pub explode: f64,
    /// Camera; `None` uses the scene's [`ViewHints`].
    pub view: Option<ViewHints>,
}

impl Default for PreviewOptions {
    fn default() -> Self {
        PreviewOptions {
            width: 1024,
            height: 768,
            supersample: 2,
            legend: true,
            guards: true,
            explode: 0.0,
            view: None,
        }
    }
}

/// An 8-bit RGB raster, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Image {
    /// The colour at `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> Rgb {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// Background gradient, top and bottom.
pub const BACKGROUND_TOP: Rgb = [0x34, 0x38, 0x41];
pub const BACKGROUND_BOTTOM: Rgb = [0x16, 0x18, 0x1c];

/// Render and encode the preview as PNG bytes.
pub fn preview_png(scene: &Scene, options: &PreviewOptions) -> Result<Vec<u8>> {
    let img = preview_image(scene, options)?;
    encode_png(&img)
}

/// Encode an image as an 8-bit RGB PNG.
pub fn encode_png(img: &Image) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(img.rgb.len() / 4);
    {
        let mut enc = png::Encoder::new(&mut out, img.width, img.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let err = |e: png::EncodingError| Error::stage("report", format!("PNG encoding: {e}"));
        let mut w = enc.write_header().map_err(err)?;
        w.write_image_data(&img.rgb).map_err(err)?;
        w.finish().map_err(err)?;
    }
    Ok(out)
}

/// One triangle to draw: model positions (exploded), unit corner normals, colour.
struct DrawTri {
    p: [Point; 3],
    n: [Point; 3],
    color: Rgb,
}

/// A projected triangle.
#[derive(Clone, Copy)]
struct ScreenTri {
    x: [f64; 3],
    y: [f64; 3],
    /// 1 / depth at each corner (linear in screen space).
    iw: [f64; 3],
    area: f64,
}

fn check_options(o: &PreviewOptions) -> Result<()> {
    if !(16..=8192).contains(&o.width) || !(16..=8192).contains(&o.height) {
        return Err(Error::Option(format!(
            "preview size {}x{} is outside 16..=8192",
            o.width, o.height
        )));
    }
    if !(1..=4).contains(&o.supersample) {
        return Err(Error::Option(format!(
            "preview supersample {} is outside 1..=4",
            o.supersample
        )));
    }
    if !o.explode.is_finite() || !(0.0..=10.0).contains(&o.explode) {
        return Err(Error::Option(format!(
            "preview explode {} is outside 0..=10",
            o.explode
        )));
    }
    if let Some(v) = &o.view {
        if !v.azimuth_deg.is_finite() || !v.elevation_deg.is_finite() {
            return Err(Error::Option("preview view angles must be finite".into()));
        }
    }
    Ok(())
}

/// The triangles of the picture: the boundary (and, exploded, the faces between parts), with
/// corner normals and part colours.
fn collect_triangles(scene: &Scene, explode: f64) -> Result<Vec<DrawTri>> {
    let parts = scene.triangle_parts();
    let mut faces: Vec<([u32; 3], u32)> = scene
        .boundary
        .iter()
        .zip(&parts)
        .map(|(&t, &p)| (t, p))
        .collect();
    let exploded = explode > 0.0 && scene.part_count() > 1;
    let mut offsets = vec![[0.0; 3]; scene.part_count().max(1)];
    if exploded {
        faces.extend(
            scene
                .part_interfaces()?
                .into_iter()
                .map(|f| (f.vertices, f.part)),
        );
        let centre = scene.centroid();
        for (p, s) in scene.part_stats().iter().enumerate() {
            offsets[p] = [0, 1, 2].map(|a| explode * (s.centroid[a] - centre[a]));
        }
    }
    // Face normals (area-weighted raw and unit).
    let pos = &scene.positions;
    let raw: Vec<Point> = faces
        .iter()
        .map(|(t, _)| {
            let (a, b, c) = (
                &pos[t[0] as usize],
                &pos[t[1] as usize],
                &pos[t[2] as usize],
            );
            tri_normal(a, b, c)
        })
        .collect();
    let unit: Vec<Point> = raw.iter().map(|n| normalize_or(n, [0.0; 3])).collect();
    // Vertex -> faces (CSR).
    let n = pos.len();
    let mut start = vec![0usize; n + 1];
    for (t, _) in &faces {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut inc = vec![0u32; start[n]];
    for (f, (t, _)) in faces.iter().enumerate() {
        for &v in t {
            inc[fill[v as usize]] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let cos_crease = CREASE_DEG.to_radians().cos();
    let tris = faces
        .par_iter()
        .enumerate()
        .map(|(f, (t, part))| {
            let off = offsets[*part as usize];
            let mut p = [[0.0; 3]; 3];
            let mut nn = [[0.0; 3]; 3];
            for k in 0..3 {
                let v = t[k] as usize;
                p[k] = [0, 1, 2].map(|a| pos[v][a] + off[a]);
                let mut s = [0.0; 3];
                for &g in &inc[start[v]..start[v + 1]] {
                    let g = g as usize;
                    if (exploded && faces[g].1 != *part) || dot(&unit[g], &unit[f]) < cos_crease {
                        continue;
                    }
                    for a in 0..3 {
                        s[a] += raw[g][a];
                    }
                }
                let s = normalize_or(&s, [0.0; 3]);
                nn[k] = if s == [0.0; 3] { unit[f] } else { s };
            }
            let color = if scene.parts.is_some() {
                colors::part_color(*part as usize)
            } else {
                colors::NEUTRAL
            };
            DrawTri { p, n: nn, color }
        })
        .collect();
    Ok(tris)
}

/// Lights in camera space (x right, y up, z towards the viewer): key from the upper left,
/// fill from the right; weights (ambient, key, fill).
pub(crate) const KEY: Point = [-0.42, 0.55, 0.72];
pub(crate) const FILL: Point = [0.75, -0.05, 0.66];
pub(crate) const AMBIENT: f64 = 0.26;
pub(crate) const KEY_W: f64 = 0.62;
pub(crate) const FILL_W: f64 = 0.24;

/// Ambient + Lambert for unit normal `n`, with unit lights `k`, `f`; never above 1.
#[inline]
fn lighting(n: &Point, k: &Point, f: &Point) -> f64 {
    (AMBIENT + KEY_W * dot(n, k).max(0.0) + FILL_W * dot(n, f).max(0.0)).min(1.0)
}

/// Render the preview as an RGB image (what [`preview_png`] encodes).
pub fn preview_image(scene: &Scene, options: &PreviewOptions) -> Result<Image> {
    check_options(options)?;
    scene.validate()?;
    let ss = options.supersample as usize;
    let (w, h) = (options.width as usize * ss, options.height as usize * ss);
    let view = options.view.unwrap_or(scene.view);
    let tris = collect_triangles(scene, options.explode)?;

    let mut fit: Vec<Point> = tris.iter().flat_map(|t| t.p).collect();
    if let Some(g) = scene.guards.as_ref().filter(|_| options.guards) {
        fit.extend(g.iter().map(|g| g.position));
    }
    if fit.is_empty() {
        fit = scene.positions.clone();
    }
    let diag = Aabb::of_points(&fit).diagonal();
    let cam = Camera::fit_points(&view, &fit, options.width as f64 / options.height as f64);
    drop(fit);

    // Project and cull.
    let (wf, hf) = (w as f64, h as f64);
    let screen: Vec<Option<ScreenTri>> = tris
        .par_iter()
        .map(|t| {
            let mut s = ScreenTri {
                x: [0.0; 3],
                y: [0.0; 3],
                iw: [0.0; 3],
                area: 0.0,
            };
            for k in 0..3 {
                let (x, y, z) = cam.to_pixel(&t.p[k], wf, hf)?;
                s.x[k] = x;
                s.y[k] = y;
                s.iw[k] = 1.0 / z;
            }
            s.area = (s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - (s.x[2] - s.x[0]) * (s.y[1] - s.y[0]);
            // Counter-clockwise seen from outside is clockwise with y pointing down.
            (s.area < 0.0 && s.area.is_finite()).then_some(s)
        })
        .collect();

    // Bin into bands of rows.
    let band_h = 16 * ss;
    let bands = h.div_ceil(band_h);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (f, s) in screen.iter().enumerate() {
        let Some(s) = s else { continue };
        let y0 = s.y.iter().cloned().fold(f64::INFINITY, f64::min);
        let y1 = s.y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        if y1 < 0.0 || y0 >= hf {
            continue;
        }
        let b0 = (y0.max(0.0) as usize / band_h).min(bands - 1);
        let b1 = (y1.min(hf - 1.0) as usize / band_h).min(bands - 1);
        for bin in &mut bins[b0..=b1] {
            bin.push(f as u32);
        }
    }

    // Rasterize: depth = 1/z (larger is nearer), id = triangle.
    let mut depth = vec![0.0f64; w * h];
    let mut ids = vec![NONE; w * h];
    depth
        .par_chunks_mut(band_h * w)
        .zip(ids.par_chunks_mut(band_h * w))
        .enumerate()
        .for_each(|(b, (dz, di))| {
            let row0 = b * band_h;
            let rows = dz.len() / w;
            for &f in &bins[b] {
                let Some(s) = &screen[f as usize] else {
                    continue;
                };
                let xmin = s.x.iter().cloned().fold(f64::INFINITY, f64::min);
                let xmax = s.x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let ymin = s.y.iter().cloned().fold(f64::INFINITY, f64::min);
                let ymax = s.y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let x0 = (xmin - 0.5).ceil().max(0.0) as usize;
                let x1 = ((xmax - 0.5).floor()).min(wf - 1.0);
                let y0 = ((ymin - 0.5).ceil().max(row0 as f64)) as usize;
                let y1 = ((ymax - 0.5).floor()).min((row0 + rows) as f64 - 1.0);
                if x1 < 0.0 || y1 < 0.0 {
                    continue;
                }
                let (x1, y1) = (x1 as usize, y1 as usize);
                let inv = 1.0 / s.area;
                for py in y0..=y1 {
                    let cy = py as f64 + 0.5;
                    for px in x0..=x1 {
                        let cx = px as f64 + 0.5;
                        let b = bary(s, cx, cy, inv);
                        if b[0] < 0.0 || b[1] < 0.0 || b[2] < 0.0 {
                            continue;
                        }
                        let z = b[0] * s.iw[0] + b[1] * s.iw[1] + b[2] * s.iw[2];
                        let i = (py - row0) * w + px;
                        if z > dz[i] {
                            dz[i] = z;
                            di[i] = f;
                        }
                    }
                }
            }
        });

    // Camera-space corner normals.
    let view_normals: Vec<[Point; 3]> = tris
        .par_iter()
        .map(|t| t.n.map(|n| cam.dir_to_view(&n)))
        .collect();

    // Shade (with outline at silhouettes and depth jumps).
    let jump = 0.02 * diag.max(f64::MIN_POSITIVE);
    let (key, fill) = (normalize_or(&KEY, [0.0; 3]), normalize_or(&FILL, [0.0; 3]));
    let mut ssrgb = vec![0u8; w * h * 3];
    ssrgb
        .par_chunks_mut(w * 3)
        .enumerate()
        .for_each(|(py, row)| {
            let t = py as f64 / (hf - 1.0).max(1.0);
            let bg = [0, 1, 2].map(|k| {
                (BACKGROUND_TOP[k] as f64 * (1.0 - t) + BACKGROUND_BOTTOM[k] as f64 * t).round()
                    as u8
            });
            for px in 0..w {
                let i = py * w + px;
                let f = ids[i];
                let out = &mut row[px * 3..px * 3 + 3];
                if f == NONE {
                    out.copy_from_slice(&bg);
                    continue;
                }
                let s = screen[f as usize]
                    .as_ref()
                    .expect("drawn triangles are projected");
                let b = bary(s, px as f64 + 0.5, py as f64 + 0.5, 1.0 / s.area);
                let pw = [b[0] * s.iw[0], b[1] * s.iw[1], b[2] * s.iw[2]];
                let sum = pw[0] + pw[1] + pw[2];
                let vn = &view_normals[f as usize];
                let n = normalize_or(
                    &[0, 1, 2]
                        .map(|a| (pw[0] * vn[0][a] + pw[1] * vn[1][a] + pw[2] * vn[2][a]) / sum),
                    [0.0; 3],
                );
                let mut light = lighting(&n, &key, &fill);
                // Outline.
                let z = 1.0 / depth[i];
                let mut edge = 1.0f64;
                let mut probe = |j: usize| {
                    if ids[j] == NONE {
                        edge = edge.min(0.4);
                    } else if (1.0 / depth[j] - z) > jump {
                        edge = edge.min(0.6);
                    }
                };
                if px > 0 {
                    probe(i - 1);
                }
                if px + 1 < w {
                    probe(i + 1);
                }
                if py > 0 {
                    probe(i - w);
                }
                if py + 1 < h {
                    probe(i + w);
                }
                light *= edge;
                let c = tris[f as usize].color;
                for k in 0..3 {
                    out[k] = (c[k] as f64 * light).round().clamp(0.0, 255.0) as u8;
                }
            }
        });

    // Guards.
    if options.guards {
        if let Some(guards) = &scene.guards {
            draw_guards(
                &mut ssrgb, &depth, &ids, w, h, &cam, scene, guards, diag, ss, options,
            );
        }
    }

    // Downsample.
    let (ow, oh) = (options.width as usize, options.height as usize);
    let mut rgb = vec![0u8; ow * oh * 3];
    rgb.par_chunks_mut(ow * 3).enumerate().for_each(|(y, row)| {
        for x in 0..ow {
            for k in 0..3 {
                let mut acc = 0u32;
                for dy in 0..ss {
                    for dx in 0..ss {
                        acc += ssrgb[((y * ss + dy) * w + x * ss + dx) * 3 + k] as u32;
                    }
                }
                row[x * 3 + k] = ((acc + (ss * ss / 2) as u32) / (ss * ss) as u32) as u8;
            }
        }
    });
    let mut img = Image {
        width: options.width,
        height: options.height,
        rgb,
    };
    if options.legend {
        draw_legend(&mut img, scene, options.guards);
    }
    Ok(img)
}

/// Screen-space barycentrics of pixel centre `(cx, cy)`; `inv` = 1 / signed area.
#[inline]
fn bary(s: &ScreenTri, cx: f64, cy: f64, inv: f64) -> [f64; 3] {
    let e = |a: usize, b: usize| {
        ((s.x[b] - s.x[a]) * (cy - s.y[a]) - (s.y[b] - s.y[a]) * (cx - s.x[a])) * inv
    };
    [e(1, 2), e(2, 0), e(0, 1)]
}

/// Opacity of a guard marker where the surface hides it (guards are interior points).
pub const HIDDEN_GUARD_ALPHA: f64 = 0.8;

/// World radius of a guard marker as a fraction of the bounding-box diagonal.
pub const GUARD_RADIUS: f64 = 0.014;

#[allow(clippy::too_many_arguments)]
fn draw_guards(
    buf: &mut [u8],
    depth: &[f64],
    ids: &[u32],
    w: usize,
    h: usize,
    cam: &Camera,
    scene: &Scene,
    guards: &[super::scene::SceneGuard],
    diag: f64,
    ss: usize,
    options: &PreviewOptions,
) {
    // Guards move with their part in an exploded view.
    let mut offsets = vec![[0.0; 3]; scene.part_count().max(1)];
    if options.explode > 0.0 && scene.part_count() > 1 {
        let centre = scene.centroid();
        for (p, s) in scene.part_stats().iter().enumerate() {
            offsets[p] = [0, 1, 2].map(|a| options.explode * (s.centroid[a] - centre[a]));
        }
    }
    let mut order: Vec<(f64, usize, f64, f64, f64)> = guards
        .iter()
        .enumerate()
        .filter_map(|(i, g)| {
            let off = g.part.map_or([0.0; 3], |p| offsets[p as usize]);
            let p = [0, 1, 2].map(|a| g.position[a] + off[a]);
            let (x, y, z) = cam.to_pixel(&p, w as f64, h as f64)?;
            let r = (GUARD_RADIUS * diag * cam.pixels_per_unit(z, h as f64)).max(3.5 * ss as f64);
            Some((z, i, x, y, r))
        })
        .collect();
    // Far to near; ties by index.
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let outline = 1.6 * ss as f64;
    let key = normalize_or(&KEY, [0.0; 3]);
    for (z, _, cx, cy, r) in order {
        let world_r = r / cam.pixels_per_unit(z, h as f64);
        let ro = r + outline;
        let x0 = (cx - ro).floor().max(0.0) as usize;
        let x1 = ((cx + ro).ceil().min(w as f64 - 1.0)).max(0.0) as usize;
        let y0 = (cy - ro).floor().max(0.0) as usize;
        let y1 = ((cy + ro).ceil().min(h as f64 - 1.0)).max(0.0) as usize;
        for py in y0..=y1 {
            for px in x0..=x1 {
                let dx = px as f64 + 0.5 - cx;
                let dy = py as f64 + 0.5 - cy;
                let d = (dx * dx + dy * dy).sqrt();
                if d > ro {
                    continue;
                }
                let i = py * w + px;
                let (color, nz) = if d <= r {
                    let n = [dx / r, -dy / r, (1.0 - (d / r).powi(2)).max(0.0).sqrt()];
                    let l = 0.68 + 0.32 * dot(&n, &key).max(0.0);
                    (colors::GUARD.map(|c| c as f64 * l), n[2])
                } else {
                    (colors::GUARD_OUTLINE.map(|c| c as f64), 0.0)
                };
                // Hidden behind the surface: translucent.
                let front = z - world_r * nz;
                let hidden = ids[i] != NONE && 1.0 / depth[i] < front;
                let alpha = if hidden { HIDDEN_GUARD_ALPHA } else { 1.0 };
                for k in 0..3 {
                    let old = buf[i * 3 + k] as f64;
                    buf[i * 3 + k] = (old * (1.0 - alpha) + color[k] * alpha)
                        .round()
                        .clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}

/// Draw `text` with the 8×8 font at `(x, y)`, `scale` pixels per font pixel.
fn draw_text(img: &mut Image, x: i64, y: i64, text: &str, scale: i64, color: Rgb) {
    let mut cx = x;
    for ch in text.chars() {
        let code = if ch.is_ascii() && !ch.is_ascii_control() {
            ch as usize
        } else {
            b'?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 1 {
                    fill_rect(
                        img,
                        cx + col * scale,
                        y + row as i64 * scale,
                        scale,
                        scale,
                        color,
                        1.0,
                    );
                }
            }
        }
        cx += 8 * scale;
    }
}

fn fill_rect(img: &mut Image, x: i64, y: i64, w: i64, h: i64, color: Rgb, alpha: f64) {
    let (iw, ih) = (img.width as i64, img.height as i64);
    for py in y.max(0)..(y + h).min(ih) {
        for px in x.max(0)..(x + w).min(iw) {
            let i = 3 * (py * iw + px) as usize;
            for k in 0..3 {
                let old = img.rgb[i + k] as f64;
                img.rgb[i + k] = (old * (1.0 - alpha) + color[k] as f64 * alpha).round() as u8;
            }
        }
    }
}

/// Legend rows shown at most; the rest are summarized as "+N more".
pub const LEGEND_ROWS: usize = 20;

fn draw_legend(img: &mut Image, scene: &Scene, guards: bool) {
    let scale: i64 = if img.height >= 600 { 2 } else { 1 };
    let line = 11 * scale;
    let mut rows: Vec<(Option<Rgb>, String)> = Vec::new();
    let parts = scene.part_count();
    if scene.parts.is_some() {
        let stats = scene.part_stats();
        for p in 0..parts.min(LEGEND_ROWS) {
            rows.push((
                Some(colors::part_color(p)),
                format!("part {p}  {} tets", stats[p].tets),
            ));
        }
        if parts > LEGEND_ROWS {
            rows.push((None, format!("+{} more parts", parts - LEGEND_ROWS)));
        }
    } else {
        rows.push((Some(colors::NEUTRAL), "decomposition not run".into()));
    }
    if guards {
        match &scene.guards {
            Some(g) => rows.push((Some(colors::GUARD), format!("{} guards", g.len()))),
            None => rows.push((None, "guards not run".into())),
        }
    }
    let title: String = scene.title.chars().take(60).collect();
    let text_w = rows
        .iter()
        .map(|r| r.1.chars().count() as i64 * 8 * scale + 14 * scale)
        .chain(std::iter::once(title.chars().count() as i64 * 8 * scale))
        .max()
        .unwrap_or(0);
    let pad = 6 * scale;
    let box_h = pad * 2 + line * (rows.len() as i64 + 1) + 3 * scale;
    fill_rect(img, 8, 8, text_w + 2 * pad, box_h, [0, 0, 0], 0.45);
    let (x, mut y) = (8 + pad, 8 + pad);
    draw_text(img, x, y, &title, scale, [0xf0, 0xf0, 0xf0]);
    y += line + 3 * scale;
    for (c, label) in rows {
        if let Some(c) = c {
            fill_rect(img, x, y, 8 * scale, 8 * scale, colors::GUARD_OUTLINE, 1.0);
            let inset = (scale / 2).max(1);
            fill_rect(
                img,
                x + inset,
                y + inset,
                8 * scale - 2 * inset,
                8 * scale - 2 * inset,
                c,
                1.0,
            );
        }
        draw_text(img, x + 12 * scale, y, &label, scale, [0xe0, 0xe0, 0xe0]);
        y += line;
    }
}
