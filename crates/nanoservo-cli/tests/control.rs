//! The controller registry and the designs built from it.

use nanoservo::control::{ControllerKind, LoopBuilder, Params, SensingMode};
use nanoservo::stage::StageConfig;
use nanoservo_paper::protocol::{FREQUENCIES_HZ, PAPER_TABLE1_CSV, paper_cell};

#[test]
fn registry_names_are_unique_and_round_trip() {
    let mut names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    for k in ControllerKind::ALL {
        assert_eq!(ControllerKind::from_name(k.name()), Some(k));
        assert!(!k.label().is_empty() && !k.spec().info().summary.is_empty());
    }
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), ControllerKind::ALL.len(), "duplicate names");
    assert_eq!(ControllerKind::from_name("PID"), None, "names are exact");
    assert_eq!(ControllerKind::NotchPid.name(), "notch-pid");
}

/// The registry is whole: every real-time controller of the core (`Kind::ALL`, itself checked
/// against every variant by the core's tests) is built by exactly one kind of
/// `ControllerKind::ALL`. A controller added to `ControllerKind` but left out of `ALL` (which
/// every loop over the controllers iterates: validation, checks against the stage, scaling,
/// back-off, tables) fails here.
#[test]
fn the_registry_builds_every_core_controller_once() {
    use nanoservo_core::any_controller::Kind;
    let (p, st) = (Params::paper(), StageConfig::reference());
    let built: Vec<Kind> = ControllerKind::ALL
        .iter()
        .map(|&k| {
            LoopBuilder::new(k, &p, &st)
                .build()
                .unwrap()
                .controller
                .kind()
        })
        .collect();
    for kind in Kind::ALL {
        let n = built.iter().filter(|b| **b == kind).count();
        assert_eq!(
            n, 1,
            "{kind:?} is built by {n} entries of ControllerKind::ALL"
        );
    }
    assert_eq!(built.len(), Kind::ALL.len());
}

/// Every controller of the registry builds on the reference stage in both sensing modes, and
/// only the sliding-mode ones have a design order.
#[test]
fn every_controller_builds_in_both_sensing_modes() {
    let (p, st) = (Params::paper(), StageConfig::reference());
    for k in ControllerKind::ALL {
        for mode in SensingMode::ALL {
            let lp = LoopBuilder::new(k, &p, &st).sensing(mode).build().unwrap();
            assert_eq!(lp.kind, k);
            assert_eq!(lp.order.is_some(), k.is_sliding_mode(), "{k:?} {mode:?}");
            let rate = lp.stage().timing.sample_rate_hz;
            match mode {
                SensingMode::Measured => assert_eq!(rate, 20_000.0),
                SensingMode::Ideal => {
                    assert_eq!(rate, 1e6);
                    assert_eq!(lp.plant.derivatives, Some(10), "{k:?}");
                }
            }
        }
    }
}

/// The paper's columns are read from the shipped CSV by the registry's column names; the
/// controllers beyond the paper have none.
#[test]
fn paper_cells_come_from_the_printed_table() {
    assert_eq!(paper_cell(ControllerKind::Pid, 50.0), Some((2.43, 6.38)));
    assert_eq!(
        paper_cell(ControllerKind::Fotsmc, 100.0),
        Some((1.54, 2.34))
    );
    assert_eq!(paper_cell(ControllerKind::Lsmc, 25.0), Some((0.35, 1.84)));
    assert_eq!(paper_cell(ControllerKind::Ppfi, 25.0), Some((0.37, 1.94)));
    assert_eq!(paper_cell(ControllerKind::NotchPid, 50.0), None);
    assert_eq!(paper_cell(ControllerKind::Pid, 75.0), None);
    let header = PAPER_TABLE1_CSV.lines().next().unwrap();
    let in_paper = ControllerKind::ALL.iter().filter(|k| k.in_paper()).count();
    assert_eq!(header.split(',').count(), 2 + in_paper, "{header}");
    for k in ControllerKind::ALL.into_iter().filter(|k| k.in_paper()) {
        for f in FREQUENCIES_HZ {
            assert!(paper_cell(k, f).is_some(), "{k:?} {f}");
        }
    }
}

/// Each knob writes the field it names: setting it through the knob changes that dotted path
/// of the serialised parameters, and nothing else.
#[test]
fn knobs_write_the_field_they_name() {
    let p = Params::paper();
    let before: toml::Table = toml::from_str(&p.to_toml()).unwrap();
    for k in ControllerKind::ALL {
        let knobs = k.spec().knobs();
        assert!(!knobs.is_empty(), "{k:?} has nothing to tune");
        for knob in knobs {
            let v0 = (knob.get)(&p);
            assert!(v0.is_finite() && v0 > 0.0, "{}", knob.name);
            let mut q = p.clone();
            (knob.set)(&mut q, 0.5 * v0);
            assert_eq!((knob.get)(&q), 0.5 * v0, "{}", knob.name);
            let after: toml::Table = toml::from_str(&q.to_toml()).unwrap();
            let path = knob.name.split(' ').next().unwrap();
            let section = path.split('.').next().unwrap();
            for (name, value) in &before {
                if name == section {
                    assert_ne!(&after[name], value, "{}: {section} unchanged", knob.name);
                } else {
                    assert_eq!(&after[name], value, "{} also changed [{name}]", knob.name);
                }
            }
        }
    }
}

/// The notch-PID's notches sit on the lightly damped modes below Nyquist that no
/// anti-resonance within 15 % cancels, lowest first, at most `max_notches`.
#[test]
fn notches_are_placed_on_the_uncancelled_modes_below_nyquist() {
    let p = Params::paper();
    let reference = p.notch_pid.notches(&StageConfig::reference());
    // 716 Hz; 4.5 and 7 kHz sit beside anti-resonances at 4.3 and 7.3 kHz, 12 and 16 kHz are
    // above Nyquist
    assert_eq!(reference.len(), 1);
    assert_eq!(reference[0].freq_hz, 716.0);
    assert_eq!(reference[0].zeta_pole, p.notch_pid.notch_damping);
    assert!((reference[0].zeta_zero - 0.008 * p.notch_pid.notch_depth).abs() < 1e-15);
    // stage B: 420 Hz, then 1150 and 3200 Hz are cancelled (980, 3400 Hz), then 9 kHz
    let b = p
        .notch_pid
        .notches(&StageConfig::example("stage_b").unwrap());
    let f: Vec<f64> = b.iter().map(|n| n.freq_hz).collect();
    assert_eq!(f, [420.0, 9000.0]);
    let mut one = p.clone();
    one.notch_pid.max_notches = 1;
    assert_eq!(
        one.notch_pid
            .notches(&StageConfig::example("stage_b").unwrap())
            .len(),
        1
    );
}

/// Every section is validated whichever controller is run: a bad notch-PID value refuses the
/// whole file.
#[test]
fn every_section_is_validated() {
    for (text, field) in [
        ("[notch_pid]\nmax_notches = 3\n", "notch_pid.max_notches"),
        (
            "[notch_pid]\nnotch_damping = 1.5\n",
            "notch_pid.notch_damping",
        ),
        ("[notch_pid]\nkp = -1.0\n", "notch_pid.kp"),
        (
            "[pid]\nderivative_cutoff_hz = 0.0\n",
            "pid.derivative_cutoff_hz",
        ),
        ("[smc]\nmeasured_order = 11\n", "smc.measured_order"),
    ] {
        let e = Params::from_overrides(text, "p.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml") && e.contains(field), "{text}: {e}");
    }
}

/// The IRC's default design follows its stated rule: the damping loop is in IRC's regime
/// (`G(0) + D < 0` at every hysteresis slope, so no warning) and the loop has GM >= 6 dB and
/// PM >= 30 deg at every slope; a feedthrough that leaves the regime is warned about.
#[test]
fn irc_default_design_keeps_its_rule_and_leaving_the_regime_is_warned() {
    let (mut p, st) = (Params::paper(), StageConfig::reference());
    let k = ControllerKind::Irc;
    assert!(k.spec().warnings(&p, &st).is_empty());
    let m = nanoservo::analysis::controller_margins(k, &p, &st)
        .unwrap()
        .unwrap();
    for r in &m {
        assert!(r.stable(), "{r:?}");
        assert!(r.gain_margin_db.unwrap() >= 6.0, "{r:?}");
        assert!(r.phase_margin_deg.unwrap() >= 30.0, "{r:?}");
    }
    // -1.25 x the static gain at the highest slope
    let g_hi = m[2].plant_dc_gain;
    assert!(
        (p.irc.feedthrough / (-1.25 * g_hi) - 1.0).abs() < 0.01,
        "{g_hi}"
    );
    p.irc.feedthrough = -0.55;
    let w = k.spec().warnings(&p, &st);
    assert_eq!(w.len(), 1);
    assert!(w[0].contains("outside IRC's regime"), "{w:?}");
}

/// The IRC's static behaviour by hand: at rest the damping filter passes `1/|D|`, so the
/// tracking integral holds the bias; the closed loop tracks a slow triangle with the ramp lag
/// of its velocity constant `ki G(0)/(|D| - G(0))` (type-1 loop, error `200 f/Kv` % at most).
#[test]
fn irc_tracks_with_the_ramp_lag_of_its_velocity_constant() {
    let (mut p, st) = (Params::paper(), StageConfig::reference());
    p.irc.kp = 0.0;
    p.irc.ki = 300.0;
    let g0 = 0.54;
    let kv = p.irc.ki * g0 / (-p.irc.feedthrough - g0);
    let f = 5.0;
    let lp = LoopBuilder::new(ControllerKind::Irc, &p, &st)
        .build()
        .unwrap();
    let out = lp
        .run(&nanoservo::sim::RunSpec::triangle(&p.reference, f))
        .unwrap();
    let lag_pct = 200.0 * f / kv;
    // the hysteresis moves G(0) between 0.54 and 0.60 over a cycle: within 15 %
    assert!(
        (out.metrics.rms_pct / lag_pct - 1.0).abs() < 0.15,
        "{} vs {lag_pct}",
        out.metrics.rms_pct
    );
}
