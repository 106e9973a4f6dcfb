//! Opens a page in headless Chromium (the `chromium` Debian package, or `$CHROMIUM`): once with
//! `--dump-dom` for the page's state after its scripts ran, once with `--screenshot` for the
//! picture. `--virtual-time-budget` lets the page finish loading and draw before either is taken.
//! The page reports itself in the DOM: `body[data-rendered]` once the first frame is drawn,
//! `body[data-grippers]`, `body[data-point-sets]`, and every JavaScript error in `<pre id=errors>`.
//! Set `RCVGRASP_SCREENSHOTS=DIR` to keep each screenshot as `DIR/<page name>.png`.
#![allow(dead_code)]
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The window the page is opened in (the 300 px side panel on the right).
pub const WINDOW: (u32, u32) = (1280, 800);
/// The page's background colour where nothing is drawn.
const BACKGROUND: [u8; 3] = [244, 245, 247];

pub struct Shot {
    pub dom: String,
    pub png: PathBuf,
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[u8; 3]>,
}

fn chromium(work: &Path, extra: &[String], url: &str) -> Vec<u8> {
    let exe = std::env::var("CHROMIUM").unwrap_or_else(|_| "chromium".into());
    let profile = tempfile::tempdir_in(work).unwrap();
    let mut child = Command::new(&exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            // WebGL on the CPU (SwiftShader): headless machines have no GPU.
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--virtual-time-budget=20000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--window-size={},{}", WINDOW.0, WINDOW.1))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {exe} (apt-get install chromium): {e}"));
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut v).unwrap();
        v
    });
    let deadline = Instant::now() + Duration::from_secs(180);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{exe} failed: {status}");
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("{exe} took more than 180 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    reader.join().unwrap()
}

/// The page's DOM after its scripts ran and its screenshot.
pub fn open(page: &Path, work: &Path) -> Shot {
    open_with(page, work, "")
}

/// [`open`] with a URL fragment (e.g. `#hide=cloud`).
pub fn open_with(page: &Path, work: &Path, fragment: &str) -> Shot {
    let url = format!(
        "file://{}{fragment}",
        page.canonicalize().unwrap().display()
    );
    let dom = String::from_utf8(chromium(work, &["--dump-dom".into()], &url)).unwrap();
    let png = work.join("screenshot.png");
    chromium(work, &[format!("--screenshot={}", png.display())], &url);
    // For a person to look at (and for the README's picture): `RCVGRASP_SCREENSHOTS=DIR`.
    if let Ok(keep) = std::env::var("RCVGRASP_SCREENSHOTS") {
        let tag: String = fragment.chars().filter(|c| c.is_alphanumeric()).collect();
        let name = format!("{}{tag}", page.file_stem().unwrap().to_string_lossy());
        std::fs::copy(&png, Path::new(&keep).join(format!("{name}.png"))).unwrap();
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "screenshot is not RGB: {:?}",
        info.color_type
    );
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    Shot {
        dom,
        png,
        width: info.width,
        height: info.height,
        pixels,
    }
}

impl Shot {
    /// The value of attribute `name` on `<body>`.
    pub fn body_attr(&self, name: &str) -> Option<String> {
        let start = self.dom.find("<body")?;
        let tag = &self.dom[start..start + self.dom[start..].find('>')?];
        let key = format!("{name}=\"");
        let at = tag.find(&key)? + key.len();
        Some(tag[at..at + tag[at..].find('"')?].to_string())
    }

    /// What the page wrote into `<pre id="errors">`.
    pub fn errors(&self) -> String {
        let start = self
            .dom
            .find("<pre id=\"errors\"")
            .expect("the page has no #errors");
        let body = &self.dom[start..];
        let open = body.find('>').unwrap() + 1;
        body[open..body.find("</pre>").unwrap()].to_string()
    }

    /// Pixels of the 3-D view (left of the side panel) for which `f` holds.
    pub fn count_pixels(&self, f: impl Fn([u8; 3]) -> bool) -> usize {
        let view_width = self.width.saturating_sub(300) as usize;
        self.pixels
            .iter()
            .enumerate()
            .filter(|(i, _)| i % (self.width as usize) < view_width)
            .filter(|(_, &p)| f(p))
            .count()
    }

    /// The page drew its scene with `grippers` grippers listed and in the scene, logged no
    /// JavaScript error, and its 3-D view is not blank.
    pub fn assert_clean(&self, grippers: usize) {
        let errors = self.errors();
        assert!(errors.trim().is_empty(), "JavaScript errors: {errors}");
        assert_eq!(
            self.body_attr("data-rendered").as_deref(),
            Some("true"),
            "the scene never rendered"
        );
        assert_eq!(
            self.body_attr("data-grippers"),
            Some(grippers.to_string()),
            "grippers in the scene"
        );
        assert_eq!(
            self.dom.matches("<li class=\"grasp").count(),
            grippers,
            "grasps listed"
        );
        let drawn = self.count_pixels(|p| {
            p.iter()
                .zip(BACKGROUND)
                .any(|(&a, b)| (a as i32 - b as i32).abs() > 30)
        });
        let view = (self.width.saturating_sub(300) * self.height) as usize;
        assert!(
            drawn * 100 > view * 3,
            "the 3-D view is blank: {drawn} of {view} pixels drawn ({})",
            self.png.display()
        );
    }
}
