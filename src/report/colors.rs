//! The categorical palette shared by the HTML viewer and the PNG preview: colour `i` is the
//! colour of part `i` everywhere.
//!
//! Guarantees: deterministic (a pure function of the index); the first [`BASE`].len() colours
//! are a hand-picked, well-separated set of mid-lightness hues (Tableau 10 without its grey,
//! plus two); beyond them hues step by the golden ratio (≈ 222.5°) with alternating lightness
//! and saturation, so neighbouring indices always differ strongly. No palette colour is near
//! white, near black or grey, so the guard markers (white, dark outline) and the neutral
//! "no decomposition" grey never collide with a part. Cost: O(1) per colour.

/// An sRGB colour, 8 bits per channel.
pub type Rgb = [u8; 3];

/// Hand-picked first colours.
pub const BASE: [Rgb; 11] = [
    [0x4e, 0x79, 0xa7], // blue
    [0xf2, 0x8e, 0x2b], // orange
    [0xe1, 0x57, 0x59], // red
    [0x76, 0xb7, 0xb2], // teal
    [0x59, 0xa1, 0x4f], // green
    [0xed, 0xc9, 0x48], // yellow
    [0xb0, 0x7a, 0xa1], // purple
    [0xff, 0x9d, 0xa7], // pink
    [0x9c, 0x75, 0x5f], // brown
    [0x7b, 0x4f, 0xd6], // violet
    [0x2f, 0xa8, 0xd8], // sky
];

/// Surface colour when no decomposition was run.
pub const NEUTRAL: Rgb = [0xb4, 0xb8, 0xc0];
/// Guard marker fill.
pub const GUARD: Rgb = [0xff, 0xff, 0xff];
/// Guard marker outline.
pub const GUARD_OUTLINE: Rgb = [0x10, 0x10, 0x14];
/// Highlight of inverted or flat tets in a ball map.
pub const INVERTED: Rgb = [0xff, 0x00, 0xff];

/// Colour of part `i`.
pub fn part_color(i: usize) -> Rgb {
    if let Some(c) = BASE.get(i) {
        return *c;
    }
    let k = i - BASE.len();
    // Golden-ratio hue stepping from a start hue between the base colours.
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let h = (0.07 + k as f64 * INV_PHI).fract();
    let (s, l) = match k % 3 {
        0 => (0.62, 0.55),
        1 => (0.55, 0.42),
        _ => (0.70, 0.66),
    };
    hsl_to_rgb(h, s, l)
}

/// The first `n` part colours.
pub fn palette(n: usize) -> Vec<Rgb> {
    (0..n).map(part_color).collect()
}

/// `#rrggbb`.
pub fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// HSL (all in [0, 1]) to 8-bit sRGB.
pub fn hsl_to_rgb(h: f64, s: f64, l: f64) -> Rgb {
    let q = if l < 0.5 {
        l * (1.0 + s)
    } else {
        l + s - l * s
    };
    let p = 2.0 * l - q;
    let f = |t: f64| {
        let t = t.rem_euclid(1.0);
        let v = if t < 1.0 / 6.0 {
            p + (q - p) * 6.0 * t
        } else if t < 0.5 {
            q
        } else if t < 2.0 / 3.0 {
            p + (q - p) * (2.0 / 3.0 - t) * 6.0
        } else {
            p
        };
        (v * 255.0).round().clamp(0.0, 255.0) as u8
    };
    [f(h + 1.0 / 3.0), f(h), f(h - 1.0 / 3.0)]
}

/// Hue in degrees [0, 360), saturation and value in [0, 1] (HSV) of an 8-bit colour.
pub fn hsv(c: Rgb) -> (f64, f64, f64) {
    let r = c[0] as f64 / 255.0;
    let g = c[1] as f64 / 255.0;
    let b = c[2] as f64 / 255.0;
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    let s = if max == 0.0 { 0.0 } else { d / max };
    (h, s, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: Rgb, b: Rgb) -> f64 {
        (0..3)
            .map(|k| (a[k] as f64 - b[k] as f64).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn base_colours_are_well_separated_and_not_grey() {
        for i in 0..BASE.len() {
            for j in 0..i {
                assert!(
                    dist(BASE[i], BASE[j]) > 60.0,
                    "colours {i} and {j} too close"
                );
            }
            let (_, s, v) = hsv(BASE[i]);
            assert!(s > 0.25 && v > 0.3, "colour {i} is greyish or dark");
        }
    }

    #[test]
    fn many_parts_distinct_from_neighbours_and_markers() {
        let p = palette(200);
        for i in 1..p.len() {
            assert!(
                dist(p[i], p[i - 1]) > 40.0,
                "colours {i} and {} close",
                i - 1
            );
        }
        for (i, &c) in p.iter().enumerate() {
            assert!(dist(c, GUARD) > 80.0, "colour {i} near white");
            assert!(dist(c, GUARD_OUTLINE) > 80.0, "colour {i} near black");
            let (_, s, _) = hsv(c);
            assert!(s > 0.25, "colour {i} greyish");
        }
        assert_eq!(palette(200), palette(200));
    }

    #[test]
    fn hsl_known_values() {
        assert_eq!(hsl_to_rgb(0.0, 1.0, 0.5), [255, 0, 0]);
        assert_eq!(hsl_to_rgb(1.0 / 3.0, 1.0, 0.5), [0, 255, 0]);
        assert_eq!(hsl_to_rgb(2.0 / 3.0, 1.0, 0.5), [0, 0, 255]);
        assert_eq!(hsl_to_rgb(0.5, 0.0, 0.5), [128, 128, 128]);
        let (h, s, v) = hsv([0, 0, 255]);
        assert_eq!((h, s, v), (240.0, 1.0, 1.0));
        assert_eq!(hex([0x4e, 0x79, 0xa7]), "#4e79a7");
    }
}
