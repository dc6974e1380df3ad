//! The replay viewer in a real browser (issue #21): `forage eval --trace`
//! writes a trace, `forage render --from-trace --html` makes the page,
//! headless Chromium (Debian's `chromium`) screenshots it at two steps selected
//! by the URL hash, and the PNG's pixels must show the robots and the box where
//! the trace says, and no robot where it no longer is; the readout, the legend,
//! the keys' help and the reward strip's step marker (issue #39) are read from
//! the page's DOM and pixels. Without chromium the tests say so and pass,
//! except under CI (`CI` set), where .ci/run installs it.
use std::path::{Path, PathBuf};
use std::process::Command;

use forage::episode::Trace;
use forage::render::scene::{BOX, ROBOT};

/// The viewer's layout contract (assets/viewer.html): a SIZE x SIZE canvas at
/// the page's top-left, the arena centred with MARGIN pixels around it.
const SIZE: f64 = 640.0;
const MARGIN: f64 = 20.0;
/// The reward strip under the canvas: its height, its plot's left and right
/// insets, the step marker's colour.
const STRIP_H: usize = 90;
const STRIP_X0: f64 = 44.0;
const STRIP_X1: f64 = 8.0;
const MARK: [u8; 3] = [200, 0, 200];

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
            "--window-size=1000,900",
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

/// The browser, or `None` (the test then passes with a note) off CI.
fn browser_or_skip() -> Option<PathBuf> {
    let b = chromium();
    if b.is_none() {
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is missing under CI: .ci/run should have installed it"
        );
        eprintln!("SKIPPED: no /usr/bin/chromium (apt-get install chromium) — the viewer was not tested in a browser");
    }
    b
}

/// A fresh folder `name` with one evaluated episode's trace (`steps` long, or
/// the full episode) and its viewer page; returns (folder, trace CSV, page).
fn episode_page(name: &str, steps: Option<&str>) -> (PathBuf, PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("forage-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let traces = dir.join("traces");
    let mut args = vec!["eval", "--episodes", "1"];
    if let Some(n) = steps {
        args.extend(["--steps", n]);
    }
    args.extend(["--trace", traces.to_str().unwrap(), "--json"]);
    forage(&args);
    let csv = traces.join("episode_0000.csv");
    let page = dir.join("replay.html");
    forage(&[
        "render",
        "--from-trace",
        csv.to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
    ]);
    (dir, csv, page)
}

#[test]
fn the_viewer_draws_robots_and_box_where_the_trace_says() {
    let Some(browser) = browser_or_skip() else {
        return;
    };
    let (dir, csv, page) = episode_page("viewer", Some("150"));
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

/// The page's DOM after its script ran, at URL hash `hash`.
fn dump_dom(browser: &Path, dir: &Path, page: &Path, hash: &str) -> String {
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=3000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", dir.join("profile").display()))
        .arg(format!("file://{}#{hash}", page.display()))
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        dom.contains("id=\"readout\""),
        "chromium dumped no page: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    dom
}

/// The text of the element with `id` (no nested tags).
fn text_of(dom: &str, id: &str) -> String {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no element #{id} on the page"));
    let open = at + dom[at..].find('>').unwrap() + 1;
    let close = open + dom[open..].find('<').unwrap();
    dom[open..close].to_string()
}

#[test]
fn the_viewer_reads_out_the_episode_and_marks_the_step_on_its_reward_strip() {
    let Some(browser) = browser_or_skip() else {
        return;
    };
    let (dir, csv, page) = episode_page("viewer-readout", None);
    let t = Trace::load_csv(&csv).unwrap();
    let n = t.worlds.len();
    let done_at = t
        .worlds
        .iter()
        .position(|w| !w.boxes.is_empty() && w.boxes.iter().all(|b| b.delivered));
    for k in [n / 3, n - 1] {
        let dom = dump_dom(&browser, &dir, &page, &format!("step={k}&help=1"));
        // Return so far: the rewards of the steps before this one.
        let want: f64 = t.steps[..k].iter().filter_map(|s| s.reward).sum();
        let got: f64 = text_of(&dom, "return").parse().unwrap();
        assert!(
            (got - want).abs() < 0.006,
            "step {k}: return so far {got}, trace says {want}"
        );
        let delivered = t.worlds[k].boxes.iter().filter(|b| b.delivered).count();
        assert_eq!(
            text_of(&dom, "delivered"),
            delivered.to_string(),
            "step {k}"
        );
        assert_eq!(
            text_of(&dom, "steps-left"),
            (n - 1 - k).to_string(),
            "step {k}"
        );
        let outcome = match done_at {
            Some(d) => format!("delivered at step {d}"),
            None => format!("not delivered in {} steps", n - 1),
        };
        assert_eq!(text_of(&dom, "outcome"), outcome, "step {k}");
        // The legend names every kind of thing drawn, and one path per robot.
        for what in [
            "robot (",
            "box (",
            "nest",
            "the U",
            "slot",
            "LiDAR beam",
            "step shown",
        ] {
            assert!(dom.contains(what), "the legend has no entry for '{what}'");
        }
        for i in 0..t.worlds[0].robots.len().min(8) {
            assert!(
                dom.contains(&format!("path of robot {i}")),
                "no path entry for robot {i}"
            );
        }
        // help=1 opens the keys' help.
        assert!(
            dom.contains("<div id=\"help\">"),
            "the help is still hidden with help=1"
        );
    }
    let closed = dump_dom(&browser, &dir, &page, "step=0");
    assert!(
        closed.contains("<div id=\"help\" hidden"),
        "the help opens by itself"
    );
    // The step marker: on the strip right under the canvas, where step k is, and
    // nowhere far from it.
    let column_has_mark = |img: &(usize, Vec<u8>), x: usize| {
        (SIZE as usize + 14..SIZE as usize + STRIP_H).any(|y| {
            let i = 3 * (y * img.0 + x);
            near([img.1[i], img.1[i + 1], img.1[i + 2]], MARK)
        })
    };
    let strip_x = |k: usize| {
        (STRIP_X0 + k as f64 / (n - 1) as f64 * (SIZE - STRIP_X0 - STRIP_X1)).round() as usize
    };
    for (k, away) in [(n / 4, 3 * n / 4), (3 * n / 4, n / 4)] {
        let img = screenshot(
            &browser,
            &dir,
            &page,
            &format!("step={k}"),
            &format!("mark{k}.png"),
        );
        assert!(
            column_has_mark(&img, strip_x(k)),
            "no step marker at step {k}"
        );
        assert!(
            !column_has_mark(&img, strip_x(away)),
            "a step marker at step {away} while step {k} is shown"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
