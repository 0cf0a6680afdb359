//! Differential evolution (Storn & Price 1997), strategy current-to-best/1/bin, with a fixed
//! budget, seeded, and parallel over each generation's trials.
//!
//! ```text
//! v = x_i + F (x_best - x_i) + F (x_r1 - x_r2),   trial = binomial crossover of x_i and v (CR)
//! ```
//!
//! `F` is dithered per generation in `[F_MIN, F_MAX]`; a coordinate that leaves its bounds is
//! put halfway between the parent's value and the bound. All random numbers are drawn in a
//! fixed order from the crate's seeded generator before the generation's costs are evaluated in
//! parallel, so a run is identical for a seed whatever the number of threads.

use crate::util::rng::Rng;
use rayon::prelude::*;

/// Lower end of the dithered mutation factor.
pub(crate) const F_MIN: f64 = 0.5;
/// Upper end of the dithered mutation factor.
pub(crate) const F_MAX: f64 = 0.9;
/// Crossover probability.
pub(crate) const CROSSOVER: f64 = 0.9;

/// Population and budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DeSettings {
    /// Individuals (>= 4).
    pub population: usize,
    /// Generations after the initial population.
    pub generations: usize,
    /// Seed of the random stream.
    pub seed: u64,
}

/// Result of a run.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DeResult {
    /// Best point found.
    pub best: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// Cost evaluations.
    pub evaluations: usize,
}

fn index(rng: &mut Rng, n: usize) -> usize {
    ((rng.uniform() * n as f64).ceil() as usize).clamp(1, n) - 1
}

/// Minimise `cost` over the box `bounds` (`(lo, hi)` per coordinate). Non-finite costs count
/// as infinite. `progress(g)` is called after generation `g` (`0` = initial population).
pub(crate) fn minimise<F>(
    bounds: &[(f64, f64)],
    cost: F,
    settings: DeSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> DeResult
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimise_from(bounds, &[], cost, settings, progress)
}

/// [`minimise`] with `starts` (clamped into the box) replacing the first individuals of the
/// random initial population, so a known good point is never lost.
pub(crate) fn minimise_from<F>(
    bounds: &[(f64, f64)],
    starts: &[Vec<f64>],
    cost: F,
    settings: DeSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> DeResult
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    minimise_bounded(bounds, starts, |x, _| cost(x), settings, progress)
}

/// [`minimise_from`] with a cost told the value it will be compared with: a trial is
/// evaluated as `cost(trial, parent's cost)` and replaces its parent only if its cost is at
/// most that, so `cost` may stop as soon as it knows it exceeds the bound and return anything
/// above it (the initial population gets an infinite bound). The search, its random stream
/// and its result are exactly those of [`minimise_from`] with the exact cost.
pub(crate) fn minimise_bounded<F>(
    bounds: &[(f64, f64)],
    starts: &[Vec<f64>],
    cost: F,
    settings: DeSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> DeResult
where
    F: Fn(&[f64], f64) -> f64 + Sync,
{
    let np = settings.population.max(4);
    let mut rng = Rng::new(settings.seed);
    let finite = |c: f64| if c.is_finite() { c } else { f64::INFINITY };
    let mut pop = initial_population(bounds, starts, np, &mut rng);
    let mut costs: Vec<f64> = pop
        .par_iter()
        .map(|x| finite(cost(x, f64::INFINITY)))
        .collect();
    let mut evaluations = np;
    progress(0);
    for g in 1..=settings.generations {
        let best = best_index(&costs);
        let f = F_MIN + (F_MAX - F_MIN) * rng.uniform();
        let trials = trial_vectors(&pop, best, f, bounds, &mut rng);
        let trial_costs: Vec<f64> = trials
            .par_iter()
            .zip(&costs)
            .map(|(x, &parent)| finite(cost(x, parent)))
            .collect();
        evaluations += np;
        for (i, (t, c)) in trials.into_iter().zip(trial_costs).enumerate() {
            if c <= costs[i] {
                pop[i] = t;
                costs[i] = c;
            }
        }
        progress(g);
    }
    let best = best_index(&costs);
    DeResult {
        best: pop[best].clone(),
        cost: costs[best],
        evaluations,
    }
}

/// The initial population: `np` uniform random points in the box, the first replaced by
/// `starts` (clamped into it).
fn initial_population(
    bounds: &[(f64, f64)],
    starts: &[Vec<f64>],
    np: usize,
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let mut pop: Vec<Vec<f64>> = (0..np)
        .map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| lo + (hi - lo) * rng.uniform())
                .collect()
        })
        .collect();
    for (slot, start) in pop.iter_mut().zip(starts) {
        *slot = start
            .iter()
            .zip(bounds)
            .map(|(&v, &(lo, hi))| v.clamp(lo, hi))
            .collect();
    }
    pop
}

/// The trial of every individual (current-to-best/1/bin with scale `f`; a component beyond
/// the box is put halfway between the parent and the bound).
fn trial_vectors(
    pop: &[Vec<f64>],
    best: usize,
    f: f64,
    bounds: &[(f64, f64)],
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let (np, dim) = (pop.len(), bounds.len());
    (0..np)
        .map(|i| {
            let r1 = loop {
                let r = index(rng, np);
                if r != i {
                    break r;
                }
            };
            let r2 = loop {
                let r = index(rng, np);
                if r != i && r != r1 {
                    break r;
                }
            };
            let forced = index(rng, dim);
            (0..dim)
                .map(|j| {
                    let x = pop[i][j];
                    if j != forced && rng.uniform() > CROSSOVER {
                        return x;
                    }
                    let v = x + f * (pop[best][j] - x) + f * (pop[r1][j] - pop[r2][j]);
                    let (lo, hi) = bounds[j];
                    if v < lo {
                        0.5 * (lo + x)
                    } else if v > hi {
                        0.5 * (hi + x)
                    } else {
                        v
                    }
                })
                .collect()
        })
        .collect()
}

/// The index of the least cost (the first of equals; 0 if empty).
fn best_index(costs: &[f64]) -> usize {
    (0..costs.len())
        .min_by(|&a, &b| costs[a].total_cmp(&costs[b]))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_shifted_rosenbrock_valley() {
        // minimum 0 at (1.5, 2.25): a curved valley that defeats coordinate search
        let f = |x: &[f64]| (1.5 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let settings = DeSettings {
            population: 30,
            generations: 300,
            seed: 3,
        };
        let r = minimise(&[(-3.0, 3.0), (-3.0, 6.0)], f, settings, &|_| {});
        assert!(
            (r.best[0] - 1.5).abs() < 1e-3 && (r.best[1] - 2.25).abs() < 2e-3,
            "{r:?}"
        );
        assert_eq!(r.evaluations, 30 * 301);
    }

    #[test]
    fn a_cost_that_stops_above_its_bound_gives_the_same_search() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        // the exact cost, and one that gives up (returns 1e300) whenever it exceeds the bound
        let f = |x: &[f64]| (1.5 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let stopped = AtomicUsize::new(0);
        let lazy = |x: &[f64], bound: f64| {
            let c = f(x);
            if c > bound {
                stopped.fetch_add(1, Ordering::Relaxed);
                1e300
            } else {
                c
            }
        };
        let s = DeSettings {
            population: 20,
            generations: 60,
            seed: 5,
        };
        let b = [(-3.0, 3.0), (-3.0, 6.0)];
        let exact = minimise_from(&b, &[vec![0.0, 0.0]], f, s, &|_| {});
        let bounded = minimise_bounded(&b, &[vec![0.0, 0.0]], lazy, s, &|_| {});
        assert_eq!(exact, bounded);
        assert!(stopped.load(Ordering::Relaxed) > 100, "the bound was used");
    }

    #[test]
    fn same_seed_same_result_and_bounds_respected() {
        let f = |x: &[f64]| x.iter().map(|v| (v - 0.3).powi(2)).sum::<f64>();
        let s = DeSettings {
            population: 12,
            generations: 20,
            seed: 9,
        };
        let b = [(0.0, 1.0); 3];
        let (r1, r2) = (minimise(&b, f, s, &|_| {}), minimise(&b, f, s, &|_| {}));
        assert_eq!(r1, r2);
        assert!(r1.best.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}
