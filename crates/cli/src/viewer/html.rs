//! The page: `assets/viewer/page.html` with the page data and three modules (three.js r170 and its
//! OrbitControls, vendored from the npm package `three@0.170.0` with its LICENSE, and
//! `viewer.js`) inlined, so the file needs no server and no network.
use super::scene::PageData;

pub(super) const TEMPLATE: &str = include_str!("../../assets/viewer/page.html");
pub(super) const THREE: &str = include_str!("../../assets/viewer/three.module.min.js");
pub(super) const ORBIT: &str = include_str!("../../assets/viewer/OrbitControls.js");
pub(super) const VIEWER: &str = include_str!("../../assets/viewer/viewer.js");

/// JSON safe inside a `<script>` element: a `</script` would close it early and a `<!--` could
/// make the parser skip the real closing tag. `<` occurs only inside JSON strings, where
/// `\u003c` reads as the same character. (The JavaScript is inlined as it is: a test checks it
/// holds neither sequence.)
pub fn json_script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
}

/// `template` with each `/*KEY*/` replaced once, in the order the keys appear (a value is never
/// searched for later keys).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    for (key, value) in values {
        let mark = format!("/*{key}*/");
        let (head, tail) = rest
            .split_once(&mark)
            .unwrap_or_else(|| panic!("page template lacks {mark} (a build-time asset)"));
        out.push_str(head);
        out.push_str(value);
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// The whole page for `data`.
pub fn page_html(data: &PageData) -> serde_json::Result<String> {
    let json = json_script_safe(&serde_json::to_string(data)?);
    Ok(fill(
        TEMPLATE,
        &[
            ("DATA", &json),
            ("THREE", THREE),
            ("ORBIT", ORBIT),
            ("VIEWER", VIEWER),
        ],
    ))
}
