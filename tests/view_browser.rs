//! `morphogen view` in headless Chromium: pages for an MJCF file and for a recorded rollout
//! load without console errors, draw the robot (screenshot not blank) and play the rollout;
//! the harness itself catches a JS error and a blank page; bad inputs are clear errors.
//! (A run directory's page is checked in `report_experiment.rs`, on a real run.)

mod browser;

use browser::cli::{self, fails, morphogen, ok, repo, s};

fn work(name: &str) -> std::path::PathBuf {
    cli::work("view_browser", name)
}

#[test]
fn view_of_a_design_renders_in_chromium() {
    let Some(chrome) = testkit::chromium() else {
        return;
    };
    let w = work("design");
    let page = w.join("ant.html");
    let xml = repo().join("assets/seeds/ant/hexapod.xml");
    let stdout = ok(&morphogen(&["view", s(&xml), "-o", s(&page)]));
    assert!(stdout.contains("1 scene"), "{stdout}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "page must be offline"
    );
    let loaded = browser::load(&chrome, &page, &w, "design");
    browser::assert_viewer_ok(&loaded, "design page");
    // a static design: no playback
    assert_eq!(
        browser::body_attr(&loaded.dom, "data-pose").as_deref(),
        Some("0")
    );
}

#[test]
fn view_of_a_rollout_plays_in_chromium() {
    let Some(chrome) = testkit::chromium() else {
        return;
    };
    let w = work("rollout");
    let traj = w.join("traj.json");
    ok(&morphogen(&[
        "rollout",
        "--task",
        "hopper",
        "--random",
        "--steps",
        "300",
        "--seed",
        "3",
        "--out",
        s(&traj),
    ]));
    let page = w.join("traj.html");
    let stdout = ok(&morphogen(&["view", s(&traj), "-o", s(&page)]));
    assert!(stdout.contains("a rollout"), "{stdout}");
    let loaded = browser::load(&chrome, &page, &w, "rollout");
    browser::assert_viewer_ok(&loaded, "rollout page");
    let pose: usize = browser::body_attr(&loaded.dom, "data-pose")
        .and_then(|p| p.parse().ok())
        .unwrap();
    assert!(pose > 0, "the rollout did not play (pose {pose})");
    let renders: usize = browser::body_attr(&loaded.dom, "data-renders")
        .and_then(|p| p.parse().ok())
        .unwrap();
    assert!(renders > 5, "only {renders} frames drawn while playing");
}

#[test]
fn harness_catches_script_errors_and_blank_pages() {
    let Some(chrome) = testkit::chromium() else {
        return;
    };
    let w = work("negative");
    let page = w.join("design.html");
    ok(&morphogen(&[
        "view",
        s(&repo().join("assets/robots/hopper.xml")),
        "-o",
        s(&page),
    ]));
    // the same page with a failing script after the viewer's
    let html = std::fs::read_to_string(&page).unwrap();
    let broken = w.join("broken.html");
    std::fs::write(
        &broken,
        html.replace("</body>", "<script>notAFunction();</script></body>"),
    )
    .unwrap();
    let loaded = browser::load(&chrome, &broken, &w, "broken");
    assert!(
        loaded.console.iter().any(|l| l.contains("notAFunction")),
        "console: {:?}",
        loaded.console
    );
    assert!(browser::error_box(&loaded.dom).contains("notAFunction"));
    assert_eq!(
        browser::body_attr(&loaded.dom, "data-viewer-status").as_deref(),
        Some("error")
    );
    // a page that draws nothing is blank to the pixel check
    let blank = w.join("blank.html");
    std::fs::write(
        &blank,
        "<!doctype html><html><body style=\"background:#fff\"></body></html>",
    )
    .unwrap();
    let loaded = browser::load(&chrome, &blank, &w, "blank");
    let (x0, x1, y0, y1) = browser::VIEW_AREA;
    let px = browser::pixels(&loaded.screenshot, x0, x1, y0, y1);
    assert_eq!(px.saturated, 0, "{px:?}");
    assert!(px.colours < 20, "{px:?}");
}

#[test]
fn view_rejects_bad_inputs_clearly() {
    let w = work("bad");
    let missing = w.join("nope.xml");
    assert!(fails(&morphogen(&["view", s(&missing)])).contains("does not exist"));
    let not_traj = w.join("x.json");
    std::fs::write(&not_traj, r#"{"format": "something-else"}"#).unwrap();
    let err = fails(&morphogen(&["view", s(&not_traj)]));
    assert!(err.contains("not a trajectory"), "{err}");
    assert!(fails(&morphogen(&["view", s(&w)])).contains("not a run directory"));
    let bad_xml = w.join("bad.xml");
    std::fs::write(&bad_xml, "<mujoco><worldbody><body></mujoco>").unwrap();
    assert!(fails(&morphogen(&["view", s(&bad_xml)])).contains("bad.xml"));
}
