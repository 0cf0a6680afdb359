//! `nanoservo analyze`: section 4's stability numbers and the sampled loop of the sliding-mode
//! laws on their design model and on the stage.

use super::{CliError, CliResult};
use clap::Args;
use nanoservo::analysis::{self, LawPlant, LawSensing, SampledLawReport, StabilityReport};
use nanoservo::control::{SensingMode, smc};
use nanoservo::stage::IDEAL_SENSING_RATE_HZ;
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

pub fn run(a: &AnalyzeArgs) -> CliResult {
    if let Some(d) = a.delta_bar {
        if !(d.is_finite() && d >= 0.0) {
            return Err(CliError::Flag {
                flag: "--delta-bar",
                value: nanoservo::error::show(d),
                reason: "must be finite and >= 0".into(),
            });
        }
    }
    let stage = a.setup.stage()?;
    // the parameter file, or the paper's (scaled for a stage other than the reference)
    let params = super::DesignArgs::default()
        .resolve(&a.setup, &stage, &a.setup.stage_name())?
        .params;
    let report = analysis::stability_report(&params, &stage, a.delta_bar, SHOWCASE_FREQ_HZ)?;
    let cases = analysis::standard_cases(&params, &stage, &INCREMENTS_SIGNED_PCT);
    let mut sampled = Vec::new();
    for (law, case) in &cases {
        sampled.push((*law, analysis::sampled_law(&params, &stage, case)?));
    }
    // the headline pair: the printed law on its design model with exact states
    let pick = |comp: bool| {
        sampled.iter().find(|(law, r)| {
            *law == "printed"
                && r.plant == LawPlant::DesignModel
                && r.sensing == LawSensing::ExactStates
                && r.delay_compensated == comp
                && r.mode1_shift_pct == 0.0
        })
    };
    let headline = |comp: bool| {
        pick(comp).map(|(_, r)| {
            serde_json::json!({
                "spectral_radius": r.spectral_radius,
                "stable": r.stable,
                "least_damped": r.least_damped.first(),
            })
        })
    };
    // the chain-of-integrators stand-in, labelled for what it is
    let pr = &params.proposed;
    let n10 = smc::design_order(&params, SensingMode::Ideal);
    let delay = stage.timing.computational_delay_samples as usize;
    let mut stand_in = Vec::new();
    for (rate_hz, delay_samples) in [
        (stage.timing.sample_rate_hz, delay),
        (stage.timing.sample_rate_hz, 0),
        (IDEAL_SENSING_RATE_HZ, 0),
    ] {
        stand_in.push(StandIn {
            order: n10,
            beta_s: pr.beta,
            rate_hz,
            delay_samples,
            spectral_radius: analysis::emulation_spectral_radius(
                n10,
                pr.beta,
                pr.phi1,
                1.0 / rate_hz,
                delay_samples,
            )?,
        });
    }
    if a.json {
        let cases: Vec<serde_json::Value> = sampled
            .iter()
            .map(|(law, r)| {
                let mut v = serde_json::to_value(r).expect("plain data");
                v["law"] = serde_json::Value::from(*law);
                v
            })
            .collect();
        // what the numbers say that a user must not miss: the printed law, as printed, does
        // not hold on its own design model
        let warnings: Vec<String> = [
            (true, "with its delay compensated"),
            (false, "with one sample of delay"),
        ]
        .into_iter()
        .filter_map(|(comp, how)| {
            let (_, r) = pick(comp)?;
            (!r.stable).then(|| {
                format!(
                    "the printed order-{n10} law on its design model, sampled at {} Hz {how}, \
                         is linearly unstable (spectral radius {:.4})",
                    stage.timing.sample_rate_hz, r.spectral_radius
                )
            })
        })
        .collect();
        let obj = serde_json::json!({
            "stability": report,
            "printed_law_on_design_model": {
                "order": n10,
                "beta_s": pr.beta,
                "rate_hz": stage.timing.sample_rate_hz,
                "sensing": "exact-states",
                "delay_compensated": headline(true),
                "one_sample_delay": headline(false),
            },
            "sampled_loop": cases,
            "integrator_chain_stand_in": {
                "what": "the law's linear part emulated on a chain of n integrators (not the design model): NOT the loop, kept to show why the earlier 'cannot be sampled' claim was wrong",
                "cases": stand_in,
            },
        });
        out!(
            "{}",
            nanoservo::front::json::document("analyze", obj, &warnings)
        );
    } else {
        print_human(&report, &sampled, &stand_in)?;
    }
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

fn print_human(
    r: &StabilityReport,
    s: &[(&str, SampledLawReport)],
    stand_in: &[StandIn],
) -> super::CliResult {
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
    out!();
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
    out!();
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
