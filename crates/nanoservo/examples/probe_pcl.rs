use nanoservo::analysis::discrete_plant;
use nanoservo::control::{AnyController, ControllerKind, LoopBuilder, Params};
use nanoservo::lti::C64;
use nanoservo::sim::{RunSpec, simulate};
use nanoservo::stage::StageConfig;
use nanoservo_core::{Controller, Fault, OperatingPoint, StepInput};

struct Excited {
    inner: AnyController,
    exc: Vec<f64>,
    k: usize,
    on: bool,
}
impl Controller for Excited {
    fn step(&mut self, i: &StepInput<'_>) -> f64 {
        let u = self.inner.step(i);
        let d = if self.on {
            self.exc[self.k % self.exc.len()]
        } else {
            0.0
        };
        self.k += 1;
        u + d
    }
    fn reset(&mut self, op: OperatingPoint) {
        self.inner.reset(op);
        self.k = 0;
    }
    fn fault(&self) -> Option<Fault> {
        self.inner.fault()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let kind = ControllerKind::from_name(&args[1]).unwrap();
    let f0: f64 = args[2].parse().unwrap();
    let amp: f64 = args[3].parse().unwrap();
    let params = Params::paper();
    let stage = StageConfig::reference();
    let lp = LoopBuilder::new(kind, &params, &stage).build().unwrap();
    let n = (20000.0 / f0).round() as usize;
    // multisine over bins 1..n/2
    let mut exc = vec![0.0; n];
    let kmax = n / 2 - 1;
    let only: usize = args.get(4).map(|v| v.parse().unwrap()).unwrap_or(0);
    let phase: f64 = args.get(5).map(|v| v.parse().unwrap()).unwrap_or(0.0);
    for k in 1..=kmax {
        if only != 0 && k != only {
            continue;
        }
        let ph = if only != 0 {
            phase.to_radians()
        } else {
            -std::f64::consts::PI * (k * (k - 1)) as f64 / kmax as f64
        };
        for t in 0..n {
            exc[t] += (2.0 * std::f64::consts::PI * (k * t) as f64 / n as f64 + ph).cos();
        }
    }
    let pk = exc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for v in &mut exc {
        *v *= amp / pk;
    }
    let spec = RunSpec {
        record: true,
        ..RunSpec::triangle(&params.reference, f0)
    };
    let mut run = |on: bool| {
        let mut plant = lp.plant.instantiate(1).unwrap();
        let mut c = Excited {
            inner: lp.controller.clone(),
            exc: exc.clone(),
            k: 0,
            on,
        };
        simulate(&mut plant, &mut c, &spec, &mut |_, _| {}).unwrap()
    };
    let a = run(false);
    let b = run(true);
    let ta = a.trace.unwrap();
    let tb = b.trace.unwrap();
    let start = 6 * n;
    let periods = 4;
    // DFT of y difference averaged
    let s = 0.2e6; // V/m
    let disc = discrete_plant(&stage, stage.hysteresis_slopes().1).unwrap();
    let kfb = kind.spec().feedback(&params, &stage).unwrap();
    for k in [1usize, 3, 5, 7, 9, 11, 15, 21, 25, 31, 41, 51, 61, 81, 99] {
        if only != 0 && k != only {
            continue;
        }
        if k > kmax {
            continue;
        }
        let mut y = C64::new(0.0, 0.0);
        let mut d = C64::new(0.0, 0.0);
        for t in 0..periods * n {
            let w = -2.0 * std::f64::consts::PI * (k * t) as f64 / n as f64;
            let z = C64::new(w.cos(), w.sin());
            y += z * (tb.y[start + t] - ta.y[start + t]);
            d += z * (tb.u[start + t] - ta.u[start + t] - 0.0);
            let _ = d;
        }
        let mut dd = C64::new(0.0, 0.0);
        for t in 0..periods * n {
            let w = -2.0 * std::f64::consts::PI * (k * t) as f64 / n as f64;
            dd += C64::new(w.cos(), w.sin()) * exc[t % n];
        }
        let pcl = y / dd; // m/V
        let f = k as f64 * f0;
        let w = 2.0 * std::f64::consts::PI * f / 20000.0;
        let zz = C64::new(w.cos(), w.sin());
        let p = disc.ss.eval(zz).unwrap();
        let an = match &kfb {
            Some(kf) => {
                let kv = kf.eval(zz).unwrap();
                Some(p / (1.0 + kv * p) / s)
            }
            None => None,
        };
        println!(
            "{f:7.0} Hz  Pcl {:9.4} um/V {:8.1} deg   open P {:8.4} {:8.1}  analytic {:?}",
            pcl.norm() * 1e6,
            pcl.arg().to_degrees(),
            p.norm() / s * 1e6,
            p.arg().to_degrees(),
            an.map(|a| (a.norm() * 1e6, a.arg().to_degrees()))
        );
    }
}
