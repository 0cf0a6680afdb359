//! `nanoservo analyze`: section 4's stability numbers and the sampled loop of the sliding-mode
//! laws on their design model and on the stage.

use super::{CliError, CliResult};
use clap::Args;
use nanoservo::analysis::{self, LawPlant, LawSensing, SampledLawReport, StabilityReport};
use nanoservo::control::{Params, SensingMode, smc};
use nanoservo::stage::{IDEAL_SENSING_RATE_HZ, StageConfig};
use nanoservo_paper::protocol::{INCREMENTS_SIGNED_PCT, SHOWCASE_FREQ_HZ};

/// Arguments of `analyze`.
#[derive(Args, Debug)]
pub struct AnalyzeArgs {
    /// TDE error bound Δ̄ of eq. (15) (m/s^n); default: measured in an ideal-sensing run.
    #[arg(long, allow_negative_numbers = true)]
    delta_bar: Option<f64>,
    /// Stage and parameter files.
    #[command(flatten)]
    setup: super::SetupArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct StandIn {
    order: usize,
    beta_s: f64,
    rate_hz: f64,
    delay_samples: usize,
    spectral_radius: f64,
}

/// What `analyze` computed, for either report.
struct Analysis {
    report: StabilityReport,
    /// Each standard case's sampled loop, by the law's name.
    sampled: Vec<(&'static str, SampledLawReport)>,
    stand_in: Vec<StandIn>,
    /// The printed (ideal-sensing) law's order.
    order: usize,
    /// The printed law's beta (s).
    beta_s: f64,
    /// The stage's sample rate (Hz).
    rate_hz: f64,
}

pub fn run(a: &AnalyzeArgs) -> CliResult {
    check_delta_bar(a.delta_bar)?;
    let stage = a.setup.stage()?;
    // the parameter file, or the paper's (scaled for a stage other than the reference)
    let params = super::DesignArgs::default()
        .resolve(&a.setup, &stage, &a.setup.stage_name())?
        .params;
    let analysis = analyze(&params, &stage, a.delta_bar)?;
    if a.json {
        print_json(&analysis)?;
    } else {
        print_human(&analysis.report, &analysis.sampled, &analysis.stand_in)?;
    }
    Ok(())
}

/// `--delta-bar`, if given, finite and non-negative.
fn check_delta_bar(delta_bar: Option<f64>) -> CliResult {
    if let Some(d) = delta_bar {
        if !(d.is_finite() && d >= 0.0) {
            return Err(CliError::Flag {
                flag: "--delta-bar",
                value: nanoservo::error::show(d),
                reason: "must be finite and >= 0".into(),
            });
        }
    }
    Ok(())
}

/// The stability report, the sampled loop of every standard case and the stand-in.
fn analyze(params: &Params, stage: &StageConfig, delta_bar: Option<f64>) -> CliResult<Analysis> {
    let report = analysis::stability_report(params, stage, delta_bar, SHOWCASE_FREQ_HZ)?;
    let cases = analysis::standard_cases(params, stage, &INCREMENTS_SIGNED_PCT);
    let mut sampled = Vec::new();
    for (law, case) in &cases {
        sampled.push((*law, analysis::sampled_law(params, stage, case)?));
    }
    let order = smc::design_order(params, SensingMode::Ideal);
    Ok(Analysis {
        report,
        sampled,
        stand_in: stand_in(params, stage, order)?,
        order,
        beta_s: params.proposed.beta,
        rate_hz: stage.timing.sample_rate_hz,
    })
}

/// The chain-of-integrators stand-in of the order-`order` law, labelled for what it is: at the
/// stage's rate with and without its delay, and at the ideal-sensing rate.
fn stand_in(params: &Params, stage: &StageConfig, order: usize) -> CliResult<Vec<StandIn>> {
    let pr = &params.proposed;
    let delay = stage.timing.computational_delay_samples as usize;
    let mut stand_in = Vec::new();
    for (rate_hz, delay_samples) in [
        (stage.timing.sample_rate_hz, delay),
        (stage.timing.sample_rate_hz, 0),
        (IDEAL_SENSING_RATE_HZ, 0),
    ] {
        stand_in.push(StandIn {
            order,
            beta_s: pr.beta,
            rate_hz,
            delay_samples,
            spectral_radius: analysis::emulation_spectral_radius(
                order,
                pr.beta,
                pr.phi1,
                1.0 / rate_hz,
                delay_samples,
            )?,
        });
    }
    Ok(stand_in)
}

/// The headline case: the printed law on its design model with exact states, its delay
/// compensated or not.
fn headline_case<'a>(
    sampled: &'a [(&str, SampledLawReport)],
    comp: bool,
) -> Option<&'a SampledLawReport> {
    sampled
        .iter()
        .find(|(law, r)| {
            *law == "printed"
                && r.plant == LawPlant::DesignModel
                && r.sensing == LawSensing::ExactStates
                && r.delay_compensated == comp
                && r.mode1_shift_pct == 0.0
        })
        .map(|(_, r)| r)
}

/// The headline case's figures for JSON.
fn headline_json(sampled: &[(&str, SampledLawReport)], comp: bool) -> Option<serde_json::Value> {
    headline_case(sampled, comp).map(|r| {
        serde_json::json!({
            "spectral_radius": r.spectral_radius,
            "stable": r.stable,
            "least_damped": r.least_damped.first(),
        })
    })
}

/// What the numbers say that a user must not miss: the printed law, as printed, does not hold
/// on its own design model.
fn warnings(an: &Analysis) -> Vec<String> {
    [
        (true, "with its delay compensated"),
        (false, "with one sample of delay"),
    ]
    .into_iter()
    .filter_map(|(comp, how)| {
        let r = headline_case(&an.sampled, comp)?;
        (!r.stable).then(|| {
            format!(
                "the printed order-{} law on its design model, sampled at {} Hz {how}, \
                     is linearly unstable (spectral radius {:.4})",
                an.order, an.rate_hz, r.spectral_radius
            )
        })
    })
    .collect()
}

/// The JSON document.
fn print_json(an: &Analysis) -> CliResult {
    let cases: Vec<serde_json::Value> = an
        .sampled
        .iter()
        .map(|(law, r)| {
            let mut v = serde_json::to_value(r).expect("plain data");
            v["law"] = serde_json::Value::from(*law);
            v
        })
        .collect();
    let obj = serde_json::json!({
        "stability": an.report,
        "printed_law_on_design_model": {
            "order": an.order,
            "beta_s": an.beta_s,
            "rate_hz": an.rate_hz,
            "sensing": "exact-states",
            "delay_compensated": headline_json(&an.sampled, true),
            "one_sample_delay": headline_json(&an.sampled, false),
        },
        "sampled_loop": cases,
        "integrator_chain_stand_in": {
            "what": "the law's linear part emulated on a chain of n integrators (not the design model): NOT the loop, kept to show why the earlier 'cannot be sampled' claim was wrong",
            "cases": an.stand_in,
        },
    });
    out!(
        "{}",
        nanoservo::front::json::document("analyze", obj, &warnings(an))
    );
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or("none".into(), |v| format!("{:.1} ms", 1e3 * v))
}

/// Four significant digits, in exponent form outside 1e-3..1e5 (`0` for zero).
fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The human report: section 4's numbers, the sampled loops, the stand-in.
fn print_human(
    r: &StabilityReport,
    s: &[(&str, SampledLawReport)],
    stand_in: &[StandIn],
) -> super::CliResult {
    print_stability(r)?;
    out!();
    print_sampled(s)?;
    out!();
    print_stand_in(stand_in)
}

/// Section 4's numbers: the parameters' conditions, the convergence region, the settling time.
fn print_stability(r: &StabilityReport) -> CliResult {
    out!(
        "Stability of the proposed controller (section 4), order {}, printed parameters, SI units",
        r.order
    );
    out!(
        "  beta^(n-1)                      {} s^{}",
        num(r.beta_pow),
        r.order - 1
    );
    out!(
        "  phi1' (eq. 49)                  {:.4} (lambda-check = 1), {:.4} (= lambda1/lambda2)",
        r.phi1_prime[0],
        r.phi1_prime[1]
    );
    out!(
        "  phi2' without disturbance (50)  {:.4}",
        r.phi2_prime_nominal
    );
    out!(
        "  TDE error bound Delta-bar       {} m/s^{} ({})",
        num(r.delta_bar),
        r.order,
        r.delta_bar_source
    );
    out!(
        "  convergence region (54)         |s_{}| <= {} m",
        r.order - 1,
        num(r.convergence_radius_m)
    );
    if let Some(m) = r.observed_max_surface_m {
        out!(
            "  observed max |s_{}| in that run  {} m",
            r.order - 1,
            num(m)
        );
    }
    out!(
        "  settling-time bound (56)        {} without disturbance (|s| < 1)",
        opt(r.settling_time_bound_s)
    );
    out!(
        "                                  {} to twice the region with Delta-bar",
        opt(r.settling_time_to_twice_region_s)
    );
    Ok(())
}

/// One line per sampled loop: its spectral radius and least damped poles.
fn print_sampled(s: &[(&str, SampledLawReport)]) -> CliResult {
    out!(
        "The sampled loop linearised (terminal and switching terms left out), at the stage's rate; \
         closed-loop spectral radius and the least damped poles:"
    );
    for (law, c) in s {
        let poles: Vec<String> = c
            .least_damped
            .iter()
            .take(2)
            .map(|p| format!("{:.0} Hz zeta {:.4}", p.freq_hz, p.zeta))
            .collect();
        out!(
            "  {law:<8} n = {:>2}, beta {:.3e} s, {:<12} {:<12} {:<22} shift {:>+4} %: {:>9.6} ({}) {}",
            c.order,
            c.beta_s,
            match c.plant {
                LawPlant::DesignModel => "design model",
                LawPlant::Stage => "stage",
            },
            match c.sensing {
                LawSensing::ExactStates => "exact states",
                LawSensing::Observer => "observer",
            },
            if c.delay_compensated {
                "delay compensated"
            } else {
                "one sample of delay"
            },
            c.mode1_shift_pct,
            c.spectral_radius,
            if c.stable { "stable" } else { "UNSTABLE" },
            poles.join(", ")
        );
    }
    Ok(())
}

/// The chain-of-integrators stand-in, said to be NOT the loop.
fn print_stand_in(stand_in: &[StandIn]) -> CliResult {
    out!(
        "Stand-in, NOT the loop: the law's linear part emulated on a chain of integrators (the \
         earlier 'cannot be sampled' evidence):"
    );
    for c in stand_in {
        out!(
            "  n = {}, {:>9.0} Hz, delay {}: spectral radius {:.4}",
            c.order,
            c.rate_hz,
            c.delay_samples,
            c.spectral_radius
        );
    }
    Ok(())
}
