//! Headless-Chromium harness for the viewer tests: loads a page from a file, lets its timers
//! run for a few seconds of virtual time, and collects the DOM after that, every console
//! message the page produced (Chromium's `--enable-logging=stderr` prints them as
//! `INFO:CONSOLE` lines, whatever their level), and a screenshot.
//!
//! Chromium comes from Debian's `chromium` package (`.ci/run` installs it), found on `PATH`;
//! `MORPHOGEN_CHROMIUM` overrides the path (`none` hides the browser). Without a browser the
//! tests fail under CI and print a loud SKIPPED line elsewhere ([`testkit::chromium`]).

#![allow(dead_code)]

pub mod cli;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Flags every run uses (as root, on a machine with no network: no sandbox, no GPU, no
/// background connections).
const FLAGS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--hide-scrollbars",
    "--enable-logging=stderr",
    "--v=0",
    "--window-size=1400,1100",
    "--virtual-time-budget=3000",
];

/// What a page did in the browser.
#[derive(Debug)]
pub struct Loaded {
    /// The serialised DOM after the virtual-time budget.
    pub dom: String,
    /// Console messages (from either run).
    pub console: Vec<String>,
    /// The screenshot.
    pub screenshot: PathBuf,
}

fn run(browser: &Path, work: &Path, name: &str, extra: &[String], page: &Path) -> (String, String) {
    let profile = work.join(format!("profile-{name}"));
    let _ = std::fs::remove_dir_all(&profile);
    std::fs::create_dir_all(&profile).unwrap();
    let url = format!("file://{}", std::path::absolute(page).unwrap().display());
    let out_path = work.join(format!("{name}.stdout"));
    let err_path = work.join(format!("{name}.stderr"));
    let mut child = Command::new(browser)
        .args(FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(&url)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("starting chromium");
    let deadline = Instant::now() + Duration::from_secs(90);
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within 90 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let _ = std::fs::remove_dir_all(&profile);
    (
        std::fs::read_to_string(&out_path).unwrap_or_default(),
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

fn console_lines(stderr: &str) -> Vec<String> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(|l| l.split_once("] ").map_or(l, |(_, m)| m).to_string())
        .collect()
}

/// Loads `page` twice (DOM dump, screenshot) with a fresh profile each time.
pub fn load(browser: &Path, page: &Path, work: &Path, name: &str) -> Loaded {
    std::fs::create_dir_all(work).unwrap();
    let (dom, err1) = run(
        browser,
        work,
        &format!("{name}-dom"),
        &["--dump-dom".into()],
        page,
    );
    let shot = work.join(format!("{name}.png"));
    let _ = std::fs::remove_file(&shot);
    let (_, err2) = run(
        browser,
        work,
        &format!("{name}-shot"),
        &[format!("--screenshot={}", shot.display())],
        page,
    );
    let mut console = console_lines(&err1);
    console.extend(console_lines(&err2));
    assert!(
        shot.is_file(),
        "chromium wrote no screenshot for {}; stderr:\n{err2}",
        page.display()
    );
    Loaded {
        dom,
        console,
        screenshot: shot,
    }
}

/// The value of attribute `name` on `<body>` in a DOM dump.
pub fn body_attr(dom: &str, name: &str) -> Option<String> {
    let start = dom.find("<body")?;
    let end = start + dom[start..].find('>')?;
    let tag = &dom[start..end];
    let key = format!("{name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = i + tag[i..].find('"')?;
    Some(tag[i..j].to_string())
}

/// The text inside `<pre id="viewer-errors" ...>…</pre>`.
pub fn error_box(dom: &str) -> String {
    let Some(start) = dom.find("id=\"viewer-errors\"") else {
        return String::new();
    };
    let rest = &dom[start..];
    let open = rest.find('>').map_or(0, |i| i + 1);
    let close = rest.find("</pre>").unwrap_or(open);
    rest[open..close].trim().to_string()
}

/// Pixel statistics of a screenshot region (fractions of the image size).
#[derive(Debug, Clone, Copy)]
pub struct Pixels {
    /// Pixels in the region.
    pub total: usize,
    /// Pixels clearly coloured (max − min channel ≥ 80): drawn robot bodies, not UI greys.
    pub saturated: usize,
    /// Distinct colours (quantised to 4 bits per channel).
    pub colours: usize,
}

/// Reads a PNG screenshot and measures the region `x0..x1, y0..y1` (fractions).
pub fn pixels(png_path: &Path, x0: f64, x1: f64, y0: f64, y1: f64) -> Pixels {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let ch = match info.color_type {
        png::ColorType::Rgba => 4,
        png::ColorType::Rgb => 3,
        other => panic!("unexpected screenshot colour type {other:?}"),
    };
    let mut colours = std::collections::HashSet::new();
    let (mut total, mut saturated) = (0, 0);
    for y in (y0 * h as f64) as usize..(y1 * h as f64) as usize {
        for x in (x0 * w as f64) as usize..(x1 * w as f64) as usize {
            let p = &buf[(y * w + x) * ch..(y * w + x) * ch + 3];
            total += 1;
            let (mx, mn) = (p.iter().max().unwrap(), p.iter().min().unwrap());
            if mx - mn >= 80 {
                saturated += 1;
            }
            colours.insert((p[0] >> 4, p[1] >> 4, p[2] >> 4));
        }
    }
    Pixels {
        total,
        saturated,
        colours: colours.len(),
    }
}

/// The 3-D view's area in a 1400 × 1100 screenshot of a viewer page (fractions).
pub const VIEW_AREA: (f64, f64, f64, f64) = (0.03, 0.70, 0.08, 0.52);

/// Asserts a viewer page loaded without errors, drew frames, and shows a robot.
pub fn assert_viewer_ok(loaded: &Loaded, what: &str) {
    assert!(
        loaded.console.is_empty(),
        "{what}: the page wrote to the console:\n{}",
        loaded.console.join("\n")
    );
    let errors = error_box(&loaded.dom);
    assert!(
        errors.is_empty(),
        "{what}: the page reported errors:\n{errors}"
    );
    assert_eq!(
        body_attr(&loaded.dom, "data-viewer-status").as_deref(),
        Some("ok"),
        "{what}: viewer status"
    );
    let renders: usize = body_attr(&loaded.dom, "data-renders")
        .and_then(|r| r.parse().ok())
        .unwrap_or(0);
    assert!(renders >= 1, "{what}: nothing was drawn");
    let (x0, x1, y0, y1) = VIEW_AREA;
    let px = pixels(&loaded.screenshot, x0, x1, y0, y1);
    assert!(
        px.saturated * 1000 >= px.total && px.colours >= 20,
        "{what}: the 3-D view looks blank ({px:?}); screenshot {}",
        loaded.screenshot.display()
    );
}
