use nanoservo::control::{ControllerKind, DesignSource, Params};
use nanoservo::learn::{self, filters};
use nanoservo::sim::RunSpec;
use nanoservo::stage::StageConfig;

fn m_idx(_: &learn::CheckedModel) -> usize {
    unsafe { IDX }
}
static mut IDX: usize = 0;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind = ControllerKind::from_name(&a[1]).unwrap();
    let f: f64 = a[2].parse().unwrap();
    let unc: f64 = a.get(3).map_or(10.0, |v| v.parse().unwrap());
    let params = Params::paper();
    let base = StageConfig::reference();
    let spec = RunSpec::triangle(&params.reference, f);
    let n = (20000.0 / f) as usize;
    let (models, _) = learn::models(
        kind,
        &params,
        &base,
        &DesignSource::default(),
        &spec,
        n,
        unc,
    )
    .unwrap();
    let nom = &models[0].p;
    print!("   f_Hz  |Pnom|um/V  ph  ");
    for m in &models[1..] {
        print!(" | {:>24}", m.label);
    }
    println!();
    for m in 1..=nom.values.len() {
        let fh = nom.bin_hz(m);
        if fh > 6000.0 {
            break;
        }
        let p0 = nom.values[m - 1];
        unsafe {
            IDX = m - 1;
        }
        print!(
            "{fh:7.0} {:8.3} {:7.1}",
            p0.norm() * 1e6,
            p0.arg().to_degrees()
        );
        let ps: Vec<_> = models.iter().map(|m| m.p.values[m_idx(m)]).collect();
        let (l, rs) = learn::design::robust_inverse(&ps);
        print!(
            " | minimax rho* {rs:5.3} gain {:6.3} {:7.1}",
            (l * p0).norm(),
            (l * p0).arg().to_degrees()
        );
        for md in &models[1..] {
            let r = md.p.values[m - 1] / p0;
            print!(
                " | ratio {:6.3} {:7.1} rho {:5.2}",
                r.norm(),
                r.arg().to_degrees(),
                (1.0 - 0.5 * r).norm()
            );
        }
        println!();
    }
    let _ = filters::Q_FLOOR;
}
#[allow(dead_code)]
fn unused() {}
