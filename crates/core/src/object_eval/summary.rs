//! The report's data: per-object results, means over objects, and the thesis' Table 4.1 to put
//! beside them. Plain serde structures; the CLI renders them as Markdown and JSON.
use super::acronym_agreement::AcronymAgreement;
use super::physical::FRICTION_SWEEP;
use super::protocol::{mu_key, MethodResult};
use crate::sensing::CloudKind;
use serde::Serialize;
use std::collections::BTreeMap;

/// One row of the thesis' Table 4.1: NMS survivors and their analytic validity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ThesisRow {
    pub object: &'static str,
    /// A substring of the YCB file name that identifies the object.
    pub key: &'static str,
    pub kept: usize,
    pub valid_percent: f64,
}

/// METHOD §4, Table 4.1.
pub const THESIS_TABLE_4_1: [ThesisRow; 6] = [
    ThesisRow {
        object: "cracker box",
        key: "cracker_box",
        kept: 125,
        valid_percent: 53.6,
    },
    ThesisRow {
        object: "mustard bottle",
        key: "mustard_bottle",
        kept: 70,
        valid_percent: 21.4,
    },
    ThesisRow {
        object: "flat screwdriver",
        key: "flat_screwdriver",
        kept: 27,
        valid_percent: 11.1,
    },
    ThesisRow {
        object: "apple",
        key: "apple",
        kept: 13,
        valid_percent: 15.4,
    },
    ThesisRow {
        object: "power drill",
        key: "power_drill",
        kept: 88,
        valid_percent: 8.0,
    },
    ThesisRow {
        object: "hammer",
        key: "hammer",
        kept: 232,
        valid_percent: 16.8,
    },
];

/// The thesis' fraction of all pairs classified graspable (≈ 1.2 %).
pub const THESIS_FRACTION_GRASPABLE: f64 = 0.012;

/// The thesis row for an object named like its file (e.g. `003_cracker_box`).
pub fn thesis_row(object: &str) -> Option<&'static ThesisRow> {
    THESIS_TABLE_4_1.iter().find(|r| object.contains(r.key))
}

/// Everything measured on one mesh.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectReport {
    pub object: String,
    /// The mesh file, relative to the folder searched (`eval-objects --meshes`).
    pub mesh: String,
    /// Fraction of the mesh surface that is graspable (coverage's denominator).
    pub graspable_surface_fraction: f64,
    pub results: Vec<MethodResult>,
    /// Steps that failed (cloud × method: message); the run goes on without them.
    pub errors: Vec<String>,
}

impl ObjectReport {
    pub fn result(&self, cloud: CloudKind, method: &str) -> Option<&MethodResult> {
        self.results
            .iter()
            .find(|r| r.cloud == cloud && r.method == method)
    }
}

/// Means over the objects that have a result for one cloud × method.
#[derive(Clone, Debug, Serialize)]
pub struct MeanRow {
    pub cloud: CloudKind,
    pub method: String,
    pub objects: usize,
    pub fraction_graspable: Option<f64>,
    pub after_nms: Option<f64>,
    /// Mean of the per-object analytic validity percentages (objects with candidates).
    pub analytic_validity_percent: Option<f64>,
    pub precision_at_1: BTreeMap<String, f64>,
    pub precision_at_5: BTreeMap<String, f64>,
    pub precision_at_10: BTreeMap<String, f64>,
    pub coverage: Option<f64>,
    /// Mean simulated success@1/@5/@10 over the objects simulated (`--sim`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated_success_at_1: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated_success_at_5: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulated_success_at_10: Option<f64>,
}

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = v.into_iter().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// One [`MeanRow`] per cloud × method present, in first-seen order.
pub fn means(objects: &[ObjectReport]) -> Vec<MeanRow> {
    let mut keys: Vec<(CloudKind, String)> = Vec::new();
    for r in objects.iter().flat_map(|o| &o.results) {
        if !keys.iter().any(|(c, m)| *c == r.cloud && *m == r.method) {
            keys.push((r.cloud, r.method.clone()));
        }
    }
    keys.into_iter()
        .map(|(cloud, method)| {
            let rs: Vec<&MethodResult> = objects
                .iter()
                .filter_map(|o| o.result(cloud, &method))
                .collect();
            let p = |f: fn(&MethodResult) -> &BTreeMap<String, f64>| {
                FRICTION_SWEEP
                    .iter()
                    .filter_map(|&mu| {
                        mean(rs.iter().filter_map(|r| f(r).get(&mu_key(mu)).copied()))
                            .map(|m| (mu_key(mu), m))
                    })
                    .collect()
            };
            let sim = |k| {
                mean(
                    rs.iter()
                        .filter_map(|r| r.simulated.as_ref().and_then(|s| s.success_at(k))),
                )
            };
            MeanRow {
                cloud,
                objects: rs.len(),
                fraction_graspable: mean(rs.iter().filter_map(|r| r.fraction_graspable)),
                after_nms: mean(rs.iter().filter_map(|r| r.after_nms.map(|n| n as f64))),
                analytic_validity_percent: mean(
                    rs.iter().filter_map(|r| r.analytic_validity.percent),
                ),
                precision_at_1: p(|r| &r.precision_at_1),
                precision_at_5: p(|r| &r.precision_at_5),
                precision_at_10: p(|r| &r.precision_at_10),
                coverage: mean(rs.iter().filter_map(|r| r.coverage)),
                simulated_success_at_1: sim(1),
                simulated_success_at_5: sim(5),
                simulated_success_at_10: sim(10),
                method,
            }
        })
        .collect()
}

/// The whole `eval-objects` report (`report.json`).
#[derive(Clone, Debug, Serialize)]
pub struct EvalReport {
    pub schema: &'static str,
    /// How the numbers were made, in words (also at the top of `report.md`).
    pub protocol: Vec<String>,
    pub objects: Vec<ObjectReport>,
    pub means: Vec<MeanRow>,
    pub thesis_table_4_1: Vec<ThesisRow>,
    pub acronym: Vec<AcronymAgreement>,
    pub acronym_note: Option<String>,
    pub runtime_s: f64,
}

pub const REPORT_SCHEMA: &str = "rcvgrasp.eval-objects/1";
