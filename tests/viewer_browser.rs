//! The replay viewer in a real browser (issue #21): `forage eval --trace`
//! writes a trace, `forage render --from-trace --html` makes the page,
//! headless Chromium (Debian's `chromium`) screenshots it at two steps selected
//! by the URL hash, and the PNG's pixels must show the robots and the box where
//! the trace says, and no robot where it no longer is. Without chromium the test
//! says so and passes, except under CI (`CI` set), where .ci/run installs it.
use std::path::{Path, PathBuf};
use std::process::Command;

use forage::episode::Trace;
use forage::render::scene::{BOX, ROBOT};

/// The viewer's layout contract (assets/viewer.html): a SIZE x SIZE canvas at
/// the page's top-left, the arena centred with MARGIN pixels around it.
const SIZE: f64 = 640.0;
const MARGIN: f64 = 20.0;

fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

fn forage(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_forage"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("forage runs");
    assert!(
        out.status.success(),
        "forage {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Screenshot `page` at `hash`; returns (width, RGB bytes).
fn screenshot(browser: &Path, dir: &Path, page: &Path, hash: &str, name: &str) -> (usize, Vec<u8>) {
    let png = dir.join(name);
    let url = format!("file://{}#{hash}", page.display());
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            "--window-size=660,820",
            "--virtual-time-budget=3000",
        ])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(
        png.exists(),
        "chromium wrote no screenshot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let rgb: Vec<u8> = buf[..info.buffer_size()]
        .chunks(ch)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width as usize, rgb)
}

/// Pixel at world (x, y) under the viewer's mapping for an arena w x h.
fn pixel(img: &(usize, Vec<u8>), w: f64, h: f64, x: f64, y: f64) -> [u8; 3] {
    let scale = (SIZE - 2.0 * MARGIN) / w.max(h);
    let (ox, oy) = ((SIZE - w * scale) / 2.0, (SIZE - h * scale) / 2.0);
    let px = (ox + (x + w / 2.0) * scale).floor() as usize;
    let py = (oy + (h / 2.0 - y) * scale).floor() as usize;
    let i = 3 * (py * img.0 + px);
    [img.1[i], img.1[i + 1], img.1[i + 2]]
}

fn near(a: [u8; 3], b: [u8; 3]) -> bool {
    a.iter()
        .zip(b)
        .all(|(&p, q)| (p as i32 - q as i32).abs() <= 24)
}

#[test]
fn the_viewer_draws_robots_and_box_where_the_trace_says() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is missing under CI: .ci/run should have installed it"
        );
        eprintln!("SKIPPED: no /usr/bin/chromium (apt-get install chromium) — the viewer was not tested in a browser");
        return;
    };
    let dir = std::env::temp_dir().join(format!("forage-viewer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let traces = dir.join("traces");
    forage(&[
        "eval",
        "--episodes",
        "1",
        "--steps",
        "150",
        "--trace",
        traces.to_str().unwrap(),
        "--json",
    ]);
    let csv = traces.join("episode_0000.csv");
    let page = dir.join("replay.html");
    forage(&[
        "render",
        "--from-trace",
        csv.to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
    ]);
    let t = Trace::load_csv(&csv).unwrap();
    let last = t.worlds.len() - 1;
    assert!(last >= 100, "a long enough episode to move: {last} steps");
    let (w, h) = (t.worlds[0].arena_width, t.worlds[0].arena_height);
    let shots: Vec<_> = [0, last]
        .iter()
        .map(|&k| {
            (
                k,
                screenshot(
                    &browser,
                    &dir,
                    &page,
                    &format!("step={k}&paths=0"),
                    &format!("step{k}.png"),
                ),
            )
        })
        .collect();
    for (k, img) in &shots {
        let world = &t.worlds[*k];
        // Each robot and box is drawn in its colour where the trace has it.
        let drawn = |what: String, (x, y): (f64, f64), want: [u8; 3]| {
            let p = pixel(img, w, h, x, y);
            assert!(
                near(p, want),
                "step {k}: {what} at ({x:.2}, {y:.2}) drawn {p:?}, expected {want:?}"
            );
        };
        for (i, r) in world.robots.iter().enumerate() {
            drawn(format!("robot {i}"), (r.x, r.y), ROBOT);
        }
        for b in world.boxes.iter().filter(|b| !b.delivered) {
            drawn("box".to_string(), (b.x, b.y), BOX);
        }
    }
    // The replay moved: where a robot stood at step 0 and no robot or box is at
    // the last step, the last screenshot shows no robot.
    let (end, first) = (&t.worlds[last], &t.worlds[0]);
    let clear = |x: f64, y: f64| {
        end.robots
            .iter()
            .all(|r| (r.x - x).hypot(r.y - y) > 3.0 * r.radius)
            && end.boxes.iter().all(|b| (b.x - x).hypot(b.y - y) > b.size)
    };
    let mut checked = 0;
    for r in first.robots.iter().filter(|r| clear(r.x, r.y)) {
        let p = pixel(&shots[1].1, w, h, r.x, r.y);
        assert!(
            !near(p, ROBOT),
            "a robot still drawn at its start ({:.2}, {:.2}) at step {last}",
            r.x,
            r.y
        );
        checked += 1;
    }
    assert!(checked > 0, "no robot moved away from its start");
    let _ = std::fs::remove_dir_all(&dir);
}
