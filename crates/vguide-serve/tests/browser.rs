//! End to end in real headless Chromium (Debian's `chromium` and `chromium-driver`, which
//! `.ci/run` installs), driven over WebDriver: load the page, start a study trial, drag the
//! mouse along the path to its end, read Err and a learning-curve point off the page,
//! record and save a short demonstration, and check screenshots are not blank.
//!
//! `VGUIDE_SCREENSHOTS=DIR` keeps the two screenshots (docs/ holds the committed ones).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine;
use serde_json::{Value, json};

const CHROMEDRIVER: &str = "/usr/bin/chromedriver";
const CHROMIUM: &str = "/usr/bin/chromium";
const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

struct Driver {
    child: Child,
    base: String,
    session: String,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = ureq::delete(&format!("{}/session/{}", self.base, self.session)).call();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn post(url: &str, body: Value) -> Value {
    let mut response = ureq::post(url)
        .send_json(&body)
        .unwrap_or_else(|e| panic!("POST {url} {body}: {e}"));
    response.body_mut().read_json::<Value>().unwrap()["value"].clone()
}

impl Driver {
    fn start(profile: &Path) -> Self {
        for binary in [CHROMEDRIVER, CHROMIUM] {
            assert!(
                Path::new(binary).exists(),
                "{binary} is missing: install Debian's chromium and chromium-driver (.ci/run does: apt-get install chromium chromium-driver)"
            );
        }
        let port = free_port();
        let child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let base = format!("http://127.0.0.1:{port}");
        let deadline = Instant::now() + Duration::from_secs(20);
        while ureq::get(&format!("{base}/status")).call().is_err() {
            assert!(Instant::now() < deadline, "chromedriver did not answer");
            std::thread::sleep(Duration::from_millis(100));
        }
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--window-size=1500,1250",
            &format!("--user-data-dir={}", profile.display()),
        ];
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
        }}});
        let value = post(&format!("{base}/session"), caps);
        let session = value["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("chromedriver did not start chromium: {value}"))
            .to_string();
        Self {
            child,
            base,
            session,
        }
    }

    fn url(&self, tail: &str) -> String {
        format!("{}/session/{}/{tail}", self.base, self.session)
    }

    fn go(&self, url: &str) {
        post(&self.url("url"), json!({"url": url}));
    }

    fn script(&self, body: &str) -> Value {
        post(
            &self.url("execute/sync"),
            json!({"script": body, "args": []}),
        )
    }

    fn element(&self, css: &str) -> String {
        let v = post(
            &self.url("element"),
            json!({"using": "css selector", "value": css}),
        );
        v[ELEMENT]
            .as_str()
            .unwrap_or_else(|| panic!("no element {css}: {v}"))
            .to_string()
    }

    fn click(&self, css: &str) {
        let e = self.element(css);
        post(&self.url(&format!("element/{e}/click")), json!({}));
    }

    fn text(&self, css: &str) -> String {
        self.script(&format!(
            "return document.querySelector('{css}').textContent"
        ))
        .as_str()
        .unwrap_or_default()
        .to_string()
    }

    fn type_into(&self, css: &str, text: &str) {
        let e = self.element(css);
        post(&self.url(&format!("element/{e}/clear")), json!({}));
        post(
            &self.url(&format!("element/{e}/value")),
            json!({"text": text}),
        );
    }

    /// Polls `script` until it returns something truthy.
    fn wait_for(&self, what: &str, script: &str, within: Duration) -> Value {
        let deadline = Instant::now() + within;
        loop {
            let v = self.script(script);
            let truthy = !(v.is_null() || v == json!(false) || v == json!(""));
            if truthy {
                return v;
            }
            if Instant::now() > deadline {
                let said = self.script("return document.querySelector('#message').textContent + ' | ' + document.querySelector('#conn').textContent");
                panic!("timed out waiting for {what}; the page says: {said}");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Presses the mouse at the first point, moves through the others `step_ms` apart,
    /// holds at the last for `hold_ms`, and lets go.
    fn drag(&self, points: &[(i64, i64)], step_ms: u64, hold_ms: u64) {
        let mut actions = vec![
            json!({"type": "pointerMove", "duration": 0, "x": points[0].0, "y": points[0].1, "origin": "viewport"}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        for &(x, y) in &points[1..] {
            actions.push(json!({"type": "pointerMove", "duration": step_ms, "x": x, "y": y, "origin": "viewport"}));
        }
        actions.push(json!({"type": "pause", "duration": hold_ms}));
        actions.push(json!({"type": "pointerUp", "button": 0}));
        post(
            &self.url("actions"),
            json!({"actions": [{"type": "pointer", "id": "mouse", "parameters": {"pointerType": "mouse"}, "actions": actions}]}),
        );
    }

    fn screenshot(&self) -> Vec<u8> {
        let mut response = ureq::get(&self.url("screenshot")).call().unwrap();
        let v: Value = response.body_mut().read_json().unwrap();
        base64::engine::general_purpose::STANDARD
            .decode(v["value"].as_str().unwrap())
            .unwrap()
    }
}

/// The path on screen, with one more point 6 px past its end along its last direction.
fn path_on_screen(d: &Driver) -> Vec<(i64, i64)> {
    let v = d.script("return window.vguide.pathScreenPoints('top', 180)");
    let mut pts: Vec<(f64, f64)> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    let (a, b) = (pts[pts.len() - 2], pts[pts.len() - 1]);
    let n = ((b.0 - a.0).hypot(b.1 - a.1)).max(1e-9);
    pts.push((b.0 + 6.0 * (b.0 - a.0) / n, b.1 + 6.0 * (b.1 - a.1) / n));
    pts.iter()
        .map(|&(x, y)| (x.round() as i64, y.round() as i64))
        .collect()
}

/// Decodes a PNG and checks it shows something: many colours, most pixels not background.
fn check_not_blank(png_bytes: &[u8]) -> (u32, u32) {
    let decoder = png::Decoder::new(png_bytes);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let mut colours: Vec<[u8; 3]> = pixels.iter().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 200,
        "only {} colours: blank?",
        colours.len()
    );
    let first = pixels[0];
    let differ = pixels.iter().filter(|p| p[..3] != first[..3]).count();
    assert!(
        differ * 10 > pixels.len(),
        "{differ} of {} pixels differ from the corner",
        pixels.len()
    );
    (info.width, info.height)
}

/// A screenshot, checked not blank, kept as `name` under `VGUIDE_SCREENSHOTS`.
fn screenshot(driver: &Driver, name: &str) {
    let png = driver.screenshot();
    check_not_blank(&png);
    keep(name, &png);
}

fn keep(name: &str, bytes: &[u8]) {
    if let Ok(dir) = std::env::var("VGUIDE_SCREENSHOTS") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    }
}

#[test]
fn a_person_trains_is_measured_and_records_a_demonstration_in_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("serve");
    let server = common::server(&out);
    let driver = Driver::start(&dir.path().join("profile"));
    driver.go(&server.url());
    driver.wait_for(
        "the scene",
        "return window.vguide.scene() && window.vguide.last()",
        Duration::from_secs(20),
    );
    assert!(driver.text("#mouse-notice").contains("No force feedback"));

    // A study of one condition, two trials; then the first trial, by mouse.
    driver.type_into("#subject", "S03");
    driver.script("for (const i of document.querySelectorAll('#conditions input')) i.checked = i.value === 'passive+sg'; return true");
    driver.type_into("#trials", "2");
    driver.click("#start-study");
    driver.wait_for(
        "the study",
        "return document.querySelector('#study-state').textContent.includes('Study of 2 trials')",
        Duration::from_secs(10),
    );
    driver.click("#start-trial");
    driver.wait_for(
        "the trial",
        "return window.vguide.last().trial",
        Duration::from_secs(10),
    );
    let path = path_on_screen(&driver);
    driver.drag(&path, 25, 2500);
    let err_text = driver
        .wait_for(
            "the trial's Err",
            "const t = document.querySelector('#err-value').textContent; return t !== '–' && t",
            Duration::from_secs(30),
        )
        .as_str()
        .unwrap()
        .to_string();
    let err_page: f64 = err_text.parse().unwrap();
    let curve = driver.script("return window.vguide.curve()");
    assert_eq!(curve[0]["condition"], "passive+sg", "{curve}");
    assert_eq!(curve[0]["pts"][0]["trial"], 1, "{curve}");
    let err_curve = curve[0]["pts"][0]["err"].as_f64().unwrap();
    assert!(
        (err_curve * 1e6 - err_page).abs() < 0.051,
        "{err_curve} vs {err_page}"
    );
    assert!(err_page > 0.0, "the trainee moved, so Err > 0: {err_page}");
    // The study's results.csv holds that trial, with the same Err.
    let results = std::fs::read_to_string(out.join("study-S03").join("results.csv")).unwrap();
    let row: Vec<&str> = results.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(&row[..3], ["S03", "passive+sg", "1"]);
    assert!((row[4].parse::<f64>().unwrap() - err_curve).abs() < 1e-12);
    assert_eq!(row[9], "1", "completed: the drag reached the end");
    screenshot(&driver, "trainer.png");

    // Record a short demonstration, preview it, save it and train on it.
    driver.click("#record-start");
    driver.wait_for(
        "recording",
        "return window.vguide.last().recording",
        Duration::from_secs(10),
    );
    // From where the trial left the hand (the end) back to the start.
    let mut back = path_on_screen(&driver);
    back.pop();
    back.reverse();
    driver.drag(&back, 25, 300);
    driver.click("#record-stop");
    driver.wait_for(
        "the preview",
        "return !document.querySelector('#record-save').disabled",
        Duration::from_secs(20),
    );
    screenshot(&driver, "trainer-recording.png");
    driver.type_into("#record-name", "mouse-demo");
    driver.click("#record-save");
    driver.wait_for(
        "the save",
        "return document.querySelector('#record-state').textContent.includes('saved to')",
        Duration::from_secs(20),
    );
    let guide = vguide_demo::Guide::load(&out.join("guides").join("mouse-demo.json")).unwrap();
    assert!(
        guide.length_m > 0.05,
        "the demonstration moved: {} m",
        guide.length_m
    );
    let profile = driver.wait_for(
        "the new scene",
        "return window.vguide.scene().profile.startsWith('guide:') && window.vguide.scene().profile",
        Duration::from_secs(10),
    );
    assert_eq!(profile, "guide:mouse-demo");
    drop(driver);
    let report = server.shutdown().unwrap();
    assert!(report.failure().is_none(), "{:?}", report.failure());
}
