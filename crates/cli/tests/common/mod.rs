//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test file uses part of them
pub mod chromium;
pub mod cli;
pub mod server;
