//! `imitgym discover`: the paper's observation process (Section 4.1) alone, on demonstrations
//! in a `.npz` (written by `imitgym demonstrate`, or by a user in the same format).

use std::path::Path;

use imitgym_agents::paper::strategy::{determine_from_events, weights};
use imitgym_env::{Event, read_events_npz};
use imitgym_sim::BOX_NAMES;

/// Reads the events of `demos`, runs the observation process, and prints its findings (JSON
/// with `json`, words and a table otherwise).
pub fn run(demos: &Path, json: bool) -> anyhow::Result<()> {
    let events = read_events_npz(demos)?;
    let slices: Vec<&[Event]> = events.iter().map(|e| e.as_slice()).collect();
    let det = determine_from_events(&slices);
    let w = weights(&det.probabilities);
    let value = serde_json::json!({
        "file": demos.display().to_string(),
        "demonstrations": events.len(),
        "hits": events.iter().map(Vec::len).sum::<usize>(),
        "counts": det.counts,
        "orders": det.orders.iter().map(|o| o.iter().map(|&b| BOX_NAMES[b]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "probabilities": det.probabilities,
        "weights": w,
        "strategy": det.strategy,
        "invariant": det.invariant,
        "in_words": det.invariant.map(|i| i.to_string()),
        "tied": det.tied,
        "invariant_tied": det.invariant_tied,
    });
    if json {
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let c = &det.counts;
    println!(
        "{}: {} demonstrations, {} hits",
        demos.display(),
        events.len(),
        value["hits"]
    );
    println!("  hits per box h ({}): {:?}", BOX_NAMES.join(", "), c.hits);
    println!("  directed hits d1..d8: {:?}", c.directions);
    println!("  arm choice a (right, left): {:?}", c.arms);
    println!("  close-far c (closer, farther): {:?}", c.close_far);
    let p = &det.probabilities;
    println!(
        "  P(s11) = {:.2}  P(s12) = {:.2}  P(s21) = {:.2}  P(s31) = {:.2}  P(s32) = {:.2}",
        p.s11, p.s12, p.s21, p.s31, p.s32
    );
    println!(
        "  weights: w_1&2 = {:.2}, w_3 = {:.2}",
        w["w_1&2"], w["w_3"]
    );
    match (det.strategy, det.invariant) {
        (Some(s), Some(inv)) => {
            println!("  strategy {}: {inv}", s.name());
            if !det.tied.is_empty() {
                let names: Vec<&str> = det.tied.iter().map(|s| s.name()).collect();
                println!(
                    "  (tied with {}: the lower level was taken)",
                    names.join(", ")
                );
            }
            if det.invariant_tied {
                println!("  (the invariant was tied: the lowest index was taken)");
            }
        }
        _ => println!("  no hit in any demonstration: nothing to discover"),
    }
    Ok(())
}
