//! The interactive 3-D page (`detect --html`, one per object in the `eval-objects` report): a
//! single self-contained HTML file a person opens in any browser, without a network. The page
//! data is built here ([`scene`], [`points`]); the page itself is the template and JavaScript in
//! `assets/viewer/` with three.js vendored beside them, all inlined by [`html`].
pub mod html;
pub mod pages;
pub mod points;
pub mod scene;

#[cfg(test)]
mod tests;

pub use html::page_html;
