//! The results that take minutes, shipped as data files with their provenance, so that
//! `reproduce` only reads them and `reproduce --retune` recomputes them:
//!
//! - `data/tuned/tuned.toml`: every controller tuned on the one stage (the auto-tuned table);
//! - `data/tuned/robust.toml`: every controller robust-tuned over an ensemble (the fair
//!   comparison);
//! - `data/tuned/ensemble.toml`: the paper's, the tuned and the robust-tuned parameter sets
//!   over the evaluation ensembles (the robustness table and the ensemble form of Fig. 7);
//! - `data/tuned/ablations.toml`: the ablations (seconds, most of them at the ideal-sensing
//!   rate of 1 MHz: shipped so that `reproduce` stays fast).
//!
//! Each file records the fingerprint of everything it was computed from: the starting
//! parameters, the stage, the search or ensemble settings, the knobs and their ranges, and
//! [`RESULTS_VERSION`]. [`Precomputed::stale`] recomputes the fingerprints from the current
//! code and inputs; the tests also re-run what is cheap (each tuned set's figures on the stage,
//! a few stages of each ensemble) and compare with the file, so a change of the simulator or a
//! controller that alters the results fails a test until `reproduce --retune` is run.

use super::ablations::{self, AblationCell};
use super::protocol::{
    ENSEMBLE_SAMPLES, ENSEMBLE_SEED, ENSEMBLE_SPREADS_PCT, FREQUENCIES_HZ, ROBUST_SAMPLES,
    ROBUST_SEED, ROBUST_SPREAD_PCT, SEED, SHOWCASE_FREQ_HZ, TUNE_BUDGET,
};
use crate::fingerprint::fingerprint;
use nanoservo::analysis::{EnsembleSpec, EnsembleStats, SampleOutcome, run_ensemble};
use nanoservo::control::{ControllerKind, Params, SensingMode, Setup};
use nanoservo::error::{Error, Result};
use nanoservo::io as file_io;
use nanoservo::optimize::DifferentialEvolution;
use nanoservo::stage::StageConfig;
use nanoservo::tune::{self, Objective, RobustSpec, RobustStatistic, TuneSpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Version of what the shipped results compute: bump it when a change alters the searches or
/// the ensembles in a way the inputs do not show (the tests' re-runs catch a changed
/// simulator or controller). 3: the loop's reference from the exact phase of the sample index
/// (`nanoservo_core::reference::ReferenceClock`), every corner on its entering segment.
pub const RESULTS_VERSION: u32 = 3;

/// The shipped files, embedded.
const SHIPPED: [(&str, &str); 4] = [
    ("tuned.toml", include_str!("../data/tuned/tuned.toml")),
    ("robust.toml", include_str!("../data/tuned/robust.toml")),
    ("ensemble.toml", include_str!("../data/tuned/ensemble.toml")),
    (
        "ablations.toml",
        include_str!("../data/tuned/ablations.toml"),
    ),
];

/// Where `reproduce --retune` writes by default: the shipped files' place in the source tree
/// (relative to the working directory, the repository's root when run as the README says).
pub const SOURCE_TREE_DIR: &str = "crates/nanoservo-paper/data/tuned";

/// Stage indices of each ensemble whose outcomes are recorded, for the tests' re-runs.
const SPOT_STAGES: usize = 2;

/// What `--retune` computes (the protocol's values by default; the tests use small ones).
#[derive(Clone, Debug, PartialEq)]
pub struct RetuneSettings {
    /// Controllers.
    pub controllers: Vec<ControllerKind>,
    /// Evaluations of each search.
    pub budget: usize,
    /// Triangle frequencies of the searches (Hz).
    pub freqs_hz: Vec<f64>,
    /// Seed of the searches.
    pub seed: u64,
    /// The robust tuning's ensemble and statistic.
    pub robust: RobustSpec,
    /// Stages of each evaluation ensemble.
    pub ensemble_samples: usize,
    /// Seed of the evaluation ensembles.
    pub ensemble_seed: u64,
    /// Their spreads (%).
    pub ensemble_spreads_pct: Vec<f64>,
    /// Their triangle frequency (Hz).
    pub ensemble_freq_hz: f64,
}

impl Default for RetuneSettings {
    fn default() -> Self {
        Self {
            controllers: ControllerKind::ALL.to_vec(),
            budget: TUNE_BUDGET,
            freqs_hz: FREQUENCIES_HZ.to_vec(),
            seed: SEED,
            robust: RobustSpec {
                ensemble: EnsembleSpec::new(ROBUST_SAMPLES, ROBUST_SPREAD_PCT, ROBUST_SEED),
                statistic: RobustStatistic::P95,
            },
            ensemble_samples: ENSEMBLE_SAMPLES,
            ensemble_seed: ENSEMBLE_SEED,
            ensemble_spreads_pct: ENSEMBLE_SPREADS_PCT.to_vec(),
            ensemble_freq_hz: SHOWCASE_FREQ_HZ,
        }
    }
}

/// Each controller's parameters in one set.
pub(crate) type ParameterSet = Vec<(ControllerKind, Params)>;

/// Which parameter set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SetKind {
    /// The paper's parameters (and nanoservo's stated adaptations).
    Paper,
    /// Tuned on the one stage.
    Tuned,
    /// Robust-tuned over an ensemble.
    Robust,
}

impl SetKind {
    /// All, in the report's order.
    pub const ALL: [SetKind; 3] = [SetKind::Paper, SetKind::Tuned, SetKind::Robust];

    /// Label in tables.
    pub fn label(self) -> &'static str {
        match self {
            SetKind::Paper => "paper's parameters",
            SetKind::Tuned => "tuned on the stage",
            SetKind::Robust => "robust-tuned",
        }
    }
}

/// One tuned controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TunedSet {
    /// Controller name.
    pub controller: String,
    /// Search method.
    pub method: String,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Tuned value of each knob, by its name.
    pub knobs: BTreeMap<String, f64>,
    /// The starting value of each knob.
    pub start: BTreeMap<String, f64>,
    /// The objective at the start and tuned (robust cost for a robust tuning).
    pub objective_start: Option<f64>,
    /// The objective tuned.
    pub objective_tuned: f64,
    /// `[freq_hz, rms_pct, max_pct]` of the tuned set on the stage.
    pub cells: Vec<[f64; 3]>,
    /// Robust tuning: the tuning stages on which the tuned set holds.
    pub holds: Option<usize>,
}

/// The robust settings as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustRecord {
    /// Stages.
    pub samples: usize,
    /// Spread (%).
    pub spread_pct: f64,
    /// Seed.
    pub seed: u64,
    /// `worst` or `p95`.
    pub statistic: String,
}

/// `tuned.toml` or `robust.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TunedFile {
    /// How to regenerate it.
    pub written_by: String,
    /// The program's version that wrote it (informational).
    pub nanoservo_version: String,
    /// [`RESULTS_VERSION`] when written.
    pub results_version: u32,
    /// Fingerprint of the inputs.
    pub inputs_hash: String,
    /// Objective.
    pub objective: String,
    /// Frequencies (Hz).
    pub freqs_hz: Vec<f64>,
    /// Budget per controller.
    pub budget: usize,
    /// Search seed.
    pub seed: u64,
    /// Robust settings, for `robust.toml`.
    pub robust: Option<RobustRecord>,
    /// One per controller.
    pub set: Vec<TunedSet>,
}

/// One ensemble summary as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleRecord {
    /// Which parameter set.
    pub set: SetKind,
    /// Controller name.
    pub controller: String,
    /// Spread (%).
    pub spread_pct: f64,
    /// Stages that hold.
    pub stable: usize,
    /// Fraction that holds.
    pub fraction_stable: f64,
    /// Median MAX (%).
    pub max_pct_median: Option<f64>,
    /// 95th percentile of MAX (%).
    pub max_pct_p95: Option<f64>,
    /// Median RMS (%).
    pub rms_pct_median: Option<f64>,
    /// 95th percentile of RMS (%).
    pub rms_pct_p95: Option<f64>,
    /// The first `SPOT_STAGES` (2) stages' outcomes, which the tests re-run.
    pub spot: Vec<SpotRecord>,
}

/// One stage's outcome as recorded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotRecord {
    /// Stage index.
    pub index: usize,
    /// MAX (%), absent if the loop did not hold.
    pub max_pct: Option<f64>,
    /// RMS (%).
    pub rms_pct: Option<f64>,
}

/// `ensemble.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleFile {
    /// How to regenerate it.
    pub written_by: String,
    /// The program's version that wrote it (informational).
    pub nanoservo_version: String,
    /// [`RESULTS_VERSION`] when written.
    pub results_version: u32,
    /// Fingerprint of the inputs (the parameter sets of the other two files included).
    pub inputs_hash: String,
    /// Stages per ensemble.
    pub samples: usize,
    /// Seed.
    pub seed: u64,
    /// Triangle frequency (Hz).
    pub freq_hz: f64,
    /// Spreads (%).
    pub spreads_pct: Vec<f64>,
    /// Per set, controller and spread.
    pub summary: Vec<EnsembleRecord>,
}

/// One ablation cell as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AblationRecord {
    /// Variant name ([`ablations::ABLATIONS`]).
    pub variant: String,
    /// Controller name.
    pub controller: String,
    /// `measured` or `ideal`.
    pub sensing: String,
    /// Triangle frequency (Hz).
    pub freq_hz: f64,
    /// eq. (57) (%).
    pub rms_pct: Option<f64>,
    /// eq. (58) (%).
    pub max_pct: Option<f64>,
    /// `ok`, `not applicable` or why the run failed.
    pub status: String,
}

/// `ablations.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AblationFile {
    /// How to regenerate it.
    pub written_by: String,
    /// The program's version that wrote it (informational).
    pub nanoservo_version: String,
    /// [`RESULTS_VERSION`] when written.
    pub results_version: u32,
    /// Fingerprint of the inputs.
    pub inputs_hash: String,
    /// Every cell.
    pub cell: Vec<AblationRecord>,
}

impl AblationFile {
    /// The cells, named as the code names them.
    ///
    /// # Errors
    /// A variant or sensing mode this code does not know (a stale file).
    pub(crate) fn cells(&self) -> Result<Vec<AblationCell>> {
        self.cell
            .iter()
            .map(|r| {
                let ab = ablations::ABLATIONS
                    .iter()
                    .find(|a| a.name == r.variant)
                    .ok_or_else(|| {
                        stale_error(
                            "data/tuned/ablations.toml",
                            &format!("unknown {}", r.variant),
                        )
                    })?;
                let sensing = SensingMode::ALL
                    .into_iter()
                    .find(|s| s.name() == r.sensing)
                    .ok_or_else(|| {
                        stale_error(
                            "data/tuned/ablations.toml",
                            &format!("sensing {}", r.sensing),
                        )
                    })?;
                Ok(AblationCell {
                    variant: ab.name,
                    controller: ab.controller,
                    sensing,
                    freq_hz: r.freq_hz,
                    rms_pct: r.rms_pct,
                    max_pct: r.max_pct,
                    status: r.status.clone(),
                })
            })
            .collect()
    }
}

fn ablation_records(cells: &[AblationCell]) -> Vec<AblationRecord> {
    cells
        .iter()
        .map(|c| AblationRecord {
            variant: c.variant.into(),
            controller: c.controller.name().into(),
            sensing: c.sensing.name().into(),
            freq_hz: c.freq_hz,
            rms_pct: c.rms_pct,
            max_pct: c.max_pct,
            status: c.status.clone(),
        })
        .collect()
}

/// The fingerprint of the ablations' inputs.
fn ablation_hash(params: &Params, stage: &StageConfig) -> String {
    let mut text = format!(
        "results {RESULTS_VERSION}\n{}\n{}\nfreqs {FREQUENCIES_HZ:?} seed {SEED}\n",
        params.to_toml(),
        toml::to_string(stage).expect("a stage serialises"),
    );
    for a in &ablations::ABLATIONS {
        text.push_str(&format!(
            "{} {} {} {} {}\n",
            a.name,
            a.controller.name(),
            a.what,
            a.apply.is_some(),
            a.measured_only
        ));
    }
    fingerprint(&text)
}

/// The four files.
#[derive(Clone, Debug, PartialEq)]
pub struct Precomputed {
    /// Tuned on the stage.
    pub tuned: TunedFile,
    /// Robust-tuned.
    pub robust: TunedFile,
    /// The ensembles.
    pub ensemble: EnsembleFile,
    /// The ablations.
    pub ablations: AblationFile,
}

/// Who wrote a results file (the files record it; the command line is the CLI's business).
const WRITTEN_BY: &str = "nanoservo reproduce, retuning";

fn knob_signature(kind: ControllerKind) -> String {
    format!("{:?}", kind.spec().knobs())
}

/// The search settings of `settings` for `kind`.
fn tune_spec(settings: &RetuneSettings, kind: ControllerKind, robust: bool) -> TuneSpec {
    TuneSpec {
        robust: robust.then_some(settings.robust),
        ..TuneSpec::new(
            kind,
            Objective::Max,
            settings.freqs_hz.clone(),
            settings.budget,
        )
    }
}

/// The fingerprint of a tuned file's inputs.
fn tuned_hash(params: &Params, stage: &StageConfig, s: &RetuneSettings, robust: bool) -> String {
    let mut text = format!(
        "results {RESULTS_VERSION}\n{}\n{}\nseed {}\n",
        params.to_toml(),
        toml::to_string(stage).expect("a stage serialises"),
        s.seed
    );
    for &k in &s.controllers {
        text.push_str(&format!(
            "{:?}\n{}\n",
            tune_spec(s, k, robust),
            knob_signature(k)
        ));
    }
    fingerprint(&text)
}

/// The fingerprint of the ensemble file's inputs: the parameter sets it evaluates.
fn ensemble_hash(
    sets: &[(SetKind, ParameterSet)],
    stage: &StageConfig,
    s: &RetuneSettings,
) -> String {
    let mut text = format!(
        "results {RESULTS_VERSION}\n{}\nsamples {} seed {} freq {:?} spreads {:?}\n",
        toml::to_string(stage).expect("a stage serialises"),
        s.ensemble_samples,
        s.ensemble_seed,
        s.ensemble_freq_hz,
        s.ensemble_spreads_pct
    );
    for (kind, set) in sets {
        for (k, p) in set {
            text.push_str(&format!("{kind:?} {}\n{}\n", k.name(), p.to_toml()));
        }
    }
    fingerprint(&text)
}

fn stale_error(what: &str, why: &str) -> Error {
    Error::NoSolution(format!(
        "{what} is stale ({why}): regenerate it ({})",
        nanoservo::error::Setting::Retune
    ))
}

impl TunedFile {
    /// The set of `kind`.
    pub(crate) fn set_of(&self, kind: ControllerKind) -> Option<&TunedSet> {
        self.set.iter().find(|s| s.controller == kind.name())
    }

    /// `base` with `kind`'s tuned knobs.
    ///
    /// # Errors
    /// The file has no set for `kind` or lacks one of its knobs (it is stale).
    pub(crate) fn params_of(&self, kind: ControllerKind, base: &Params) -> Result<Params> {
        let set = self
            .set_of(kind)
            .ok_or_else(|| stale_error("a tuned file", &format!("no set for {}", kind.name())))?;
        let mut p = base.clone();
        for k in kind.spec().knobs() {
            let v = set.knobs.get(k.name).ok_or_else(|| {
                stale_error(
                    "a tuned file",
                    &format!("{} has no knob `{}`", kind.name(), k.name),
                )
            })?;
            (k.set)(&mut p, *v);
        }
        Ok(p)
    }
}

impl Precomputed {
    /// The shipped files.
    ///
    /// # Errors
    /// A file that does not parse (a bad edit).
    pub fn shipped() -> Result<Self> {
        let parse = |i: usize| {
            let (name, text) = SHIPPED[i];
            (format!("embedded data/tuned/{name}"), text)
        };
        let (o0, t0) = parse(0);
        let (o1, t1) = parse(1);
        let (o2, t2) = parse(2);
        let (o3, t3) = parse(3);
        Ok(Self {
            tuned: file_io::parse_toml(t0, &o0)?,
            robust: file_io::parse_toml(t1, &o1)?,
            ensemble: file_io::parse_toml(t2, &o2)?,
            ablations: file_io::parse_toml(t3, &o3)?,
        })
    }

    /// The parameter sets, per controller of `settings`.
    ///
    /// # Errors
    /// A tuned file without a set or knob (stale).
    pub(crate) fn sets(
        &self,
        base: &Params,
        settings: &RetuneSettings,
    ) -> Result<Vec<(SetKind, ParameterSet)>> {
        SetKind::ALL
            .iter()
            .map(|&kind| {
                let set = settings
                    .controllers
                    .iter()
                    .map(|&k| {
                        Ok((
                            k,
                            match kind {
                                SetKind::Paper => base.clone(),
                                SetKind::Tuned => self.tuned.params_of(k, base)?,
                                SetKind::Robust => self.robust.params_of(k, base)?,
                            },
                        ))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok((kind, set))
            })
            .collect()
    }

    /// Why each file is stale against the current code and inputs (empty: all current).
    pub fn stale(&self, base: &Params, stage: &StageConfig, s: &RetuneSettings) -> Vec<String> {
        let mut out = Vec::new();
        for (name, file, robust) in [
            ("data/tuned/tuned.toml", &self.tuned, false),
            ("data/tuned/robust.toml", &self.robust, true),
        ] {
            if file.inputs_hash != tuned_hash(base, stage, s, robust) {
                out.push(format!(
                    "{name}: its inputs changed (parameters, stage, search settings or knobs)"
                ));
            }
        }
        match self.sets(base, s) {
            Ok(sets) => {
                if self.ensemble.inputs_hash != ensemble_hash(&sets, stage, s) {
                    out.push(
                        "data/tuned/ensemble.toml: its inputs changed (a parameter set, the \
                         stage or the ensemble settings)"
                            .into(),
                    );
                }
            }
            Err(e) => out.push(e.to_string()),
        }
        if self.ablations.inputs_hash != ablation_hash(base, stage) {
            out.push(
                "data/tuned/ablations.toml: its inputs changed (the parameters, the stage or the \
                 variants)"
                    .into(),
            );
        }
        out
    }

    /// The summary of `set`, `kind` at `spread_pct`.
    pub fn summary(
        &self,
        set: SetKind,
        kind: ControllerKind,
        spread_pct: f64,
    ) -> Option<&EnsembleRecord> {
        self.ensemble
            .summary
            .iter()
            .find(|r| r.set == set && r.controller == kind.name() && r.spread_pct == spread_pct)
    }

    /// Write the three files into `dir` (created if missing).
    ///
    /// # Errors
    /// The directory or a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(file_io::io_error("create", dir))?;
        let header = "# nanoservo's shipped results (see src/paper/precomputed.rs): written by \
                      the reproduction's retuning; a test fails when they are stale.\n";
        let texts = [
            toml::to_string(&self.tuned).expect("plain data serialises"),
            toml::to_string(&self.robust).expect("plain data serialises"),
            toml::to_string(&self.ensemble).expect("plain data serialises"),
            toml::to_string(&self.ablations).expect("plain data serialises"),
        ];
        let mut out = Vec::new();
        for ((name, _), text) in SHIPPED.iter().zip(texts) {
            let p = dir.join(name);
            file_io::write_text(&p, &format!("{header}{text}"))?;
            out.push(p);
        }
        Ok(out)
    }
}

/// Tune every controller of `s` (on the stage, or robustly) from `base`.
fn tune_all(
    base: &Params,
    stage: &StageConfig,
    s: &RetuneSettings,
    robust: bool,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<TunedFile> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let what = if robust { "robust-tuning" } else { "tuning" };
    // the controllers' searches run concurrently (each deterministic); `progress` hears the
    // evaluations done over all of them
    let done: Vec<AtomicUsize> = s.controllers.iter().map(|_| AtomicUsize::new(0)).collect();
    let totals: Vec<AtomicUsize> = s
        .controllers
        .iter()
        .map(|_| AtomicUsize::new(s.budget))
        .collect();
    let sum = |v: &[AtomicUsize]| v.iter().map(|a| a.load(Ordering::Relaxed)).sum::<usize>();
    progress(what, 0, sum(&totals));
    let sets = s
        .controllers
        .par_iter()
        .enumerate()
        .map(|(i, &k)| {
            let spec = tune_spec(s, k, robust);
            let t = tune::tune(
                &spec,
                base,
                Setup::on(stage),
                &DifferentialEvolution { seed: s.seed },
                &|d, total| {
                    done[i].store(d, Ordering::Relaxed);
                    totals[i].store(total, Ordering::Relaxed);
                    progress(what, sum(&done), sum(&totals));
                },
            )?;
            let objective_tuned = t.tuned.objective(robust).ok_or_else(|| {
                Error::NoSolution(format!("the tuned {} set is infeasible", k.name()))
            })?;
            Ok(TunedSet {
                controller: k.name().into(),
                method: t.method.into(),
                evaluations: t.evaluations,
                knobs: t
                    .knobs
                    .iter()
                    .map(|(n, _, v)| (n.to_string(), *v))
                    .collect(),
                start: t
                    .knobs
                    .iter()
                    .map(|(n, v, _)| (n.to_string(), *v))
                    .collect(),
                objective_start: t.start.objective(robust),
                objective_tuned,
                cells: t.tuned.cells.iter().map(|c| [c.0, c.1, c.2]).collect(),
                holds: t.tuned.robust_holds,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(TunedFile {
        written_by: WRITTEN_BY.into(),
        nanoservo_version: env!("CARGO_PKG_VERSION").into(),
        results_version: RESULTS_VERSION,
        inputs_hash: tuned_hash(base, stage, s, robust),
        objective: Objective::Max.name().into(),
        freqs_hz: s.freqs_hz.clone(),
        budget: s.budget,
        seed: s.seed,
        robust: robust.then(|| RobustRecord {
            samples: s.robust.ensemble.samples,
            spread_pct: s.robust.ensemble.spread_pct,
            seed: s.robust.ensemble.seed,
            statistic: s.robust.statistic.name().into(),
        }),
        set: sets,
    })
}

/// The ensemble summaries of `sets`.
fn evaluate(
    sets: &[(SetKind, ParameterSet)],
    stage: &StageConfig,
    s: &RetuneSettings,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<EnsembleFile> {
    let mut summary = Vec::new();
    for (kind, set) in sets {
        for &spread in &s.ensemble_spreads_pct {
            progress(&format!("ensemble: {} at {spread} %", kind.label()), 0, 0);
            let designs: Vec<(ControllerKind, &Params)> =
                set.iter().map(|(k, p)| (*k, p)).collect();
            let spec = EnsembleSpec::new(s.ensemble_samples, spread, s.ensemble_seed);
            let e = run_ensemble(
                &designs,
                Setup::on(stage),
                &spec,
                &[s.ensemble_freq_hz],
                &|_, _| {},
            )?;
            for (st, outcomes) in e.stats.iter().zip(&e.outcomes) {
                summary.push(record(*kind, spread, st, outcomes));
            }
        }
    }
    Ok(EnsembleFile {
        written_by: WRITTEN_BY.into(),
        nanoservo_version: env!("CARGO_PKG_VERSION").into(),
        results_version: RESULTS_VERSION,
        inputs_hash: ensemble_hash(sets, stage, s),
        samples: s.ensemble_samples,
        seed: s.ensemble_seed,
        freq_hz: s.ensemble_freq_hz,
        spreads_pct: s.ensemble_spreads_pct.clone(),
        summary,
    })
}

fn record(set: SetKind, spread: f64, st: &EnsembleStats, o: &[SampleOutcome]) -> EnsembleRecord {
    EnsembleRecord {
        set,
        controller: st.controller.name().into(),
        spread_pct: spread,
        stable: st.stable,
        fraction_stable: st.fraction_stable,
        max_pct_median: st.max_pct_median,
        max_pct_p95: st.max_pct_p95,
        rms_pct_median: st.rms_pct_median,
        rms_pct_p95: st.rms_pct_p95,
        spot: o
            .iter()
            .take(SPOT_STAGES)
            .map(|x| SpotRecord {
                index: x.index,
                max_pct: x.max_pct,
                rms_pct: x.rms_pct,
            })
            .collect(),
    }
}

/// Recompute everything (minutes with the protocol's settings). `progress(what, done, total)`
/// names each step and counts the tunings' evaluations (`total` 0 where there is no count).
///
/// # Errors
/// A search or an ensemble fails.
pub fn regenerate(
    base: &Params,
    stage: &StageConfig,
    s: &RetuneSettings,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<Precomputed> {
    let tuned = tune_all(base, stage, s, false, progress)?;
    let robust = tune_all(base, stage, s, true, progress)?;
    let mut p = Precomputed {
        tuned,
        robust,
        ensemble: EnsembleFile {
            written_by: String::new(),
            nanoservo_version: String::new(),
            results_version: RESULTS_VERSION,
            inputs_hash: String::new(),
            samples: 0,
            seed: 0,
            freq_hz: 0.0,
            spreads_pct: vec![],
            summary: vec![],
        },
        ablations: AblationFile {
            written_by: String::new(),
            nanoservo_version: String::new(),
            results_version: RESULTS_VERSION,
            inputs_hash: String::new(),
            cell: vec![],
        },
    };
    let sets = p.sets(base, s)?;
    p.ensemble = evaluate(&sets, stage, s, progress)?;
    progress("ablations", 0, 0);
    p.ablations = ablation_file(base, stage)?;
    Ok(p)
}

/// The ablations' file, recomputed (seconds).
///
/// # Errors
/// A variant cannot be built.
fn ablation_file(base: &Params, stage: &StageConfig) -> Result<AblationFile> {
    Ok(AblationFile {
        written_by: WRITTEN_BY.into(),
        nanoservo_version: env!("CARGO_PKG_VERSION").into(),
        results_version: RESULTS_VERSION,
        inputs_hash: ablation_hash(base, stage),
        cell: ablation_records(&ablations::run(base, stage, None)?),
    })
}

/// Re-run what is cheap and compare with the file: each tuned set's figures on the stage and
/// the recorded stages of each ensemble. Returns the differences (empty: the file reproduces),
/// each naming what differs; `rel_tol` is the relative tolerance.
///
/// # Errors
/// A controller cannot be built, or a stale file lacks a set.
pub fn recheck(
    p: &Precomputed,
    base: &Params,
    stage: &StageConfig,
    s: &RetuneSettings,
    rel_tol: f64,
) -> Result<Vec<String>> {
    let close = |a: f64, b: f64| (a - b).abs() <= rel_tol * b.abs().max(1e-12);
    let mut diffs = recheck_tuned(p, base, stage, s, &close)?;
    diffs.extend(recheck_ensembles(p, base, stage, s, &close)?);
    diffs.extend(recheck_ablations(p, base, stage, &close)?);
    Ok(diffs)
}

/// Whether a recomputed figure is close to the recorded one (the second).
type Close<'a> = &'a dyn Fn(f64, f64) -> bool;

/// [`recheck`] of each tuned and robust-tuned set: its cells on the stage.
fn recheck_tuned(
    p: &Precomputed,
    base: &Params,
    stage: &StageConfig,
    s: &RetuneSettings,
    close: Close<'_>,
) -> Result<Vec<String>> {
    let mut diffs = Vec::new();
    for (file, name) in [(&p.tuned, "tuned"), (&p.robust, "robust")] {
        for &k in &s.controllers {
            let params = file.params_of(k, base)?;
            let scored = tune::score(
                &TuneSpec::new(k, Objective::Max, file.freqs_hz.clone(), file.budget),
                &params,
                Setup::on(stage),
            );
            let recorded = &file.set_of(k).expect("params_of found it").cells;
            let same = scored.cells.len() == recorded.len()
                && scored
                    .cells
                    .iter()
                    .zip(recorded)
                    .all(|(c, r)| c.0 == r[0] && close(c.1, r[1]) && close(c.2, r[2]));
            if !same {
                diffs.push(format!(
                    "{name} {}: recorded {recorded:?}, now {:?}",
                    k.name(),
                    scored.cells
                ));
            }
        }
    }
    Ok(diffs)
}

/// [`recheck`] of the ensembles: the recorded stages of each summary, drawn and run again.
fn recheck_ensembles(
    p: &Precomputed,
    base: &Params,
    stage: &StageConfig,
    s: &RetuneSettings,
    close: Close<'_>,
) -> Result<Vec<String>> {
    let mut diffs = Vec::new();
    let sets = p.sets(base, s)?;
    for r in &p.ensemble.summary {
        let Some(kind) = ControllerKind::from_name(&r.controller) else {
            diffs.push(format!("ensemble: unknown controller {}", r.controller));
            continue;
        };
        let Some(params) = sets
            .iter()
            .find(|(k, _)| *k == r.set)
            .and_then(|(_, set)| set.iter().find(|(k, _)| *k == kind))
            .map(|(_, p)| p)
        else {
            continue;
        };
        let spec = EnsembleSpec::new(p.ensemble.samples, r.spread_pct, p.ensemble.seed);
        let design = nanoservo::analysis::NominalDesign::new(kind, params, stage)?;
        for spot in &r.spot {
            let drawn = nanoservo::analysis::draw_stage(stage, &spec, spot.index)?;
            let o = design.run_on(&drawn, p.ensemble.freq_hz)?;
            let same = match (o.max_pct, spot.max_pct, o.rms_pct, spot.rms_pct) {
                (Some(a), Some(b), Some(c), Some(d)) => close(a, b) && close(c, d),
                (None, None, None, None) => true,
                _ => false,
            };
            if !same {
                diffs.push(format!(
                    "ensemble {:?} {} {} % stage {}: recorded {spot:?}, now {o:?}",
                    r.set, r.controller, r.spread_pct, spot.index
                ));
            }
        }
    }
    Ok(diffs)
}

/// [`recheck`] of the ablations: every cell under measured sensing, and one variant under
/// ideal sensing (1 MHz).
fn recheck_ablations(
    p: &Precomputed,
    base: &Params,
    stage: &StageConfig,
    close: Close<'_>,
) -> Result<Vec<String>> {
    let recorded = p.ablations.cells()?;
    let now = ablations::run_where(base, stage, None, &|a, sensing| {
        sensing == SensingMode::Measured || a.name == RECHECKED_IDEAL_ABLATION
    })?;
    let mut diffs = Vec::new();
    for c in &now {
        let r = recorded
            .iter()
            .find(|r| r.variant == c.variant && r.sensing == c.sensing && r.freq_hz == c.freq_hz);
        let same = r.is_some_and(|r| {
            r.status == c.status
                && match (r.max_pct, c.max_pct, r.rms_pct, c.rms_pct) {
                    (Some(a), Some(b), Some(x), Some(y)) => close(b, a) && close(y, x),
                    (None, None, None, None) => true,
                    _ => false,
                }
        });
        if !same {
            diffs.push(format!("ablation {c:?}: recorded {r:?}"));
        }
    }
    Ok(diffs)
}

/// The ideal-sensing ablation the tests re-run (each costs about a second at 1 MHz).
const RECHECKED_IDEAL_ABLATION: &str = "phi2-zero";
