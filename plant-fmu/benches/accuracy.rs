//! Accuracy against cost of the plant integrator on EXP12, open loop.
//!
//!     cargo bench -p plant-fmu --bench accuracy                   # the table of docs/performance.md
//!     cargo bench -p plant-fmu --bench accuracy -- --sequence chatter
//!     cargo bench -p plant-fmu --bench accuracy -- --sequence both   # + the default choice
//!
//! The valve commands of a coupled EXP12 run (benches/data/exp12_valves.txt, recorded by
//! scripts/bench/record_exp12.py at the default tolerance) are replayed open loop, so every
//! run sees exactly the same inputs and the comparison is about the integrator only. The
//! reference is classical RK4 at a fixed 1 us step over the same hybrid model
//! (`plant_fmu::model::reference`), checked against RK4 at 0.5 us. For each
//! `solver.method` (1 Dormand-Prince 5(4), 2 Bogacki-Shampine 3(2), the FMU's adaptive
//! integrator), each `solver.tolerance` from 1e-3 to 1e-10, and for fixed-step RK4 at
//! coarser steps, it prints the position error at the 1 ms
//! communication points (max over the run and final), the work counters, and the cost
//! (median wall time over repeats, per simulated second, through the model API; the FMI
//! layer adds ~0.1 us per step, see plant_step). With `--sequence both` it runs both
//! sequences and picks the cheapest (method, tolerance) whose max error stays within
//! 0.001 mm on both (the rule for the default in params.rs).
//!
//! Run without `--bench` (as `cargo test --benches` does) it does a quick smoke run only.

mod common;

use std::time::Instant;

use common::{exp12_chatter, exp12_recorded, H};
use plant_fmu::model::integrator::Stats;
use plant_fmu::model::params::{METHOD_BOGACKI_SHAMPINE, METHOD_DORMAND_PRINCE};
use plant_fmu::model::{Plant, PlantParams};

#[derive(Clone, Copy, PartialEq)]
enum Method {
    /// `solver.method`, `solver.tolerance`.
    Adaptive {
        method: i32,
        tolerance: f64,
    },
    Rk4 {
        h: f64,
    },
}

fn pair_name(method: i32) -> &'static str {
    match method {
        METHOD_DORMAND_PRINCE => "DP5(4)",
        METHOD_BOGACKI_SHAMPINE => "BS3(2)",
        _ => "?",
    }
}

impl Method {
    fn label(&self) -> String {
        match self {
            Method::Adaptive { method, tolerance } => format!("{} tol {tolerance:.0e}", pair_name(*method)),
            Method::Rk4 { h } => format!("RK4 h {:.3} us", h * 1e6),
        }
    }
}

struct Run {
    /// x at every communication point, t = 0 .. n h.
    xs: Vec<f64>,
    stats: Stats,
    seconds: f64,
    ok: Result<(), String>,
}

fn simulate(method: Method, cmds: &[[bool; 2]]) -> Run {
    let params = match method {
        Method::Adaptive { method, tolerance } => PlantParams { method, tolerance, ..PlantParams::default() },
        Method::Rk4 { .. } => PlantParams::default(),
    };
    let mut plant = Plant::new(params, 0.0).unwrap();
    let mut xs = Vec::with_capacity(cmds.len() + 1);
    xs.push(plant.outputs().x);
    let mut total = Stats::default();
    let t0 = Instant::now();
    let mut ok = Ok(());
    for (k, &[v1, v2]) in cmds.iter().enumerate() {
        plant.command_valves(v1, v2);
        let t_end = k as f64 * H + H;
        let r = match method {
            Method::Adaptive { .. } => plant.advance_with_stats(t_end),
            Method::Rk4 { h } => plant.advance_reference(t_end, h),
        };
        match r {
            Ok(s) => {
                total.accepted += s.accepted;
                total.rejected += s.rejected;
                total.events += s.events;
            }
            Err(e) => {
                ok = Err(e.to_string());
                break;
            }
        }
        xs.push(plant.outputs().x);
    }
    let seconds = t0.elapsed().as_secs_f64();
    Run { xs, stats: total, seconds, ok }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// (max error, final error), m; None if the run failed.
fn errors(run: &Run, reference: &[f64]) -> Option<(f64, f64)> {
    if run.ok.is_err() || run.xs.len() != reference.len() {
        return None;
    }
    let max = run.xs.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let fin = (run.xs.last().unwrap() - reference.last().unwrap()).abs();
    Some((max, fin))
}

struct Row {
    method: Method,
    max_err: Option<f64>,
    final_err: Option<f64>,
    stats: Stats,
    cost_per_sim_s: f64,
    note: String,
}

fn measure(method: Method, cmds: &[[bool; 2]], reference: &[f64], repeats: usize) -> Row {
    let first = simulate(method, cmds);
    let mut times = vec![first.seconds];
    for _ in 1..repeats {
        times.push(simulate(method, cmds).seconds);
    }
    let sim_seconds = cmds.len() as f64 * H;
    let e = errors(&first, reference);
    Row {
        method,
        max_err: e.map(|e| e.0),
        final_err: e.map(|e| e.1),
        stats: first.stats,
        cost_per_sim_s: median(times) / sim_seconds,
        note: first.ok.err().unwrap_or_default(),
    }
}

fn print_rows(rows: &[Row]) {
    println!("| method | max abs(x - x_ref) mm | final abs(x - x_ref) mm | steps | rejected | events | cost ms per simulated s | x real time |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let f = |v: Option<f64>| v.map_or("failed".to_string(), |v| format!("{:.2e}", v * 1e3));
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.0} |{}",
            r.method.label(),
            f(r.max_err),
            f(r.final_err),
            r.stats.accepted,
            r.stats.rejected,
            r.stats.events,
            r.cost_per_sim_s * 1e3,
            1.0 / r.cost_per_sim_s,
            if r.note.is_empty() { String::new() } else { format!(" {}", r.note) }
        );
    }
}

/// Accuracy-cost rows of one sequence.
struct Study {
    name: &'static str,
    rows: Vec<Row>,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let full = args.iter().any(|a| a == "--bench");
    let sequence = args.windows(2).find(|w| w[0] == "--sequence").map(|w| w[1].as_str()).unwrap_or("recorded");
    let studies: Vec<Study> = match sequence {
        "chatter" => vec![study(true, full)],
        "both" => vec![study(false, full), study(true, full)],
        _ => vec![study(false, full)],
    };
    if studies.len() < 2 {
        return;
    }
    // The default rule: the cheapest adaptive configuration whose max error on every
    // sequence stays within 0.001 mm (10x inside the 0.01 mm accuracy criterion); cost =
    // the sum over the sequences.
    let limit = 1e-6;
    println!();
    println!("## Both sequences: max error and cost (sum), within {:.0e} mm?", limit * 1e3);
    println!();
    println!("| method | max error mm, recorded | max error mm, chatter | cost ms per simulated s (sum) | within |");
    println!("|---|---:|---:|---:|---|");
    let mut within: Vec<(Method, f64)> = Vec::new();
    for r0 in studies[0].rows.iter().filter(|r| matches!(r.method, Method::Adaptive { .. })) {
        let others: Vec<&Row> =
            studies[1..].iter().filter_map(|s| s.rows.iter().find(|r| r.method == r0.method)).collect();
        if others.len() != studies.len() - 1 {
            continue;
        }
        let all: Vec<&Row> = std::iter::once(r0).chain(others).collect();
        let ok = all.iter().all(|r| r.max_err.is_some_and(|e| e <= limit));
        let cost: f64 = all.iter().map(|r| r.cost_per_sim_s).sum();
        let f = |v: Option<f64>| v.map_or("failed".to_string(), |v| format!("{:.2e}", v * 1e3));
        println!(
            "| {} | {} | {} | {:.3} | {} |",
            r0.method.label(),
            f(all[0].max_err),
            f(all[1].max_err),
            cost * 1e3,
            if ok { "yes" } else { "no" }
        );
        if ok {
            within.push((r0.method, cost));
        }
    }
    println!();
    let Some(cheapest) = within.iter().map(|w| w.1).min_by(|a, b| a.partial_cmp(b).unwrap()) else {
        println!("no adaptive configuration is within {:.0e} mm on every sequence", limit * 1e3);
        return;
    };
    // Configurations doing the same work differ only by timing noise (a few %): of those
    // within NOISE of the cheapest, take the tightest tolerance (the most accuracy where
    // the error control does start to act, at no cost on these cases).
    const NOISE: f64 = 1.03;
    let tol = |m: &Method| match m {
        Method::Adaptive { tolerance, .. } => *tolerance,
        Method::Rk4 { .. } => f64::INFINITY,
    };
    let choice = within
        .iter()
        .filter(|w| w.1 <= NOISE * cheapest)
        .min_by(|a, b| tol(&a.0).partial_cmp(&tol(&b.0)).unwrap())
        .unwrap();
    println!(
        "within {:.0e} mm on {}: cheapest {:.3} ms per simulated s (sum); tightest tolerance within {:.0} % of it: {} at {:.3}",
        limit * 1e3,
        studies.iter().map(|s| s.name).collect::<Vec<_>>().join(" and "),
        cheapest * 1e3,
        (NOISE - 1.0) * 100.0,
        choice.0.label(),
        choice.1 * 1e3
    );
}

fn study(chatter: bool, full: bool) -> Study {
    let mut cmds = if chatter { exp12_chatter() } else { exp12_recorded() };
    if !full {
        // Smoke run for `cargo test --benches`: 0.3 s, two tolerances, no timing.
        cmds.truncate(300);
    }
    let defaults = PlantParams::default();
    let (default_method, default_tol) = (defaults.method, defaults.tolerance);
    let default_config = Method::Adaptive { method: default_method, tolerance: default_tol };
    println!();
    println!(
        "EXP12 open-loop replay ({}), {} steps of {} ms, default solver.method {} ({}), solver.tolerance {:.0e}",
        if chatter { "synthetic 1 kHz chatter" } else { "recorded coupled-run commands" },
        cmds.len(),
        H * 1e3,
        default_method,
        pair_name(default_method),
        default_tol
    );

    let h_ref = 1e-6;
    let t0 = Instant::now();
    let reference = simulate(Method::Rk4 { h: h_ref }, &cmds);
    reference.ok.as_ref().expect("reference run");
    let ref_seconds = t0.elapsed().as_secs_f64();
    println!(
        "reference RK4 h = 1 us: {} steps, {} events, {:.2} s wall; final x = {:.9} m",
        reference.stats.accepted,
        reference.stats.events,
        ref_seconds,
        reference.xs.last().unwrap()
    );
    if full {
        let half = simulate(Method::Rk4 { h: h_ref / 2.0 }, &cmds);
        let (m, f) = errors(&half, &reference.xs).expect("half-step reference");
        println!("reference check, RK4 0.5 us vs 1 us: max {:.2e} mm, final {:.2e} mm", m * 1e3, f * 1e3);
    }

    let tolerances: Vec<f64> =
        if full { vec![1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] } else { vec![1e-4, default_tol] };
    let repeats = if full { 7 } else { 1 };
    let mut rows: Vec<Row> = [METHOD_DORMAND_PRINCE, METHOD_BOGACKI_SHAMPINE]
        .iter()
        .flat_map(|&method| tolerances.iter().map(move |&tolerance| Method::Adaptive { method, tolerance }))
        .map(|m| measure(m, &cmds, &reference.xs, repeats))
        .collect();
    if full {
        for h in [1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3] {
            let reps = if h < 5e-6 { 3 } else { repeats };
            rows.push(measure(Method::Rk4 { h }, &cmds, &reference.xs, reps));
        }
    }
    println!();
    print_rows(&rows);

    // Equal accuracy: the cheapest configuration of each method within 0.01 mm.
    let target = 1e-5;
    let cheapest = |adaptive: bool| {
        rows.iter()
            .filter(|r| matches!(r.method, Method::Adaptive { .. }) == adaptive)
            .filter(|r| r.max_err.is_some_and(|e| e <= target))
            .min_by(|a, b| a.cost_per_sim_s.partial_cmp(&b.cost_per_sim_s).unwrap())
    };
    let default_row = rows.iter().find(|r| r.method == default_config);
    println!();
    if let Some(d) = default_row {
        println!(
            "default {}: max error {:.2e} mm, {:.3} ms per simulated s ({:.0}x real time)",
            default_config.label(),
            d.max_err.unwrap_or(f64::NAN) * 1e3,
            d.cost_per_sim_s * 1e3,
            1.0 / d.cost_per_sim_s
        );
        let ref_row = rows.iter().find(|r| matches!(r.method, Method::Rk4 { h } if h == h_ref));
        if let Some(r) = ref_row {
            println!(
                "default vs the 1 us RK4 reference: {:.0}x cheaper (medians)",
                r.cost_per_sim_s / d.cost_per_sim_s
            );
        }
    }
    if let (Some(a), Some(r)) = (cheapest(true), cheapest(false)) {
        println!(
            "within 0.01 mm: cheapest adaptive {} at {:.3} ms/s, cheapest fixed-step {} at {:.3} ms/s: ratio {:.1}",
            a.method.label(),
            a.cost_per_sim_s * 1e3,
            r.method.label(),
            r.cost_per_sim_s * 1e3,
            r.cost_per_sim_s / a.cost_per_sim_s
        );
        if let Some(d) = default_row {
            println!("fixed-step RK4 at 0.01 mm vs the default: {:.1}x the cost", r.cost_per_sim_s / d.cost_per_sim_s);
        }
    }
    Study { name: if chatter { "chatter" } else { "recorded" }, rows }
}
