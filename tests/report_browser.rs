//! The HTML viewer in a real browser: headless Chromium with SwiftShader (software WebGL 2).
//!
//! A report of the built-in grid scene is written to a temp dir and opened; the screenshot is
//! decoded and must show the part colours on the canvas (hue match, allowing for shading), and
//! the DOM dump must report a running viewer (no error) whose face counts for clipping planes,
//! part interfaces and the ball view equal an independent computation here (from the decoded
//! page data and `TetMesh::adjacency`, not from the viewer's code). Without WebGL the page
//! must say so visibly.
//!
//! Needs Chromium: where none is installed or it cannot start, each test fails, naming the
//! missing tool and how to install it (`apt-get install -y chromium`; `.ci/run` does). The
//! Firefox test is `#[ignore]`d (CI installs no Firefox). Tests run one browser at a time.

mod report_support;

use base64::Engine as _;
use report_support::*;
use stardec::mesh::{TetMesh, NONE};
use stardec::report::colors::part_color;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

static ONE_BROWSER: Mutex<()> = Mutex::new(());

fn find_on_path(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    for n in names {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(n);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

fn find_browser() -> Option<PathBuf> {
    find_on_path(&[
        "chromium",
        "chromium-browser",
        "google-chrome",
        "google-chrome-stable",
    ])
}

/// Run the browser headless on `url` with `extra` flags; stdout on success.
fn run(browser: &Path, extra: &[String], url: &str) -> Result<Vec<u8>, String> {
    let profile = tempfile::tempdir().map_err(|e| e.to_string())?;
    let mut cmd = Command::new(browser);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        "--mute-audio",
        "--window-size=1024,768",
        "--virtual-time-budget=8000",
    ])
    .arg(format!("--user-data-dir={}", profile.path().display()))
    .args(extra)
    .arg(url)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::null());
    wait_for(cmd)
}

/// Run `cmd` to completion within 120 s, draining its stdout; stdout on success.
fn wait_for(mut cmd: Command) -> Result<Vec<u8>, String> {
    let mut child = cmd.spawn().map_err(|e| format!("cannot start: {e}"))?;
    // Drain stdout while waiting (a DOM dump is larger than a pipe buffer).
    let mut stdout = child.stdout.take().ok_or("no stdout")?;
    let reader = std::thread::spawn(move || {
        let mut buf = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut buf).map(|_| buf)
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if start.elapsed() > Duration::from_secs(120) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err("browser did not finish within 120 s".into());
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => return Err(e.to_string()),
        }
    };
    let out = reader
        .join()
        .map_err(|_| "stdout reader panicked".to_string())?
        .map_err(|e| e.to_string())?;
    if !status.success() {
        return Err(format!("browser exited with {status}"));
    }
    Ok(out)
}

/// How to get a working Chromium, named in every failure to find or start one.
const INSTALL_CHROMIUM: &str =
    "install it with `apt-get install -y chromium` (`.ci/run` does), or put chromium, \
     chromium-browser or google-chrome on PATH";

/// The browser: installed and able to render a trivial page. A missing or broken Chromium
/// fails the test `test`, naming the tool and how to install it.
fn browser(test: &str) -> PathBuf {
    let Some(b) = find_browser() else {
        panic!("{test}: needs Chromium, but none was found on PATH; {INSTALL_CHROMIUM}");
    };
    match run(
        &b,
        &["--dump-dom".into()],
        "data:text/html,<p id=probe>ok</p>",
    ) {
        Ok(out) if String::from_utf8_lossy(&out).contains("id=\"probe\"") => b,
        Ok(_) => panic!(
            "{test}: Chromium at {} starts but renders nothing; {INSTALL_CHROMIUM}",
            b.display()
        ),
        Err(e) => panic!(
            "{test}: Chromium at {} cannot start ({e}); {INSTALL_CHROMIUM}",
            b.display()
        ),
    }
}

fn write_report(dir: &Path, scene: &stardec::report::Scene) -> (PathBuf, String) {
    let page = stardec::report::html(scene).unwrap();
    let path = dir.join("report.html");
    std::fs::write(&path, &page).unwrap();
    (path, page)
}

fn url(path: &Path, hash: &str) -> String {
    format!("file://{}{hash}", path.display())
}

/// `data-*` attributes of the `#status` element in a DOM dump.
fn status(dom: &str) -> std::collections::HashMap<String, String> {
    let i = dom
        .find("<div id=\"status\"")
        .expect("status element in the DOM");
    let tag = &dom[i..i + dom[i..].find('>').unwrap()];
    let mut out = std::collections::HashMap::new();
    let mut rest = tag;
    while let Some(k) = rest.find(" data-") {
        rest = &rest[k + 6..];
        let eq = rest.find("=\"").unwrap();
        let name = rest[..eq].to_string();
        rest = &rest[eq + 2..];
        let end = rest.find('"').unwrap();
        out.insert(name, rest[..end].to_string());
        rest = &rest[end + 1..];
    }
    out
}

fn data(page: &str) -> serde_json::Value {
    let open = "<script id=\"stardec-data\" type=\"application/json\">";
    let i = page.find(open).unwrap() + open.len();
    let j = i + page[i..].find("</script>").unwrap();
    serde_json::from_str(&page[i..j]).unwrap()
}

fn decode(v: &serde_json::Value) -> (String, Vec<u8>) {
    (
        v["t"].as_str().unwrap().into(),
        base64::engine::general_purpose::STANDARD
            .decode(v["b"].as_str().unwrap())
            .unwrap(),
    )
}

fn f32s(v: &serde_json::Value) -> Vec<f32> {
    let (t, b) = decode(v);
    assert_eq!(t, "f32");
    b.chunks(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

fn ints(v: &serde_json::Value) -> Vec<u32> {
    let (t, b) = decode(v);
    match t.as_str() {
        "u8" => b.iter().map(|&x| x as u32).collect(),
        "u16" => b
            .chunks(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]) as u32)
            .collect(),
        _ => b
            .chunks(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    }
}

/// Clipping key of every tet: its centroid in f64 from the f32 page positions, rounded to f32
/// (what a float32 array of centroids holds), and the plane offset for fraction `t` of the
/// page's bounding box along `axis`.
fn keys(pos: &[f32], tets: &[[u32; 4]]) -> Vec<[f32; 3]> {
    tets.iter()
        .map(|t| {
            [0, 1, 2].map(|a| {
                let s: f64 = t.iter().map(|&v| pos[3 * v as usize + a] as f64).sum();
                (s * 0.25) as f32
            })
        })
        .collect()
}

fn plane(d: &serde_json::Value, axis: usize, t: f64) -> f32 {
    let lo = d["bbox"]["min"][axis].as_f64().unwrap();
    let hi = d["bbox"]["max"][axis].as_f64().unwrap();
    (lo + t * (hi - lo)) as f32
}

/// Faces of kept tets whose neighbour across is in the same part and not kept.
fn cut_faces(
    tets: &[[u32; 4]],
    part: &[u32],
    keys: &[[f32; 3]],
    axis: usize,
    d: f32,
    flip: bool,
) -> usize {
    let keep = |t: usize| {
        let k = keys[t][axis];
        if flip {
            k >= d
        } else {
            k <= d
        }
    };
    let adj = TetMesh {
        positions: Vec::new(),
        tets: tets.to_vec(),
        labels: None,
    }
    .adjacency()
    .unwrap();
    let mut n = 0;
    for (t, nb) in adj.neighbors.iter().enumerate() {
        if !keep(t) {
            continue;
        }
        for &u in nb {
            if u != NONE && part[u as usize] == part[t] && !keep(u as usize) {
                n += 1;
            }
        }
    }
    n
}

fn quads(flat: &[u32]) -> Vec<[u32; 4]> {
    flat.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
}

#[test]
fn viewer_draws_the_parts_in_headless_chromium() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("viewer_draws_the_parts_in_headless_chromium");
    let dir = tempfile::tempdir().unwrap();
    let (_, scene) = demo_scene(8);
    let (path, _) = write_report(dir.path(), &scene);
    let dom =
        String::from_utf8(run(&browser, &["--dump-dom".into()], &url(&path, "")).unwrap()).unwrap();
    let st = status(&dom);
    assert_eq!(
        st.get("state").map(String::as_str),
        Some("ok"),
        "status {st:?}"
    );
    assert_eq!(st["webgl"], "2");
    assert_eq!(st["parts"], "4");
    assert_eq!(st["boundary-triangles"], scene.boundary.len().to_string());
    assert!(st["frames"].parse::<u32>().unwrap() >= 1);

    let shot = dir.path().join("shot.png");
    run(
        &browser,
        &[format!("--screenshot={}", shot.display())],
        &url(&path, "#skeleton=0"),
    )
    .unwrap();
    let (w, h, rgb) = decode_png(&std::fs::read(&shot).expect("screenshot written"));
    assert!(w >= 800 && h >= 600, "screenshot {w}x{h}");
    // The canvas is left of the 330-px panel.
    let canvas_w = w - 340;
    let px = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    for p in 0..4 {
        let mut n = 0;
        for y in 0..h {
            for x in 0..canvas_w {
                n += matches_hue(px(x, y), part_color(p)) as usize;
            }
        }
        assert!(
            n > 3000,
            "part {p}: {n} canvas pixels have its colour (blank or wrong canvas?)"
        );
    }
    // Not a blank page: the canvas also shows the background and white guard markers.
    let mut dark = 0;
    let mut white = 0;
    for y in 0..h {
        for x in 0..canvas_w {
            let (_, s, v) = hsv(px(x, y));
            dark += (s < 0.3 && v < 0.3) as usize;
            white += (s < 0.16 && v > 0.72) as usize;
        }
    }
    assert!(dark > 10_000, "background pixels: {dark}");
    assert!(white > 30, "guard marker pixels: {white}");
}

#[test]
fn viewer_face_counts_match_an_independent_computation() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("viewer_face_counts_match_an_independent_computation");
    let (_, scene) = demo_scene(7);
    check_face_counts(
        &browser,
        &scene,
        &[
            ("#clip=x,0.37&select=0", 0, 0.37, false, 0usize),
            ("#clip=z,0.61,flip&select=2&hide=1", 2, 0.61, true, 2),
            ("#clip=y,0.5&select=1&explode=0.5", 1, 0.5, false, 1),
        ],
    );
}

/// The same on irregular TetGen tets (the torus-cone), where vertex ids in a face come in any
/// order and many tets share a vertex.
#[cfg(feature = "tetgen")]
#[test]
fn viewer_face_counts_on_tetgen_tets() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("viewer_face_counts_on_tetgen_tets");
    let (_, scene) = torus_cone_scene(16);
    check_face_counts(
        &browser,
        &scene,
        &[
            ("#clip=x,0.55&select=1", 0, 0.55, false, 1usize),
            ("#clip=z,0.3,flip&select=1&hide=0,3", 2, 0.3, true, 1),
        ],
    );
}

/// Open the report of `scene` with each hash (clip axis, fraction, flip, selected part with a
/// ball map) and compare the viewer's face counts with a computation here.
fn check_face_counts(
    browser: &Path,
    scene: &stardec::report::Scene,
    cases: &[(&str, usize, f64, bool, usize)],
) {
    let dir = tempfile::tempdir().unwrap();
    let (path, page) = write_report(dir.path(), scene);
    let d = data(&page);
    let pos = f32s(&d["positions"]);
    let tets = quads(&ints(&d["tets"]));
    let part = ints(&d["part_of_tet"]);
    let k = keys(&pos, &tets);
    let interfaces = scene.part_interfaces().unwrap().len();
    for &(hash, axis, t, flip, sel) in cases {
        let dom =
            String::from_utf8(run(browser, &["--dump-dom".into()], &url(&path, hash)).unwrap())
                .unwrap();
        let st = status(&dom);
        assert_eq!(
            st.get("state").map(String::as_str),
            Some("ok"),
            "{hash}: {st:?}"
        );
        let dv = plane(&d, axis, t);
        let expected_cut = cut_faces(&tets, &part, &k, axis, dv, flip);
        assert!(expected_cut > 0, "{hash}: the plane cuts the mesh");
        assert_eq!(
            st["cut-faces"],
            expected_cut.to_string(),
            "{hash}: cut faces"
        );
        assert_eq!(st["interface-faces"], interfaces.to_string(), "{hash}");
        // The ball view of the selected part: its boundary (the sphere) and the image of the
        // same cut, on the part's own tets and model positions.
        let b = d["balls"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| b["part"].as_u64() == Some(sel as u64))
            .unwrap();
        let btets = quads(&ints(&b["tets"]));
        let bpos = f32s(&b["positions"]);
        let bk = keys(&bpos, &btets);
        let adj = TetMesh {
            positions: Vec::new(),
            tets: btets.clone(),
            labels: None,
        }
        .adjacency()
        .unwrap();
        assert_eq!(st["ball-part"], sel.to_string());
        assert_eq!(
            st["ball-boundary-faces"],
            adj.boundary_faces.len().to_string(),
            "{hash}: ball boundary"
        );
        let zeros = vec![0u32; btets.len()];
        assert_eq!(
            st["ball-cut-faces"],
            cut_faces(&btets, &zeros, &bk, axis, dv, flip).to_string(),
            "{hash}: ball cut"
        );
    }
}

/// Picking (the id buffer behind click-to-select): the ray through the canvas centre meets
/// the bounding-box centre, where the four quadrant parts meet, after crossing the front
/// quadrant (part 3: x and z above the middle, which the default 3/4 view looks at); a corner
/// of the canvas is background. With part 3 hidden and x clipped at 0.6 (of 0..2) the same ray
/// runs on past the centre and first meets kept tets at x = 0.6, where z ≈ 0.23 < 0.8: part 0.
#[test]
fn viewer_picks_the_part_under_the_cursor() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("viewer_picks_the_part_under_the_cursor");
    let dir = tempfile::tempdir().unwrap();
    let (_, scene) = demo_scene(6);
    let (path, _) = write_report(dir.path(), &scene);
    for (hash, expected) in [
        ("#pick=0.5,0.5", "3"),
        ("#pick=0.02,0.98", "-1"),
        ("#hide=3&clip=x,0.3&pick=0.5,0.5", "0"),
    ] {
        let dom =
            String::from_utf8(run(&browser, &["--dump-dom".into()], &url(&path, hash)).unwrap())
                .unwrap();
        let st = status(&dom);
        assert_eq!(
            st.get("state").map(String::as_str),
            Some("ok"),
            "{hash}: {st:?}"
        );
        assert_eq!(
            st.get("picked").map(String::as_str),
            Some(expected),
            "{hash}"
        );
    }
}

#[test]
fn viewer_screenshot_shows_the_ball_map_inset() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("viewer_screenshot_shows_the_ball_map_inset");
    let dir = tempfile::tempdir().unwrap();
    let (_, scene) = demo_scene(6);
    let (path, _) = write_report(dir.path(), &scene);
    // Part 2 hidden in the main view but selected: its colour can only come from the inset
    // (bottom right of the canvas) and its legend swatch (in the panel).
    let shot = dir.path().join("inset.png");
    run(
        &browser,
        &[format!("--screenshot={}", shot.display())],
        &url(&path, "#hide=2&select=2&clip=x,0.6"),
    )
    .unwrap();
    let (w, h, rgb) = decode_png(&std::fs::read(&shot).unwrap());
    let canvas_w = w - 340;
    let (mut inside, mut outside) = (0, 0);
    for y in 0..h {
        for x in 0..canvas_w {
            let i = 3 * (y * w + x) as usize;
            if matches_hue([rgb[i], rgb[i + 1], rgb[i + 2]], part_color(2)) {
                if x > canvas_w / 2 && y > h / 3 {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
    }
    assert!(inside > 2000, "ball view pixels of part 2: {inside}");
    assert!(outside < 50, "part 2 is hidden in the main view: {outside}");
}

#[test]
fn without_webgl_the_page_says_so() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let browser = browser("without_webgl_the_page_says_so");
    let dir = tempfile::tempdir().unwrap();
    let (_, scene) = demo_scene(3);
    let (path, _) = write_report(dir.path(), &scene);
    let dom = String::from_utf8(
        run(
            &browser,
            &["--disable-webgl".into(), "--dump-dom".into()],
            &url(&path, ""),
        )
        .unwrap(),
    )
    .unwrap();
    let st = status(&dom);
    assert_eq!(
        st.get("state").map(String::as_str),
        Some("no-webgl"),
        "{st:?}"
    );
    let m = dom.find("<div id=\"message\"").unwrap();
    let tag = &dom[m..m + dom[m..].find('>').unwrap()];
    assert!(!tag.contains("hidden"), "the message is visible: {tag}");
    assert!(dom[m..].starts_with(tag) && dom[m..].contains("WebGL 2 is not available"));
    // The numbers are still on the page.
    assert!(dom.contains("4 guards") && dom.contains("4 parts"));
}

/// Count canvas pixels (left of the panel) of each part's hue in a screenshot.
fn part_pixels(png_bytes: &[u8], parts: usize) -> Vec<usize> {
    let (w, h, rgb) = decode_png(png_bytes);
    let canvas_w = w.saturating_sub(340);
    (0..parts)
        .map(|p| {
            let mut n = 0;
            for y in 0..h {
                for x in 0..canvas_w {
                    let i = 3 * (y * w + x) as usize;
                    n += matches_hue([rgb[i], rgb[i + 1], rgb[i + 2]], part_color(p)) as usize;
                }
            }
            n
        })
        .collect()
}

/// Firefox too (headless Firefox gets WebGL from Mesa through a virtual X server): the
/// screenshot must show the part colours. Firefox and Xvfb are not installed by CI, so the test
/// is ignored by default (listed as `ignored` in `cargo test`, never a silent pass); run it with
/// `cargo test --release --test report_browser -- --ignored` after
/// `apt-get install -y firefox-esr xvfb xauth`. Run so, a missing tool fails it.
#[test]
#[ignore = "needs firefox-esr, xvfb and xauth (not installed by CI); run with --ignored"]
fn viewer_draws_the_parts_in_firefox() {
    let _one = ONE_BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let test = "viewer_draws_the_parts_in_firefox";
    let (Some(firefox), Some(xvfb)) = (
        find_on_path(&["firefox", "firefox-esr"]),
        find_on_path(&["xvfb-run"]),
    ) else {
        panic!(
            "{test}: needs firefox (or firefox-esr) and xvfb-run on PATH; install them with \
             `apt-get install -y firefox-esr xvfb xauth`"
        );
    };
    let dir = tempfile::tempdir().unwrap();
    let (_, scene) = demo_scene(6);
    let (path, _) = write_report(dir.path(), &scene);
    let profile = dir.path().join("profile");
    std::fs::create_dir(&profile).unwrap();
    std::fs::write(
        profile.join("user.js"),
        "user_pref(\"webgl.force-enabled\", true);\nuser_pref(\"browser.shell.checkDefaultBrowser\", false);\n",
    )
    .unwrap();
    // Firefox's --screenshot has no virtual-time budget: on a loaded machine it can capture
    // the page before the first WebGL frame is composited (a blank canvas, no error), so a
    // blank capture is retried, after a pause that grows (load spikes pass); five blank
    // captures fail the test.
    let mut counts = Vec::new();
    for attempt in 0..5u64 {
        if attempt > 0 {
            std::thread::sleep(std::time::Duration::from_secs(2 * attempt));
        }
        let shot = dir.path().join(format!("firefox{attempt}.png"));
        let mut cmd = Command::new(&xvfb);
        cmd.args(["-a", "-s", "-screen 0 1280x900x24"])
            .arg(&firefox)
            .args(["--headless", "-no-remote", "-profile"])
            .arg(&profile)
            .args(["--window-size=1024,768", "--screenshot"])
            .arg(&shot)
            .arg(url(&path, "#skeleton=0"))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null());
        if let Err(e) = wait_for(cmd) {
            panic!(
                "{test}: firefox at {} cannot start under xvfb-run: {e}",
                firefox.display()
            );
        }
        let Ok(bytes) = std::fs::read(&shot) else {
            panic!(
                "{test}: firefox at {} wrote no screenshot",
                firefox.display()
            );
        };
        counts = part_pixels(&bytes, 4);
        if counts.iter().any(|&n| n > 0) {
            break;
        }
    }
    for (p, n) in counts.iter().enumerate() {
        assert!(
            *n > 3000,
            "firefox: part {p} has {n} canvas pixels: {counts:?}"
        );
    }
}
