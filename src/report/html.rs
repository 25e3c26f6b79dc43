//! The self-contained HTML viewer: one file with the page, the style, the WebGL 2 viewer
//! (`viewer.js`, plain JavaScript, no framework) and the data, all inline — nothing is fetched
//! at view time (no CDN, no fonts, no network).
//!
//! Data layout: one JSON block (`<script type="application/json" id="stardec-data">`) whose
//! bulk arrays are base64 of little-endian typed arrays: `f32` coordinates (shifted to the
//! bounding-box centre first, so far-from-origin models keep their precision) and the
//! narrowest of `u8`/`u16`/`u32` for indices. Measured: a 131,712-tet grid with a ball map of
//! every part is 4.39 MB (the ball maps are ~half of it), the 40k-triangle armadillo surface
//! 0.69 MB (`cargo bench --bench report`).
//! `<`, `>` and `&` inside the JSON are written as `\u003c`-style escapes, so no user string
//! (title, summary, notes) can close the script element; every string shown by the page is set
//! as text, never parsed as HTML.
//!
//! The panel (run stages, legend, summary) is rendered here as static HTML, so the numbers
//! are readable even where JavaScript or WebGL is unavailable; the script then adds the 3D view
//! or shows a visible message saying why it cannot.
//!
//! Ball maps are re-checked here with the exact [`orient3d`]: inverted and flat tets are
//! counted, listed in the panel and drawn in magenta in the ball view (nothing is taken on
//! trust from the caller).
//!
//! Cost: O(T log T + V + F) for T tets (one adjacency pass to reject non-conforming meshes),
//! output size ≈ 1.33 × (12 V + 4–16 T + 6–12 F) bytes.

use super::camera::{FOV_Y_DEG, MARGIN};
use super::colors::{self, hex, Rgb};
use super::png::{AMBIENT, FILL, FILL_W, HIDDEN_GUARD_ALPHA, KEY, KEY_W};
use super::scene::{Scene, UpAxis};
use crate::error::{Error, Result};
use crate::geometry::predicates::{orient3d, Sign};
use crate::math::Point;
use crate::mesh::TetMesh;
use base64::Engine as _;
use serde::Serialize;

const TEMPLATE: &str = include_str!("viewer.html");
const CSS: &str = include_str!("viewer.css");
const JS: &str = include_str!("viewer.js");

/// Skeleton line colour.
pub const SKELETON: Rgb = [0xf5, 0xf0, 0xd8];
/// Candidate point colour.
pub const CANDIDATE: Rgb = [0x9a, 0xa0, 0xa6];

/// A typed array as base64.
#[derive(Serialize)]
struct Packed {
    /// "f32", "u8", "u16" or "u32".
    t: &'static str,
    /// Number of elements.
    n: usize,
    b: String,
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn pack_f32(values: impl IntoIterator<Item = f32>) -> Packed {
    let mut bytes = Vec::new();
    let mut n = 0;
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
        n += 1;
    }
    Packed {
        t: "f32",
        n,
        b: b64(&bytes),
    }
}

/// Indices in the narrowest unsigned type that holds them.
fn pack_index(values: &[u32]) -> Packed {
    let max = values.iter().copied().max().unwrap_or(0);
    let (t, bytes): (&'static str, Vec<u8>) = if max < 1 << 8 {
        ("u8", values.iter().map(|&v| v as u8).collect())
    } else if max < 1 << 16 {
        (
            "u16",
            values
                .iter()
                .flat_map(|&v| (v as u16).to_le_bytes())
                .collect(),
        )
    } else {
        (
            "u32",
            values.iter().flat_map(|&v| v.to_le_bytes()).collect(),
        )
    };
    Packed {
        t,
        n: values.len(),
        b: b64(&bytes),
    }
}

fn flat<const N: usize>(a: &[[u32; N]]) -> Vec<u32> {
    a.iter().flatten().copied().collect()
}

/// Model coordinates relative to `origin`, as f32; fails when a value leaves the f32 range.
fn centred(points: &[Point], origin: &Point, what: &str) -> Result<Packed> {
    let mut out = Vec::with_capacity(points.len() * 3);
    for (i, p) in points.iter().enumerate() {
        for a in 0..3 {
            let v = (p[a] - origin[a]) as f32;
            if !v.is_finite() {
                return Err(Error::invalid(
                    "report scene",
                    format!(
                        "{what} {i}: coordinate {} is too large for the viewer",
                        p[a]
                    ),
                ));
            }
            out.push(v);
        }
    }
    Ok(pack_f32(out))
}

fn ball_f32(points: &[Point], what: &str) -> Result<Packed> {
    centred(points, &[0.0; 3], what)
}

#[derive(Serialize)]
struct Bbox {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Serialize)]
struct View {
    up: &'static str,
    azimuth_deg: f64,
    elevation_deg: f64,
}

#[derive(Serialize)]
struct CameraJ {
    fov_y_deg: f64,
    margin: f64,
}

#[derive(Serialize)]
struct Light {
    ambient: f64,
    key_weight: f64,
    fill_weight: f64,
    key: Point,
    fill: Point,
}

#[derive(Serialize)]
struct Colors {
    guard: Rgb,
    outline: Rgb,
    inverted: Rgb,
    skeleton: Rgb,
    candidate: Rgb,
    neutral: Rgb,
}

#[derive(Serialize)]
struct PartJ {
    name: String,
    color: Rgb,
    tets: usize,
    volume: f64,
    /// Exploded-view direction: part centroid minus solid centroid.
    offset: [f32; 3],
    /// Bounding box (relative to the origin), to fit the exploded view.
    bbox: Bbox,
}

#[derive(Serialize)]
struct SkeletonJ {
    nodes: Packed,
    edges: Packed,
}

#[derive(Serialize)]
struct BallJ {
    part: u32,
    positions: Packed,
    ball: Packed,
    tets: Packed,
    /// Tets inverted or flat on the ball (exact check).
    bad: Vec<u32>,
    inverted: usize,
    flat: usize,
}

#[derive(Serialize)]
struct Payload<'a> {
    version: u32,
    title: &'a str,
    origin: Point,
    bbox: Bbox,
    view: View,
    camera: CameraJ,
    light: Light,
    colors: Colors,
    decomposed: bool,
    hidden_guard_alpha: f64,
    positions: Packed,
    tets: Option<Packed>,
    part_of_tet: Option<Packed>,
    boundary: Packed,
    boundary_tet: Option<Packed>,
    parts: Vec<PartJ>,
    guards: Option<Packed>,
    guard_part: Vec<i64>,
    skeleton: Option<SkeletonJ>,
    candidates: Option<Packed>,
    balls: Option<Vec<BallJ>>,
}

/// Exact orientation check of a ball map: (inverted tets, flat tets) as tet ids.
pub fn ball_map_defects(ball: &[Point], tets: &[[u32; 4]]) -> (Vec<u32>, Vec<u32>) {
    let mut inverted = Vec::new();
    let mut flat = Vec::new();
    for (t, tet) in tets.iter().enumerate() {
        let p = |k: usize| &ball[tet[k] as usize];
        match orient3d(p(0), p(1), p(2), p(3)) {
            Sign::Positive => {}
            Sign::Negative => inverted.push(t as u32),
            Sign::Zero => flat.push(t as u32),
        }
    }
    (inverted, flat)
}

/// HTML-escape text for element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// JSON that is safe inside a `<script>` element.
fn script_safe_json(json: &str) -> String {
    json.replace('<', "\\u003c")
        .replace('>', "\\u003e")
        .replace('&', "\\u0026")
}

fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn kv_row(name: &str, value: Option<&str>) -> String {
    match value {
        Some(v) => format!(
            "        <tr><td>{}</td><td>{}</td></tr>\n",
            escape(name),
            escape(v)
        ),
        None => format!(
            "        <tr><td>{}</td><td class=\"not-run\">not run</td></tr>\n",
            escape(name)
        ),
    }
}

/// Fill `{{KEY}}` placeholders in one pass (values are never re-scanned).
fn fill_template(template: &str, values: &[(&str, &str)]) -> Result<String> {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        let j = after
            .find("}}")
            .ok_or_else(|| Error::stage("report", "viewer template: unclosed placeholder"))?;
        let key = &after[..j];
        let v = values.iter().find(|(k, _)| *k == key).ok_or_else(|| {
            Error::stage("report", format!("viewer template: no value for {key}"))
        })?;
        out.push_str(v.1);
        rest = &after[j + 2..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The self-contained HTML report of `scene`.
pub fn html(scene: &Scene) -> Result<String> {
    scene.validate()?;
    if !scene.tets.is_empty() {
        // The viewer derives face neighbours; reject meshes where a face has > 2 tets.
        TetMesh {
            positions: Vec::new(),
            tets: scene.tets.clone(),
            labels: None,
        }
        .adjacency()?;
    }
    let bbox = scene.bbox();
    let origin = if bbox.min[0] <= bbox.max[0] {
        bbox.center()
    } else {
        [0.0; 3]
    };
    let rel = |p: &Point| [0, 1, 2].map(|a| (p[a] - origin[a]) as f32);
    let (bmin, bmax) = if bbox.min[0] <= bbox.max[0] {
        (rel(&bbox.min), rel(&bbox.max))
    } else {
        ([-1.0; 3], [1.0; 3])
    };
    let decomposed = scene.parts.is_some();
    let stats = scene.part_stats();
    let centre = scene.centroid();
    let total_volume: f64 = stats.iter().map(|s| s.volume).sum();
    let parts: Vec<PartJ> = stats
        .iter()
        .enumerate()
        .map(|(p, s)| PartJ {
            name: if decomposed {
                format!("part {p}")
            } else {
                "solid".into()
            },
            color: if decomposed {
                colors::part_color(p)
            } else {
                colors::NEUTRAL
            },
            tets: s.tets,
            volume: s.volume,
            offset: [0, 1, 2].map(|a| (s.centroid[a] - centre[a]) as f32),
            bbox: if s.bbox.min[0] <= s.bbox.max[0] {
                Bbox {
                    min: rel(&s.bbox.min),
                    max: rel(&s.bbox.max),
                }
            } else {
                Bbox {
                    min: bmin,
                    max: bmax,
                }
            },
        })
        .collect();

    // Guards: which legend part each guards.
    let mut guards_of_part: Vec<Vec<usize>> = vec![Vec::new(); parts.len()];
    if let Some(g) = &scene.guards {
        for (i, g) in g.iter().enumerate() {
            if let Some(p) = g.part {
                guards_of_part[p as usize].push(i);
            }
        }
    }

    // Ball maps, re-checked exactly.
    let mut ball_stats: Vec<Option<(usize, usize)>> = vec![None; parts.len()];
    let balls = match &scene.ball_maps {
        None => None,
        Some(maps) => {
            let mut out = Vec::with_capacity(maps.len());
            for (m, map) in maps.iter().enumerate() {
                let what = format!("ball map {m} vertex");
                let (inv, fl) = ball_map_defects(&map.ball, &map.tets);
                ball_stats[map.part as usize] = Some((inv.len(), fl.len()));
                let mut bad = inv.clone();
                bad.extend_from_slice(&fl);
                bad.sort_unstable();
                out.push(BallJ {
                    part: map.part,
                    positions: centred(&map.positions, &origin, &what)?,
                    ball: ball_f32(&map.ball, &what)?,
                    tets: pack_index(&flat(&map.tets)),
                    bad,
                    inverted: inv.len(),
                    flat: fl.len(),
                });
            }
            Some(out)
        }
    };

    let payload = Payload {
        version: 1,
        title: &scene.title,
        origin,
        bbox: Bbox {
            min: bmin,
            max: bmax,
        },
        view: View {
            up: match scene.view.up {
                UpAxis::Y => "Y",
                UpAxis::Z => "Z",
            },
            azimuth_deg: if scene.view.azimuth_deg.is_finite() {
                scene.view.azimuth_deg
            } else {
                0.0
            },
            elevation_deg: if scene.view.elevation_deg.is_finite() {
                scene.view.elevation_deg
            } else {
                0.0
            },
        },
        camera: CameraJ {
            fov_y_deg: FOV_Y_DEG,
            margin: MARGIN,
        },
        light: Light {
            ambient: AMBIENT,
            key_weight: KEY_W,
            fill_weight: FILL_W,
            key: KEY,
            fill: FILL,
        },
        colors: Colors {
            guard: colors::GUARD,
            outline: colors::GUARD_OUTLINE,
            inverted: colors::INVERTED,
            skeleton: SKELETON,
            candidate: CANDIDATE,
            neutral: colors::NEUTRAL,
        },
        decomposed,
        hidden_guard_alpha: HIDDEN_GUARD_ALPHA,
        positions: centred(&scene.positions, &origin, "vertex")?,
        tets: (!scene.tets.is_empty()).then(|| pack_index(&flat(&scene.tets))),
        part_of_tet: scene.parts.as_ref().map(|p| pack_index(&p.part_of_tet)),
        boundary: pack_index(&flat(&scene.boundary)),
        boundary_tet: (!scene.tets.is_empty()).then(|| pack_index(&scene.boundary_tet)),
        parts,
        guards: match &scene.guards {
            Some(g) => Some(centred(
                &g.iter().map(|g| g.position).collect::<Vec<_>>(),
                &origin,
                "guard",
            )?),
            None => None,
        },
        guard_part: scene
            .guards
            .iter()
            .flatten()
            .map(|g| g.part.map_or(-1, |p| p as i64))
            .collect(),
        skeleton: match &scene.skeleton {
            Some(s) => Some(SkeletonJ {
                nodes: centred(&s.nodes, &origin, "skeleton node")?,
                edges: pack_index(&flat(&s.edges)),
            }),
            None => None,
        },
        candidates: match &scene.candidates {
            Some(c) => Some(centred(c, &origin, "candidate")?),
            None => None,
        },
        balls,
    };
    let json = serde_json::to_string(&payload)
        .map_err(|e| Error::stage("report", format!("serializing viewer data: {e}")))?;
    let data = script_safe_json(&json);

    // Static panel.
    let n_parts = scene.part_count();
    let mut stages = String::new();
    stages += &kv_row(
        "mesh",
        Some(&format!(
            "{} vertices, {} tets, {} boundary triangles",
            thousands(scene.positions.len()),
            thousands(scene.tets.len()),
            thousands(scene.boundary.len())
        )),
    );
    stages += &kv_row(
        "skeleton",
        scene
            .skeleton
            .as_ref()
            .map(|s| {
                format!(
                    "{} nodes, {} edges",
                    thousands(s.nodes.len()),
                    thousands(s.edges.len())
                )
            })
            .as_deref(),
    );
    stages += &kv_row(
        "candidates",
        scene
            .candidates
            .as_ref()
            .map(|c| format!("{} points", thousands(c.len())))
            .as_deref(),
    );
    stages += &kv_row(
        "guards",
        scene
            .guards
            .as_ref()
            .map(|g| format!("{} guards", g.len()))
            .as_deref(),
    );
    stages += &kv_row(
        "decomposition",
        scene
            .parts
            .as_ref()
            .map(|p| format!("{} parts", p.count))
            .as_deref(),
    );
    let ball_summary = scene.ball_maps.as_ref().map(|maps| {
        let (inv, fl) = ball_stats
            .iter()
            .flatten()
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        format!(
            "{} of {} parts mapped; {} inverted, {} flat tets (re-checked exactly here)",
            maps.len(),
            n_parts,
            inv,
            fl
        )
    });
    stages += &kv_row("ball maps", ball_summary.as_deref());

    let mut legend = String::new();
    if decomposed {
        let notes = scene.parts.as_ref().map(|p| &p.notes);
        for (p, part) in payload.parts.iter().enumerate() {
            let pct = if total_volume > 0.0 {
                format!(" · {:.1}%", 100.0 * part.volume / total_volume)
            } else {
                String::new()
            };
            let mut info = format!("{} tets{pct}", thousands(part.tets));
            let g = &guards_of_part[p];
            if !g.is_empty() {
                let ids: Vec<String> = g.iter().map(|i| i.to_string()).collect();
                info += &format!(" · guard {}", ids.join(", "));
            }
            if let Some(n) = notes.and_then(|n| n.get(p)) {
                if !n.is_empty() {
                    info += &format!(" · {n}");
                }
            }
            let badge = match ball_stats[p] {
                Some((0, 0)) => "<span class=\"badge\">ball</span>".to_string(),
                Some((i, f)) => format!(
                    "<span class=\"badge\" style=\"background:#7a2a6a\">ball: {} bad</span>",
                    i + f
                ),
                None => String::new(),
            };
            legend += &format!(
                "        <li data-part=\"{p}\" title=\"{title}\"><input type=\"checkbox\" checked aria-label=\"show part {p}\"><span class=\"swatch\" style=\"background:{color}\"></span><span class=\"pname\">part {p}</span><span class=\"pinfo\">{info}</span>{badge}</li>\n",
                title = escape(&info),
                color = hex(part.color),
                info = escape(&info),
            );
        }
    } else {
        legend += &format!(
            "        <li><span class=\"swatch\" style=\"background:{}\"></span><span class=\"pinfo\">decomposition not run: one solid, {} tets</span></li>\n",
            hex(colors::NEUTRAL),
            thousands(scene.tets.len())
        );
    }

    let (ball_select, ball_note) = match &scene.ball_maps {
        None => (
            "<select id=\"ball-part\" disabled><option value=\"-1\">not run</option></select>"
                .to_string(),
            "The ball-map stage was not run.".to_string(),
        ),
        Some(maps) => {
            let mut ids: Vec<u32> = maps.iter().map(|m| m.part).collect();
            ids.sort_unstable();
            let mut s = String::from("<select id=\"ball-part\"><option value=\"-1\">none</option>");
            for p in &ids {
                s += &format!("<option value=\"{p}\">part {p}</option>");
            }
            s += "</select>";
            let note = if ids.is_empty() {
                "The ball-map stage ran but no part has a ball map.".to_string()
            } else if ids.len() < n_parts {
                format!(
                    "{} of {} parts have a ball map. Select one (or click a part) to see it on the unit ball.",
                    ids.len(),
                    n_parts
                )
            } else {
                "Select a part (or click it) to see it on the unit ball.".to_string()
            };
            (s, note)
        }
    };

    let mut summary = String::new();
    for row in &scene.summary {
        summary += &kv_row(&row.name, Some(&row.value));
    }
    if summary.is_empty() {
        summary +=
            "        <tr><td colspan=\"2\" class=\"not-run\">no summary rows given</td></tr>\n";
    }
    let note = |run: bool| {
        if run {
            ""
        } else {
            "<span class=\"note\">(not run)</span>"
        }
    };
    let title = escape(if scene.title.is_empty() {
        "stardec report"
    } else {
        &scene.title
    });
    fill_template(
        TEMPLATE,
        &[
            ("VERSION", env!("CARGO_PKG_VERSION")),
            ("TITLE", &title),
            ("CSS", CSS),
            ("STAGES", &stages),
            ("LEGEND", &legend),
            ("GUARD_NOTE", note(scene.guards.is_some())),
            ("SKELETON_NOTE", note(scene.skeleton.is_some())),
            ("CANDIDATE_NOTE", note(scene.candidates.is_some())),
            ("BALL_SELECT", &ball_select),
            ("BALL_NOTE", &escape(&ball_note)),
            ("SUMMARY", &summary),
            ("DATA", &data),
            ("JS", JS),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assets_cannot_close_their_elements() {
        assert!(!JS.to_ascii_lowercase().contains("</script"));
        assert!(!CSS.to_ascii_lowercase().contains("</style"));
        // Every placeholder of the template has a value in `html` (checked by filling with
        // the same keys).
        let keys = [
            "VERSION",
            "TITLE",
            "CSS",
            "STAGES",
            "LEGEND",
            "GUARD_NOTE",
            "SKELETON_NOTE",
            "CANDIDATE_NOTE",
            "BALL_SELECT",
            "BALL_NOTE",
            "SUMMARY",
            "DATA",
            "JS",
        ];
        let vals: Vec<(&str, &str)> = keys.iter().map(|k| (*k, "")).collect();
        let out = fill_template(TEMPLATE, &vals).unwrap();
        assert!(!out.contains("{{"));
        assert!(fill_template("a {{X}} b", &vals).is_err());
    }

    #[test]
    fn json_is_script_safe() {
        let j = serde_json::to_string(&"</script><b>&").unwrap();
        let s = script_safe_json(&j);
        assert!(!s.contains('<') && !s.contains('>') && !s.contains('&'));
        let back: String = serde_json::from_str(&s).unwrap();
        assert_eq!(back, "</script><b>&");
    }

    #[test]
    fn index_packing_width() {
        assert_eq!(pack_index(&[0, 255]).t, "u8");
        assert_eq!(pack_index(&[256]).t, "u16");
        assert_eq!(pack_index(&[65536]).t, "u32");
        let p = pack_index(&[1, 65535]);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(p.b)
            .unwrap();
        assert_eq!(bytes, vec![1, 0, 255, 255]);
        assert_eq!(thousands(1234567), "1,234,567");
        assert_eq!(thousands(12), "12");
        assert_eq!(escape("a<b&\"c'"), "a&lt;b&amp;&quot;c&#39;");
    }
}
