//! `nanoservo stage build`: a stage file (a digital twin) from identified models and the
//! datasheet numbers the records cannot separate.

use super::{CliError, CliResult};
use clap::{Args, Subcommand};
use nanoservo::model::{HysteresisFile, ModelFile};
use nanoservo::stage::twin::{self, Datasheet};
use std::path::PathBuf;

/// Arguments of `stage`.
#[derive(Args, Debug)]
pub struct StageArgs {
    #[command(subcommand)]
    action: StageAction,
}

#[derive(Subcommand, Debug)]
enum StageAction {
    /// A stage file from an identified linear model and Bouc-Wen element (a digital twin);
    /// every value is written with its origin.
    Build(BuildArgs),
}

/// Arguments of `stage build`.
#[derive(Args, Debug)]
struct BuildArgs {
    /// Identified linear model (`nanoservo identify --out`).
    #[arg(long)]
    model: PathBuf,
    /// Identified Bouc-Wen element (`nanoservo identify-hysteresis --out`).
    #[arg(long)]
    hysteresis: PathBuf,
    /// The stage file to write.
    #[arg(long)]
    out: PathBuf,
    /// Amplifier gain (V/V); default 20 (the reference stage's).
    #[arg(long, allow_negative_numbers = true)]
    amp_gain: Option<f64>,
    /// Amplifier output range MIN,MAX (V); default 0,200.
    #[arg(long, allow_hyphen_values = true)]
    amp_range: Option<String>,
    /// Sensor sensitivity (V/um); default 0.2.
    #[arg(long, allow_negative_numbers = true)]
    sensor_v_per_um: Option<f64>,
    /// Sensor noise (nm RMS); default: from the chirp record's rest, else 1.
    #[arg(long, allow_negative_numbers = true)]
    sensor_noise_nm: Option<f64>,
    /// Operating point, DC command at the amplifier input (V); default: the hysteresis
    /// record's first input.
    #[arg(long, allow_negative_numbers = true)]
    bias_v: Option<f64>,
    /// DAC resolution (bits); default 16.
    #[arg(long)]
    dac_bits: Option<u32>,
    /// DAC range MIN,MAX (V); default -10,10.
    #[arg(long, allow_hyphen_values = true)]
    dac_range: Option<String>,
    /// ADC resolution (bits); default 16.
    #[arg(long)]
    adc_bits: Option<u32>,
    /// ADC range MIN,MAX (V); default -10,10.
    #[arg(long, allow_hyphen_values = true)]
    adc_range: Option<String>,
    /// Loop delay: samples from reading the ADC to the command reaching the DAC; default: the
    /// model's record delay.
    #[arg(long)]
    loop_delay: Option<u32>,
}

fn range(flag: &'static str, v: &Option<String>) -> CliResult<Option<(f64, f64)>> {
    let Some(s) = v else { return Ok(None) };
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(a), Ok(b)) => Ok(Some((a, b))),
            _ => Err(CliError::Flag {
                flag,
                value: s.clone(),
                reason: "must be two numbers MIN,MAX".into(),
            }),
        },
        _ => Err(CliError::Flag {
            flag,
            value: s.clone(),
            reason: "must be two numbers MIN,MAX".into(),
        }),
    }
}

pub fn run(a: &StageArgs) -> CliResult {
    match &a.action {
        StageAction::Build(b) => build(b),
    }
}

fn build(a: &BuildArgs) -> CliResult {
    let ds = Datasheet {
        amp_gain_v_per_v: a.amp_gain,
        amp_range_v: range("--amp-range", &a.amp_range)?,
        sensor_v_per_um: a.sensor_v_per_um,
        sensor_noise_nm: a.sensor_noise_nm,
        bias_v: a.bias_v,
        dac_bits: a.dac_bits,
        dac_range_v: range("--dac-range", &a.dac_range)?,
        adc_bits: a.adc_bits,
        adc_range_v: range("--adc-range", &a.adc_range)?,
        loop_delay_samples: a.loop_delay,
    };
    ds.validate()?;
    let model = ModelFile::from_file(&a.model)?;
    let element = HysteresisFile::from_file(&a.hysteresis)?;
    let t = twin::build(
        &model,
        &a.model.display().to_string(),
        &element,
        &a.hysteresis.display().to_string(),
        &ds,
    )?;
    t.write(&a.out)?;
    let st = &t.stage;
    let (lo, hi) = st.command_range();
    out!(
        "nanoservo stage build: {} from {} and {}",
        a.out.display(),
        a.model.display(),
        a.hysteresis.display()
    );
    out!(
        "  loop        {} Hz, {} sample(s) of delay; command range {lo}-{hi} V, bias {} V",
        st.timing.sample_rate_hz,
        st.timing.computational_delay_samples,
        st.operating_point.bias_v
    );
    let modes: Vec<String> = st
        .mechanics
        .modes
        .iter()
        .map(|m| format!("{:.1} Hz (zeta {:.4})", m.freq_hz, m.zeta))
        .collect();
    out!(
        "  mechanics   modes {}; {} anti-resonance(s), {} real pole(s), {} real zero(s); static gain {:.4}",
        modes.join(", "),
        st.mechanics.antiresonances.len(),
        st.mechanics.real_poles_hz.len(),
        st.mechanics.real_zeros_hz.len(),
        st.mechanics.dc_gain
    );
    let h = &st.hysteresis;
    out!(
        "  hysteresis  d {:.5} um/V, alpha1 {:.5} um/V, alpha2 {:.5} 1/V, alpha3 {:.5} 1/V",
        h.d_um_per_v,
        h.alpha1_um_per_v,
        h.alpha2_per_v,
        h.alpha3_per_v
    );
    out!(
        "  datasheet   amplifier x{} ({}-{} V), sensor {} V/um ({:.3} nm noise); origins in the file",
        st.amplifier.gain_v_per_v,
        st.amplifier.min_output_v,
        st.amplifier.max_output_v,
        st.sensor.sensitivity_v_per_um,
        st.sensor.noise_rms_nm
    );
    if t.warnings.is_empty() {
        out!("  checks      no warning");
    }
    for w in &t.warnings {
        out!("  warning     {}", super::error::with_flags(w));
    }
    Ok(())
}
