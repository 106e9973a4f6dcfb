//! The object-level report as markdown (`report.md`), generated from the [`EvalReport`] alone:
//! every protocol parameter it states comes from the run's own configuration (its `protocol`
//! notes), none is typed in here.
use super::protocol::MethodResult;
use super::summary::{EvalReport, THESIS_FRACTION_GRASPABLE};
use super::{mu_key, thesis_row, FRICTION_SWEEP, HEADLINE_MU, THESIS_TABLE_4_1};
use crate::sensing::CloudKind;
use std::fmt::Write as _;

fn pct(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{:.1}", 100.0 * v))
}
fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or("–".into(), |v| v.to_string())
}
fn p(r: &MethodResult, k: usize, mu: f32) -> String {
    r.precision(k, mu).map_or("–".into(), |v| format!("{v:.1}"))
}

/// Valid (μ = 0.5) over returned grasps of one cloud × method, summed over the objects.
fn valid_of_returned(rep: &EvalReport, cloud: CloudKind, method: &str) -> String {
    let (mut valid, mut returned) = (0, 0);
    for r in rep.objects.iter().filter_map(|o| o.result(cloud, method)) {
        returned += r.grasps.len();
        valid += r
            .grasps
            .iter()
            .filter(|g| g.check.valid(HEADLINE_MU))
            .count();
    }
    format!("{valid} / {returned}")
}

/// `report.md`.
pub fn report_markdown(rep: &EvalReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Object-level evaluation (`rcvgrasp eval-objects`)\n");
    for line in &rep.protocol {
        let _ = writeln!(s, "- {line}");
    }
    let _ = writeln!(s, "\nRuntime: {:.0} s.\n", rep.runtime_s);

    let _ = writeln!(s, "## Per object, cloud and method (P@k at μ = 0.5)\n");
    let _ = writeln!(s, "| object | cloud | method | patches | pairs scored | graspable % | after NMS | analytic valid % (mesh n) | (cloud n) | grasps | P@1 | P@5 | P@10 | coverage % | detect s |");
    let _ = writeln!(
        s,
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for o in &rep.objects {
        for r in &o.results {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |",
                o.object,
                r.cloud.name(),
                r.method,
                opt(r.patches),
                opt(r.pairs_scored),
                r.fraction_graspable
                    .map_or("–".into(), |f| format!("{:.2}", 100.0 * f)),
                opt(r.after_nms),
                r.analytic_validity
                    .percent
                    .map_or("–".into(), |v| format!("{v:.1} ({})", r.candidates)),
                r.analytic_validity_cloud_normals
                    .percent
                    .map_or("–".into(), |v| format!("{v:.1}")),
                r.grasps.len(),
                p(r, 1, HEADLINE_MU),
                p(r, 5, HEADLINE_MU),
                p(r, 10, HEADLINE_MU),
                pct(r.coverage),
                r.seconds
            );
        }
        for e in &o.errors {
            let _ = writeln!(
                s,
                "| {} | error | {} | | | | | | | | | | | | |",
                o.object,
                e.replace('|', "/")
            );
        }
    }

    let _ = writeln!(s, "\n## Means over objects\n");
    let _ = writeln!(s, "| cloud | method | objects | graspable % | after NMS | analytic valid % | P@1 | P@5 | P@10 | valid / returned | coverage % |");
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let key = mu_key(HEADLINE_MU);
    for m in &rep.means {
        let g = |map: &std::collections::BTreeMap<String, f64>| {
            map.get(&key).map_or("–".into(), |v| format!("{v:.2}"))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.cloud.name(),
            m.method,
            m.objects,
            m.fraction_graspable
                .map_or("–".into(), |f| format!("{:.2}", 100.0 * f)),
            m.after_nms.map_or("–".into(), |v| format!("{v:.1}")),
            m.analytic_validity_percent
                .map_or("–".into(), |v| format!("{v:.1}")),
            g(&m.precision_at_1),
            g(&m.precision_at_5),
            g(&m.precision_at_10),
            valid_of_returned(rep, m.cloud, &m.method),
            pct(m.coverage)
        );
    }
    let _ = writeln!(s, "\n`valid / returned`: grasps valid at μ = 0.5 over grasps returned, summed over objects (precision without the charge for missing grasps).");

    simulated_section(&mut s, rep);

    let _ = writeln!(s, "\n## Friction sweep: P@10 (and P@1) per μ\n");
    let head: Vec<String> = FRICTION_SWEEP.iter().map(|mu| format!("μ={mu}")).collect();
    let _ = writeln!(s, "| object | cloud | method | {} |", head.join(" | "));
    let _ = writeln!(s, "|---|---|---|{}", "---:|".repeat(FRICTION_SWEEP.len()));
    for o in &rep.objects {
        for r in &o.results {
            let cells: Vec<String> = FRICTION_SWEEP
                .iter()
                .map(|&mu| format!("{} ({})", p(r, 10, mu), p(r, 1, mu)))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                o.object,
                r.cloud.name(),
                r.method,
                cells.join(" | ")
            );
        }
    }
    for m in &rep.means {
        let cells: Vec<String> = FRICTION_SWEEP
            .iter()
            .map(|&mu| {
                let k = mu_key(mu);
                format!(
                    "{} ({})",
                    m.precision_at_10
                        .get(&k)
                        .map_or("–".into(), |v| format!("{v:.2}")),
                    m.precision_at_1
                        .get(&k)
                        .map_or("–".into(), |v| format!("{v:.2}"))
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "| **mean** | {} | {} | {} |",
            m.cloud.name(),
            m.method,
            cells.join(" | ")
        );
    }

    let _ = writeln!(s, "\n## Beside the thesis' Table 4.1 (learned model)\n");
    let _ = writeln!(s, "Thesis: about {:.1} % of all pairs graspable; kept = NMS survivors, valid = analytic check.\n", 100.0 * THESIS_FRACTION_GRASPABLE);
    let _ = writeln!(s, "| object | thesis kept | thesis valid % | mesh: kept | valid % (mesh n) | valid % (cloud n) | graspable % | rendered: kept | valid % (mesh n) | valid % (cloud n) | graspable % |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for o in &rep.objects {
        let t = thesis_row(&o.object);
        let mut cells = vec![
            o.object.clone(),
            t.map_or("–".into(), |t| t.kept.to_string()),
            t.map_or("–".into(), |t| format!("{:.1}", t.valid_percent)),
        ];
        for kind in CloudKind::ALL {
            match o.result(kind, "model") {
                Some(r) => cells.extend([
                    opt(r.after_nms),
                    r.analytic_validity
                        .percent
                        .map_or("–".into(), |v| format!("{v:.1}")),
                    r.analytic_validity_cloud_normals
                        .percent
                        .map_or("–".into(), |v| format!("{v:.1}")),
                    r.fraction_graspable
                        .map_or("–".into(), |f| format!("{:.2}", 100.0 * f)),
                ]),
                None => cells.extend(["–".to_string(), "–".into(), "–".into(), "–".into()]),
            }
        }
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    for t in THESIS_TABLE_4_1
        .iter()
        .filter(|t| !rep.objects.iter().any(|o| o.object.contains(t.key)))
    {
        let _ = writeln!(
            s,
            "| {} (not evaluated) | {} | {:.1} | | | | | | | | |",
            t.object, t.kept, t.valid_percent
        );
    }

    let _ = writeln!(s, "\n## ACRONYM agreement (FleX success labels)\n");
    if let Some(n) = &rep.acronym_note {
        let _ = writeln!(s, "{n}\n");
    }
    if !rep.acronym.is_empty() {
        let _ = writeln!(s, "| predictor | grasps | successes | mapped | unmapped | ROC AUC (mapped) | accuracy (all) | accuracy (mapped) | TP | FP | TN | FN |");
        let _ = writeln!(
            s,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        );
        for a in &rep.acronym {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} |",
                a.predictor,
                a.grasps,
                a.successes,
                a.mapped,
                a.unmapped,
                a.auc.map_or("–".into(), |v| format!("{v:.3}")),
                a.accuracy,
                a.accuracy_mapped.map_or("–".into(), |v| format!("{v:.3}")),
                a.true_positives,
                a.false_positives,
                a.true_negatives,
                a.false_negatives
            );
        }
    }
    let _ = writeln!(s, "\n## Figures\n");
    for o in &rep.objects {
        let _ = writeln!(
            s,
            "- {0}: [precision]({0}_precision.png), [scores]({0}_scores.png), [model grasps on the rendered cloud]({0}_grasps.png), [3-D view of every method's top 10 on the rendered cloud, valid green, invalid red with the reason]({0}_grasps.html)",
            o.object
        );
    }
    if !rep.acronym.is_empty() {
        let _ = writeln!(
            s,
            "- ACRONYM: [model scores by outcome](acronym_model_scores.png)"
        );
    }
    s
}

/// Simulated success beside force closure (only when the run simulated, `--sim`).
fn simulated_section(s: &mut String, rep: &EvalReport) {
    if !rep
        .means
        .iter()
        .any(|m| m.simulated_success_at_10.is_some())
    {
        return;
    }
    let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2}"));
    let key = mu_key(HEADLINE_MU);
    let _ = writeln!(
        s,
        "\n## Simulated success beside force closure (μ = {HEADLINE_MU})\n"
    );
    let _ = writeln!(
        s,
        "Each returned grasp closed, lifted and shaken on the true mesh (`rcvgrasp simulate`'s \
         trial, protocol in the notes above); S@k = held after the shake among the top k, missing \
         grasps counted as failures like P@k. Means over objects:\n"
    );
    let _ = writeln!(
        s,
        "| cloud | method | objects | S@1 | S@5 | S@10 | P@1 | P@5 | P@10 |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for m in &rep.means {
        let g = |map: &std::collections::BTreeMap<String, f64>| f(map.get(&key).copied());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.cloud.name(),
            m.method,
            m.objects,
            f(m.simulated_success_at_1),
            f(m.simulated_success_at_5),
            f(m.simulated_success_at_10),
            g(&m.precision_at_1),
            g(&m.precision_at_5),
            g(&m.precision_at_10),
        );
    }
    let _ = writeln!(
        s,
        "\nPer object (outcomes of the top 10, best first: H held, D dropped, M missed at \
         closing, C open gripper in collision):\n"
    );
    let _ = writeln!(
        s,
        "| object | cloud | method | S@1 | S@5 | S@10 | P@10 | top 10 |"
    );
    let _ = writeln!(s, "|---|---|---|---:|---:|---:|---:|---|");
    for o in &rep.objects {
        for r in &o.results {
            let Some(sim) = &r.simulated else { continue };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {} | {} |",
                o.object,
                r.cloud.name(),
                r.method,
                sim.success_at_1,
                sim.success_at_5,
                sim.success_at_10,
                p(r, 10, HEADLINE_MU),
                outcome_letters(&sim.outcomes)
            );
        }
    }
}

/// `HDDM…`: one letter per simulated outcome.
pub fn outcome_letters(outcomes: &[crate::simulation::Outcome]) -> String {
    use crate::simulation::Outcome::*;
    outcomes
        .iter()
        .map(|o| match o {
            Held => 'H',
            Dropped => 'D',
            Missed => 'M',
            Collision => 'C',
        })
        .collect()
}
